"""The 2-D table: obstacle height x supply pressure -> servo angle.

A calibration fitted across supply pressures carries ``height_surface``: the
launch height on the height curve's angle grid at a dense set of supply
pressures (docs/CALIBRATION.md). The firmware holds one 1-D row (apex -> angle
points, placed where the curve bends exactly as :mod:`codegen.table` does it)
at each of a few *row* pressures, and interpolates linearly in pressure between
the two rows around the measured supply (:func:`codegen.lookup.supply_lookup`).

Rows are chosen from the surface's curvature in pressure: from each row the next
one is pushed as far up the dense pressure set as the interpolated table keeps
within tolerance at every dense pressure in between, so rows crowd where the
height changes its shape with pressure and spread where it scales evenly. The
error at a dense pressure ``p`` is evaluated for every obstacle the firmware
accepts there (0.1 mm steps) exactly as the 1-D table's: ``|h_p(lookup) -
h_p(ideal)|`` beyond one 0.1 deg step, where ``ideal`` is the smallest angle that
reaches the target on the curve at ``p``, plus any part of the target above
what the curve at ``p`` reaches at all (interpolating the rows' ranges must
not promise an apex the rig cannot throw). The table must fit
:data:`FLASH_BUDGET_BYTES`.

The margin is per row: twice the launch scatter at that pressure over the
angles the row commands (the measured launch sd interpolated in angle between
settings and in pressure between the measured supply levels).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from codegen.calibration import Calibration, servo_range_mask
from codegen.lookup import (
    FRAC_HALF,
    FRAC_ONE,
    FRAC_SHIFT,
    INV_SHIFT,
    PLACE_SHIFT,
    SLOPE_HALF,
    SLOPE_SHIFT,
    U32_MAX,
    JumpTable,
    SupplyTable,
    supply_table_make,
)
from codegen.table import TOLERANCE_MM, TableError, inverse_sample, table_build

FLASH_BUDGET_BYTES = 2048
"""Flash the 2-D table may take: 8 bytes a point (apex, angle, slope) and 14 a row.
The ATmega328P has 32 KiB and the firmware ~10 KiB; 2 KiB leaves room for growth
and allows ~240 points (the 8-bit point index allows 255)."""
ROW_BYTES = 2 * 5 + 4
POINT_BYTES = 2 + 2 + 4


def table_bytes(table: SupplyTable) -> int:
    """Flash the table's arrays take (the row index is one byte per row + 1)."""
    return POINT_BYTES * len(table.points.apex) + ROW_BYTES * table.rows + 1


@dataclass(frozen=True)
class BuiltSurface:
    """A 2-D table and how well it follows the surface."""

    table: SupplyTable
    worst_interp_mm: float
    worst_at_kpa: float
    worst_at_tenths: int
    """Obstacle (0.1 mm) where the worst error is."""
    worst_by_kpa: tuple[tuple[float, float], ...]
    """(dense pressure kPa, worst error mm there)."""
    margin_source: str


@dataclass(frozen=True)
class _Level:
    """One dense pressure of the surface: its curve, inverse and margin."""

    kpa: float
    grid_deg: np.ndarray
    grid_mm: np.ndarray
    inverse: object
    margin_tenths: int
    row: JumpTable


def _sd_at(cal: Calibration, kpa: float, angles: np.ndarray) -> np.ndarray | None:
    """Launch sd (mm) at a supply pressure: measured sd interpolated in angle per level,
    then in pressure between levels (held beyond the outermost ones)."""
    rows = cal.launch_sd_by_supply
    if not rows:
        return None
    levels = sorted({k for k, _, _ in rows})
    per = []
    for level in levels:
        pts = sorted((a, sd) for k, a, sd in rows if k == level)
        per.append(np.interp(angles, [a for a, _ in pts], [sd for _, sd in pts]))
    stack = np.asarray(per)
    return np.asarray([np.interp(kpa, levels, stack[:, i]) for i in range(angles.size)])


