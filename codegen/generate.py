"""``generate``: the pipeline step calibration.json -> the firmware's table files.

``host codegen`` and the software-in-the-loop chain (:mod:`host.hil.sil`) both run
it. :func:`generate` renders (nothing written), :func:`write_files` writes the
files atomically, :func:`stale_files` is ``--check``'s comparison with the files
on disk, :func:`summary` the lines ``host codegen`` prints.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from pathlib import Path

import host
from codegen.calibration import calibration_load
from codegen.plausibility import launch_misfit
from codegen.render import CurveError, Generated, render_tables
from codegen.table import TableError
from host.atomic import write_text
from host.errors import InputError


def generate(
    calibration: str | Path,
    margin: str = "auto",
    points: int | None = None,
    *,
    force: bool = False,
    warn: Callable[[str], None] | None = None,
) -> Generated:
    """Read and validate ``calibration`` and render the table files for it.

    ``margin`` is ``"auto"`` or a clearance in mm; ``points`` caps the table's
    points (None: the fewest within the tolerance). A calibration no table can
    be built from, or whose curve is not a physical launch height where the
    table commands it (unless ``force``), is an InputError naming the file.
    ``warn`` hears when the calibration misses its own measured launches.
    """
    cal = calibration_load(calibration)
    try:
        gen = render_tables(cal, margin, points, host.__version__, force=force)
    except CurveError as exc:
        raise InputError(
            f"{exc}; refit it (host calibrate) or pass --force", file=Path(calibration)
        ) from None
    except TableError as exc:
        raise InputError(str(exc), file=Path(calibration)) from None
    warning = launch_misfit(cal)
    if warning and warn is not None:
        warn(warning)
    return gen


def write_files(gen: Generated, firmware_dir: str | Path) -> list[Path]:
    """Write the rendered files under ``firmware_dir``, each atomically; their paths."""
    out = []
    for rel, text in gen.files.items():
        path = Path(firmware_dir) / rel
        write_text(path, text)
        out.append(path)
    return out


def stale_files(gen: Generated, firmware_dir: str | Path) -> list[str]:
    """What differs between the rendered files and those on disk (empty: current).

    One line per missing or different file, each different one followed by the
    first lines of its diff.
    """
    stale = []
    for rel, text in gen.files.items():
        path = Path(firmware_dir) / rel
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
    return stale


def summary(gen: Generated) -> list[str]:
    """The table's points, CRC, interpolation error, margin and clearable obstacles."""
    if gen.surface is not None:
        return _surface_summary(gen)
    built = gen.built
    t = built.table
    return [
        f"table: {len(t.apex)} points, apex {t.apex[0] / 10:.1f}..{t.apex[-1] / 10:.1f} mm, "
        f"angle {t.angle[0] / 10:.1f}..{t.angle[-1] / 10:.1f} deg, CRC32 {gen.crc32:08x}",
        f"worst interpolation error {built.worst_interp_mm:.3f} mm at apex "
        f"{built.worst_interp_at_tenths / 10:.1f} mm; beyond one 0.1 deg step "
        f"{built.worst_excess_mm:.3f} mm; end-to-end incl. resolution "
        f"{built.worst_total_mm:.3f} mm",
        f"margin {gen.margin_tenths / 10:.1f} mm ({gen.margin_source}); clearable obstacles "
        f"{gen.min_obstacle_tenths / 10:.1f}..{gen.max_obstacle_tenths / 10:.1f} mm",
    ]


def _surface_summary(gen: Generated) -> list[str]:
    """A 2-D table's rows, size, CRC, interpolation error (worst, and per pressure), margins."""
    from codegen.surface import FLASH_BUDGET_BYTES, table_bytes

    surface = gen.surface
    assert surface is not None
    t = surface.table
    kpa = [p / 10 for p in t.pressure]
    per = ", ".join(f"{k:g} {e:.2f}" for k, e in surface.worst_by_kpa)
    rows = ", ".join(
        f"{k:g} kPa: {t.min_obstacle[j] / 10:.1f}..{t.max_obstacle[j] / 10:.1f} mm "
        f"(margin {t.margin[j] / 10:.1f})"
        for j, k in enumerate(kpa)
    )
    return [
        f"2-D table: {t.rows} pressures {kpa[0]:g}..{kpa[-1]:g} kPa "
        f"({', '.join(f'{k:g}' for k in kpa)}), {len(t.points.apex)} points, "
        f"{table_bytes(t)} B of flash (budget {FLASH_BUDGET_BYTES}), CRC32 {gen.crc32:08x}",
        f"worst interpolation error {surface.worst_interp_mm:.3f} mm at {surface.worst_at_kpa:g} "
        f"kPa, obstacle {surface.worst_at_tenths / 10:.1f} mm; per supply kPa (mm): {per}",
        f"clearable obstacles per row: {rows}",
    ]
