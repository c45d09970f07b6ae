"""The held-out errors' approximations against real refits, fold by fold.

Usage: python benchmarks/held_out_check.py [--worlds N] [--seed S] [--datasets DIR,DIR]
           [--jobs J]

Not a test: it prints figures (docs/DIAGNOSE.md, section 3d). The datasets
are the foreign null worlds ``benchmarks/foreign_worlds.py --worlds N --effects none
--seed S`` draws, then each extra dataset (default data/foreign/null-a and
data/reference). Each is fitted as ``host diagnose`` fits its base model
(``fit_multistart``), and then, angle by angle, the angle's launches are held out
three ways: the linearised Gauss-Newton step (``simulations=0``), the walked refit
the diagnosis reports (``crossval.WALK_SIMULATIONS``), and a real refit (a joint
polish from the full fit without them, 60 evaluations with fresh finite-difference
Jacobians). Printed per angle: the held-out error of the angle's mean height by each
way; per dataset and over all, the mean and max distance of each approximation from
the refit, over all angles and off the end stop (rig.toml ``servo_min_deg``). For
the leave-one-trial-out folds it prints the in-sample cost of the held-out rows
beside their linearised and walked held-out cost: a held-out cost below the
in-sample one is the linear step's artifact (no refit can predict data it has not
seen better than a fit that has), and the wall time of each way.

On a foreign world it also prints, scoring only (the fits never read it), the
seat gap of the launch block at the end stop over that of the contraction block
there (truth.json ``runs.seat_gap_mm``): the gate re-seats at every command, so
the two blocks leak through different gaps, and the launches at the stop, held
out, are predicted with the contraction block's.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import host  # noqa: E402,F401  first: BLAS single-threaded before numpy's users load
from host.jobs import run_all  # noqa: E402

REFIT_NFEV = 60


def check_one(path: str) -> dict[str, Any]:
    """Fit one dataset; every angle held out three ways, the trial folds two ways."""
    from host.dataset import load_dataset
    from host.diagnose.crossval import (
        PRIOR_GROUP,
        WALK_SIMULATIONS,
        held_out_residuals,
        residual_groups,
    )
    from host.diagnose.gain import launch_groups
    from host.models.dynamic.characterisation import characterise
    from host.models.dynamic.fitting import fit, fit_multistart
    from host.models.dynamic.model import DynamicModel
    from host.models.dynamic.residuals import Selection

    ds = load_dataset(path)
    res = fit_multistart(DynamicModel(characterise(ds)))
    out: dict[str, Any] = {"dataset": path, "end_stop_deg": ds.rig.servo_min_deg, "angles": []}
    out["seat_gap_ratio"] = seat_gap_ratio(Path(path), ds.rig.servo_min_deg)
    la = ds.launch
    if la is not None:
        groups = launch_groups(res)
        sigma = res.fit_weights.sigma_launch_m
        heights = {}
        for label, sims in (("linear", 0), ("walked", WALK_SIMULATIONS)):
            t0 = time.perf_counter()
            ho = held_out_residuals(res, groups, skip=(-1,), simulations=sims)
            out[f"launch_{label}_s"] = time.perf_counter() - t0
            heights[label] = la.height_m + ho[res.layout.launch] * sigma
        sel = Selection.all(res.model)
        for a in np.unique(la.angle_deg):
            k = la.angle_deg == a
            kept = Selection(sel.trials, sel.launches & ~k)
            refit = fit(res.model, theta0=res.theta, selection=kept,
                        staged=False, max_nfev=REFIT_NFEV)  # fmt: skip
            measured = float(np.mean(la.height_m[k]))
            row = {"angle_deg": float(a), "measured_mm": 1e3 * measured}
            for label, h in (*heights.items(), ("refit", refit.prediction.height_m)):
                row[label] = 100.0 * (float(np.mean(h[k])) - measured) / measured
            out["angles"].append(row)
    groups = residual_groups(res, "trial")
    scored = groups != PRIOR_GROUP
    out["trial_in_sample"] = float(np.sum(res.residual_fit[scored] ** 2))
    for label, sims in (("linear", 0), ("walked", WALK_SIMULATIONS)):
        t0 = time.perf_counter()
        ho = held_out_residuals(res, groups, simulations=sims)
        out[f"trial_{label}_s"] = time.perf_counter() - t0
        out[f"trial_{label}"] = float(np.sum(ho[scored] ** 2))
    return out


def seat_gap_ratio(path: Path, end_stop_deg: float | None) -> float | None:
    """Launch block's mean seat gap at the end stop over the contraction block's there,
    from a foreign world's truth.json; None for any other dataset."""
    truth = path / "truth.json"
    if end_stop_deg is None or not truth.exists():
        return None
    runs = json.loads(truth.read_text()).get("runs", {})
    if "seat_gap_mm" not in runs:
        return None
    kind = np.array(runs["kind"])
    at_stop = np.array(runs["setting"], float) == end_stop_deg
    gap = np.array([np.nan if g is None else g for g in runs["seat_gap_mm"]], float)
    launch, contraction = gap[at_stop & (kind == "launch")], gap[at_stop & (kind == "sofd")]
    if not launch.size or not contraction.size:
        return None
    return float(np.mean(launch) / np.mean(contraction))