ROW_TOLERANCE_MM = 0.3
"""Each row's own points keep within this; the rest of the tolerance is the pressure's."""


def _level(cal: Calibration, kpa: float, heights: np.ndarray, row_tol: float) -> _Level:
    inside = servo_range_mask(cal)
    grid_deg = np.asarray(cal.curve_angle_deg)[inside]
    grid_mm = np.asarray(heights)[inside]
    peak = int(np.argmax(grid_mm))
    if peak < 1:
        raise TableError(f"at {kpa:g} kPa the curve does not rise from the servo minimum")
    grid_deg, grid_mm = grid_deg[: peak + 1], grid_mm[: peak + 1]
    built = table_build(grid_deg, grid_mm, tolerance=row_tol)
    sd = _sd_at(cal, kpa, grid_deg)
    if sd is None:
        raise TableError("a 2-D table's margin needs measured launch sd per supply level")
    margin = math.ceil(2 * float(np.max(sd)) * 10 - 1e-9)
    return _Level(kpa, grid_deg, grid_mm, inverse_sample(grid_deg, grid_mm), margin, built.table)


def _row_angles(row: JumpTable, target: np.ndarray) -> np.ndarray:
    """:func:`codegen.lookup.table_lookup` over an array of targets."""
    apex = np.asarray(row.apex, np.int64)
    angle = np.asarray(row.angle, np.int64)
    seg = np.clip(np.searchsorted(apex, target, side="right") - 1, 0, len(apex) - 2)
    product = ((target - apex[seg]) * np.asarray(row.slope, np.int64)[seg] + SLOPE_HALF) & U32_MAX
    out = angle[seg] + (product >> SLOPE_SHIFT)
    return np.where(target <= apex[0], angle[0], np.where(target >= apex[-1], angle[-1], out))


def _lerp(a: np.ndarray | int, b: np.ndarray | int, frac: int) -> np.ndarray:
    a, b = np.asarray(a, np.int64), np.asarray(b, np.int64)
    up = a + (((b - a) * frac + FRAC_HALF) >> FRAC_SHIFT)
    down = a - (((a - b) * frac + FRAC_HALF) >> FRAC_SHIFT)
    return np.where(b >= a, up, down)


def _place_apex(row: JumpTable, place: np.ndarray) -> np.ndarray:
    lo, span = row.apex[0], row.apex[-1] - row.apex[0]
    return lo + ((place * span + (1 << (PLACE_SHIFT - 1))) >> PLACE_SHIFT)


