"""How long one full dynamic calibration takes (target: under 10 s on the 2-core machine).

Usage: python benchmarks/dynamic_speed.py [DATASET] [--repeat N]

Prints wall and CPU time of each stage (loading, characterisation, least
squares) and of one full simulation of the dataset's runs. CPU time is printed
beside wall time because the machine may be shared: the target is about what
one calibration costs, and wall time on a loaded machine overstates it.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from host.dataset import load_dataset
from host.models.dynamic.characterisation import characterise
from host.models.dynamic.fitting import fit
from host.models.dynamic.integrate import _library
from host.models.dynamic.model import DynamicModel


def clock() -> tuple[float, float]:
    return time.perf_counter(), time.process_time()


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "dataset",
        nargs="?",
        default=str(Path(__file__).resolve().parents[1] / "data" / "reference"),
    )
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    _library()  # compile once, outside the timing
    for k in range(args.repeat):
        w0, c0 = clock()
        ds = load_dataset(args.dataset)
        w1, _ = clock()
        rg = characterise(ds)
        model = DynamicModel(rg)
        w2, _ = clock()
        res = fit(model)
        w3, c3 = clock()
        model.predict(res.theta)
        w4, _ = clock()
        print(
            f"run {k + 1}: load {w1 - w0:.2f} s, characterisation {w2 - w1:.2f} s, "
            f"least squares {w3 - w2:.2f} s ({res.nfev} evaluations), one simulation "
            f"{1e3 * (w4 - w3):.0f} ms; total wall {w3 - w0:.2f} s, CPU {c3 - c0:.2f} s"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
