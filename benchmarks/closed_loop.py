"""Closed-loop apex error on the virtual bench (reference data, reference preset).

Calibrates data/reference (dynamic model by default), generates the table,
builds the host firmware core with it, and for obstacles from the table's
minimum to its maximum in 5 mm steps lets the firmware jump and the bench
fly. Prints one row per obstacle and the RMS apex error (target <= 3 mm).

Usage: python benchmarks/closed_loop.py [--model dynamic] [--step-mm 5] [--calibration C]
                                       [--set prime_timeout_ms=6000 --set prime_ms=3000]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from host.hil.closed_loop import closed_loop, parse_settings
from host.hil.sil import build_chain, stderr_progress

REFERENCE = Path(__file__).resolve().parents[1] / "data" / "reference"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", type=Path, default=REFERENCE)
    parser.add_argument("--calibration", type=Path)
    parser.add_argument("--model", default="dynamic")
    parser.add_argument("--preset", default="paper")
    parser.add_argument("--step-mm", type=float, default=5.0)
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="firmware setting to SET first, e.g. prime_ms=3000 (repeatable)",
    )
    args = parser.parse_args()
    settings = parse_settings(args.set)
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="ipam-closed-loop-") as tmp:
        chain = build_chain(
            Path(tmp), args.dataset, args.calibration, args.model, stderr_progress("closed-loop")
        )
        report = closed_loop(chain, args.preset, round(args.step_mm * 10), settings=settings)
    print("\n".join(report.lines()))
    print(f"({time.monotonic() - start:.0f} s)")
    return 0 if report.all_cleared and report.within_margin and report.rms_mm <= 3.0 else 1


if __name__ == "__main__":
    sys.exit(main())
