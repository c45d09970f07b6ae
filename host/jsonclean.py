"""Plain JSON values from what the pipeline computes: the one cleaner of every document.

numpy scalars and arrays become Python numbers and lists, dict keys strings,
NaN and infinities None (JSON has neither). ``significant_digits`` rounds every
float for documents whose bytes must not move with the last bit of a library
(calibration.json: 12, truth.json: 10); None keeps each float exact
(diagnosis.json). Rounding also writes -0.0 as 0.0; a float that rounding would
carry past the largest float (within half a last digit of it) is kept exact.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def clean(value: Any, significant_digits: int | None = None) -> Any:
    """``value`` as plain JSON data (see the module docstring)."""
    if isinstance(value, dict):
        return {str(k): clean(v, significant_digits) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [clean(v, significant_digits) for v in value]
    if isinstance(value, np.ndarray):
        return [clean(v, significant_digits) for v in value.tolist()]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, bool):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return None
        if significant_digits is None:
            return value
        if value == 0.0:
            return 0.0
        rounded = float(f"{value:.{significant_digits}g}")
        # within half a last digit of the largest float, rounding up overflows
        return rounded if math.isfinite(rounded) else value
    return value
