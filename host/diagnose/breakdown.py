"""Where a model is wrong: contraction residuals by setting and phase, launches by
angle, and (for the paper model) peak contraction speeds by orifice meter; the
diagnosis's ``where_wrong`` and ``attribution`` sections.

Phases are read off the *measured* trajectory, so every model is judged on
the same frames:

* ``onset``: before the tube has given up 10 % of its primed extension;
* ``main_stroke``: from there to the deepest point of the stroke, while the
  tube is still extended (x >= 0);
* ``past_rest``: any frame with x < 0 (the tube overshot its rest length);
* ``rebound``: after the deepest point, x >= 0 (trapped air pushing it back, or
  the folded tube springing back).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from host.dataset import Dataset, Trial
from host.models.interface import negative_spans

if TYPE_CHECKING:
    from host.models.dynamic.fitting import FitResult
    from host.models.interface import ModelFit

PHASES = ("onset", "main_stroke", "past_rest", "rebound")
ONSET_FRACTION = 0.10


def phase_labels(trial: Trial) -> np.ndarray:
    x = trial.displacement_m
    x0 = float(np.median(x[: max(3, min(10, x.size // 20))]))
    labels = np.empty(x.size, dtype=object)
    below = np.nonzero(x < (1 - ONSET_FRACTION) * x0)[0]
    i_on = int(below[0]) if below.size else x.size
    i_min = int(np.argmin(x))
    idx = np.arange(x.size)
    labels[:] = "rebound"
    labels[idx < i_min] = "main_stroke"
    labels[idx < i_on] = "onset"
    labels[x < 0] = "past_rest"
    return labels


def contraction_table(
    dataset: Dataset, curves: Sequence[np.ndarray] | Callable[[Trial], np.ndarray]
) -> list[dict[str, Any]]:
    """Rows (valve, setting, phase): frames, mean error (model - data) and RMSE in mm."""
    acc: dict[tuple[str, float, str], list[np.ndarray]] = {}
    for i, trial in enumerate(dataset.contraction.trials):
        model = curves(trial) if callable(curves) else curves[i]
        err = np.asarray(model, float) - trial.displacement_m
        lab = phase_labels(trial)
        for ph in PHASES:
            m = lab == ph
            if m.any():
                acc.setdefault((trial.valve, trial.setting, ph), []).append(err[m])
    rows = []
    for (valve, setting, ph), parts in sorted(acc.items(), key=lambda kv: (kv[0][0], kv[0][1])):
        e = np.concatenate(parts)
        e = e[np.isfinite(e)]
        if e.size == 0:
            continue
        rows.append(error_row(valve, setting, ph, e))
    return rows


def error_row(valve: str, setting: float, phase: str, err_m: np.ndarray) -> dict[str, Any]:
    """One contraction group's row: the setting in its reported unit (orifice radius in
    mm, servo angle in deg), frames, mean error and RMSE (model - data) in mm."""
    return {
        "valve": valve,
        "setting": setting * 1e3 if valve == "orifice" else setting,
        "setting_unit": "mm" if valve == "orifice" else "deg",
        "phase": phase,
        "frames": int(err_m.size),
        "mean_error_mm": float(err_m.mean() * 1e3),
        "rmse_mm": float(np.sqrt(np.mean(err_m**2)) * 1e3),
    }


def phase_summary(rows: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Frame-weighted RMSE and mean error per phase over all settings."""
    out = {}
    for ph in PHASES:
        sel = [r for r in rows if r["phase"] == ph]
        n = sum(r["frames"] for r in sel)
        if n == 0:
            continue
        mse = sum(r["frames"] * r["rmse_mm"] ** 2 for r in sel) / n
        me = sum(r["frames"] * r["mean_error_mm"] for r in sel) / n
        out[ph] = {"frames": n, "rmse_mm": float(np.sqrt(mse)), "mean_error_mm": float(me)}
    return out


