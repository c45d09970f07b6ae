"""``host codegen``: calibration.json -> the firmware's generated jump table."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from codegen.generate import generate, stale_files, summary, write_files
from codegen.table import TOLERANCE_MM

HELP = "generate the firmware's apex -> servo angle lookup table from a calibration"
DESCRIPTION = """\
Reads CALIBRATION (calibration.json), builds the apex-height -> servo-angle table
from its predicted height curve and renders codegen/templates into
  <out>/include/jump_table.h and <out>/src/jump_table.c
(written atomically, only after everything validated). With --check nothing is
written: exit 1 and a diff summary when the files differ from what the
calibration generates. See docs/CODEGEN.md.

A calibration whose heights are not physical where the table uses them
(negative, or falling as the gate opens) is refused (exit 2) unless --force.
A calibration that misses its own measured launches by more than their sd is
built with a loud warning on stderr naming the worst setting.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``host codegen``."""
    parser.add_argument("calibration", metavar="CALIBRATION", type=Path)
    parser.add_argument(
        "-o", "--output", type=Path, default=Path("firmware"), help="firmware dir (firmware/)"
    )
    parser.add_argument(
        "--margin-mm",
        default="auto",
        help="clearance added to every obstacle: 'auto' (2 x launch sd) or mm (default auto)",
    )
    parser.add_argument(
        "--points",
        type=int,
        default=None,
        help=f"use up to N points to minimise the error (default: fewest within {TOLERANCE_MM} mm)",
    )
    parser.add_argument(
        "--check", action="store_true", help="compare with the files on disk; write nothing"
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="build a table even from a curve that is not a physical launch height",
    )


def run(args: argparse.Namespace) -> int:
    """Generate (or check) the table files; 0 ok, 1 check failed."""

    def warn(message: str) -> None:
        print(f"host codegen: {message}", file=sys.stderr)

    gen = generate(args.calibration, args.margin_mm, args.points, force=args.force, warn=warn)
    if args.check:
        stale = stale_files(gen, args.output)
        if stale:
            print("generated table is out of date with the calibration:")
            print("\n".join(stale))
            print("regenerate with: python -m host codegen <calibration> -o <firmware dir>")
            return 1
        print(f"{args.output}: generated table matches the calibration (CRC32 {gen.crc32:08x})")
        return 0
    for path in write_files(gen, args.output):
        print(f"wrote {path}")
    print("\n".join(summary(gen)))
    return 0
