"""``host simulate``: the firmware core runs a JUMP; the virtual bench flies it."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from host.board.cliopts import obstacle_tenths
from host.errors import InputError

HELP = "run a JUMP on the host-compiled firmware and fly its timeline on the virtual bench"
DESCRIPTION = """\
Builds the firmware core for the host with a table (the shipped firmware/ table,
or one generated from --calibration, or from calibrating --dataset), sends
JUMP OBSTACLE, and hands the firmware's own valve/servo timeline to the virtual
bench's plant. Prints the event timeline, the target apex, the apex the bench
achieved and whether the obstacle was cleared (exit 0 cleared, 1 not, or when
the firmware refuses the JUMP).
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``host simulate``."""
    parser.add_argument("--jump", required=True, metavar="OBSTACLE_MM", help="obstacle height")
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--calibration", type=Path, help="calibration.json to generate from")
    source.add_argument("--dataset", type=Path, help="bench dataset to calibrate first")
    parser.add_argument("--model", default="dynamic", help="(--dataset) model to fit")
    parser.add_argument("--preset", default="paper", help="virtual bench preset (default paper)")
    parser.add_argument("--seed", type=int, help="draw one launch's physical scatter")
    parser.add_argument("--keep", type=Path, help="keep the scratch folder here")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="firmware setting to SET before the jump, e.g. prime_ms=3000 (repeatable)",
    )


def run(args: argparse.Namespace) -> int:
    """Build, jump, fly, print."""
    from host.hil.sil import build_chain, describe_flight, fly, jump_on_sim, stderr_progress
    from host.sim import FirmwareSim

    obstacle = obstacle_tenths(args.jump, "--jump")
    with tempfile.TemporaryDirectory(prefix="ipam-simulate-") as tmp:
        scratch = args.keep or Path(tmp)
        progress = stderr_progress("simulate")
        if args.calibration or args.dataset:
            chain = build_chain(
                scratch, args.dataset, args.calibration, args.model, progress=progress
            )
            sim = chain.sim
        else:
            progress("using the shipped table in firmware/")
            sim = FirmwareSim()
        from host.hil.closed_loop import apply_settings, parse_settings

        try:
            apply_settings(sim, parse_settings(args.set))
        except ValueError as exc:
            raise InputError(str(exc)) from None
        jump = jump_on_sim(sim, obstacle)
        if not jump.ok:
            print(jump.reply)
            return 1
        flight = fly(jump, args.preset, args.seed)
        print("\n".join(describe_flight(flight)))
        return 0 if flight.cleared else 1
