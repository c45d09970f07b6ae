"""Measure the gain: held-out launch error and contraction RMSE, model by model.

Held-out launch error is leave-one-angle-out: each commanded angle's launches are
predicted by the model fitted without them (the refit walked from the full fit by a
few simulated, damped Gauss-Newton steps, :mod:`host.diagnose.crossval`), and the
error is that of the angle's mean height, as in the paper's Table I. The contraction
RMSE is leave-one-trial-out in the same way. The paper model never fits launch
heights (its launch prediction is built from the static, drop and contraction
tests), so its launch error is held out by construction; its contraction curves are
its own quasi-static predictions. :func:`gain_report` is the diagnosis's ``gain``
section.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from host.dataset import Dataset
from host.diagnose.breakdown import rmse_mm
from host.diagnose.crossval import WALK_SIMULATIONS, held_out_residuals, residual_groups
from host.models.dynamic.fitting import FitResult

GAIN_METHOD = (
    "launch: leave-one-angle-out, mean height per angle; contraction: "
    "leave-one-trial-out RMSE; both refits walked from the full fit by damped "
    "Gauss-Newton steps with its Jacobian, each step simulated"
)


def launch_groups(result: FitResult) -> np.ndarray:
    """Fold labels: one fold per launch angle; contraction residuals are never held out.

    A launch's tracked primed displacement goes with its height (a row of its
    run): an angle held out is held out whole. The contraction trials' rows and
    the priors are never held out here.
    """
    runs = result.model.runs
    launch = result.model.characterisation.dataset.launch
    per_run = np.full(runs.size, -1)
    if launch is not None:
        angles = np.array(launch.angles())
        per_run[runs.is_launch] = np.searchsorted(angles, launch.angle_deg)
    run = result.layout.run
    return np.where(run >= 0, per_run[run], -1)


def held_out_heights_m(result: FitResult) -> np.ndarray:
    """Every launch's height predicted with its angle held out (m)."""
    ds = result.model.characterisation.dataset
    if ds.launch is None:
        return np.zeros(0)
    groups = launch_groups(result)
    ho = held_out_residuals(result, groups, skip=(-1,), simulations=WALK_SIMULATIONS)
    sigma = result.fit_weights.sigma_launch_m
    return ds.launch.height_m + ho[result.layout.launch] * sigma


def held_out_contraction_rmse_m(result: FitResult) -> float:
    """Leave-one-trial-out contraction RMSE (m), from the fitted frames."""
    groups = residual_groups(result, "trial")
    ho = held_out_residuals(result, groups, simulations=WALK_SIMULATIONS)
    wc = result.fit_weights.contraction_per_m
    return float(np.sqrt(np.mean((ho[result.layout.contraction] / wc) ** 2)))


def off_end_stop_mean(rows: list[dict[str, Any]], end_stop_deg: float | None) -> float | None:
    """Mean |%| of the ``by_angle`` rows of :func:`launch_errors` other than the end
    stop's (rig.toml ``servo_min_deg``). At the stop the seal, not the opening, sets
    the gate's area, and it seats afresh at every command: the drop test, the
    contraction block and the launch block each see their own seat. None without an
    end stop or without another angle."""
    if end_stop_deg is None:
        return None
    errs = [
        abs(r["error_percent"])
        for r in rows
        if r["error_percent"] is not None and r["angle_deg"] != end_stop_deg
    ]
    return float(np.mean(errs)) if errs else None


def launch_errors(
    dataset_heights: np.ndarray,
    angles: np.ndarray,
    predicted: np.ndarray,
    end_stop_deg: float | None = None,
) -> dict[str, Any]:
    """Per-angle % error of the mean height; mean and max |%|, and the mean off the
    end stop (:func:`off_end_stop_mean`; None when ``end_stop_deg`` is not given)."""
    rows = []
    for a in np.unique(angles):
        k = angles == a
        meas = float(np.mean(dataset_heights[k]))
        pred = float(np.mean(predicted[k]))
        rows.append(
            {
                "angle_deg": float(a),
                "measured_mm": meas * 1e3,
                "model_mm": pred * 1e3,
                "error_percent": 100.0 * (pred - meas) / meas if meas > 0 else None,
            }
        )
    errs = [abs(r["error_percent"]) for r in rows if r["error_percent"] is not None]
    return {
        "by_angle": rows,
        "mean_abs_percent": float(np.mean(errs)) if errs else None,
        "max_abs_percent": float(np.max(errs)) if errs else None,
        "mean_abs_percent_off_end_stop": off_end_stop_mean(rows, end_stop_deg),
    }


def gain_report(
    dataset: Dataset,
    paper_curves: list[np.ndarray] | None,
    paper_heights_m: np.ndarray | None,
    paper_error: str | None,
    fits: Mapping[str, FitResult],
) -> dict[str, Any]:
    """The ``gain`` section: the paper model's errors (held out by construction), then
    each dynamic fit's held-out and in-sample errors.

    ``paper_curves``/``paper_heights_m`` are None when the paper model failed
    (``paper_error`` says why).
    """
    launch = dataset.launch
    stop = dataset.rig.servo_min_deg
    gain: dict[str, Any] = {}
    if paper_curves is not None:
        entry: dict[str, Any] = {"contraction_rmse_mm": rmse_mm(dataset, paper_curves)}
        if launch is not None and paper_heights_m is not None:
            entry["launch"] = launch_errors(
                launch.height_m, launch.angle_deg, paper_heights_m, stop
            )
        entry["note"] = "launches never enter the paper model's fit: its launch error is held out"
        gain["paper"] = entry
    else:
        gain["paper"] = {"error": paper_error}
    for label, res in fits.items():
        entry = {
            "contraction_rmse_mm": held_out_contraction_rmse_m(res) * 1e3,
            "contraction_rmse_mm_in_sample": rmse_mm(dataset, res.prediction.contraction_m),
        }
        if launch is not None:
            entry["launch"] = launch_errors(
                launch.height_m, launch.angle_deg, held_out_heights_m(res), stop
            )
            entry["launch_in_sample"] = launch_errors(
                launch.height_m, launch.angle_deg, res.prediction.height_m, stop
            )
        gain[label] = entry
    gain["method"] = GAIN_METHOD
    return gain
