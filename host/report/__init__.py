"""``host report``: a Markdown page with PNG plots comparing a calibration to its data.

:mod:`host.report.inputs` reads and checks calibration.json against the
dataset, :mod:`host.report.plots` draws the figures, :mod:`host.report.page`
writes report.md.
"""
