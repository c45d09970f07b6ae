"""Closed-loop apex error on the virtual bench (reference data, reference preset).

Calibrates data/reference (dynamic model by default), generates the table,
builds the host firmware core with it, and for obstacles from the table's
minimum to its maximum in 5 mm steps lets the firmware jump and the bench
fly. Prints one row per obstacle and the RMS apex error (target <= 3 mm).

Usage: python benchmarks/closed_loop.py [--model dynamic] [--step-mm 5] [--calibration C]
                                       [--set prime_timeout_ms=6000 --set prime_ms=3000]
       python benchmarks/closed_loop.py --tank [--jumps 36] [--seed 0] [--calibration C2D]
                                       [--set KEY=VALUE ...]

--tank: a session of jumps at random obstacle heights from a tank that drains
from 300 kPa while its pump refills it (host/hil/tank_loop.py), flown by the
firmware with a 2-D table (calibrated on a bench supply sweep, 150-300 kPa, or
--calibration) and by the firmware with today's shipped 1-D table, side by side,
both with the demo's priming (prime_ms=3000, prime_timeout_ms=6000) unless --set.
Target: 2-D apex RMS <= 3 mm, every obstacle cleared.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from host.hil.closed_loop import apply_settings, closed_loop, parse_settings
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
    parser.add_argument("--tank", action="store_true", help="the draining-tank session")
    parser.add_argument("--jumps", type=int, default=36)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.tank:
        return tank_main(args)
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


SWEEP_KPA = [150.0, 200.0, 250.0, 300.0]


def tank_main(args: argparse.Namespace) -> int:
    from codegen.generate import generate, summary, write_files
    from host.bench import generate as bench
    from host.commands.demo import REFERENCE_RIG_SETTINGS
    from host.hil.sil import calibrate
    from host.hil.tank_loop import tank_loop, tank_session
    from host.sim import FirmwareSim

    say = stderr_progress("closed-loop --tank")
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="ipam-tank-") as tmp:
        cal = args.calibration
        if cal is None:
            say(f"bench supply sweep {SWEEP_KPA} kPa (seed {args.seed}), then calibrating")
            bench(Path(tmp) / "sweep", seed=args.seed, supply_kpa=SWEEP_KPA)
            cal = calibrate(Path(tmp) / "sweep", Path(tmp) / "cal.json", args.model, say)
        gen = generate(cal)
        if gen.surface is None:
            print(f"{cal} has no height_surface: not a calibration across supply pressures")
            return 2
        write_files(gen, Path(tmp) / "fw2d")
        for line in summary(gen):
            say(line)
        sim_2d = FirmwareSim(table_dir=Path(tmp) / "fw2d")
        sim_1d = FirmwareSim()  # the shipped table (data/reference_calibration.json)
        # the bench's tube needs ~3 s of priming to settle (docs/BENCH.md, "Plant"),
        # as in the demo; both firmwares get the same settings
        settings = parse_settings(args.set or list(REFERENCE_RIG_SETTINGS))
        say(f"settings for both firmwares: {settings}")
        for sim in (sim_2d, sim_1d):
            apply_settings(sim, settings)
        shots = tank_session(gen.surface.table, args.jumps, args.seed, args.preset)
        report = tank_loop(sim_2d, sim_1d, shots, args.preset)
    print("\n".join(report.lines()))
    print(f"({time.monotonic() - start:.0f} s)")
    ok = report.rms(report.two_d) <= 3.0 and report.cleared(report.two_d) == len(shots)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
