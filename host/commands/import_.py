"""``host import kinovea``: tracked contractions from Kinovea exports -> contraction.csv."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "import tracked contractions from Kinovea exports into a dataset"
DESCRIPTION = """\
Import tracked contractions from Kinovea exports into a dataset.

Reads: each FILE, a Kinovea export in any locale: from 2023.1 on the trajectory
CSV, XLSX, JSON or Gnuplot text of File > Export to spreadsheet; from 0.9 its
Microsoft Excel (MS-XML), XHTML or Gnuplot text; from either the kinematics
dialog's CSV (with --quantity). Also DIR/rig.toml (frame rate, tube length,
valve ranges), DIR/contraction.csv and DIR/imports.json when present.
Writes: DIR/contraction.csv with one new trial per FILE appended (next free
trial number per valve and setting), and DIR/imports.json (sha256 of every
imported file, so a second import of the same file is refused unless --force).
Both are replaced atomically; nothing is written on any error.

Prints one line per FILE: trial number, frames kept/dropped, how time zero was
found, units, axis and zero used, and the stroke in mm. See docs/KINOVEA.md.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from host.importers.kinovea.choices import QUANTITIES, TIME_UNITS

    parser.add_argument("source", choices=["kinovea"], help="the tool that wrote the files")
    parser.add_argument(
        "files", nargs="+", metavar="FILE", type=Path, help="export(s), one trial each"
    )
    parser.add_argument(
        "--dataset", required=True, type=Path, metavar="DIR", help="dataset directory"
    )
    parser.add_argument("--valve", required=True, choices=["orifice", "sofd"])
    parser.add_argument(
        "--setting",
        required=True,
        type=float,
        metavar="VALUE",
        help="orifice radius in mm (orifice) or servo angle in degrees (sofd)",
    )
    parser.add_argument(
        "--trial", type=int, metavar="N", help="trial number (N, N+1, ... for several files)"
    )
    parser.add_argument("--point", metavar="NAME", help="tracked point, when the file has several")
    units = parser.add_mutually_exclusive_group()
    units.add_argument(
        "--scale-mm-per-unit",
        type=float,
        metavar="S",
        help="mm per file unit, for pixel or unit-less coordinates",
    )
    units.add_argument(
        "--calibrated", action="store_true", help="the coordinates are already in mm"
    )
    parser.add_argument(
        "--zero",
        choices=["rest", "first"],
        default="rest",
        help="displacement zero: the settled rest position at the end (default) or the first "
        "frame (only when tracking starts at rest)",
    )
    parser.add_argument(
        "--axis",
        choices=["x", "y", "-x", "-y"],
        help="actuator axis in image coordinates, pointing toward extension; write "
        "--axis=-y for a negative one (default: the principal direction of motion)",
    )
    when = parser.add_mutually_exclusive_group()
    when.add_argument(
        "--exhaust-frame",
        type=int,
        metavar="N",
        help="frame of the exhaust command (N / frame rate)",
    )
    when.add_argument(
        "--exhaust-time",
        metavar="T",
        help="time of the exhaust command on the file's axis: seconds or a time code as "
        "Kinovea shows it ([h:][mm:]ss.xx, 0.9's h:mm:ss:cc; before the time origin "
        "'- 0.04' or --exhaust-time=-0.04)",
    )
    parser.add_argument(
        "--quantity",
        choices=list(QUANTITIES),
        help="what a kinematics-dialog CSV holds (required for that format: the file does not "
        "say, and the dialog exports speed unless changed)",
    )
    parser.add_argument(
        "--time-unit",
        choices=list(TIME_UNITS),
        help="the time column's unit, when the file does not say or says it ambiguously",
    )
    parser.add_argument("--decimal", choices=[".", ","], help="override the sniffed decimal mark")
    parser.add_argument(
        "--retime",
        action="store_true",
        help="rebuild times as frame index / rig frame rate (export timed at the playback rate)",
    )
    parser.add_argument("--force", action="store_true", help="import a file already imported")
    parser.add_argument("--dry-run", action="store_true", help="check and print, write nothing")


def run(args: argparse.Namespace) -> int:
    from dataclasses import fields

    from host.importers.kinovea.importer import Options, import_kinovea

    # Every option's dest is the name of its Options field; only --axis has a default
    # that the command line leaves unset.
    chosen = {f.name: getattr(args, f.name) for f in fields(Options)}
    opts = Options(**{**chosen, "axis": args.axis or "auto"})
    for line in import_kinovea(list(args.files), args.dataset, opts):
        print(line)
    return 0
