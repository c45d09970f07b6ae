"""Render the jinja2 templates into the firmware's generated table files.

The output depends only on the calibration bytes and the codegen options (no
dates, no paths), so the same calibration always gives byte-identical files.
Templates use ``<< >>`` / ``<% %>`` delimiters so C braces need no escaping.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import jinja2
import numpy as np

from codegen.calibration import Calibration, servo_range_deg, servo_range_mask
from codegen.lookup import SLOPE_SHIFT, supply_crc32, table_crc32
from codegen.margin import margin_choose
from codegen.plausibility import curve_problem
from codegen.surface import BuiltSurface, surface_build, table_bytes
from codegen.table import BuiltTable, TableError, table_build
from host.errors import InputError

TEMPLATES = Path(__file__).resolve().parent / "templates"
OUTPUTS = {
    "include/jump_table.h": "jump_table.h.j2",
    "src/jump_table.c": "jump_table.c.j2",
}
"""Generated file (relative to the firmware dir) -> template name."""
SHA_PREFIX = 12


@dataclass(frozen=True)
class Generated:
    """Rendered files plus the figures ``host codegen`` reports."""

    files: dict[str, str]
    built: BuiltTable
    crc32: int
    margin_tenths: int
    margin_source: str
    min_obstacle_tenths: int
    max_obstacle_tenths: int
    surface: BuiltSurface | None = None
    """The 2-D table (a calibration across supply pressures); ``built`` is then its
    lowest row's 1-D table."""


def _tenths(value: float) -> int:
    return math.floor(value * 10 + 0.5)


def clearance_top_deg(
    cal: Calibration, margin: str, grid_deg: np.ndarray, grid_mm: np.ndarray
) -> float:
    """The angle the table ends at: where the highest clearable obstacle peaks.

    The clearable range's top is the table's top apex less the margin. With a
    given margin that is highest at the curve's peak. With the ``auto`` margin
    the margin depends on the angles the table commands (the launch scatter
    grows with the opening), so on a flat top the last few tenths of a mm of
    apex can cost more margin than they add: on the reference calibration the
    curve rises 0.3 mm from 126.6 to 147 deg while the interpolated launch sd
    rises from 8.0 to 10.4 mm, and ending at the peak would take 4.6 mm off the
    highest clearable obstacle (120.0 instead of 124.6 mm). Every angle where the curve
    reaches a new maximum is a candidate end; the one with the highest
    ``apex - margin`` wins (the smallest such angle on a tie).
    """
    if margin != "auto" or grid_deg.size < 2:
        return float(grid_deg[-1]) if grid_deg.size else 0.0
    running = np.maximum.accumulate(grid_mm)
    new_max = np.r_[True, running[1:] > running[:-1]]
    best_deg, best_tenths = float(grid_deg[-1]), None
    for i in np.flatnonzero(new_max)[1:]:  # a table needs at least two grid points
        margin_t, _ = margin_choose(cal, "auto", float(grid_deg[i]))
        clearable = math.floor(float(running[i]) * 10 + 1e-6) - margin_t
        if best_tenths is None or clearable > best_tenths:
            best_deg, best_tenths = float(grid_deg[i]), clearable
    return best_deg


class CurveError(TableError):
    """The calibration's curve is not a physical launch height where the table uses it
    (:func:`codegen.plausibility.curve_problem`); ``force`` builds it anyway."""


def render_tables(
    cal: Calibration,
    margin: str,
    points: int | None,
    host_version: str,
    *,
    force: bool = False,
) -> Generated:
    """Build the table for ``cal`` and render both files.

    ``margin`` is ``"auto"`` or a number of mm (``--margin-mm``); the auto rule
    depends on the angles the built table commands, so it is applied here. A
    curve that is not physical over the table's span raises :class:`CurveError`
    unless ``force``.
    """
    if cal.surface_kpa is not None:
        return _render_surface(cal, margin, points, host_version, force=force)
    # whole degrees, as the servo-limit settings hold them: every table angle is within
    angles = np.asarray(cal.curve_angle_deg)
    inside = servo_range_mask(cal)
    grid_deg, grid_mm = angles[inside], np.asarray(cal.curve_height_mm)[inside]
    top = clearance_top_deg(cal, margin, grid_deg, grid_mm)
    keep = grid_deg <= top + 1e-9
    # the table commands the smallest angle reaching each apex: never beyond the peak
    used = np.arange(grid_deg.size) <= int(np.argmax(np.where(keep, grid_mm, -np.inf)))
    problem = curve_problem(cal, grid_deg[used], grid_mm[used])
    if problem is not None and not force:
        raise CurveError(problem)
    built = table_build(grid_deg[keep], grid_mm[keep], points)
    table = built.table
    margin_t, source = margin_choose(cal, margin, table.angle[-1] / 10)
    lo = max(0, table.apex[0] - margin_t)
    hi = table.apex[-1] - margin_t
    if hi <= lo:
        raise InputError(f"a margin of {margin_t / 10:.1f} mm leaves no clearable obstacle")
    crc = table_crc32(table)
    stamps = _stamps(cal, host_version, crc, margin_t, source, lo, hi, built, len(table.apex))
    rows = list(zip(table.apex, table.angle, strict=True))
    files = _render(stamps, rows, table.slope)
    return Generated(files, built, crc, margin_t, source, lo, hi)


