"""Eq. 1 (compressible orifice flow) against hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from host.constants import CRITICAL_PRESSURE_RATIO, GAMMA_AIR, R_AIR_J_PER_KG_K, T_AMBIENT_K
from host.models.flow import mass_flow_kg_s, upstream_density_kg_m3


def _alt_form(co: float, a: float, pu: float, r: float) -> float:
    """The textbook form sqrt(2k/((k-1)RT) Pu^2 (r^(2/k) - r^((k+1)/k))), written independently."""
    k, rt = GAMMA_AIR, R_AIR_J_PER_KG_K * T_AMBIENT_K
    return co * a * math.sqrt(2 * k / (k - 1) / rt * pu**2 * (r ** (2 / k) - r ** ((k + 1) / k)))


def test_unchoked_hand_value() -> None:
    # Co 0.6, A 10 mm^2, 300 kPa abs -> 200 kPa abs (ratio 0.667 > 0.528).
    m = mass_flow_kg_s(0.6, 1e-5, 300_000.0, 200_000.0)
    assert float(m) == pytest.approx(0.0040644189, rel=1e-8)
    assert float(m) == pytest.approx(_alt_form(0.6, 1e-5, 300_000.0, 2 / 3), rel=1e-12)


def test_choked_hand_value() -> None:
    # 400 kPa abs into the atmosphere: ratio 0.253 < 0.528, choked.
    m = float(mass_flow_kg_s(0.6, 1e-5, 400_000.0, 101_325.0))
    assert m == pytest.approx(0.0056650229, rel=1e-8)
    # The classical choked-flow formula (exact critical ratio 0.5283) agrees closely.
    k, rt = GAMMA_AIR, R_AIR_J_PER_KG_K * T_AMBIENT_K
    classical = (
        0.6 * 1e-5 * 400_000.0 * math.sqrt(k / rt) * (2 / (k + 1)) ** ((k + 1) / (2 * (k - 1)))
    )
    assert m == pytest.approx(classical, rel=1e-5)


def test_choked_flow_independent_of_downstream() -> None:
    pd = np.array([10_000.0, 50_000.0, 101_325.0, 0.5 * 400_000.0])
    m = mass_flow_kg_s(0.5, 2e-6, 400_000.0, pd)
    assert np.allclose(m, m[0], rtol=0, atol=0)


def test_continuous_at_critical_ratio() -> None:
    pu = 350_000.0
    eps = 1e-9
    below = float(mass_flow_kg_s(1.0, 1e-5, pu, pu * (CRITICAL_PRESSURE_RATIO - eps)))
    above = float(mass_flow_kg_s(1.0, 1e-5, pu, pu * (CRITICAL_PRESSURE_RATIO + eps)))
    assert above == pytest.approx(below, rel=1e-6)


def test_no_flow_without_pressure_difference() -> None:
    assert float(mass_flow_kg_s(1.0, 1e-5, 200_000.0, 200_000.0)) == 0.0
    assert float(mass_flow_kg_s(1.0, 1e-5, 200_000.0, 250_000.0)) == 0.0


@given(
    co=st.floats(0.01, 1.0),
    pu=st.floats(110_000.0, 600_000.0),
    ratio=st.floats(0.0, 1.0),
)
@settings(deadline=None)
def test_linear_in_co_and_bounded_by_choked(co: float, pu: float, ratio: float) -> None:
    m = float(mass_flow_kg_s(co, 1e-5, pu, ratio * pu))
    assert m == pytest.approx(co * float(mass_flow_kg_s(1.0, 1e-5, pu, ratio * pu)), rel=1e-12)
    choked = float(mass_flow_kg_s(co, 1e-5, pu, 0.0))
    # within 1e-6, not 1e-12: eq. 1 peaks at the exact critical ratio 0.52828, a hair
    # above the paper's 0.528 where it is clipped, so between the two the subsonic
    # flow exceeds the choked value by ~1e-7 relative (found by Hypothesis)
    assert 0.0 <= m <= choked * (1 + 1e-6)


def test_upstream_density_ideal_gas() -> None:
    assert float(upstream_density_kg_m3(101_325.0)) == pytest.approx(1.2041, rel=1e-3)
