"""``host codegen``: calibration.json -> the firmware's generated jump table."""

from __future__ import annotations

import argparse
import difflib
import sys
from pathlib import Path

from codegen.calibration import calibration_load
from codegen.plausibility import launch_misfit
from codegen.render import CurveError, Generated, render_tables
from codegen.table import TOLERANCE_MM, TableError
from host import __version__
from host.atomic import write_text
from host.errors import InputError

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
    cal = calibration_load(args.calibration)
    try:
        gen = render_tables(cal, args.margin_mm, args.points, __version__, force=args.force)
    except CurveError as exc:
        raise InputError(
            f"{exc}; refit it (host calibrate) or pass --force", file=args.calibration
        ) from None
    except TableError as exc:
        raise InputError(str(exc), file=args.calibration) from None
    warning = launch_misfit(cal)
    if warning:
        print(f"host codegen: {warning}", file=sys.stderr)
    if args.check:
        return _check(gen, args.output)
    for rel, text in gen.files.items():
        write_text(args.output / rel, text)
        print(f"wrote {args.output / rel}")
    _summarise(gen)
    return 0


def _summarise(gen: Generated) -> None:
    built = gen.built
    t = built.table
    print(
        f"table: {len(t.apex)} points, apex {t.apex[0] / 10:.1f}..{t.apex[-1] / 10:.1f} mm, "
        f"angle {t.angle[0] / 10:.1f}..{t.angle[-1] / 10:.1f} deg, CRC32 {gen.crc32:08x}"
    )
    print(
        f"worst interpolation error {built.worst_interp_mm:.3f} mm at apex "
        f"{built.worst_interp_at_tenths / 10:.1f} mm; beyond one 0.1 deg step "
        f"{built.worst_excess_mm:.3f} mm; end-to-end incl. resolution {built.worst_total_mm:.3f} mm"
    )
    print(
        f"margin {gen.margin_tenths / 10:.1f} mm ({gen.margin_source}); clearable obstacles "
        f"{gen.min_obstacle_tenths / 10:.1f}..{gen.max_obstacle_tenths / 10:.1f} mm"
    )


def _check(gen: Generated, out: Path) -> int:
    stale = []
    for rel, text in gen.files.items():
        path = out / rel
        try:
            current = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            stale.append(f"{path}: missing or unreadable")
            continue
        if current != text:
            diff = list(
                difflib.unified_diff(current.splitlines(), text.splitlines(), lineterm="", n=0)
            )
            changed = sum(1 for d in diff if d[:1] in "+-" and d[:3] not in ("+++", "---"))
            stale.append(f"{path}: {changed} line(s) differ, e.g.")
            stale += [f"    {d}" for d in diff[2:8]]
    if stale:
        print("generated table is out of date with the calibration:")
        print("\n".join(stale))
        print("regenerate with: python -m host codegen <calibration> -o <firmware dir>")
        return 1
    print(f"{out}: generated table matches the calibration (CRC32 {gen.crc32:08x})")
    return 0