def _stamps(
    cal: Calibration,
    host_version: str,
    crc: int,
    margin_t: int,
    source: str,
    lo: int,
    hi: int,
    built: BuiltTable | BuiltSurface,
    points: int,
) -> dict:
    """The values the templates stamp (a 2-D table adds its ``pressures``)."""
    servo_min, servo_max = servo_range_deg(cal)
    return {
        "crc32": f"0x{crc:08x}",
        "crc32_hex": f"{crc:08x}",
        "cal_sha": cal.sha256[:SHA_PREFIX],
        "model": cal.model,
        "dataset": cal.dataset_name if _printable(cal.dataset_name) else "?",
        "host_version": host_version,
        "cal_host_version": cal.host_version,
        "margin": margin_t,
        "margin_source": source,
        "min_obstacle": lo,
        "max_obstacle": hi,
        "supply": _tenths(cal.supply_pressure_kpa),
        "payload": _tenths(cal.payload_mass_g),
        "servo_min": servo_min,
        "servo_max": servo_max,
        "slope_shift": SLOPE_SHIFT,
        "worst_interp": f"{built.worst_interp_mm:.3f}",
        "points": points,
        "pressures": 0,
    }


def _render(stamps: dict, rows: list, slopes: tuple, **extra: object) -> dict[str, str]:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATES),
        block_start_string="<%",
        block_end_string="%>",
        variable_start_string="<<",
        variable_end_string=">>",
        comment_start_string="<#",
        comment_end_string="#>",
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        undefined=jinja2.StrictUndefined,
        autoescape=False,
    )
    return {
        out: env.get_template(name).render(s=stamps, rows=rows, slopes=slopes, **extra)
        for out, name in OUTPUTS.items()
    }


def _render_surface(
    cal: Calibration, margin: str, points: int | None, host_version: str, *, force: bool
) -> Generated:
    """The 2-D table (docs/CODEGEN.md, "2-D table"): rows of points per pressure."""
    if margin != "auto" or points is not None:
        raise InputError("a 2-D table (height_surface) takes --margin-mm auto and no --points")
    servo = servo_range_mask(cal)
    if not force:
        for kpa, heights in zip(cal.surface_kpa or (), cal.surface_mm or (), strict=True):
            grid_deg = np.asarray(cal.curve_angle_deg)[servo]
            grid_mm = np.asarray(heights)[servo]
            used = np.arange(grid_deg.size) <= int(np.argmax(grid_mm))
            problem = curve_problem(cal, grid_deg[used], grid_mm[used])
            if problem is not None:
                raise CurveError(f"{problem} (height_surface at {kpa:g} kPa)")
    surface = surface_build(cal)
    t = surface.table
    crc = supply_crc32(t)
    lo, hi, margin_t = min(t.min_obstacle), max(t.max_obstacle), max(t.margin)
    lowest = surface_row_built(surface)
    stamps = _stamps(cal, host_version, crc, margin_t, surface.margin_source, lo, hi, surface,
                     len(t.points.apex))  # fmt: skip
    stamps["pressures"] = t.rows
    stamps["table_bytes"] = table_bytes(t)
    rows = list(zip(t.points.apex, t.points.angle, strict=True))
    pressure_rows = [
        {"start": t.row_start[j], "kpa": t.pressure[j], "margin": t.margin[j],
         "min": t.min_obstacle[j], "max": t.max_obstacle[j]}
        for j in range(t.rows)
    ]  # fmt: skip
    files = _render(stamps, rows, t.points.slope, pressure_rows=pressure_rows,
                    row_end=t.row_start[-1], inverses=t.pressure_inv)  # fmt: skip
    return Generated(files, lowest, crc, margin_t, surface.margin_source, lo, hi, surface)


def surface_row_built(surface: BuiltSurface) -> BuiltTable:
    """The lowest row as a :class:`BuiltTable` (what ``TABLE?``-style 1-D views show)."""
    return BuiltTable(surface.table.row(0), surface.worst_interp_mm,
                      surface.worst_at_tenths, surface.worst_interp_mm,
                      surface.worst_interp_mm)  # fmt: skip


def _printable(text: str) -> bool:
    """Free text goes into a C comment only if it cannot end or garble it."""
    return text.isascii() and text.isprintable() and "*/" not in text and len(text) <= 60
