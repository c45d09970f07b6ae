"""How well the dynamic model predicts launches on rigs it was not written alongside.

Usage: python benchmarks/foreign_launches.py [--worlds N] [--seed S] [--jobs J]
           [--datasets DIR,DIR] [--keep DIR]

Not a test: it prints figures. N foreign worlds with no hidden effect
(``host bench DIR --world random --seed K``, K = S, S+1, ...), then each extra
dataset (default data/foreign/null-a and data/reference). On each, the dynamic
model is fitted twice in the same run: as it is, and with its tracking offset
held at 0 (the model before the offset was added), so the gain is measured
against a baseline on the same data and machine.

Per dataset: the contraction RMSE, the leave-one-angle-out launch error per angle
(the model refitted without that angle's launches, walked from the full fit by
simulated steps, as ``host diagnose``'s gain table), its mean and max, the mean without the
end stop, and for every angle the error the gate's re-seating alone would make:
a launch block re-commands the gate, whose area then scatters by the drop test's
own per-command scatter, so the height a held-out angle can be predicted to is
no better than |dh/d log A| x that scatter (printed as ``sd``; an end-stop
error inside 2 sd is the measurement's limit, not the model's). For a world,
truth.json's camera marker offset is printed beside the fitted tracking offset:
read only to score, never by the model.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from host.jobs import run_all  # noqa: E402

VARIANTS = ("model", "offset held at 0")
DELTA = 0.05
"""Step in log gate area for the height's sensitivity (5 %: linear enough, above noise)."""


def fit_one(path: str, variant: str) -> dict[str, Any]:
    """Fit one variant of the dynamic model to one dataset; the figures this prints."""
    from host.dataset import load_dataset
    from host.diagnose.gain import held_out_heights_m, launch_errors
    from host.errors import InputError
    from host.models.dynamic.characterisation import characterise
    from host.models.dynamic.fitting import fit_multistart
    from host.models.dynamic.model import DynamicModel

    pinned = (("tracking_offset_m", 0.0),) if variant != "model" else ()
    try:
        ds = load_dataset(path)
        ch = characterise(ds)
    except InputError as e:
        return {"path": path, "variant": variant, "error": str(e)}
    model = DynamicModel(ch, pinned=pinned)
    fit = fit_multistart(model)
    launch = ds.launch
    held = launch_errors(launch.height_m, launch.angle_deg, held_out_heights_m(fit))
    curves = fit.prediction.contraction_m
    resid = np.concatenate(
        [c - t.displacement_m for c, t in zip(curves, ds.contraction.trials, strict=True)]
    )
    rows = []
    base_h = fit.prediction.height_m
    for row in held["by_angle"]:
        angle = float(row["angle_deg"])
        sel = launch.angle_deg == angle
        theta = fit.theta.copy()
        theta[model.names.index(f"gate_area_{angle:g}deg")] += DELTA
        moved = model.predict(theta, contractions=False).height_m
        dh_dlog = float(np.mean(moved[sel]) - np.mean(base_h[sel])) / DELTA
        scatter = float(np.interp(angle, ch.sofd.setting, ch.sofd.command_sd))
        n_drop = float(np.interp(angle, ch.sofd.setting, ch.sofd.n_trials))
        sd_m = abs(dh_dlog) * scatter * np.sqrt(1.0 / max(n_drop, 1.0) + 1.0)
        measured = float(np.mean(launch.height_m[sel]))
        rows.append(
            {
                "angle_deg": angle,
                "error_percent": float(row["error_percent"]),
                "sd_percent": 100.0 * sd_m / measured if measured > 0 else float("nan"),
            }
        )
    errors = np.abs([r["error_percent"] for r in rows])
    return {
        "path": path,
        "variant": variant,
        "contraction_rmse_mm": float(np.sqrt(np.mean(resid**2)) * 1e3),
        "mean": float(held["mean_abs_percent"]),
        "max": float(held["max_abs_percent"]),
        "mean_past_end_stop": float(np.mean(errors[1:])) if errors.size > 1 else float("nan"),
        "by_angle": rows,
        "tracking_offset_mm": float(fit.theta[model.names.index("tracking_offset_m")] * 1e3),
    }


