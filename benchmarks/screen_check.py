"""What the selection's screen sees of a cause, against what its full fit finds.

Usage: python benchmarks/screen_check.py DATASET [--cause NAME,...] [--jobs J]

Not a test: it prints figures (docs/DIAGNOSE.md, section 3, item 1, and "The
screen was blind to the muffler"). The base model is fitted as ``host diagnose``
fits it (``fit_multistart``). Then, for each cause (default: every extension), at
each magnitude of a grid (the screen's own fractions of the cause's range and
three more up to its bound), the cost drop from the base (positive: better), with
every other parameter at the base optimum (``held``) and after the screen's
linear re-fit of them (``linear re-fit``): ``selection.screen_drops``. Then the
fits a round would run for the cause (``selection._candidate_tasks``: the warm
start and the cold starts), each one's magnitude in the reported unit and its
cost against the base's. A cause whose screen is at or below zero at every
magnitude while a fit lowers the cost is one the screen cannot see
(``Cause.screen_blind``).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import host  # noqa: E402,F401  first: BLAS single-threaded before numpy's users load

GRID = (0.6, 0.8, 1.0)
"""Fractions of the range tried beyond the screen's own (``selection.SCREEN_FRACTIONS``)."""


def main() -> int:
    from host.dataset import load_dataset
    from host.diagnose import selection
    from host.jobs import run_all
    from host.models.causes import CATALOGUE, EXTENSIONS
    from host.models.dynamic.characterisation import characterise
    from host.models.dynamic.fitting import fit_multistart
    from host.models.dynamic.model import DynamicModel

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dataset")
    ap.add_argument("--cause", default=",".join(EXTENSIONS), help="comma-separated names")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    names = [n.strip() for n in args.cause.split(",") if n.strip()]
    unknown = [n for n in names if n not in EXTENSIONS]
    if unknown:
        print(f"screen_check: unknown cause(s) {', '.join(unknown)}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    base = fit_multistart(DynamicModel(characterise(load_dataset(args.dataset))), jobs=args.jobs)
    print(f"{args.dataset}: base cost {base.cost:.2f} ({time.perf_counter() - t0:.0f} s)")
    project = selection._refit_projector(base)
    fractions = (*selection.SCREEN_FRACTIONS, *GRID)
    for name in names:
        p = CATALOGUE[name].magnitude_param
        drops = selection.screen_drops(base, name, project, fractions)
        blind = " (declared screen-blind)" if CATALOGUE[name].screen_blind else ""
        print(f"\n{name}{blind}: score {selection.score(base, name, project):.2f}")
        print(f"  {'fraction':>8s} {'magnitude':>12s} {'held':>12s} {'linear re-fit':>14s}")
        for frac, (value, held, refit) in zip(fractions, drops, strict=True):
            shown = "failed" if held is None else f"{held:12.2f} {refit:14.2f}"
            print(f"  {frac:8.3f} {p.reported(value):12.4g} {shown}")
        t1 = time.perf_counter()
        fits = run_all(selection._candidate_tasks(base, name), args.jobs)
        labels = ("warm", *(f"cold {k}" for k in range(1, len(fits))))
        for label, res in zip(labels, fits, strict=True):
            print(f"  fit {label:7s}: {p.reported(res.value(p.name)):.4g} {p.unit}, cost "
                  f"{res.cost:.2f} (base {base.cost:.2f}, {res.nfev} evaluations)")  # fmt: skip
        pick = selection._candidate_pick(fits)
        print(f"  kept: {p.reported(pick.value(p.name)):.4g} {p.unit}, cost drop "
              f"{base.cost - pick.cost:.2f} ({time.perf_counter() - t1:.0f} s)")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