def launch_table(dataset: Dataset, heights_m: np.ndarray) -> list[dict[str, Any]]:
    """Per commanded angle: measured mean +- sd, model mean, error % (like Table I)."""
    launch = dataset.launch
    if launch is None:
        return []
    rows = []
    for a in launch.angles():
        k = launch.angle_deg == a
        meas = launch.height_m[k]
        model = float(np.mean(np.asarray(heights_m)[k]))
        mean = float(meas.mean())
        rows.append(
            {
                "angle_deg": a,
                "percent_open": dataset.rig.percent_open(a),
                "n": int(k.sum()),
                "measured_mm": mean * 1e3,
                "measured_sd_mm": float(meas.std(ddof=1) * 1e3) if meas.size > 1 else None,
                "model_mm": model * 1e3,
                "error_percent": 100.0 * (model - mean) / mean if mean > 0 else None,
            }
        )
    return rows


PEAK_SPEED_FRAMES = 5
"""Frames over which a tracked stroke's speed is taken: one frame's difference is
dominated by marker jitter (0.2 mm at 960 fps is 0.2 m/s), five are not."""


def tracked_peak_speed_m_s(trial: Trial, frames: int = PEAK_SPEED_FRAMES) -> float:
    """Largest contraction speed of a tracked stroke, as a difference over ``frames``."""
    x, t = trial.displacement_m, trial.time_s
    if x.size <= frames:
        return float("nan")
    dt = t[frames:] - t[:-frames]
    v = np.abs(x[frames:] - x[:-frames]) / np.where(dt > 0, dt, np.inf)
    return float(np.max(v))


def peak_speed_table(
    dataset: Dataset, model_peak_m_s: Callable[[float], float]
) -> list[dict[str, Any]]:
    """Per orifice meter: the tracked strokes' peak speed (mean over trials) beside
    a model's peak speed for that meter.

    The paper model's launch height is eq. 3 of its peak speed, and its Co is fitted
    to the tracked strokes' timing, not their speed, so this table shows whether a
    curve that matches the timing also moves as fast as the tube does."""
    rows = []
    for r in dataset.contraction.settings("orifice"):
        tracked = [tracked_peak_speed_m_s(t) for t in dataset.contraction.select("orifice", r)]
        v_tr = float(np.nanmean(tracked)) if np.isfinite(tracked).any() else float("nan")
        v_model = float(model_peak_m_s(r))
        rows.append(
            {
                "radius_mm": r * 1e3,
                "trials": len(tracked),
                "tracked_peak_m_s": v_tr,
                "model_peak_m_s": v_model,
                "tracked_over_model": v_tr / v_model if v_model > 0 else None,
            }
        )
    return rows


