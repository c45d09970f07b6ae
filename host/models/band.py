"""The measured contraction band: mean +- sd across trials on a common time grid.

Trials of one setting are filmed separately, need not share time stamps and
may miss frames, so they are put on one grid before averaging: the frame
period, from t = 0 (the exhaust command) to the end of the shortest trial.
Each trial is linearly interpolated onto it. The band is the mean +- the
sample standard deviation (ddof = 1; 0 with a single trial).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from host.dataset import Dataset, Trial


@dataclass(frozen=True)
class Band:
    """Mean and sd of the displacement of one setting's trials on ``time_s``."""

    time_s: np.ndarray
    mean_m: np.ndarray
    sd_m: np.ndarray
    n_trials: int

    @property
    def lower_m(self) -> np.ndarray:
        return self.mean_m - self.sd_m

    @property
    def upper_m(self) -> np.ndarray:
        return self.mean_m + self.sd_m


def measured_band(trials: list[Trial], frame_rate_hz: float) -> Band:
    """Band of ``trials`` (one valve setting) on the frame-period grid from 0."""
    if not trials:
        raise ValueError("measured_band needs at least one trial")
    end_s = min(float(t.time_s[-1]) for t in trials)
    period = 1.0 / frame_rate_hz
    count = int(np.floor(end_s / period + 1e-9)) + 1 if end_s >= 0 else 1
    grid = np.arange(count) * period
    rows = np.array([np.interp(grid, t.time_s, t.displacement_m) for t in trials])
    sd = rows.std(axis=0, ddof=1) if len(trials) > 1 else np.zeros(grid.size)
    return Band(time_s=grid, mean_m=rows.mean(axis=0), sd_m=sd, n_trials=len(trials))


def setting_band(dataset: Dataset, valve: str, setting: float) -> Band:
    """Band of one valve setting of a dataset (``setting`` as in :class:`Trial`)."""
    trials = dataset.contraction.select(valve, setting)
    if not trials:
        raise ValueError(f"no {valve} contractions at setting {setting!r}")
    return measured_band(trials, dataset.rig.frame_rate_hz)
