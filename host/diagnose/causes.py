"""The diagnosis's ``causes`` section: every candidate cause with its evidence.

Ranked as :func:`host.diagnose.selection.ranking` orders the selection's trials
(accepted first), then the candidates the screen left out. Each entry names the
cause, its magnitude and 95 % interval, what it explains and the residual
signature expected of it, and the evidence: round, dBIC, held-out error removed,
and for an accepted cause where it removes error (:func:`_signature`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from host.dataset import Dataset
from host.diagnose import breakdown
from host.diagnose.parameters import at_bounds, confounded_rows, param_entry
from host.diagnose.selection import (
    BIC_STRONG,
    SCREEN_KEEP,
    SelectionResult,
    magnitude,
    ranking,
)
from host.models.causes import CATALOGUE
from host.models.dynamic.fitting import FitResult
from host.models.dynamic.profile import profile_ci95


def causes_report(
    sel: SelectionResult,
    dataset: Dataset,
    progress: Callable[[str], None] | None = None,
    *,
    jobs: int = 1,
) -> list[dict[str, Any]]:
    """The ``causes`` section: every candidate ranked (:func:`ranking`), then the ones
    the screen left out.

    An accepted cause's interval is its profile (:func:`profile_ci95`): along the
    discharge / trapped-air valley the covariance's quadratic picture fails.
    """
    say = progress or (lambda _m: None)
    base = sel.base
    causes = []
    for rank, tr in enumerate(ranking(sel), start=1):
        cause = CATALOGUE[tr.name]
        v, lo, hi = magnitude(tr.result, tr.name)
        accepted = tr.name in sel.accepted
        interval: dict[str, Any] = {"ci95_method": "covariance"}
        if accepted or tr.profile is not None:
            mp = cause.magnitude_param
            prof = tr.profile
            if prof is None:
                say(f"diagnose: profile interval of {tr.name}")
                prof = profile_ci95(tr.result, mp.name, jobs=jobs)
            interval = {
                "ci95_method": "profile",
                "ci95_covariance": [lo, hi] if lo is not None else None,
                "magnitude_fit": v,
                "profile_open_ends": list(prof.open_ends),
                "profile_points": [[mp.reported(x), d] for x, d in prof.points],
                "profile_restarts": [[mp.reported(a), mp.reported(b)] for a, b in prof.restarts],
                "profile_lower_cost_at": (
                    None if prof.lower_cost_at is None else mp.reported(prof.lower_cost_at)
                ),
            }
            # the magnitude the interval is about: the profile's own optimum
            v = mp.reported(prof.value)
            lo, hi = mp.reported(prof.ci95[0]), mp.reported(prof.ci95[1])
            interval["ci95_profile"] = [lo, hi]
        causes.append(
            {
                "rank": rank,
                "name": tr.name,
                "accepted": accepted,
                "magnitude": v,
                "unit": cause.magnitude_param.unit,
                "ci95": [lo, hi] if lo is not None else None,
                "parameters": [
                    # the magnitude's entry carries the same value and interval as the cause
                    {**entry, "value": v, "ci95": [lo, hi] if lo is not None else None}
                    if entry["name"] == cause.magnitude_param.name
                    else entry
                    for entry in (param_entry(tr.result, p.name) for p in cause.params)
                ],
                "comparable": comparable_entry(tr.name, tr.result, v, lo, hi),
                "acts_on": cause.acts_on,
                "explanation": cause.explanation,
                "signature_expected": cause.signature.claim,
                "evidence": {
                    "round": tr.round,
                    "delta_bic": tr.d_bic,
                    "held_out_error_removed_percent": 100.0 * tr.cv_gain,
                    "cv_scheme": tr.scheme,
                    "fits_better": tr.fits_better,
                    "excludes_off": tr.excludes_off,
                    "profile_excludes_off": tr.profile_excludes_off,
                    "signature_test": tr.signature.to_json() if tr.signature else None,
                    "launch_error_angle_held_out_percent": tr.opening_errors,
                    "predicts_openings": tr.predicts_openings,
                    "contraction_rmse_mm": breakdown.rmse_mm(
                        dataset, tr.result.prediction.contraction_m
                    ),
                    "signature_seen": _signature(base, tr.result) if accepted else [],
                    # why it was fitted whatever its screen score (None: fitted on it)
                    "screen_blind": cause.screen_blind,
                    **interval,
                },
                "confounded": (
                    confounded := [
                        c
                        for c in confounded_rows(tr.result)
                        if any(c[k] in {p.name for p in cause.params} for k in ("a", "b"))
                    ]
                ),
                "at_bound": (bounded := at_bounds(tr.result, {p.name for p in cause.params})),
                "flags": [f for f, on in (("confounded", confounded), ("at_bound", bounded)) if on],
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
                "comparable": None,
                "acts_on": cause.acts_on,
                "explanation": cause.explanation,
                "signature_expected": cause.signature.claim,
                "evidence": {
                    "round": 1,
                    "screen_score": sc,
                    "delta_bic": None,
                    "held_out_error_removed_percent": None,
                    "signature_test": None,
                    "note": "screened out: too small a linearised score to be refitted",
                    "screen_blind": cause.screen_blind,  # None: a blind one is never left out
                },
                "confounded": [],
                "at_bound": [],
                "flags": [],
            }
        )
    for c in causes:
        c["evidence"].setdefault(
            "screen_score", sel.scores.get(c["evidence"]["round"], {}).get(c["name"])
        )
        c["evidence"]["refused_because"] = [] if c["accepted"] else refusals(c["evidence"])
    return causes


def refusals(evidence: Mapping[str, Any]) -> list[dict[str, str]]:
    """Why a cause that was not accepted was refused: each condition of the selection
    rule (:data:`host.diagnose.selection.SELECTION_RULE`) it failed, as
    ``{"condition", "why"}``: a fixed code (:data:`REFUSAL_CONDITIONS`) and the
    condition with its figure in words.

    Read from the cause's ``evidence`` in diagnosis.json, so a diagnosis written
    before the ``refused_because`` field can be labelled the same way
    (benchmarks/foreign_worlds.py). A cause that met every condition and was still
    not accepted lost its round to another cause with a lower BIC.
    """
    out: list[dict[str, str]] = []

    def refuse(condition: str, why: str) -> None:
        out.append({"condition": condition, "why": why})

    if evidence.get("delta_bic") is None:
        score = evidence.get("screen_score")
        shown = "-" if score is None else f"{score:.2f}"
        best = f"not among its round's best {SCREEN_KEEP}"
        refuse("screen", f"screened out: linearised score {shown}, {best}")
        return out
    if not evidence.get("fits_better"):
        removed = evidence.get("held_out_error_removed_percent")
        d_bic = evidence["delta_bic"]
        if removed is not None and removed <= 0:
            refuse("held_out", f"held-out error not lowered ({removed:+.1f} % removed)")
        if d_bic >= -BIC_STRONG:
            refuse("bic", f"dBIC {d_bic:+.1f}, not below -{BIC_STRONG:g}")
        if not out or evidence.get("excludes_off") is False:
            refuse("interval", "its 95 % interval does not exclude off")
    elif evidence.get("profile_excludes_off") is False:
        refuse("interval", f"its 95 % profile interval {_interval(evidence)} reaches off")
    test = evidence.get("signature_test") or {}
    if test and not test.get("passed"):
        if not test.get("testable", True):
            refuse("signature_untestable", f"signature untestable: {test.get('reason_untestable')}")
        elif test.get("gain") is not None and test["gain"] <= 0:
            refuse("signature", "signature not shown: no gain on its evidence")
        else:
            refuse("signature", f"signature not shown: p {_p(test.get('p'))} > {test.get('alpha')}")
    if evidence.get("predicts_openings") is False:
        e = evidence.get("launch_error_angle_held_out_percent") or {}
        off = e.get("without_off_end_stop") is not None and e.get("with_off_end_stop") is not None
        keys = ("without_off_end_stop", "with_off_end_stop") if off else ("without", "with")
        a, b = e.get(keys[0]), e.get(keys[1])
        where = "off the end stop" if off else "over all angles"
        figures = f" ({a:.2f} -> {b:.2f} %)" if a is not None and b is not None else ""
        refuse("openings", f"predicts the launches at a held-out angle worse {where}{figures}")
    if not out:
        refuse("round", "met every condition; another cause lowered the BIC more in its round")
    return out


REFUSAL_CONDITIONS = {
    "screen": "not refitted: the screen ranked it below its round's best",
    "held_out": "the leave-one-out held-out error did not fall",
    "bic": f"the BIC did not fall by more than {BIC_STRONG:g}",
    "interval": "the magnitude's 95 % interval reaches off",
    "signature_untestable": "the dataset lacks the evidence its signature needs",
    "signature": "its signature test did not pass (placebos)",
    "openings": "it predicts held-out openings worse (a claim about the opening)",
    "round": "it met every condition but another cause was accepted in its round",
}
"""The codes of :func:`refusals`' ``condition``, each in words (docs/DIAGNOSE.md)."""


def _p(p: float | None) -> str:
    return "-" if p is None else f"{p:.3f}"


def _interval(evidence: Mapping[str, Any]) -> str:
    """The profile interval a cause's evidence carries, in its reported unit."""
    ci = evidence.get("ci95_profile")
    return "-" if ci is None else f"[{ci[0]:.3g}, {ci[1]:.3g}]"


def comparable_entry(
    name: str, result: FitResult, value: float, lo: float | None, hi: float | None
) -> dict[str, Any] | None:
    """The magnitude in the unit that survives a change of the cause's form
    (:class:`~host.models.causes.base.Comparable`), its interval mapped end to end."""
    comp = CATALOGUE[name].comparable
    if comp is None:
        return None
    runs = result.model.runs
    ci = None
    if lo is not None and hi is not None:
        ci = sorted((comp.of(lo, runs), comp.of(hi, runs)))
    return {"value": comp.of(value, runs), "unit": comp.unit, "meaning": comp.meaning, "ci95": ci}


def _signature(base: FitResult, extended: FitResult) -> list[dict[str, Any]]:
    """Where the accepted cause removes error: the groups with the largest SSE drop."""
    ds = base.model.characterisation.dataset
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
        pos = base.model.runs.block_pos[base.model.runs.is_launch]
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
