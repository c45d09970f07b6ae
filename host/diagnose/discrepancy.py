"""The diagnosis's ``discrepancy`` section: misfit beyond the noise that no cause explains.

Real rigs carry structure no catalogue holds. When the extended model (the
dynamic model with the accepted causes) misfits by more than the data's own
noise, that is a finding in itself: ``unexplained discrepancy``, with where it
sits (which settings and phases, launch or contraction), its size against the
noise, and what it resembles (the tested cause whose direction would remove the
largest share of it), never absorbed into a cause that has not shown its
signature (:mod:`host.diagnose.signatures`).

The noise comes from the data alone, never from the model:

* contraction: the **replicate scatter** of the trajectories at each setting (each
  trial's deviation from the mean of the trials at that valve and setting, frame
  by frame, with the ``n / (n - 1)`` correction): the floor any deterministic model
  meets, tracking jitter and run-to-run variation together. The tracking jitter on
  its own (``MAD`` of the second frame-to-frame differences / ``sqrt(6)``, robust to
  the strokes) is reported beside it; it stands in for the scatter where a setting
  has a single trial;
* launch: the replicate scatter of the heights at each commanded angle (pooled sd).

The size of a misfit is ``b = sqrt(max(0, RMSE^2 - sigma^2))`` for a contraction
group (the part of the residual the noise does not account for; ``E[RMSE^2] =
sigma^2 + b^2``), and for a launch angle ``b^2 = mean error^2 - sd^2 / m`` (the
mean of ``m`` launches carries ``sd^2 / m`` of noise). The model misfits beyond the
noise when the misfit is larger than the noise itself (:data:`BEYOND`), over all
contraction frames or over the launch angles.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from host.dataset import Dataset
from host.diagnose.breakdown import PHASES, error_row, phase_labels
from host.diagnose.selection import SelectionResult

BEYOND = 1.0
"""Misfit / noise (RMS over RMS) above which the model misfits beyond the noise: the
misfit is as large as the scatter of the data themselves. A rule of scale, not a
fitted constant: a misfit below it is within what replicates of the same run
disagree by."""
CLOSE = 0.5
"""Share of a misfit a cause's direction must be able to remove (on its evidence
rows) to be called what the misfit resembles "closely"."""
FAINT = 0.05
"""Below this share, the misfit resembles no catalogued cause."""


def _jitter_m(trials: list[Any]) -> float:
    """Tracking jitter from the second frame-to-frame differences (MAD / sqrt(6))."""
    d2 = [np.diff(t.displacement_m, 2) for t in trials if t.displacement_m.size > 2]
    if not d2:
        return float("nan")
    d = np.concatenate(d2)
    d = d[np.isfinite(d)]
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / np.sqrt(6.0))


def _replicate_scatter_m(trials: list[Any]) -> float | None:
    """RMS deviation of each trial from the setting's mean trajectory (None if one trial)."""
    if len(trials) < 2:
        return None
    grid = trials[0].time_s
    lo = max(float(t.time_s[0]) for t in trials)
    hi = min(float(t.time_s[-1]) for t in trials)
    grid = grid[(grid >= lo) & (grid <= hi)]
    if grid.size < 3:
        return None
    x = np.array([np.interp(grid, t.time_s, t.displacement_m) for t in trials])
    n = x.shape[0]
    dev = x - x.mean(axis=0)
    return float(np.sqrt(np.sum(dev**2) / (x.shape[1] * (n - 1))))


def _excess(rmse: float, sigma: float) -> float:
    return float(np.sqrt(max(rmse**2 - sigma**2, 0.0)))


