"""Static, pressure-drop and coefficient fits on data with known answers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from host.dataset import DropData, StaticData, load_dataset
from host.errors import InputError
from host.models.polyfit import polyfit
from host.models.pressure_drop import fit_area_model, fit_drop_line, fit_drops
from host.models.sofd import sofd_map
from host.models.static_fit import fit_static
from tests.dataset_builder import RADII_MM, STATIC_COEFFS_MM, build_dataset, drop_line_kpa


@given(
    coeffs=st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-5, 5), st.floats(-5, 5)),
    scale=st.sampled_from([1e-3, 1.0, 3e5]),
)
@settings(max_examples=50, deadline=None)
def test_polyfit_recovers_exact_cubic(coeffs: tuple[float, ...], scale: float) -> None:
    x = np.linspace(0, 1, 12) * scale
    c = [coeffs[k] / scale**k for k in range(4)]
    y = sum(c[k] * x**k for k in range(4))
    fit = polyfit(x, y, 3)
    assert np.allclose(fit(x), y, atol=1e-9 * (1 + np.abs(y).max()))
    assert fit.rmse <= 1e-9 * (1 + np.abs(y).max())


def test_polyfit_statistics_on_noisy_line() -> None:
    rng = np.random.default_rng(1)
    x = np.linspace(0, 10, 200)
    y = 2.0 + 0.5 * x + rng.normal(0, 0.1, x.size)
    fit = polyfit(x, y, 1)
    assert fit.coeffs[1] == pytest.approx(0.5, abs=4 * fit.stderr[1])
    assert fit.rmse == pytest.approx(0.1, rel=0.2)
    assert 0.99 < fit.r2 <= 1.0
    assert fit.n == 200


def test_polyfit_derivative() -> None:
    fit = polyfit(np.array([0.0, 1, 2, 3]), np.array([1.0, 3, 9, 19]), 2)  # 1 + 0x + 2x^2
    assert np.allclose(fit.derivative(np.array([0.0, 1.0])), [0.0, 4.0])


def test_static_fit_exact_quadratic(tmp_path: Path) -> None:
    ds = load_dataset(build_dataset(tmp_path / "d"))
    fit = fit_static(ds.static)
    c0, c1, c2 = STATIC_COEFFS_MM  # mm, kPa
    assert fit.coeffs[0] == pytest.approx(c0 * 1e-3, abs=1e-12)
    assert fit.coeffs[1] == pytest.approx(c1 * 1e-3 / 1e3, rel=1e-6)
    assert fit.coeffs[2] == pytest.approx(c2 * 1e-3 / 1e6, rel=1e-6)
    assert fit.r2 == pytest.approx(1.0)


def test_static_fit_needs_three_pressures() -> None:
    static = StaticData(
        trial=np.array([1, 1, 2, 2]),
        pressure_pa=np.array([0.0, 1e5, 0.0, 1e5]),
        displacement_m=np.array([0.0, 0.01, 0.0, 0.01]),
    )
    with pytest.raises(InputError, match="at least 3 distinct pressures"):
        fit_static(static, "static.csv")


def test_drop_lines_exact(tmp_path: Path) -> None:
    ds = load_dataset(build_dataset(tmp_path / "d"))
    fits = fit_drops(ds.orifice_drop, file="orifice_drop.csv", label="orifice meter")
    assert [f.setting for f in fits] == pytest.approx([r * 1e-3 for r in RADII_MM])
    for f, r in zip(fits, RADII_MM, strict=True):
        slope, intercept_kpa = drop_line_kpa(r)
        assert f.line.slope_high == pytest.approx(slope, rel=1e-6)
        assert f.line.intercept_pa == pytest.approx(intercept_kpa * 1e3, abs=1e-3)
        assert f.line.slope_low == pytest.approx(slope, rel=1e-6)
        # The two-piece line: slope-only below 50 kPa, full line above.
        assert float(f.line.drop_pa(25_000.0)) == pytest.approx(slope * 25_000.0, rel=1e-6)
        assert float(f.line.drop_pa(200_000.0)) == pytest.approx(
            slope * 200_000.0 + intercept_kpa * 1e3, rel=1e-6
        )


def test_drop_line_separates_ranges() -> None:
    p = np.array([10e3, 20e3, 30e3, 40e3, 50e3, 100e3, 200e3])
    drop = np.where(p < 50e3, 0.7 * p, 0.4 * p + 9e3)
    line, high, low = fit_drop_line(p, drop, what="x", file="f.csv")
    assert line.slope_low == pytest.approx(0.7)
    assert line.slope_high == pytest.approx(0.4)
    assert line.intercept_pa == pytest.approx(9e3)
    assert low is not None and low.n == 4 and high.n == 3


def test_drop_line_needs_points_above_50kpa() -> None:
    data = DropData(
        setting=np.full(4, 1e-3),
        setting_unit="m",
        trial=np.ones(4, np.int64),
        supply_pa=np.array([0.0, 10e3, 20e3, 60e3]),
        drop_pa=np.array([0.0, 5e3, 10e3, 30e3]),
    )
    with pytest.raises(InputError, match=r"orifice_drop.csv.*orifice meter 1 mm.*>= 50 kPa"):
        fit_drops(data, file="orifice_drop.csv", label="orifice meter")


def test_area_quadratics_and_line_for_any_area(tmp_path: Path) -> None:
    ds = load_dataset(build_dataset(tmp_path / "d"))
    fits = fit_drops(ds.orifice_drop, file="orifice_drop.csv", label="orifice meter")
    model = fit_area_model(fits, file="orifice_drop.csv")
    # Builder: slope = 0.95 - 0.04 A[mm2], intercept = -2 + 0.1 A[mm2] kPa.
    area_mm2 = 6.0
    line = model.line(area_mm2 * 1e-6)
    assert line.slope_high == pytest.approx(0.95 - 0.04 * area_mm2, rel=1e-6)
    assert line.intercept_pa == pytest.approx((-2 + 0.1 * area_mm2) * 1e3, rel=1e-5)


@given(area_mm2=st.floats(0.5, 14.0))
@settings(deadline=None)
def test_slope_to_area_round_trip(area_mm2: float) -> None:
    # A genuinely curved slope(area) quadratic, monotone over the measured range.
    areas = np.array([0.5, 2.0, 5.0, 9.0, 14.0]) * 1e-6
    from host.models.pressure_drop import AreaDropModel

    a_mm2 = areas * 1e6
    slope = 0.95 - 0.06 * a_mm2 + 0.0015 * a_mm2**2
    model = AreaDropModel(
        slope_high=polyfit(areas, slope, 2),
        intercept=polyfit(areas, np.zeros(5), 2),
        slope_low=polyfit(areas, slope, 2),
        area_min_m2=float(areas.min()),
        area_max_m2=float(areas.max()),
    )
    target = 0.95 - 0.06 * area_mm2 + 0.0015 * area_mm2**2
    assert model.area_for_slope(target) == pytest.approx(area_mm2 * 1e-6, rel=1e-7)


def test_sofd_effective_areas_invert_builder_slopes(tmp_path: Path) -> None:
    ds = load_dataset(build_dataset(tmp_path / "d"))
    ofits = fit_drops(ds.orifice_drop, file="orifice_drop.csv", label="orifice meter")
    model = fit_area_model(ofits, file="orifice_drop.csv")
    sfits = fit_drops(ds.sofd_drop, file="sofd_drop.csv", label="SOFD angle")
    smap = sofd_map(sfits, model)
    for angle, area in zip(smap.angle_deg, smap.area_m2, strict=True):
        slope = 0.9 - 0.004 * angle  # builder's SOFD slope
        assert area * 1e6 == pytest.approx((0.95 - slope) / 0.04, rel=1e-5)
    # Linear interpolation between measured angles, held outside them.
    mid = 0.5 * (smap.area_m2[0] + smap.area_m2[1])
    assert float(smap.area_at(16.0)) == pytest.approx(mid)
    assert float(smap.area_at(-10.0)) == pytest.approx(smap.area_m2[0])


def test_sofd_drop_line_interpolates_between_angles(tmp_path: Path) -> None:
    ds = load_dataset(build_dataset(tmp_path / "d"))
    ofits = fit_drops(ds.orifice_drop, file="orifice_drop.csv", label="orifice meter")
    sfits = fit_drops(ds.sofd_drop, file="sofd_drop.csv", label="SOFD angle")
    smap = sofd_map(sfits, fit_area_model(ofits, file="orifice_drop.csv"))
    line = smap.line_at(48.0)  # halfway between 32 and 64 deg
    assert line.slope_high == pytest.approx(0.9 - 0.004 * 48.0, rel=1e-6)
    assert line.intercept_pa == pytest.approx(0.0, abs=1e-3)
