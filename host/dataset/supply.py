"""Supply levels: the pressures a session ran its strokes at, from the readings.

A dataset records the supply gauge's reading per launch (launch.csv
``supply_kpa``) and, for a session over several pressures, per contraction
trial (contraction.csv ``supply_kpa``, an extension: docs/DATASET.md). The
readings of one level scatter by the regulator's band and the gauge's noise (a
few kPa); levels set apart for a sweep are tens of kPa apart. Sorted readings
split into levels wherever two neighbours lie more than :data:`LEVEL_GAP_KPA`
apart.
"""

from __future__ import annotations

import numpy as np

LEVEL_GAP_KPA = 10.0


def level_index(readings_kpa: np.ndarray, gap_kpa: float = LEVEL_GAP_KPA) -> np.ndarray:
    """The level (0, 1, ... from the lowest) of each reading; NaN readings get -1."""
    values = np.asarray(readings_kpa, float)
    out = -np.ones(values.size, int)
    ok = np.flatnonzero(np.isfinite(values))
    if ok.size == 0:
        return out
    order = ok[np.argsort(values[ok], kind="stable")]
    jumps = np.r_[0, np.diff(values[order]) > gap_kpa].cumsum()
    out[order] = jumps
    return out


def level_means(readings_kpa: np.ndarray, gap_kpa: float = LEVEL_GAP_KPA) -> np.ndarray:
    """The mean reading of each level, lowest first."""
    values = np.asarray(readings_kpa, float)
    idx = level_index(values, gap_kpa)
    return np.asarray([values[idx == k].mean() for k in range(idx.max() + 1)])
