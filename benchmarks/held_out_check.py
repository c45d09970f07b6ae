"""The held-out errors' approximations against real refits, fold by fold.

Usage: python benchmarks/held_out_check.py [--worlds N] [--seed S] [--datasets DIR,DIR]
           [--jobs J]

Not a test: it prints figures (docs/DIAGNOSE.md, "Held-out errors"). The datasets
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
seen better than a fit that has), and so the wall time of each.
"""

from __future__ import annotations

import argparse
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
    ap.add_argument("--worlds", type=int, default=8, help="foreign null worlds (default 8)")
    ap.add_argument("--seed", type=int, default=2032, help="draws them, as foreign_worlds.py")
    ap.add_argument("--datasets", default="data/foreign/null-a,data/reference")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    from foreign_worlds import tasks_for

    import host.worlds.lab as lab

    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="held-out-") as work:
        paths = []
        for task in tasks_for(["none"], args.worlds, args.seed):
            out = Path(work) / f"world-{task['seed']}"
            lab.generate(out, task["seed"])
            paths.append(str(out))
        paths += [str(ROOT / d) for d in args.datasets.split(",") if d]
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
            print(f"  {row['angle_deg']:5g} deg, measured {row['measured_mm']:6.1f} mm: refit "
                  f"{row['refit']:+6.1f} %, linear {row['linear']:+6.1f} %, walked "
                  f"{row['walked']:+6.1f} %")  # fmt: skip
        print(f"  {_summary(r['angles'], stop)}; walked in {r['launch_walked_s']:.2f} s")
        every += r["angles"]
        every_stop += [stop] * len(r["angles"])
    if every:
        off = [row for row, s in zip(every, every_stop, strict=True) if row["angle_deg"] != s]
        at = [row for row, s in zip(every, every_stop, strict=True) if row["angle_deg"] == s]
        print(f"all {len(results)} datasets, off the end stop: {_summary(off, None)}")
        if at:
            print(f"all {len(results)} datasets, at the end stop: {_summary(at, None)}")
    below = sum(r["trial_linear"] < r["trial_in_sample"] for r in results)
    below_w = sum(r["trial_walked"] < r["trial_in_sample"] for r in results)
    print(f"trial folds held out below their in-sample cost: linear {below}/{len(results)}, "
          f"walked {below_w}/{len(results)}")  # fmt: skip
    print(f"{time.perf_counter() - t0:.0f} s wall")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
