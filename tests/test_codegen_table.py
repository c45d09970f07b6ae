"""Table builder invariants on real and adversarial curves, and the integer lookup."""

from __future__ import annotations

import math
import zlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from codegen.lookup import table_crc32, table_lookup, table_make, table_serialise
from codegen.table import TOLERANCE_MM, TableError, table_build

ANGLES = np.arange(0.0, 161.0)


def paper_like(a: np.ndarray) -> np.ndarray:
    """Saturating and non-monotone: 136.8 mm at 128 deg (80 %), 126.4 mm at 160 deg."""
    rise = 30 + 106.8 * (1 - np.exp(-a / 40)) / (1 - math.exp(-128 / 40))
    return np.where(a <= 128, rise, 136.8 - 10.4 * ((a - 128) / 32) ** 2)


def brute_force(angles: np.ndarray, heights: np.ndarray, built) -> float:
    """Worst interpolation error recomputed from scratch with the reference lookup."""
    running = np.maximum.accumulate(heights)
    worst = 0.0
    for t in range(built.table.apex[0], built.table.apex[-1] + 1):
        target = t / 10
        k = int(np.searchsorted(running, target))
        if k == 0:
            ideal = angles[0]
        else:
            h0, h1 = heights[k - 1], heights[k]
            ideal = angles[k - 1] + (target - h0) / (h1 - h0) * (angles[k] - angles[k - 1])
        ideal_t = min(math.floor(ideal * 10 + 0.5), built.table.angle[-1])
        got = table_lookup(built.table, t)
        err = abs(np.interp(got / 10, angles, heights) - np.interp(ideal_t / 10, angles, heights))
        assert err <= TOLERANCE_MM + 1e-9 or abs(got - ideal_t) <= 1  # the documented bound
        worst = max(worst, err)
    return worst


def check_invariants(angles: np.ndarray, heights: np.ndarray, built) -> None:
    t = built.table
    assert all(b > a for a, b in zip(t.apex, t.apex[1:], strict=False))
    assert all(b > a for a, b in zip(t.angle, t.angle[1:], strict=False))
    assert t.apex[-1] == math.floor(heights.max() * 10 + 1e-6)  # capped at the reachable top
    first_top = angles[int(np.argmax(heights))]
    assert t.angle[-1] <= math.ceil(first_top * 10)  # never an angle past the first maximum
    assert built.worst_excess_mm <= TOLERANCE_MM + 1e-9


def test_paper_curve_table_follows_the_bend_and_stops_at_the_peak():
    heights = paper_like(ANGLES)
    built = table_build(ANGLES, heights)
    check_invariants(ANGLES, heights, built)
    assert built.worst_interp_mm <= TOLERANCE_MM  # gentle curve: the plain bound holds
    assert built.table.apex[-1] == 1368 and built.table.angle[-1] == 1280
    assert len(built.table.apex) < 20  # placed where it bends, not every few mm
    widths = np.diff(built.table.apex)
    assert widths.max() > 3 * widths.min()  # uneven spacing
    assert built.worst_interp_mm == pytest.approx(brute_force(ANGLES, heights, built), abs=1e-9)


def test_more_points_lower_the_error_and_too_few_fail():
    heights = paper_like(ANGLES)
    fewest = table_build(ANGLES, heights)
    many = table_build(ANGLES, heights, points=40)
    assert len(many.table.apex) <= 40
    assert many.worst_interp_mm < fewest.worst_interp_mm
    with pytest.raises(TableError):
        table_build(ANGLES, heights, points=2)


def test_flat_curve_has_no_reachable_range():
    with pytest.raises(TableError, match="no range"):
        table_build(ANGLES, np.full(ANGLES.shape, 80.0))


def test_a_rise_within_one_command_step_has_no_table():
    angles = np.array([0.0, 0.01, 0.02])
    with pytest.raises(TableError, match="no usable table"):
        table_build(angles, np.array([10.0, 50.0, 50.0]))


def test_step_curve_jumps_at_the_step():
    heights = np.where(ANGLES < 60, 40.0, 100.0)  # 40 -> 100 mm between 59 and 60 deg
    built = table_build(ANGLES, heights)
    check_invariants(ANGLES, heights, built)
    assert len(built.table.apex) == 3  # foot of the step, one command step up, top
    assert built.table.angle[1] in (590, 591) and built.table.angle[-1] == 600


def test_dip_then_recovery_uses_the_first_angle_reaching_each_height():
    heights = np.interp(ANGLES, [0, 50, 80, 120, 160], [20, 100, 70, 100.0, 130])
    built = table_build(ANGLES, heights)
    check_invariants(ANGLES, heights, built)
    # 100 mm is first reached at 50 deg; just above it needs the second rise past 120 deg
    assert table_lookup(built.table, 1000) == 500
    assert table_lookup(built.table, 1001) >= 1200


curves = st.lists(
    st.one_of(st.floats(-5, 5), st.just(0.0), st.floats(10, 60)), min_size=4, max_size=40
).map(lambda steps: np.cumsum([20.0, *steps]))


@settings(max_examples=60, deadline=None)
@given(curves)
def test_random_curves_keep_every_invariant(heights):
    angles = np.linspace(0.0, 160.0, len(heights))
    try:
        built = table_build(angles, heights)
    except TableError:
        assert heights.max() * 10 - max(0.0, heights[0] * 10) < 1.0 + 1e-6 or heights.max() > 6553
        return
    check_invariants(angles, heights, built)
    assert built.worst_interp_mm == pytest.approx(brute_force(angles, heights, built), abs=1e-9)


def test_reference_lookup_clamps_and_hits_points_exactly():
    table = table_make([100, 200, 400], [0, 500, 600])
    assert table_lookup(table, 0) == 0
    assert table_lookup(table, 65535) == 600
    assert [table_lookup(table, t) for t in (100, 200, 400)] == [0, 500, 600]
    assert table_lookup(table, 150) == 250
    assert table_lookup(table, 300) == 550


@given(st.integers(0, 2000), st.integers(1, 300), st.integers(1, 1800))
def test_reference_lookup_is_linear_within_one_tenth(apex0, width, rise):
    table = table_make([apex0, apex0 + width], [0, rise])
    for t in range(apex0, apex0 + width + 1, max(1, width // 17)):
        exact = (t - apex0) * rise / width
        assert abs(table_lookup(table, t) - exact) <= 0.5 + 1e-9


def test_serialisation_layout_and_crc():
    table = table_make([1, 2], [3, 4])
    data = table_serialise(table)
    assert data == bytes([2, 0, 1, 0, 3, 0, 2, 0, 4, 0]) + (1 << 16).to_bytes(4, "little")
    assert table_crc32(table) == zlib.crc32(data)


def test_table_make_rejects_bad_columns():
    with pytest.raises(ValueError):
        table_make([1, 1], [1, 2])
    with pytest.raises(ValueError):
        table_make([1, 2], [2, 2])
    with pytest.raises(ValueError):
        table_make([1], [1])
