"""Held-out launch error of the dynamic model per supply pressure.

Fits the dynamic model to a dataset over several supply levels (by default the
bench's sweep, ``host bench S --supply-kpa 150,200,250,300 --seed 0``, made in a
scratch folder) and reports, per level, the launch error with

* one pressure left out: every run at that level (its contractions and
  launches) held out, so the level's launches are predicted by a fit to the
  other pressures only;
* one angle left out: every launch at that angle (all levels) held out;
* in the fit (no hold-out), for comparison.

Held-out predictions start from the full fit (host/diagnose/crossval.py): one angle
out is walked by simulated steps, as the diagnosis's gain table; one pressure out
is one linearised Gauss-Newton step. Figures: RMS over
the level's launches of (predicted - measured) and the worst setting's mean error.

Usage: python benchmarks/supply_holdout.py [--dataset DIR] [--seed 0]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from host.dataset import load_dataset
from host.dataset.supply import level_index, level_means
from host.diagnose.crossval import held_out_residuals
from host.diagnose.gain import held_out_heights_m
from host.models.dynamic.plugin import fit

SWEEP_KPA = [150.0, 200.0, 250.0, 300.0]


def pressure_folds(result) -> np.ndarray:
    """Fold label of every residual row: the supply level of its run (priors: -1)."""
    runs = result.model.runs
    level = level_index(runs.p0_gauge_pa / 1e3)
    row = result.layout.run
    return np.where(row >= 0, level[np.maximum(row, 0)], -1)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", type=Path)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="ipam-holdout-") as tmp:
        path = args.dataset
        if path is None:
            from host.bench import generate

            path = Path(tmp) / "sweep"
            generate(path, seed=args.seed, supply_kpa=SWEEP_KPA)
        data = load_dataset(path)
    launch = data.launch
    if launch is None or not launch.has_supply:
        print("the dataset has no launches with supply readings")
        return 2
    result = fit(data).details["fit"]
    measured = launch.height_m
    fitted = result.prediction.height_m
    by_angle = held_out_heights_m(result)
    ho = held_out_residuals(result, pressure_folds(result), skip=(-1,))
    by_pressure = measured + ho[result.layout.launch] * result.fit_weights.sigma_launch_m
    level = level_index(launch.supply_pa / 1e3)
    means = level_means(launch.supply_pa / 1e3)
    print("supply kPa  n   launch error RMS mm (worst setting mean)")
    print("            fitted         one angle out   one pressure out")
    for k, kpa in enumerate(means):
        here = level == k
        cells = []
        for pred in (fitted, by_angle, by_pressure):
            err = (pred[here] - measured[here]) * 1e3
            worst = max(
                (float(np.mean(err[launch.angle_deg[here] == a])) for a in launch.angles()),
                key=abs,
            )
            cells.append(f"{np.sqrt(np.mean(err**2)):5.1f} ({worst:+5.1f})")
        print(f"{kpa:10.1f} {int(here.sum()):2d}   " + "   ".join(cells))
    print(f"({time.monotonic() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
