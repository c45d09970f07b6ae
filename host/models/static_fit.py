"""Step 1 of the paper model: displacement as a quadratic in held pressure.

The paper pools every static trial into one quadratic fit; the quasi-static
contraction model then assumes the actuator is always on this curve.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from host.dataset import StaticData
from host.errors import InputError
from host.models.polyfit import PolyFit, polyfit

MIN_STATIC_PRESSURES = 3


def fit_static(static: StaticData, file: str | Path = "static.csv") -> PolyFit:
    """Pooled quadratic ``displacement_m = c0 + c1 p + c2 p^2`` (p gauge, Pa).

    Needs at least three distinct pressures: two would fit any quadratic exactly
    and say nothing about the curvature.
    """
    distinct = np.unique(static.pressure_pa)
    if distinct.size < MIN_STATIC_PRESSURES:
        raise InputError(
            f"static fit needs at least {MIN_STATIC_PRESSURES} distinct pressures, "
            f"found {distinct.size}",
            file=file,
        )
    return polyfit(static.pressure_pa, static.displacement_m, 2)
