"""``host diagnose``: find what the paper model gets wrong, name the cause, measure the gain.

:mod:`breakdown` (residuals by setting and phase; the ``where_wrong`` and
``attribution`` sections), :mod:`crossval` (held-out errors per fold, by a Newton
step or a walk of simulated steps from the full fit), :mod:`selection` (forward
selection of causes with cross-validation and BIC; the ``selection`` section),
:mod:`causes` (the ``causes`` section), :mod:`parameters` (the fitted parameters as
reported: ``inherent``, ``gate_areas``, ``confounded``), :mod:`gain` (held-out
launch error and contraction RMSE of the paper, dynamic and extended models; the
``gain`` section), :mod:`run` (the fits and the assembled diagnosis.json;
``diagnose_dataset``, the pipeline step), :mod:`report` (Markdown + PNG),
:mod:`table1` (the dynamic model's leave-one-out on the paper's Table I).
"""