def make_world(work: Path, seed: int) -> tuple[str, float | None]:
    """A foreign null world (its own process, as a user would make it); its marker offset."""
    out = work / f"world-{seed}"
    cmd = [sys.executable, "-m", "host", "bench", str(out), "--world", "random", "--seed",
           str(seed), "--quiet"]  # fmt: skip
    made = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if made.returncode != 0:
        raise SystemExit(f"host bench --seed {seed} failed: {made.stderr.strip()[-300:]}")
    truth = json.loads((out / "truth.json").read_text())
    return str(out), float(truth["world"]["camera"]["marker_offset_m"]) * 1e3


def _angles(r: dict[str, Any]) -> str:
    return " ".join(
        f"{a['error_percent']:+.1f}({a['sd_percent']:.1f})" for a in r.get("by_angle", [])
    )


def report(results: list[dict[str, Any]], names: list[str], marker: dict[str, float | None]) -> str:
    lines = [
        "held-out launch error per angle, % (in brackets: the gate re-seating's sd, %)",
        f"{'dataset':14s} {'variant':17s} {'c.rmse mm':>9s} {'mean %':>7s} {'max %':>6s} "
        f"{'past stop':>9s} {'offset mm':>9s} {'marker mm':>9s}  per angle",
    ]
    by = {(r["path"], r["variant"]): r for r in results}
    for path in names:
        for variant in VARIANTS:
            r = by[(path, variant)]
            tag = Path(path).name
            if "error" in r:
                lines.append(f"{tag:14s} {variant:17s} error: {r['error'][:70]}")
                continue
            m = marker.get(path)
            lines.append(
                f"{tag:14s} {variant:17s} {r['contraction_rmse_mm']:9.3f} {r['mean']:7.2f} "
                f"{r['max']:6.1f} {r['mean_past_end_stop']:9.2f} {r['tracking_offset_mm']:+9.2f} "
                f"{'' if m is None else f'{m:+.2f}':>9s}  {_angles(r)}"
            )
    worlds = [p for p in names if marker.get(p) is not None]
    for variant in VARIANTS:
        ok = [by[(p, variant)] for p in worlds if "error" not in by[(p, variant)]]
        if not ok:
            continue
        stop = [r["by_angle"][0] for r in ok]
        inside = sum(abs(a["error_percent"]) <= 2 * a["sd_percent"] for a in stop)
        lines.append(
            f"worlds ({len(ok)} of {len(worlds)} fitted), {variant}: held-out mean "
            f"{np.mean([r['mean'] for r in ok]):.2f} %, past the end stop "
            f"{np.mean([r['mean_past_end_stop'] for r in ok]):.2f} %, worst max "
            f"{max(r['max'] for r in ok):.1f} %; end-stop errors within 2 sd of the "
            f"re-seating: {inside} of {len(stop)}"
        )
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--worlds", type=int, default=10, help="foreign null worlds (default 10)")
    ap.add_argument("--seed", type=int, default=1, help="first world's seed (default 1)")
    ap.add_argument("--jobs", type=int, default=2, help="fits at a time (default 2)")
    ap.add_argument(
        "--datasets",
        default="data/foreign/null-a,data/reference",
        help="extra dataset directories, comma-separated",
    )
    ap.add_argument("--keep", default=None, help="keep the worlds in DIR")
    args = ap.parse_args()
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="foreign-launches-"))
    work.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    try:
        marker: dict[str, float | None] = {}
        names = []
        for k in range(args.worlds):
            path, offset_mm = make_world(work, args.seed + k)
            marker[path] = offset_mm
            names.append(path)
        for extra in (d.strip() for d in args.datasets.split(",") if d.strip()):
            path = str((ROOT / extra) if not Path(extra).is_absolute() else Path(extra))
            marker[path] = None
            names.append(path)
        tasks = [(fit_one, (p, v), {}) for p in names for v in VARIANTS]
        results = run_all(tasks, args.jobs)
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    print(report(results, names, marker))
    print(f"({time.perf_counter() - t0:.0f} s wall, {args.jobs} jobs)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
