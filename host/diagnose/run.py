"""The whole diagnosis of one dataset, as a JSON-ready dict (schema in docs/DIAGNOSE.md)."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from host.calibrate.api import CalibrateOptions, ModelFit, get_fit_function, negative_spans
from host.dataset import Dataset
from host.diagnose import breakdown
from host.diagnose.gain import (
    held_out_contraction_rmse_m,
    held_out_heights_m,
    launch_errors,
)
from host.diagnose.selection import (
    MAX_CAUSES,
    SelectionResult,
    forward_select,
    magnitude,
    ranking,
)
from host.models.causes import CATALOGUE, EXTENSIONS, INHERENT
from host.models.dynamic.fitting import FitResult, fit_multistart, profile_ci95
from host.models.dynamic.model import DynamicModel
from host.models.dynamic.rigging import rigging

SCHEMA = "ipam-diagnosis/1"
CONFOUNDED_R = 0.95


@dataclass
class Diagnosis:
    """The JSON document plus the objects the report draws from."""

    doc: dict[str, Any]
    dataset: Dataset
    paper: ModelFit | None
    base: FitResult
    selection: SelectionResult
    extras: dict[str, Any] = field(default_factory=dict)


def _finite(v: Any) -> Any:
    if isinstance(v, float) and not np.isfinite(v):
        return None
    return v


def _clean(obj: Any) -> Any:
    """Plain JSON: numpy scalars to Python, NaN/inf to None."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float):
        return _finite(obj)
    return obj


def _paper_fit(dataset: Dataset, say: Callable[[str], None]) -> tuple[ModelFit | None, str | None]:
    try:
        return get_fit_function("paper")(dataset, CalibrateOptions(model="paper"), say), None
    except Exception as exc:  # the paper model is another module; report, do not die
        return None, f"{type(exc).__name__}: {exc}"


def _rmse_mm(dataset: Dataset, curves: list[np.ndarray]) -> float:
    err = np.concatenate(
        [c - t.displacement_m for c, t in zip(curves, dataset.contraction.trials, strict=True)]
    )
    err = err[np.isfinite(err)]
    return float(np.sqrt(np.mean(err**2)) * 1e3) if err.size else float("nan")


def _signature(base: FitResult, extended: FitResult) -> list[dict[str, Any]]:
    """Where the accepted cause removes error: the groups with the largest SSE drop."""
    ds = base.model.rigging.dataset
    out = []
    b = breakdown.contraction_table(ds, base.prediction.contraction_m)
    e = breakdown.contraction_table(ds, extended.prediction.contraction_m)
    for rb, re_ in zip(b, e, strict=True):
        d = rb["frames"] * (rb["rmse_mm"] ** 2 - re_["rmse_mm"] ** 2)
        out.append(
            {
                "data": "contraction",
                "group": f"{rb['valve']} {rb['setting']:g} {rb['setting_unit']} {rb['phase']}",
                "rmse_mm_before": rb["rmse_mm"],
                "rmse_mm_after": re_["rmse_mm"],
                "sse_drop_mm2": d,
            }
        )
    if ds.launch is not None:
        launch = ds.launch
        pos = base.model.runs.inputs_template["block_pos"][base.model.runs.n_contraction :]
        for a in launch.angles():
            k = launch.angle_deg == a
            rb = base.prediction.height_m[k] - launch.height_m[k]
            re_ = extended.prediction.height_m[k] - launch.height_m[k]
            slope_b = float(np.polyfit(pos[k], rb, 1)[0]) if k.sum() > 2 else 0.0
            slope_e = float(np.polyfit(pos[k], re_, 1)[0]) if k.sum() > 2 else 0.0
            out.append(
                {
                    "data": "launch",
                    "group": f"launch {a:g} deg",
                    "rmse_mm_before": float(np.sqrt(np.mean(rb**2)) * 1e3),
                    "rmse_mm_after": float(np.sqrt(np.mean(re_**2)) * 1e3),
                    "mean_error_mm_before": float(rb.mean() * 1e3),
                    "mean_error_mm_after": float(re_.mean() * 1e3),
                    "trend_with_block_position_mm_per_run_before": slope_b * 1e3,
                    "trend_with_block_position_mm_per_run_after": slope_e * 1e3,
                    "sse_drop_mm2": float(np.sum(rb**2) - np.sum(re_**2)) * 1e6,
                }
            )
    out.sort(key=lambda r: -r["sse_drop_mm2"])
    return out[:5]


def _confounded(result: FitResult) -> list[dict[str, Any]]:
    return [{"a": a, "b": b, "r": r} for a, b, r in result.confounded(CONFOUNDED_R)]


def _param_entry(result: FitResult, name: str) -> dict[str, Any]:
    p = next(q for q in result.model.params if q.name == name)
    v = p.reported(result.value(name))
    ci = result.ci95(name)
    return {
        "name": name,
        "value": v,
        "unit": p.unit,
        "ci95": [p.reported(ci[0]), p.reported(ci[1])] if ci else None,
    }