def contraction_misfit(dataset: Dataset, curves: list[np.ndarray]) -> dict[str, Any]:
    """Per (valve, setting, phase): RMSE, the setting's noise and the misfit beyond it."""
    trials = dataset.contraction.trials
    jitter = _jitter_m(trials)
    by_setting: dict[tuple[str, float], list[int]] = {}
    for i, t in enumerate(trials):
        by_setting.setdefault((t.valve, t.setting), []).append(i)
    rows = []
    total_sse = total_noise = 0.0
    total_frames = 0
    for (valve, setting), idx in sorted(by_setting.items()):
        scatter = _replicate_scatter_m([trials[i] for i in idx])
        sigma = scatter if scatter is not None else jitter
        for ph in PHASES:
            parts = []
            for i in idx:
                m = phase_labels(trials[i]) == ph
                e = (np.asarray(curves[i], float) - trials[i].displacement_m)[m]
                parts.append(e[np.isfinite(e)])
            e = np.concatenate(parts)
            if e.size == 0:
                continue
            rmse = float(np.sqrt(np.mean(e**2)))
            total_sse += float(e @ e)
            total_noise += sigma**2 * e.size
            total_frames += e.size
            rows.append(
                {
                    **error_row(valve, setting, ph, e),
                    "noise_mm": sigma * 1e3,
                    "noise_from": "replicates" if scatter is not None else "jitter",
                    "misfit_mm": _excess(rmse, sigma) * 1e3,
                    "misfit_over_noise": _excess(rmse, sigma) / sigma if sigma > 0 else None,
                }
            )
    rmse = np.sqrt(total_sse / total_frames) if total_frames else float("nan")
    noise = np.sqrt(total_noise / total_frames) if total_frames else float("nan")
    return {
        "tracking_jitter_mm": jitter * 1e3,
        "noise_mm": float(noise * 1e3),
        "rmse_mm": float(rmse * 1e3),
        "misfit_mm": _excess(rmse, noise) * 1e3,
        "misfit_over_noise": _excess(rmse, noise) / noise if noise > 0 else None,
        "rows": rows,
    }


def launch_misfit(dataset: Dataset, heights_m: np.ndarray) -> dict[str, Any] | None:
    """Per commanded angle: mean error, the replicate scatter and the misfit beyond it."""
    launch = dataset.launch
    if launch is None or launch.height_m.size == 0:
        return None
    rows, sds, ms = [], [], []
    for a in launch.angles():
        k = launch.angle_deg == a
        h = launch.height_m[k]
        err = float(np.mean(heights_m[k] - h))
        rows.append({"angle_deg": float(a), "launches": int(k.sum()), "mean_error_mm": err * 1e3,
                     "measured_mm": float(h.mean() * 1e3)})  # fmt: skip
        if k.sum() > 1:
            sds.append(float(np.var(h, ddof=1)) * (k.sum() - 1))
        ms.append(int(k.sum()))
    dof = sum(m - 1 for m in ms if m > 1)
    sd = float(np.sqrt(sum(sds) / dof)) if dof > 0 else float("nan")
    for r in rows:
        se2 = sd**2 / r["launches"]
        b = np.sqrt(max((r["mean_error_mm"] * 1e-3) ** 2 - se2, 0.0))
        r["misfit_mm"] = float(b * 1e3)
        r["misfit_over_noise"] = float(b / sd) if sd > 0 else None
        r["error_percent"] = (
            100 * r["mean_error_mm"] / r["measured_mm"] if r["measured_mm"] else None
        )
    mean_sq = np.mean([(r["mean_error_mm"] * 1e-3) ** 2 for r in rows])
    se2 = np.mean([sd**2 / r["launches"] for r in rows])
    b = float(np.sqrt(max(mean_sq - se2, 0.0)))
    return {
        "scatter_mm": sd * 1e3,
        "misfit_mm": b * 1e3,
        "misfit_over_noise": b / sd if sd > 0 else None,
        "rows": rows,
    }


