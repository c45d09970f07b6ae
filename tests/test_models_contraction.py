"""The quasi-static contraction curve, the measured band, the Co searches, eq. 3."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from host.constants import G_M_PER_S2
from host.dataset import Trial, load_dataset
from host.models.band import measured_band
from host.models.contraction import unit_curve
from host.models.discharge import fit_co_vs_radius, lsq_search, paper_search
from host.models.launch import launch_height_m
from host.models.polyfit import PolyFit
from host.models.pressure_drop import DropLine
from tests.dataset_builder import build_dataset

STATIC = PolyFit(coeffs=(0.0, 1.2e-7, 2.0e-13), stderr=None, r2=1.0, rmse=0.0, n=10, degree=2)
LINE = DropLine(slope_high=0.5, intercept_pa=2_000.0, slope_low=0.55)
BORE_M2 = np.pi * 4.795e-3**2


def _curve(area_m2: float = 10e-6):
    return unit_curve(STATIC, LINE, area_m2, BORE_M2, 250_000.0)


def test_curve_monotone_from_primed_to_rest() -> None:
    c = _curve()
    assert c.time_s[0] == 0.0
    assert np.all(np.diff(c.time_s) > 0)
    assert np.all(np.diff(c.displacement_m) < 0)
    assert c.displacement_m[0] == pytest.approx(float(STATIC(250_000.0)))
    assert c.displacement_m[-1] == pytest.approx(0.0)


def test_velocity_highest_at_start() -> None:
    c = _curve()
    _, v = c.velocity_m_s()
    speed = np.abs(v)
    assert int(np.argmax(speed)) == 0
    assert c.v_max_m_s() == pytest.approx(speed[0])


@given(co=st.floats(0.01, 1.0))
@settings(max_examples=30, deadline=None)
def test_time_scales_as_one_over_co(co: float) -> None:
    c = _curve()
    t = np.linspace(0, 0.2, 50)
    # x(t; Co) = x(Co t; 1): the whole curve is the Co = 1 curve, time-stretched by 1/Co.
    assert np.allclose(c.at(co, t), c.at(1.0, co * t))
    assert c.v_max_m_s(co) == pytest.approx(co * c.v_max_m_s(1.0), rel=1e-9)
    # The time to reach half the stroke scales as 1/Co (each on its own fine grid).
    half = 0.5 * c.displacement_m[0]
    fine = np.linspace(0, 2 * c.duration_s / co, 40001)
    fine_1 = fine * co
    t_half = fine[np.argmax(c.at(co, fine) <= half)]
    t_half_1 = fine_1[np.argmax(c.at(1.0, fine_1) <= half)]
    assert t_half == pytest.approx(t_half_1 / co, rel=1e-3)


def test_first_step_velocity_is_flow_over_bore() -> None:
    from host.constants import P_ATM_PA
    from host.models.flow import mass_flow_kg_s, upstream_density_kg_m3

    c = _curve(area_m2=8e-6)
    pu = 250_000.0 + P_ATM_PA
    q = mass_flow_kg_s(1.0, 8e-6, pu, pu - float(LINE.drop_pa(250_000.0)))
    q = float(q / upstream_density_kg_m3(pu))
    assert c.v_max_m_s() == pytest.approx(q / BORE_M2, rel=1e-9)


def test_before_zero_primed_after_end_final() -> None:
    c = _curve()
    x = c.at(0.5, np.array([-0.01, 0.0, 100.0]))
    assert x[0] == pytest.approx(c.displacement_m[0])
    assert x[1] == pytest.approx(c.displacement_m[0])
    assert x[2] == pytest.approx(c.displacement_m[-1])


def _trial(t: np.ndarray, x: np.ndarray, n: int) -> Trial:
    return Trial("orifice", 1e-3, n, t, x, None, 1)


def test_band_common_grid_mean_sd() -> None:
    t1 = np.linspace(-0.005, 0.05, 60)
    t2 = np.linspace(-0.004, 0.04, 37)  # shorter, different stamps
    trials = [_trial(t1, 0.01 + 0 * t1, 1), _trial(t2, 0.02 + 0 * t2, 2)]
    band = measured_band(trials, 1000.0)
    assert band.time_s[0] == 0.0
    assert band.time_s[-1] == pytest.approx(0.04)
    assert np.allclose(np.diff(band.time_s), 1e-3)
    assert np.allclose(band.mean_m, 0.015)
    assert np.allclose(band.sd_m, np.std([0.01, 0.02], ddof=1))


def _planted_band(co: float, offsets_m=(-4e-4, 0.0, 4e-4)):
    c = _curve()
    t = np.arange(-5, 120) / 960.0
    trials = [_trial(t, c.at(co, t) + off, i + 1) for i, off in enumerate(offsets_m)]
    return c, measured_band(trials, 960.0)


@pytest.mark.parametrize("co", [0.05, 0.137, 0.42, 0.9])
def test_paper_search_recovers_planted_co(co: float) -> None:
    c, band = _planted_band(co)
    res = paper_search(c, band)
    assert res.score == band.time_s.size  # every point inside the band
    assert res.co == pytest.approx(co, abs=1.5e-3)
    lo, hi = res.second_interval
    assert 0.0 <= lo < hi <= 1.0
    assert res.pass1_co.size == 1000


@pytest.mark.parametrize("co", [0.05, 0.137, 0.42, 0.9])
def test_lsq_search_recovers_planted_co(co: float) -> None:
    c, band = _planted_band(co)
    res = lsq_search(c, band)
    assert res.co == pytest.approx(co, rel=1e-5)
    assert res.rmse_m < 1e-7


def test_paper_search_degenerate_band_is_least_squares() -> None:
    # One trial: sd = 0, no model point is inside; ties go to the smallest squared error.
    c, band = _planted_band(0.3, offsets_m=(0.0,))
    assert np.all(band.sd_m == 0)
    assert paper_search(c, band).co == pytest.approx(0.3, abs=1.5e-3)


def test_co_vs_radius_quintic_and_fallback() -> None:
    r = np.linspace(0.4e-3, 2.1e-3, 8)
    co = 0.1 + 50 * r + 1e7 * r**3
    fit = fit_co_vs_radius(r, co)
    assert fit.degree == 5
    assert np.allclose(fit(r), co)
    few = fit_co_vs_radius(r[:4], co[:4])
    assert few.degree == 3


def test_launch_height_eq3() -> None:
    # v_max 2 m/s, stroke 40 mm, linkage 1: 4 / (2 g) - 0.04.
    assert float(launch_height_m(2.0, 0.04, 1.0)) == pytest.approx(4 / (2 * G_M_PER_S2) - 0.04)
    # Linkage ratio 1.5 scales both the speed and the plate travel.
    h = float(launch_height_m(2.0, 0.04, 1.5))
    assert h == pytest.approx(9 / (2 * G_M_PER_S2) - 0.06)


def test_planted_co_recovered_from_a_whole_dataset(tmp_path: Path) -> None:
    """Contractions generated by the model itself (per-radius Co) come back out."""
    from host.models.paper.model import build

    path = build_dataset(tmp_path / "d")
    ds = load_dataset(path)
    model = build(ds, "paper", lambda _m: None)
    planted = {r: 0.2 + 150.0 * r for r in model.radii_m}
    rows = ["valve,setting,trial,time_s,displacement_mm"]
    t = np.arange(-5, 200) / 960.0
    for r, co in planted.items():
        x = model.orifice_curve(float(r)).at(co, t)
        for trial, off in ((1, -0.3), (2, 0.0), (3, 0.3)):
            rows += [
                f"orifice,{r * 1e3:g},{trial},{ti:.7f},{xi * 1e3 + off:.6f}"
                for ti, xi in zip(t, x, strict=True)
            ]
    (path / "contraction.csv").write_text("\n".join(rows) + "\n")
    ds2 = load_dataset(path)
    model2 = build(ds2, "paper", lambda _m: None)
    for r, co in planted.items():
        assert model2.co_paper[r].co == pytest.approx(co, abs=2e-3)
        assert model2.co_lsq[r].co == pytest.approx(co, rel=1e-3)


@given(
    c1=st.floats(0.02e-6, 0.3e-6),
    c2=st.floats(0.0, 5e-13),
    slope=st.floats(0.2, 0.99),
    intercept_kpa=st.floats(-5.0, 5.0),
    area_mm2=st.floats(0.3, 20.0),
)
@settings(max_examples=60, deadline=None)
def test_curve_properties_for_any_monotone_static_curve(
    c1: float, c2: float, slope: float, intercept_kpa: float, area_mm2: float
) -> None:
    static = PolyFit(coeffs=(0.0, c1, c2), stderr=None, r2=1.0, rmse=0.0, n=3, degree=2)
    # A drop line continuous at 50 kPa: the paper's two pieces need not meet, and a
    # jump there makes the speed jump too (see docs/PAPER_MODEL.md).
    low = slope + intercept_kpa * 1e3 / 50_000.0
    line = DropLine(slope_high=slope, intercept_pa=intercept_kpa * 1e3, slope_low=low)
    c = unit_curve(static, line, area_mm2 * 1e-6, BORE_M2, 250_000.0)
    finite = np.isfinite(c.time_s)
    assert np.all(np.diff(c.time_s[finite]) > 0)
    assert np.all(np.diff(c.displacement_m) < 0)
    # Non-increasing speed: constant while choked (the volumetric flow of a choked
    # orifice does not depend on the upstream pressure), falling once unchoked.
    _, v = c.velocity_m_s()
    # Tolerance 1e-6: eq. 1 peaks at the exact critical ratio 0.5283, a hair above
    # the paper's 0.528, so just after unchoking the flow rises by ~1e-7 relative.
    speed = np.abs(v)
    assert np.all(np.diff(speed) <= 1e-6 * speed[0])
    assert speed[0] == pytest.approx(speed.max(), rel=1e-6)


def test_setting_band_of_a_dataset(tmp_path: Path) -> None:
    from host.models.band import setting_band

    ds = load_dataset(build_dataset(tmp_path / "d"))
    band = setting_band(ds, "sofd", 64.0)
    assert band.n_trials == 3
    assert band.time_s[0] == 0.0 and np.allclose(np.diff(band.time_s), 1 / 960.0)
    with pytest.raises(ValueError):
        setting_band(ds, "sofd", 65.0)