def distances(rows: list[dict[str, Any]], label: str, stop: float | None) -> tuple[list, list]:
    """|approximation - refit| in percentage points: all angles, and off the end stop."""
    d = [abs(r[label] - r["refit"]) for r in rows]
    off = [abs(r[label] - r["refit"]) for r in rows if r["angle_deg"] != stop]
    return d, off


def _summary(rows: list[dict[str, Any]], stop: float | None) -> str:
    parts = []
    for label in ("linear", "walked"):
        d, off = distances(rows, label, stop)
        text = f"{label} {np.mean(d):.2f} mean / {np.max(d):.1f} max"
        if stop is not None and off:
            text += f" ({np.mean(off):.2f} / {np.max(off):.1f} off the stop)"
        parts.append(text)
    return "|held out - refit| pp: " + "; ".join(parts)


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    from foreign_worlds import add_dataset_arguments, fitted_datasets

    add_dataset_arguments(ap)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()

    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="held-out-") as work:
        paths = fitted_datasets(Path(work), args)
        results = run_all([(check_one, (p,), {}) for p in paths], args.jobs)
    every, every_stop = [], []
    for r in results:
        stop = r["end_stop_deg"]
        print(f"{Path(r['dataset']).name}: trial folds' cost in sample {r['trial_in_sample']:.1f}, "
              f"held out linear {r['trial_linear']:.1f}, walked {r['trial_walked']:.1f} "
              f"({r['trial_walked_s']:.2f} s)")  # fmt: skip
        if not r["angles"]:
            continue
        for row in r["angles"]:
            seat = ""
            if row["angle_deg"] == stop and r["seat_gap_ratio"] is not None:
                seat = f"; seat gap launch / contraction block {r['seat_gap_ratio']:.3f}"
            print(f"  {row['angle_deg']:5g} deg, measured {row['measured_mm']:6.1f} mm: refit "
                  f"{row['refit']:+6.1f} %, linear {row['linear']:+6.1f} %, walked "
                  f"{row['walked']:+6.1f} %{seat}")  # fmt: skip
        means = ", ".join(
            f"{label} {np.mean([abs(a[label]) for a in r['angles']]):.2f} / "
            f"{np.max([abs(a[label]) for a in r['angles']]):.1f}"
            for label in ("linear", "walked", "refit")
        )
        print(f"  held-out launch error, mean / max |%|: {means}")
        print(f"  {_summary(r['angles'], stop)}; walked in {r['launch_walked_s']:.2f} s")
        every += r["angles"]
        every_stop += [stop] * len(r["angles"])
    if every:
        off = [row for row, s in zip(every, every_stop, strict=True) if row["angle_deg"] != s]
        at = [row for row, s in zip(every, every_stop, strict=True) if row["angle_deg"] == s]
        print(f"all {len(results)} datasets, off the end stop: {_summary(off, None)}")
        if at:
            print(f"all {len(results)} datasets, at the end stop: {_summary(at, None)}")
    worlds = [r for r in results if Path(r["dataset"]).name.startswith("world-") and r["angles"]]
    if worlds:
        parts = []
        for label in ("linear", "walked", "refit"):
            mean = [np.mean([abs(a[label]) for a in r["angles"]]) for r in worlds]
            off = [
                np.mean([abs(a[label]) for a in r["angles"] if a["angle_deg"] != r["end_stop_deg"]])
                for r in worlds
            ]
            parts.append(f"{label} {np.mean(mean):.2f} % ({np.mean(off):.2f} % off the stop)")
        print(f"held-out launch error, mean |%| over {len(worlds)} worlds: " + ", ".join(parts))
    signs = [
        (row["walked"] > 0) == (r["seat_gap_ratio"] < 1)
        for r in results
        if r["seat_gap_ratio"] is not None
        for row in r["angles"]
        if row["angle_deg"] == r["end_stop_deg"]
    ]
    if signs:
        print(f"end stop, walked held-out error of the sign the seat gaps predict (a narrower "
              f"launch gap over-predicts): {sum(signs)}/{len(signs)} worlds")  # fmt: skip
    below = sum(r["trial_linear"] < r["trial_in_sample"] for r in results)
    below_w = sum(r["trial_walked"] < r["trial_in_sample"] for r in results)
    print(f"trial folds held out below their in-sample cost: linear {below}/{len(results)}, "
          f"walked {below_w}/{len(results)}")  # fmt: skip
    print(f"{time.perf_counter() - t0:.0f} s wall")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
