"""Calibration: fit a model to a bench dataset and write calibration.json.

:mod:`host.calibrate.api` is the model plug-in interface (registry, options,
``ModelFit``); :mod:`host.calibrate.document` builds the calibration document.
"""

from host.calibrate.api import (
    CO_FITS,
    MODELS,
    CalibrateOptions,
    ModelFit,
    Progress,
    fit_model,
    get_fit_function,
)

__all__ = [
    "CO_FITS",
    "MODELS",
    "CalibrateOptions",
    "ModelFit",
    "Progress",
    "fit_model",
    "get_fit_function",
]