def _where(con: dict[str, Any], lau: dict[str, Any] | None) -> dict[str, Any]:
    """Where the misfit sits: the groups beyond the noise, by phase, by valve, by kind."""
    beyond = [r for r in con["rows"] if (r["misfit_over_noise"] or 0) > BEYOND]
    beyond.sort(key=lambda r: -r["frames"] * r["misfit_mm"] ** 2)
    excess = {ph: 0.0 for ph in PHASES}
    by_valve: dict[str, float] = {}
    for r in con["rows"]:
        x = r["frames"] * r["misfit_mm"] ** 2
        excess[r["phase"]] += x
        by_valve[r["valve"]] = by_valve.get(r["valve"], 0.0) + x
    tot = sum(excess.values())
    angles = (
        [] if lau is None else [r for r in lau["rows"] if (r["misfit_over_noise"] or 0) > BEYOND]
    )
    return {
        "contraction_groups": [
            {
                k: r[k]
                for k in (
                    "valve",
                    "setting",
                    "setting_unit",
                    "phase",
                    "mean_error_mm",
                    "misfit_mm",
                    "misfit_over_noise",
                )
            }
            for r in beyond[:8]
        ],
        "contraction_share_by_phase": {ph: x / tot if tot > 0 else 0.0 for ph, x in excess.items()},
        "contraction_share_by_valve": {v: x / tot if tot > 0 else 0.0 for v, x in by_valve.items()},
        "launch_angles": [
            {k: r[k] for k in ("angle_deg", "mean_error_mm", "error_percent", "misfit_over_noise")}
            for r in angles
        ],
    }


def _resembles(sel: SelectionResult) -> list[dict[str, Any]]:
    """The causes tested against the final model, by the share of the misfit (on their
    evidence rows) their direction would remove; with their signature test's verdict."""
    last = len(sel.accepted) + 1
    out = []
    for t in sel.candidates:
        sig = t.signature
        if t.round != last or sig is None or not sig.testable or sig.residual_ss <= 0:
            continue
        out.append(
            {
                "cause": t.name,
                "share_removed": sig.gain / sig.residual_ss,
                "evidence": list(sig.evidence),
                "signature_p": sig.p,
                "signature_passed": sig.passed,
                "predicts_openings": t.predicts_openings,
                "delta_bic": t.d_bic,
            }
        )
    out.sort(key=lambda r: -r["share_removed"])
    return out


def discrepancy_report(dataset: Dataset, sel: SelectionResult) -> dict[str, Any]:
    """The ``discrepancy`` section (schema in docs/DIAGNOSE.md)."""
    final = sel.final
    con = contraction_misfit(dataset, list(final.prediction.contraction_m))
    lau = launch_misfit(dataset, np.asarray(final.prediction.height_m, float))
    con_beyond = (con["misfit_over_noise"] or 0.0) > BEYOND
    lau_beyond = lau is not None and (lau["misfit_over_noise"] or 0.0) > BEYOND
    present = con_beyond or lau_beyond
    like = _resembles(sel)
    closest = like[0] if like else None
    if not present:
        statement = "the extended model fits within the data's own noise"
    else:
        kinds = " and ".join(
            k for k, b in (("contraction", con_beyond), ("launch", lau_beyond)) if b
        )
        statement = (
            f"unexplained discrepancy in {kinds}: the extended model misfits beyond the noise"
        )
        if closest is not None:
            share = closest["share_removed"]
            grade = (
                "closely"
                if share >= CLOSE
                else "loosely"
                if share >= FAINT
                else "hardly: it resembles no catalogued cause"
            )
            shown = "shown" if closest["signature_passed"] else "not shown"
            statement += (
                f"; the closest cause, {closest['cause']}, resembles it {grade} (its "
                f"direction would remove {share:.0%} of the misfit on its evidence, "
                f"signature {shown}); no cause is named for it"
            )
    return {
        "present": present,
        "statement": statement,
        "rule": f"misfit beyond the noise: misfit / noise > {BEYOND:g} (RMS over RMS) over "
        "the contraction frames or over the launch angles, of the extended model "
        f"({' + '.join(sel.accepted) or 'no cause accepted'})",
        "model": "dynamic_with_causes",
        "contraction": con,
        "contraction_beyond_noise": con_beyond,
        "launch": lau,
        "launch_beyond_noise": lau_beyond,
        "where": _where(con, lau),
        "resembles": like,
        "closest": closest["cause"] if closest else None,
        "explanation": (
            None
            if not present
            else "structure the catalogue does not hold (or a cause whose signature the data "
            "do not show): see where it sits; it is reported, not absorbed into a cause"
        ),
    }
