"""Place the apex -> angle table points where the height curve bends.

The calibration's curve ``h(angle)`` rises, saturates and may fall again near
full opening. For a wanted apex ``t`` the firmware must use the *smallest*
angle that reaches it, i.e. the inverse of the curve's running maximum. That
inverse is sampled at every apex the firmware can be asked for (every 0.1 mm),
and points are chosen greedily: each segment is stretched as far as the exact
integer lookup (:func:`codegen.lookup.table_lookup`) keeps within tolerance.

Interpolation error at ``t`` is ``|h(lookup(t)) - h(ideal(t))|`` in mm, where
``ideal(t)`` is the exact smallest reaching angle rounded (half up) to the
0.1 deg command resolution: it isolates what the table adds. It must stay within
0.5 mm, except where the lookup is within one command step of the ideal: on
steep parts (> 5 mm/deg) one 0.1 deg step alone moves the apex more than 0.5 mm
and no table can do better. The end-to-end error ``|h(lookup(t)) - t|`` is
reported too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from codegen.lookup import SLOPE_HALF, SLOPE_SHIFT, JumpTable, slope_compute, table_make

TOLERANCE_MM = 0.5
"""The contract's bound on the interpolation error."""
POINTS_MAX = 128
"""Largest table the firmware accepts (flash is cheap, but the search is log2(n))."""


class TableError(ValueError):
    """The curve cannot give a table (no reachable range, or too few points)."""


@dataclass(frozen=True)
class BuiltTable:
    """A table and the figures that describe how well it follows the curve."""

    table: JumpTable
    worst_interp_mm: float
    worst_interp_at_tenths: int
    worst_excess_mm: float
    """Worst error where the lookup is more than one step off (bounded by the tolerance)."""
    worst_total_mm: float


@dataclass(frozen=True)
class _Inverse:
    """The smallest reaching angle for every target apex in tenths of a mm."""

    grid_deg: np.ndarray
    grid_mm: np.ndarray
    t_lo: int
    ideal: np.ndarray
    """Ideal angle in 0.1 deg for targets t_lo, t_lo + 1, ... (int64)."""

    def height_mm(self, angle_tenths: np.ndarray) -> np.ndarray:
        """Curve height at angles given in tenths of a degree."""
        return np.interp(angle_tenths / 10.0, self.grid_deg, self.grid_mm)


def inverse_sample(grid_deg: np.ndarray, grid_mm: np.ndarray) -> _Inverse:
    """Sample the smallest-reaching-angle inverse at every reachable 0.1 mm."""
    running_max = np.maximum.accumulate(grid_mm)
    top = float(running_max[-1])
    t_lo = max(0, math.ceil(grid_mm[0] * 10 - 1e-6))
    t_hi = math.floor(top * 10 + 1e-6)
    if t_hi - t_lo < 1:
        raise TableError("the curve reaches no range of apex heights (it is flat or negative)")
    if t_hi > 0xFFFF:
        raise TableError("apex heights above 6553.5 mm do not fit the table format")
    target = np.minimum(np.arange(t_lo, t_hi + 1) / 10.0, top)
    k = np.searchsorted(running_max, target, side="left")
    k = np.clip(k, 1, len(grid_mm) - 1)
    h0, h1 = grid_mm[k - 1], grid_mm[k]
    a0, a1 = grid_deg[k - 1], grid_deg[k]
    rising = h1 > h0
    frac = np.where(rising, (target - h0) / np.where(rising, h1 - h0, 1.0), 1.0)
    angle = np.where(target <= grid_mm[0], grid_deg[0], a0 + np.clip(frac, 0.0, 1.0) * (a1 - a0))
    ideal = np.floor(angle * 10.0 + 0.5).astype(np.int64)  # half up, as the lookup rounds
    return _Inverse(grid_deg, grid_mm, t_lo, np.maximum.accumulate(ideal))


def _excess(got: np.ndarray, want: np.ndarray, inv: _Inverse) -> np.ndarray:
    """Height error (mm) where the lookup is more than one command step off, else 0."""
    error = np.abs(inv.height_mm(got) - inv.height_mm(want))
    return np.where(np.abs(got - want) > 1, error, 0.0)


def _segment_error(inv: _Inverse, s: int, e: int) -> float:
    """Worst excess error (mm) of the integer lookup over samples s..e."""
    d_angle = int(inv.ideal[e] - inv.ideal[s])
    slope = slope_compute(e - s, d_angle)
    steps = np.arange(e - s + 1, dtype=np.int64)
    got = inv.ideal[s] + ((steps * slope + SLOPE_HALF) >> SLOPE_SHIFT)
    return float(np.max(_excess(got, inv.ideal[s : e + 1], inv)))