def diagnose(
    dataset: Dataset,
    *,
    progress: Callable[[str], None] | None = None,
    candidates: tuple[str, ...] = EXTENSIONS,
    max_causes: int = MAX_CAUSES,
) -> Diagnosis:
    """Diagnose ``dataset``: the paper model's errors, the causes, the gain.

    ``max_causes`` bounds the selection rounds (each accepted cause costs a round
    of candidate fits); a test that only asks which cause comes first needs one.
    """
    say = progress or (lambda _m: None)
    t0 = time.perf_counter()
    say("diagnose: fitting the paper model")
    paper, paper_error = _paper_fit(dataset, say)
    say("diagnose: fitting the dynamic model (inherent dynamics: air spring, overshoot)")
    model = DynamicModel(rigging(dataset))
    base = fit_multistart(model)
    say(f"diagnose: trying {len(candidates)} candidate causes")
    sel = forward_select(base, candidates=candidates, max_causes=max_causes, progress=say)
    final = sel.final
    launch = dataset.launch

    # 1. where the models are wrong
    wrong: dict[str, Any] = {}
    if paper is not None:
        paper_curves = [
            np.asarray(paper.contraction_m(t.valve, t.setting, t.time_s), float)
            for t in dataset.contraction.trials
        ]
        rows = breakdown.contraction_table(dataset, paper_curves)
        wrong["paper"] = {
            "contraction": rows,
            "contraction_by_phase": breakdown.phase_summary(rows),
        }
        quasi_static = paper.details.get("paper_model")
        if quasi_static is not None:
            wrong["paper"]["peak_speed"] = breakdown.peak_speed_table(
                dataset, quasi_static.orifice_peak_speed_m_s
            )
        if paper.height_raw_m is not None:
            grid = np.arange(dataset.rig.servo_min_deg, dataset.rig.servo_max_deg + 0.5, 1.0)
            spans = negative_spans(grid, np.asarray(paper.height_raw_m(grid), float))
            # eq. 3 below zero is "no flight": predicted 0 mm, where it happens is recorded
            wrong["paper"]["eq3_negative_deg"] = [list(sp) for sp in spans]
        if launch is not None:
            ph = np.asarray(paper.height_m(launch.angle_deg), float)
            lt = breakdown.launch_table(dataset, ph)
            wrong["paper"]["launch"] = lt
            wrong["paper"]["launch_pattern"] = breakdown.error_pattern(lt)
    for label, res in (("dynamic", base), ("dynamic_with_causes", final)):
        rows = breakdown.contraction_table(dataset, res.prediction.contraction_m)
        wrong[label] = {"contraction": rows, "contraction_by_phase": breakdown.phase_summary(rows)}
        if launch is not None:
            lt = breakdown.launch_table(dataset, res.prediction.height_m)
            wrong[label]["launch"] = lt
            wrong[label]["launch_pattern"] = breakdown.error_pattern(lt)

    # 2-4. causes, ranked
    causes = []
    for rank, tr in enumerate(ranking(sel), start=1):
        cause = CATALOGUE[tr.name]
        v, lo, hi = magnitude(tr.result, tr.name)
        accepted = tr.name in sel.accepted
        interval: dict[str, Any] = {"ci95_method": "covariance"}
        if accepted:
            # a named cause's interval is its profile: the covariance's quadratic
            # picture fails along the discharge / trapped-air valley
            say(f"diagnose: profile interval of {tr.name}")
            mp = cause.magnitude_param
            prof = profile_ci95(tr.result, mp.name)
            interval = {
                "ci95_method": "profile",
                "ci95_covariance": [lo, hi] if lo is not None else None,
                "profile_open_ends": list(prof.open_ends),
                "profile_points": [[mp.reported(x), d] for x, d in prof.points],
                "profile_lower_cost_at": (
                    None if prof.lower_cost_at is None else mp.reported(prof.lower_cost_at)
                ),
            }
            lo, hi = mp.reported(prof.ci95[0]), mp.reported(prof.ci95[1])
        causes.append(
            {
                "rank": rank,
                "name": tr.name,
                "accepted": accepted,
                "magnitude": v,
                "unit": cause.magnitude_param.unit,
                "ci95": [lo, hi] if lo is not None else None,
                "parameters": [
                    # the magnitude's entry carries the same interval as the cause
                    {**entry, "ci95": [lo, hi] if lo is not None else None}
                    if entry["name"] == cause.magnitude_param.name
                    else entry
                    for entry in (_param_entry(tr.result, p.name) for p in cause.params)
                ],
                "acts_on": cause.acts_on,
                "explanation": cause.explanation,
                "signature_expected": cause.signature,
                "evidence": {
                    "round": tr.round,
                    "delta_bic": tr.d_bic,
                    "held_out_error_removed_percent": 100.0 * tr.cv_gain,
                    "cv_scheme": tr.scheme,
                    "contraction_rmse_mm": _rmse_mm(dataset, tr.result.prediction.contraction_m),
                    "signature_seen": _signature(base, tr.result) if accepted else [],
                    **interval,
                },
                "confounded": [
                    c
                    for c in _confounded(tr.result)
                    if any(c[k] in {p.name for p in cause.params} for k in ("a", "b"))
                ],
            }
        )
    fitted = {c["name"] for c in causes}
    for name, sc in sel.scores.get(1, {}).items():
        if name in fitted:
            continue
        cause = CATALOGUE[name]
        causes.append(
            {
                "rank": len(causes) + 1,
                "name": name,
                "accepted": False,
                "magnitude": None,
                "unit": cause.magnitude_param.unit,
                "ci95": None,
                "parameters": [],
                "acts_on": cause.acts_on,
                "explanation": cause.explanation,
                "signature_expected": cause.signature,
                "evidence": {
                    "round": 1,
                    "screen_score": sc,
                    "delta_bic": None,
                    "held_out_error_removed_percent": None,
                    "note": "screened out: too small a linearised score to be refitted",
                },
                "confounded": [],
            }
        )
    for c in causes:
        c["evidence"].setdefault(
            "screen_score", sel.scores.get(c["evidence"]["round"], {}).get(c["name"])
        )
    inherent = []
    for name in INHERENT:
        cause = CATALOGUE[name]
        inherent.append(
            {
                "name": name,
                "parameters": [_param_entry(base, p.name) for p in cause.params],
                "explanation": cause.explanation,
                "signature_expected": cause.signature,
            }
        )

    # the drop test against use: how far each SOFD angle's area moved within its prior
    gates = final.model.gates
    gate_rows = []
    for a, delta, sd, par in zip(
        gates.angles_deg,
        final.model.gate_deltas(final.theta),
        gates.prior_sd,
        gates.params,
        strict=True,
    ):
        ci = final.ci95(par.name)
        gate_rows.append(
            {
                "angle_deg": float(a),
                "name": par.name,
                "area_change_percent": 100.0 * (np.exp(delta) - 1.0),
                "ci95_percent": [100.0 * (np.exp(c) - 1.0) for c in ci] if ci else None,
                "prior_sd_percent": 100.0 * float(sd),
                "z": float(delta / sd),
            }
        )

    # 5. gain
    gain: dict[str, Any] = {}
    if paper is not None:
        entry: dict[str, Any] = {"contraction_rmse_mm": _rmse_mm(dataset, paper_curves)}
        if launch is not None:
            entry["launch"] = launch_errors(launch.height_m, launch.angle_deg, ph)
        entry["note"] = "launches never enter the paper model's fit: its launch error is held out"
        gain["paper"] = entry
    else:
        gain["paper"] = {"error": paper_error}
    for label, res in (("dynamic", base), ("dynamic_with_causes", final)):
        entry = {
            "contraction_rmse_mm": held_out_contraction_rmse_m(res) * 1e3,
            "contraction_rmse_mm_in_sample": _rmse_mm(dataset, res.prediction.contraction_m),
        }
        if launch is not None:
            entry["launch"] = launch_errors(
                launch.height_m, launch.angle_deg, held_out_heights_m(res)
            )
            entry["launch_in_sample"] = launch_errors(
                launch.height_m, launch.angle_deg, res.prediction.height_m
            )
        gain[label] = entry
    gain["method"] = (
        "launch: leave-one-angle-out, mean height per angle; contraction: "
        "leave-one-trial-out RMSE; both by one Newton step from the full fit"
    )

    # attribution of the paper model's error pattern to the inherent dynamics
    attribution: dict[str, Any] = {}
    if "paper" in wrong and "launch_pattern" in wrong["paper"]:
        pp = wrong["paper"]["launch_pattern"]
        dp = wrong["dynamic"]["launch_pattern"]
        attribution = {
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
        attribution["statement"] = _attribution_text(attribution, base)

    doc = {
        "schema": SCHEMA,
        "dataset": {"path": dataset.path, "sha256": dataset.sha256},
        "accepted": list(sel.accepted),
        "causes": causes,
        "inherent": inherent,
        "gate_areas": gate_rows,
        "gain": gain,
        "attribution": attribution,
        "where_wrong": wrong,
        "confounded": _confounded(final),
        "selection": {
            "rule": "accept a cause only if it lowers the held-out error (leave-one-trial-out; "
            "blocked by sequence for drifts) AND the BIC (effective sample size); "
            "forward, best BIC first",
            "rounds": [
                {
                    "round": t.round,
                    "name": t.name,
                    "delta_bic": t.d_bic,
                    "held_out_error_removed_percent": 100 * t.cv_gain,
                    "passes": t.passes,
                }
                for t in sel.trials
            ],
            "effective_sample_size": base.n_eff,
        },
        "paper_model_error": paper_error,
        "wall_time_s": time.perf_counter() - t0,
    }
    return Diagnosis(_clean(doc), dataset, paper, base, sel)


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
