"""``host hil``: the conformance suite against a real board or the simavr rig."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from host.board import Board, BoardError
from host.board.cliopts import Connection, add_port_arguments, connect
from host.board.generated import FIRMWARE_DIR, load_generated
from host.errors import InputError

HELP = "run the hardware-in-loop conformance suite (real board or simavr rig)"
DESCRIPTION = """\
Runs the same conformance checks against a real board (--port), the firmware's
AVR build under the simavr rig (--sim), or the firmware core built for the host
(--sim-host: virtual clock, no pin checks): banner, INFO/ID, TABLE dump vs the
generated table, every command and error, JUMP timing from the EVT stamps,
BUSY, ABORT, garbage/NUL/overlong/10 kB burst; on the rig also servo pulse
widths and valve edges in simulated time. Exit 1 if any check fails.
With --record-launch DATASET (real rig) it then fires JUMPs and asks the
operator for each measured height, appending them to DATASET/launch.csv.
See docs/HIL.md.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``host hil``."""
    add_port_arguments(parser, timeout=False)
    parser.add_argument("--junit", type=Path, help="write JUnit XML here")
    parser.add_argument(
        "--firmware-dir", type=Path, default=FIRMWARE_DIR, help="where the generated table is"
    )
    parser.add_argument("-k", dest="select", help="run only checks whose name contains this")
    parser.add_argument("--record-launch", type=Path, metavar="DATASET")
    parser.add_argument(
        "--obstacles", default="", help="(--record-launch) comma-separated obstacle heights, mm"
    )
    parser.add_argument("--trials", type=int, default=1, help="(--record-launch) per obstacle")
    parser.add_argument(
        "--height-command",
        metavar="CMD",
        help="(--record-launch) run CMD after each jump and read the height (mm) from its "
        "stdout, instead of asking the operator (a sensor)",
    )


def _suite(conn: Connection, args: argparse.Namespace) -> int:
    from host.hil.context import HilContext
    from host.hil.junit import write_junit
    from host.hil.runner import failed, heading, result_line, run_checks, totals

    board = conn.board
    ctx = HilContext(board, load_generated(args.firmware_dir), conn.rig, speed=conn.speed)  # type: ignore[arg-type]
    print(heading(conn.target), flush=True)
    results = run_checks(
        ctx, select=args.select, on_result=lambda r: print(result_line(r), flush=True)
    )
    print(totals(results))
    if args.junit:
        write_junit(args.junit, results, {"avr": "sim", "host": "host"}.get(args.sim, "board"))
        print(f"wrote {args.junit}")
    if args.record_launch and not failed(results):
        _record(board, args)
    return 1 if failed(results) else 0


def _record(board: Board, args: argparse.Namespace) -> None:
    from host.board.cliopts import obstacle_tenths
    from host.hil.launches import record_launches

    obstacles = [
        obstacle_tenths(x.strip(), "--obstacles") for x in args.obstacles.split(",") if x.strip()
    ]
    if not obstacles:
        raise InputError("--record-launch needs --obstacles, e.g. --obstacles 40,80,120")
    ask = input if not args.height_command else _sensor(args.height_command)
    n = record_launches(board, args.record_launch, obstacles, args.trials, ask)
    print(f"appended {n} launches to {args.record_launch / 'launch.csv'}")


def _sensor(command: str):
    """An ``ask`` that runs a measuring command instead of prompting the operator."""
    import shlex
    import subprocess

    def ask(prompt: str) -> str:
        done = subprocess.run(shlex.split(command), capture_output=True, text=True, timeout=60)
        print(f"{prompt}{done.stdout.strip()}")
        return done.stdout.strip() if done.returncode == 0 else ""

    return ask


def run(args: argparse.Namespace) -> int:
    """Run the suite; 0 all passed, 1 a check failed, 2 ``-k`` selects no check."""
    from host.hil.runner import ALL_CHECKS, selected

    if not selected(ALL_CHECKS, args.select):
        names = " ".join(name for name, _ in ALL_CHECKS)
        raise InputError(f"-k {args.select!r} selects no check; the checks are: {names}")
    try:
        with connect(args) as conn:
            return _suite(conn, args)
    except BoardError as exc:
        print(f"host hil: {exc}", file=sys.stderr)
        return 1
