"""Confusion matrix of hidden effect vs named cause, over seeds and two noise levels.

Usage: python benchmarks/diagnose_confusion.py [--seeds N] [--trials T] [--effects a,b] [--jobs J]

For each noise level ("nominal": the paper preset; "double": tracking jitter,
gauge noise and the physical trial-to-trial scatter doubled), each effect
(plus "none") and each seed, the virtual bench makes a dataset with that
effect at a random magnitude from the upper half of its realistic range; the
diagnosis (dynamic fit + forward selection, without the paper model) names
the first accepted cause, or "none". Rows: hidden effect; columns: named
cause. Accuracy is the diagonal's share. This is a measurement script, not a
test: the bench is imported only to make data and truth.json is not read.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from host.bench import generate, get_preset
from host.bench.effects import EFFECTS
from host.dataset import load_dataset
from host.diagnose.selection import forward_select
from host.models.dynamic.characterisation import characterise
from host.models.dynamic.fitting import fit
from host.models.dynamic.model import DynamicModel


def noisy(level: str):
    preset = get_preset("paper")
    if level == "nominal":
        return preset
    n = preset.noise
    noise = dataclasses.replace(
        n,
        marker_jitter_m=2 * n.marker_jitter_m,
        displacement_m=2 * n.displacement_m,
        differential_pa=2 * n.differential_pa,
        supply_gauge_pa=2 * n.supply_gauge_pa,
    )
    sc = preset.scatter
    scatter = dataclasses.replace(
        sc,
        **{
            f.name: 2 * getattr(sc, f.name)
            for f in dataclasses.fields(sc)
            if isinstance(getattr(sc, f.name), float)
        },
    )
    return dataclasses.replace(preset, noise=noise, scatter=scatter)


def _named(task: tuple[str, str, int, float, int | None]) -> str:
    """Diagnose one dataset: the first accepted cause, or "none"."""
    level, effect, seed, mag, trials = task
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "data"
        generate(
            out,
            preset=noisy(level),
            effects={} if effect == "none" else {effect: mag},
            seed=seed,
            trials=trials,
        )
        base = fit(DynamicModel(characterise(load_dataset(out))))
        sel = forward_select(base, max_causes=1)
    named = sel.accepted[0] if sel.accepted else "none"
    print(f"{level} {effect} {mag:.3g} seed {seed}: {named}", file=sys.stderr, flush=True)
    return named


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--trials", type=int, default=None)
    ap.add_argument("--effects", default=",".join(["none", *EFFECTS]))
    ap.add_argument("--levels", default="nominal,double")
    ap.add_argument(
        "--jobs", type=int, default=1, help="datasets diagnosed in parallel (same seeds)"
    )
    args = ap.parse_args()
    effects = args.effects.split(",")
    names = ["none", *EFFECTS]
    # every seed and magnitude is drawn up front, in the serial order, so --jobs
    # changes the wall time and nothing else
    rng = np.random.default_rng(2026)
    tasks = []
    for level in args.levels.split(","):
        for e in effects:
            for _ in range(args.seeds):
                seed = int(rng.integers(1, 100_000))
                mag = 0.0
                if e != "none":
                    lo, hi = EFFECTS[e].realistic
                    mag = float(rng.uniform(lo + 0.5 * (hi - lo), hi))
                tasks.append((level, e, seed, mag, args.trials))
    t0 = time.perf_counter()
    if args.jobs > 1:
        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            named = list(pool.map(_named, tasks))
    else:
        named = [_named(t) for t in tasks]
    wall = time.perf_counter() - t0
    for level in args.levels.split(","):
        matrix = {e: dict.fromkeys(names, 0) for e in effects}
        for task, n in zip(tasks, named, strict=True):
            if task[0] == level:
                matrix[task[1]][n] += 1
        print(
            f"\nnoise level: {level} ({args.seeds} seeds per row; all levels {wall:.0f} s wall, "
            f"{args.jobs} job(s))"
        )
        short = [n[:8] for n in names]
        print("hidden \\ named".ljust(22) + " ".join(f"{s:>8}" for s in short))
        correct = total = 0
        for e in effects:
            row = matrix[e]
            print(f"{e:22s}" + " ".join(f"{row[n]:8d}" for n in names))
            correct += row[e]
            total += sum(row.values())
        print(f"accuracy {correct}/{total} = {correct / max(total, 1):.0%}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