def error_pattern(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Sign of the launch error at low (<= 40 %) and high (>= 60 %) openings."""
    if not rows:
        return {}
    pct = [r["percent_open"] if r["percent_open"] is not None else np.nan for r in rows]
    if np.all(np.isnan(pct)):
        mid = np.median([r["angle_deg"] for r in rows])
        low = [r for r in rows if r["angle_deg"] < mid]
        high = [r for r in rows if r["angle_deg"] > mid]
    else:
        low = [r for r, p in zip(rows, pct, strict=True) if p <= 40.0 + 1e-9]
        high = [r for r, p in zip(rows, pct, strict=True) if p >= 60.0 - 1e-9]

    def mean_err(rs: list[dict[str, Any]]) -> float | None:
        v = [r["error_percent"] for r in rs if r["error_percent"] is not None]
        return float(np.mean(v)) if v else None

    lo, hi = mean_err(low), mean_err(high)
    return {
        "low_openings_mean_error_percent": lo,
        "high_openings_mean_error_percent": hi,
        "over_predicts_low": bool(lo is not None and lo > 0),
        "under_predicts_high": bool(hi is not None and hi < 0),
    }


def rmse_mm(dataset: Dataset, curves: list[np.ndarray]) -> float:
    """RMSE (mm) of contraction curves against every tracked frame (NaN frames aside)."""
    err = np.concatenate(
        [c - t.displacement_m for c, t in zip(curves, dataset.contraction.trials, strict=True)]
    )
    err = err[np.isfinite(err)]
    return float(np.sqrt(np.mean(err**2)) * 1e3) if err.size else float("nan")


def where_wrong(
    dataset: Dataset,
    paper: ModelFit | None,
    paper_curves: list[np.ndarray] | None,
    paper_heights_m: np.ndarray | None,
    fits: Mapping[str, FitResult],
) -> dict[str, Any]:
    """The ``where_wrong`` section: each model's contraction and launch breakdown.

    ``paper_curves``/``paper_heights_m`` are the paper model's predictions at the
    dataset's trials and launches; ``fits`` the dynamic fits by label.
    """
    launch = dataset.launch
    wrong: dict[str, Any] = {}
    if paper is not None and paper_curves is not None:
        rows = contraction_table(dataset, paper_curves)
        wrong["paper"] = {
            "contraction": rows,
            "contraction_by_phase": phase_summary(rows),
        }
        quasi_static = paper.details.get("paper_model")
        if quasi_static is not None:
            wrong["paper"]["peak_speed"] = peak_speed_table(
                dataset, quasi_static.orifice_peak_speed_m_s
            )
        if paper.height_raw_m is not None:
            grid = np.arange(dataset.rig.servo_min_deg, dataset.rig.servo_max_deg + 0.5, 1.0)
            spans = negative_spans(grid, np.asarray(paper.height_raw_m(grid), float))
            # eq. 3 below zero is "no flight": predicted 0 mm, where it happens is recorded
            wrong["paper"]["eq3_negative_deg"] = [list(sp) for sp in spans]
        if launch is not None and paper_heights_m is not None:
            lt = launch_table(dataset, paper_heights_m)
            wrong["paper"]["launch"] = lt
            wrong["paper"]["launch_pattern"] = error_pattern(lt)
    for label, res in fits.items():
        rows = contraction_table(dataset, res.prediction.contraction_m)
        wrong[label] = {"contraction": rows, "contraction_by_phase": phase_summary(rows)}
        if launch is not None:
            lt = launch_table(dataset, res.prediction.height_m)
            wrong[label]["launch"] = lt
            wrong[label]["launch_pattern"] = error_pattern(lt)
    return wrong


def attribution(wrong: dict[str, Any], base: FitResult) -> dict[str, Any]:
    """The ``attribution`` section: the paper model's error pattern against the
    dynamic model's inherent dynamics (empty without the paper's launch pattern)."""
    if "paper" not in wrong or "launch_pattern" not in wrong["paper"]:
        return {}
    pp = wrong["paper"]["launch_pattern"]
    dp = wrong["dynamic"]["launch_pattern"]
    att: dict[str, Any] = {
        "paper_over_predicts_low_openings": pp["over_predicts_low"],
        "paper_under_predicts_high_openings": pp["under_predicts_high"],
        "paper_low_mean_error_percent": pp["low_openings_mean_error_percent"],
        "paper_high_mean_error_percent": pp["high_openings_mean_error_percent"],
        "dynamic_low_mean_error_percent": dp["low_openings_mean_error_percent"],
        "dynamic_high_mean_error_percent": dp["high_openings_mean_error_percent"],
        "attributed_to": [
            n
            for n, flag in (
                ("air_spring", pp["over_predicts_low"]),
                ("overshoot", pp["under_predicts_high"]),
            )
            if flag
        ],
    }
    att["statement"] = _attribution_text(att, base)
    return att


def _attribution_text(att: dict[str, Any], base: FitResult) -> str:
    parts = []
    if att["paper_over_predicts_low_openings"]:
        parts.append(
            f"the paper model over-predicts low openings by "
            f"{att['paper_low_mean_error_percent']:+.1f} % on average; the dynamic model's "
            f"trapped-air spring (dead volume {base.value('dead_volume_m3') * 1e6:.1f} cm3, "
            f"polytropic index {base.value('polytropic_index'):.2f}) brings it to "
            f"{att['dynamic_low_mean_error_percent']:+.1f} %"
        )
    if att["paper_under_predicts_high_openings"]:
        parts.append(
            f"the paper model under-predicts high openings by "
            f"{att['paper_high_mean_error_percent']:+.1f} %; the dynamic model's overshoot past "
            f"rest length (buckled stiffness {base.value('buckle_n_per_m'):.0f} N/m, fold limit "
            f"{base.value('fold_limit_m') * 1e3:.1f} mm) brings it to "
            f"{att['dynamic_high_mean_error_percent']:+.1f} %"
        )
    if not parts:
        return "the paper model does not show the paper's error pattern on this dataset"
    return "; ".join(parts)
