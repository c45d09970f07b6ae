"""``host demo``: the whole chain on the shipped reference data, no hardware."""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from host.board.cliopts import obstacle_tenths
from host.board.lines import format_tenths

HELP = "calibrate the reference data, generate the table, simulate JUMP 120 on the bench"
DESCRIPTION = """\
With no arguments: calibrates data/reference, generates the lookup table into a
scratch folder, builds the firmware core for the host with it, runs JUMP 120 and
flies the firmware's valve/servo timeline on the virtual bench, printing every
step (fits, table CRC, timeline, apex vs obstacle). No hardware needed.
"""
REFERENCE = Path(__file__).resolve().parents[2] / "data" / "reference"
REFERENCE_RIG_SETTINGS = ("prime_timeout_ms=6000", "prime_ms=3000")
"""The reference rig's tube needs ~3 s of priming to settle at the static extension
its dataset launched from (the firmware's default is 1 s); see docs/HIL.md."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``host demo`` (all optional)."""
    parser.add_argument("--dataset", type=Path, default=REFERENCE, help="(data/reference)")
    parser.add_argument("--model", default="dynamic", help="model to fit (dynamic)")
    parser.add_argument("--jump", default="120", metavar="OBSTACLE_MM", help="(120)")
    parser.add_argument("--preset", default="paper", help="virtual bench preset (paper)")
    parser.add_argument("--keep", type=Path, help="keep the scratch folder here")
    parser.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="firmware setting to SET before the jump (repeatable; default: "
        + " ".join(REFERENCE_RIG_SETTINGS)
        + ")",
    )


def _step(title: str) -> None:
    print(f"\n== {title}", flush=True)


def run(args: argparse.Namespace) -> int:
    """Run and print the chain; 0 when the bench cleared the obstacle."""
    from host.calibrate.document import read
    from host.calibrate.table import format_table
    from host.hil.closed_loop import apply_settings, parse_settings
    from host.hil.sil import build_chain, describe_flight, fly, jump_on_sim

    obstacle = obstacle_tenths(args.jump, "--jump")
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="ipam-demo-") as tmp:
        scratch = args.keep or Path(tmp)
        _step(f"1. calibrate {args.dataset} ({args.model} model)")
        chain = build_chain(scratch, args.dataset, None, args.model, progress=_progress)
        document = read(chain.calibration).document
        print(format_table(document["launch_table"]), end="")
        _step("2. table generated into a scratch folder")
        g = chain.generated
        print(f"{chain.table_dir}: CRC32 {g.crc:08x}, {len(g.table.apex)} points")
        _step(f"3. firmware core (host build) runs JUMP {format_tenths(obstacle)}")
        settings = parse_settings(args.set or list(REFERENCE_RIG_SETTINGS))
        apply_settings(chain.sim, settings)
        for key, value in settings.items():
            print(f"SET {key} {value}")
        jump = jump_on_sim(chain.sim, obstacle)
        if not jump.ok:
            lo, hi = g.min_obstacle_tenths, g.max_obstacle_tenths
            print(f"JUMP {format_tenths(obstacle)} -> {jump.reply}")
            obstacle = min(max(obstacle, lo), hi)
            print(
                f"(this calibration's table clears {format_tenths(lo)}..{format_tenths(hi)} mm "
                f"with a {format_tenths(g.margin_tenths)} mm margin; jumping "
                f"{format_tenths(obstacle)} mm instead)"
            )
            jump = jump_on_sim(chain.sim, obstacle)
        _step(f"4. virtual bench ({args.preset} preset) flies the firmware's timeline")
        flight = fly(jump, args.preset)
        print("\n".join(describe_flight(flight)))
    print(f"\ndemo finished in {time.monotonic() - start:.1f} s")
    return 0 if flight.cleared else 1


def _progress(message: str) -> None:
    print(f"  {message}", flush=True)
