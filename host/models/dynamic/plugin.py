"""``fit(dataset, options, progress) -> ModelFit``: the calibrate plug-in of the dynamic model."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from host.dataset import Dataset
from host.models.causes import INHERENT
from host.models.dynamic.characterisation import characterise
from host.models.dynamic.fitting import FitResult
from host.models.dynamic.fitting import fit as fit_model
from host.models.dynamic.model import DynamicModel
from host.models.interface import CalibrateOptions, ModelFit, Progress, no_flight

MODEL_ID = "dynamic"


def _json_float(v: float | None) -> float | None:
    if v is None or not np.isfinite(v):
        return None
    return float(v)


def parameters_json(result: FitResult) -> dict[str, Any]:
    """Every parameter in its reported unit, with sd and 95 % interval (JSON-ready)."""
    out: dict[str, Any] = {}
    held = result.model.held()
    for p in result.model.params:
        v = result.value(p.name)
        sd = result.sd(p.name)
        ci = result.ci95(p.name)
        tol = 1e-6 * (p.upper - p.lower)
        at_bound = bool(v - p.lower < tol or p.upper - v < tol)
        out[p.name] = {
            "value": _json_float(p.reported(v)),
            "unit": p.unit,
            "sd": _json_float(p.reported_sd(v, sd)) if sd is not None else None,
            "ci95": [_json_float(p.reported(c)) for c in ci] if ci else None,
            "bounds": [p.reported(p.lower), p.reported(p.upper)],
            "at_bound": at_bound,
            "held": p.name in held,  # measured on the rig (rig.toml) or unused: not fitted
        }
    return out


def statistics_json(result: FitResult, wall_s: float) -> dict[str, Any]:
    pred = result.prediction
    ds = result.model.characterisation.dataset
    stats: dict[str, Any] = {
        "contraction_rmse_mm": result.contraction_rmse_m() * 1e3,
        "bic": result.bic(),
        "n_frames_fitted": result.n_contraction,
        "n_launches_fitted": result.n_launch,
        "n_effective": result.n_eff,
        "weights": result.weights.to_json(),
        "causes": list(result.model.causes),
        "confounded": [{"a": a, "b": b, "r": r} for a, b, r in result.confounded()],
        "uncertainty": "Jacobian covariance, residual variance over the effective sample "
        "size (lag-1 autocorrelation of contraction residuals)",
        "wall_time_s": wall_s,
    }
    path_m2 = result.model.exhaust_path_area_m2(result.theta)
    if path_m2 is not None:  # only a dataset with exhaust_drop.csv has the key
        stats["exhaust_path_area_mm2"] = path_m2 * 1e6
    if ds.launch is not None:
        rl = pred.height_m - ds.launch.height_m
        stats["launch_rmse_mm"] = float(np.sqrt(np.mean(rl**2)) * 1e3)
        per = {}
        for a in ds.launch.angles():
            k = ds.launch.angle_deg == a
            meas = float(ds.launch.height_m[k].mean())
            model = float(pred.height_m[k].mean())
            per[f"{a:g}"] = {
                "measured_mm": meas * 1e3,
                "model_mm": model * 1e3,
                "error_percent": 100.0 * (model - meas) / meas if meas > 0 else None,
            }
        stats["launch_by_angle"] = per
        if pred.launch_x0_m is not None and np.isfinite(ds.launch.primed_m).any():
            rq = pred.launch_x0_m - ds.launch.primed_m
            stats["launch_primed_rmse_mm"] = float(np.sqrt(np.nanmean(rq**2)) * 1e3)
    return stats


def model_fit(result: FitResult, wall_s: float) -> ModelFit:
    model = result.model
    theta = result.theta.copy()

    def raw_height_m(angle_deg: np.ndarray) -> np.ndarray:
        a = np.asarray(angle_deg, float)
        return model.height_at(theta, a.ravel()).reshape(a.shape)

    def height_m(angle_deg: np.ndarray) -> np.ndarray:
        # the fit itself uses the raw value (smooth in the parameters, so the
        # optimiser sees a slope below zero too); a prediction is physical
        return no_flight(raw_height_m(angle_deg))

    def height_at_supply_m(angle_deg: np.ndarray, supply_pa: float) -> np.ndarray:
        a = np.asarray(angle_deg, float)
        return no_flight(model.height_at(theta, a.ravel(), supply_pa).reshape(a.shape))

    def contraction_m(valve: str, setting: float, time_s: np.ndarray) -> np.ndarray:
        return model.contraction_at(theta, valve, float(setting), np.asarray(time_s, float))

    return ModelFit(
        model=MODEL_ID,
        parameters=parameters_json(result),
        statistics=statistics_json(result, wall_s),
        height_m=height_m,
        contraction_m=contraction_m,
        height_sd_m=None,
        details={"fit": result},
        height_raw_m=raw_height_m,
        height_at_supply_m=height_at_supply_m,
    )


def fit(
    dataset: Dataset,
    options: CalibrateOptions | None = None,
    progress: Progress | None = None,
    *,
    causes: tuple[str, ...] = INHERENT,
) -> ModelFit:
    """Fit the dynamic model (inherent dynamics plus ``causes``) to ``dataset``."""
    say = progress or (lambda _msg: None)
    t0 = time.perf_counter()
    say("dynamic: characterisation (static curve, drop-test areas)")
    rg = characterise(dataset)
    looped = dataset.static.looped_trials()
    if looped:
        say(
            f"dynamic: static.csv sweeps back down in {looped} of "
            f"{np.unique(dataset.static.trial).size} trials; the elastic law reads the "
            "rising sweeps (a primed state is reached by inflating)"
        )
    model = DynamicModel(rg, tuple(dict.fromkeys((*INHERENT, *causes))))
    say(
        f"dynamic: least squares on {len(dataset.contraction.trials)} contraction trials"
        + (f" and {dataset.launch.height_m.size} launches" if dataset.launch else "")
    )
    if rg.exhaust is not None:
        say("dynamic: the exhaust path's drop test (exhaust_drop.csv) is in series with every run")
    result = fit_model(model)
    wall = time.perf_counter() - t0
    path_m2 = model.exhaust_path_area_m2(result.theta)
    if path_m2 is not None:
        say(f"dynamic: exhaust path {path_m2 * 1e6:.3g} mm2 at the fitted meter Cd")
    say(f"dynamic: done in {wall:.1f} s")
    return model_fit(result, wall)
