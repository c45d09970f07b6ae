"""The SOFD's drop-test areas as measurements with an error, not as exact numbers.

Every time the servo is commanded the gate lands somewhere in the SG90's
deadband and seats a little differently, so one commanded angle does not give
one area: the drop test's trials at an angle scatter by a few per cent (more on
the end stop, where the seal decides the area). The contraction runs and
launches at that angle re-command the gate and see their own draws of the same
scatter. Treating the drop test's mean area as exact leaves the model no way to
absorb that mismatch but a catalogued cause that adds SOFD area (``blast_leak``),
named then for a mismatch of areas (docs/DYNAMIC_MODEL.md, "Gate areas").

So the model carries one correction per commanded SOFD angle that the runs use:
the area in use is the drop-test area x ``exp(delta)``. Each ``delta`` has a
Gaussian prior, mean 0 and sd the scatter of one commanded setting as the drop
test itself measured it (:func:`command_scatter`), which enters the least
squares as one pseudo-residual ``delta / sd``. The contraction runs at an angle
then decide its ``delta`` within what the drop test allows, and a cause can no
longer win on one angle's area alone: a real cause has to explain a pattern
across angles (or a trend, or a pressure dependence) that per-angle areas
cannot. A run between the corrected angles (a rack drift's, or the jump
table's) gets ``delta`` interpolated linearly in angle, held outside.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from host.dataset import DropData
from host.models.causes.base import Param

DELTA_BOUND = 0.4
"""|delta| limit (log area): +-49 %, far beyond any prior (a few %); only a safety net."""
MIN_PRIOR_SD = 0.01
"""The smallest prior sd (log area): a drop test whose trials happen to agree to
0.1 % does not make the gate reproducible to 0.1 %."""


def command_scatter(per_setting: list[DropData], point_sd: np.ndarray, fit_ratio) -> np.ndarray:
    """Per drop setting: sd of log(area) of one commanded setting.

    Each trial re-commands the setting, so the spread of the per-trial ratios is
    the setting's own reproducibility (deadband, seat) plus the drop reading's
    noise. Three trials give a poor sd, so each setting's is raised to the
    pooled one (root mean square over settings) when it is smaller: the pooled
    value is the typical reproducibility, a setting's larger own value is kept
    (the end stop really is worse). With fewer than two usable trials anywhere,
    ``point_sd`` (each setting's ratio's sd of log, from its points) is used.

    ``per_setting`` holds the drop rows of each setting;
    ``fit_ratio(supply_pa, drop_pa) -> (ratio, sd_log)`` is the drop test's
    ratio estimator (:func:`host.models.dynamic.characterisation.fit_area_ratio`).
    """
    own = []
    for sel in per_setting:
        logs = []
        for t in np.unique(sel.trial):
            m = sel.trial == t
            r, _ = fit_ratio(sel.supply_pa[m], sel.drop_pa[m])
            if np.isfinite(r) and r > 0:
                logs.append(np.log(r))
        own.append(float(np.std(logs, ddof=1)) if len(logs) >= 2 else np.nan)
    own_a = np.array(own)
    if np.any(np.isfinite(own_a)):
        pooled = float(np.sqrt(np.nanmean(own_a**2)))
        out = np.where(np.isfinite(own_a), np.maximum(own_a, pooled), pooled)
    else:
        out = np.asarray(point_sd, float)
    return np.maximum(np.nan_to_num(out, nan=MIN_PRIOR_SD), MIN_PRIOR_SD)


def param_name(angle_deg: float) -> str:
    return f"gate_area_{angle_deg:g}deg"


@dataclass(frozen=True)
class GateAreas:
    """The per-angle corrections of one dataset: which angles, their priors."""

    angles_deg: np.ndarray  # ascending, the commanded SOFD angles of the runs
    prior_sd: np.ndarray  # sd of each delta (log area)

    @staticmethod
    def of(
        run_angles_deg: np.ndarray,
        drop_settings: np.ndarray,
        drop_sd: np.ndarray,
        drop_trials: np.ndarray,
    ) -> GateAreas:
        """Corrections for the run angles; each prior is that of a difference of means.

        ``delta`` is the mean area of the runs at an angle against the drop test's
        mean there: with one command's scatter ``s``, ``n_d`` drop trials and
        ``n_r`` runs, its sd is ``s sqrt(1 / n_d + 1 / n_r)``.
        """
        runs = np.asarray(run_angles_deg, float)
        angles, n_runs = np.unique(runs, return_counts=True)
        if not drop_settings.size:
            return GateAreas(angles, np.full(angles.size, MIN_PRIOR_SD))
        s = np.interp(angles, drop_settings, drop_sd)
        n_drop = np.maximum(np.interp(angles, drop_settings, drop_trials), 1.0)
        sd = s * np.sqrt(1.0 / n_drop + 1.0 / n_runs)
        return GateAreas(angles, np.maximum(sd, MIN_PRIOR_SD))

    @property
    def params(self) -> tuple[Param, ...]:
        return tuple(
            Param(param_name(a), "% (log area)", -DELTA_BOUND, DELTA_BOUND, 0.0, 0.0, 100.0, "-")
            for a in self.angles_deg
        )

    def scale(self, delta: np.ndarray, angle_deg: np.ndarray) -> np.ndarray:
        """Area factor exp(delta) at each commanded angle (linear in angle between)."""
        if self.angles_deg.size == 0:
            return np.ones(np.shape(angle_deg))
        return np.exp(np.interp(np.asarray(angle_deg, float), self.angles_deg, delta))

    def prior_residuals(self, delta: np.ndarray) -> np.ndarray:
        """The priors as least-squares rows: delta / sd."""
        return np.asarray(delta, float) / self.prior_sd