def _supply_angles(low: JumpTable, high: JumpTable, f: int, target: np.ndarray) -> np.ndarray:
    """:func:`codegen.lookup.supply_lookup` over an array of targets (one pressure)."""
    lo = int(_lerp(low.apex[0], high.apex[0], f))
    hi = int(_lerp(low.apex[-1], high.apex[-1], f))
    inside = np.clip(target, lo + 1, max(hi - 1, lo + 1))
    place = np.where(
        target >= hi,
        1 << PLACE_SHIFT,
        np.where(target <= lo, 0, ((inside - lo) << PLACE_SHIFT) // max(hi - lo, 1)),
    )
    a = _row_angles(low, _place_apex(low, place))
    b = _row_angles(high, _place_apex(high, place))
    return _lerp(a, b, f)


def _frac(p_lo: int, p_hi: int, p: int) -> int:
    """:func:`codegen.lookup.supply_at`'s fraction between two rows."""
    if p >= p_hi:
        return FRAC_ONE
    inv = ((1 << INV_SHIFT) + (p_hi - p_lo) // 2) // (p_hi - p_lo)
    shift = INV_SHIFT - FRAC_SHIFT
    return (((p - p_lo) * inv) & U32_MAX) + (1 << (shift - 1)) >> shift


def _row_range(level: _Level) -> tuple[int, int]:
    """The obstacles (0.1 mm) a row clears: its apex range less its margin."""
    t = level.row
    lo = max(0, t.apex[0] - level.margin_tenths)
    hi = t.apex[-1] - level.margin_tenths
    if hi <= lo:
        raise TableError(f"at {level.kpa:g} kPa the margin leaves no clearable obstacle")
    return lo, hi


def _error_between(a: _Level, b: _Level, at: _Level) -> tuple[float, int]:
    """Worst error (mm) and its obstacle (0.1 mm) at ``at`` of the table with rows a, b."""
    pa, pb, p = (round(x.kpa * 10) for x in (a, b, at))
    f = _frac(pa, pb, p)
    (alo, ahi), (blo, bhi) = _row_range(a), _row_range(b)
    lo, hi = int(_lerp(alo, blo, f)), int(_lerp(ahi, bhi, f))
    margin = int(_lerp(a.margin_tenths, b.margin_tenths, f))
    obstacle = np.arange(lo, hi + 1, dtype=np.int64)
    target = obstacle + margin
    got = _supply_angles(a.row, b.row, f, target)
    inv = at.inverse
    idx = np.clip(target - inv.t_lo, 0, len(inv.ideal) - 1)
    want = inv.ideal[idx]
    error = np.abs(inv.height_mm(got) - inv.height_mm(want))
    error = np.where(np.abs(got - want) > 1, error, 0.0)
    top = float(at.grid_mm.max())
    error = error + np.maximum(target / 10.0 - top - 0.05, 0.0)  # promised above the reach
    worst = int(np.argmax(error))
    return float(error[worst]), int(obstacle[worst])


def surface_build(
    cal: Calibration, tolerance_mm: float = TOLERANCE_MM, row_tolerance_mm: float = ROW_TOLERANCE_MM
) -> BuiltSurface:
    """The 2-D table for ``cal.surface``: the fewest rows within ``tolerance_mm``."""
    if cal.surface_kpa is None or cal.surface_mm is None:
        raise TableError("the calibration has no height_surface")
    levels = [
        _level(cal, k, np.asarray(h), row_tolerance_mm)
        for k, h in zip(cal.surface_kpa, cal.surface_mm, strict=True)
    ]
    chosen = [0]
    while chosen[-1] < len(levels) - 1:
        start = chosen[-1]
        best = start + 1
        for end in range(start + 2, len(levels)):
            worst = max(
                _error_between(levels[start], levels[end], levels[k])[0]
                for k in range(start + 1, end)
            )
            if worst > tolerance_mm:
                break
            best = end
        chosen.append(best)
    rows = [levels[k] for k in chosen]
    ranges = [_row_range(r) for r in rows]
    try:
        table = supply_table_make(
            [r.row for r in rows],
            [round(r.kpa * 10) for r in rows],
            [r.margin_tenths for r in rows],
            [lo for lo, _ in ranges],
            [hi for _, hi in ranges],
        )
    except ValueError as exc:
        raise TableError(f"no usable 2-D table: {exc}") from None
    if table_bytes(table) > FLASH_BUDGET_BYTES:
        raise TableError(
            f"the 2-D table needs {table_bytes(table)} bytes (flash budget {FLASH_BUDGET_BYTES})"
        )
    by_kpa = []
    worst = (0.0, levels[0].kpa, 0)
    for k, level in enumerate(levels):
        j = max(i for i in range(len(chosen)) if chosen[i] <= k)
        j = min(j, len(chosen) - 2)
        err, at = _error_between(rows[j], rows[j + 1], level)
        by_kpa.append((level.kpa, err))
        if err > worst[0]:
            worst = (err, level.kpa, at)
    return BuiltSurface(
        table,
        worst[0],
        worst[1],
        worst[2],
        tuple(by_kpa),
        "2 x measured launch sd per supply level, up to each row's peak angle",
    )
