"""Calibration: fit a model to a bench dataset and write calibration.json.

The models and their plug-in interface live in :mod:`host.models`
(:mod:`host.models.interface`); :mod:`host.calibrate.document` is the
calibration.json document, :mod:`host.calibrate.table` the Table I layout.
"""