def _place(inv: _Inverse, tolerance: float) -> list[int]:
    """Greedy point placement: indices of the samples that become table points."""
    last = len(inv.ideal) - 1
    points = [0]
    s = 0
    while s < last:
        rises = np.nonzero(inv.ideal[s + 1 :] > inv.ideal[s])[0]
        if len(rises) == 0:
            points[-1] = last  # the top is flat in 0.1 deg: end the table at the top
            break
        good = s + 1 + int(rises[0])
        step = 1
        bad = None
        while bad is None:
            probe = min(good + step, last)
            if probe == good:
                break
            if _segment_error(inv, s, probe) <= tolerance:
                good = probe
                step *= 2
            else:
                bad = probe
        if bad is not None:
            while bad - good > 1:
                mid = (good + bad) // 2
                if _segment_error(inv, s, mid) <= tolerance:
                    good = mid
                else:
                    bad = mid
        points.append(good)
        s = good
    return points


def _measure(inv: _Inverse, table: JumpTable) -> BuiltTable:
    """Evaluate the integer lookup at every target and keep the worst errors."""
    targets = np.arange(inv.t_lo, inv.t_lo + len(inv.ideal), dtype=np.int64)
    apex = np.asarray(table.apex, dtype=np.int64)
    seg = np.clip(np.searchsorted(apex, targets, side="right") - 1, 0, len(apex) - 2)
    slope = np.asarray(table.slope, dtype=np.int64)[seg]
    got = np.asarray(table.angle, dtype=np.int64)[seg] + (
        ((targets - apex[seg]) * slope + SLOPE_HALF) >> SLOPE_SHIFT
    )
    height = inv.height_mm(got)
    interp = np.abs(height - inv.height_mm(inv.ideal))
    worst = int(np.argmax(interp))
    return BuiltTable(
        table=table,
        worst_interp_mm=float(interp[worst]),
        worst_interp_at_tenths=int(targets[worst]),
        worst_excess_mm=float(np.max(_excess(got, inv.ideal, inv))),
        worst_total_mm=float(np.max(np.abs(height - targets / 10.0))),
    )


def _build_at(inv: _Inverse, tolerance: float) -> BuiltTable:
    """Place the points for one tolerance and measure the resulting table."""
    idx = _place(inv, tolerance)
    try:
        table = table_make([inv.t_lo + i for i in idx], [int(inv.ideal[i]) for i in idx])
    except ValueError as exc:  # e.g. the whole rise lies within one 0.1 deg step
        raise TableError(f"no usable table: {exc}") from None
    return _measure(inv, table)


def table_build(
    angle_deg: list[float] | tuple[float, ...] | np.ndarray,
    height_mm: list[float] | tuple[float, ...] | np.ndarray,
    points: int | None = None,
    tolerance: float = TOLERANCE_MM,
) -> BuiltTable:
    """Table for a curve sampled on an increasing angle grid.

    ``points=None`` gives the fewest points that keep the interpolation error
    within :data:`TOLERANCE_MM`; ``points=N`` spends up to N points to make the
    error as small as it can (bisecting the tolerance), and fails if even then it
    exceeds the bound.
    """
    inv = inverse_sample(np.asarray(angle_deg, float), np.asarray(height_mm, float))
    if points is None:
        built = _build_at(inv, tolerance)
        if len(built.table.apex) > POINTS_MAX:
            raise TableError(f"the curve needs {len(built.table.apex)} points (max {POINTS_MAX})")
        if built.worst_excess_mm > TOLERANCE_MM:
            raise TableError(f"interpolation error {built.worst_excess_mm:.2f} mm > {TOLERANCE_MM}")
        return built
    if not 2 <= points <= POINTS_MAX:
        raise TableError(f"points must be 2..{POINTS_MAX}")
    lo, hi = 0.0, float(np.ptp(inv.grid_mm)) + 1.0
    best = _build_at(inv, hi)
    for _ in range(30):
        mid = (lo + hi) / 2
        trial = _build_at(inv, mid)
        if len(trial.table.apex) <= points:
            best, hi = trial, mid
        else:
            lo = mid
    if len(best.table.apex) > points:
        raise TableError(f"the curve cannot be covered with {points} points")
    if best.worst_excess_mm > TOLERANCE_MM:
        raise TableError(
            f"{points} points leave {best.worst_excess_mm:.2f} mm interpolation error "
            f"(> {TOLERANCE_MM} mm); allow more points"
        )
    return best
