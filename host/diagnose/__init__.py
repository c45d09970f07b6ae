"""``host diagnose``: find what the paper model gets wrong, name the cause, measure the gain.

:mod:`breakdown` (residuals by setting and phase), :mod:`crossval` (held-out
errors by one Newton step per fold), :mod:`selection` (forward selection of
causes with cross-validation and BIC), :mod:`gain` (held-out launch error and
contraction RMSE of the paper, dynamic and extended models), :mod:`run` (the
whole diagnosis as one JSON-ready dict), :mod:`report` (Markdown + PNG).
"""
