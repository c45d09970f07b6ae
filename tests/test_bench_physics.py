"""Physics sanity of the virtual bench: flow law, conservation, inherent dynamics."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from host.bench import dynamics, flow, plant, procedure, tube
from host.bench.effects import validate
from host.bench.preset import RigPreset
from host.constants import P_ATM_PA, R_AIR_J_PER_KG_K, T_AMBIENT_K

RIG = RigPreset()


def test_flow_chokes_below_the_critical_ratio():
    p_up = 400e3
    down = np.array([50e3, 100e3, 0.5 * p_up])
    mdot = flow.mass_flow_kg_s(1e-6, p_up, T_AMBIENT_K, down)[0]
    assert np.allclose(mdot, mdot[0], rtol=1e-12)
    unchoked = flow.mass_flow_kg_s(1e-6, p_up, T_AMBIENT_K, 0.8 * p_up)[0]
    assert unchoked < mdot[0]


def test_flow_is_continuous_antisymmetric_and_zero_at_equal_pressure():
    p = np.linspace(0.9, 1.1, 2001) * P_ATM_PA
    mdot = flow.mass_flow_kg_s(1e-6, p, T_AMBIENT_K, P_ATM_PA)[0]
    assert np.all(np.diff(mdot) > 0)
    assert np.max(np.abs(np.diff(mdot))) < 1e-6  # no jump at the linear branch
    assert flow.mass_flow_kg_s(1e-6, P_ATM_PA, T_AMBIENT_K, P_ATM_PA)[0] == 0.0
    fwd = flow.mass_flow_kg_s(1e-6, 2e5, T_AMBIENT_K, 1e5)[0]
    back = flow.mass_flow_kg_s(1e-6, 1e5, T_AMBIENT_K, 2e5)[0]
    assert back == pytest.approx(-fwd)


def test_sofd_area_matches_the_paper_anchors():
    def paper_area_mm2(angle: float) -> float:
        """The paper's effective area: the orifice meter (pi r^2) with the same flow."""
        eff = float(flow.sofd_effective_area_m2(RIG.sofd, angle))
        return flow.equivalent_orifice_area_m2(RIG.orifice, eff) * 1e6

    assert paper_area_mm2(64.0) == pytest.approx(8.5, abs=1.0)  # paper: 8.5135 mm2
    assert paper_area_mm2(160.0) == pytest.approx(16.0, abs=1.5)  # paper: at most ~16 mm2
    assert paper_area_mm2(0.0) > 1.0  # the gate leaks: 0 % open still vents
    angles = np.linspace(0, 160, 161)
    assert np.all(np.diff(flow.sofd_effective_area_m2(RIG.sofd, angles)) >= 0)


def test_steady_drop_falls_with_area_and_rises_with_supply():
    supply = np.array([100e3, 200e3, 300e3])
    small = flow.steady_drop_pa(RIG.supply, 1e-6, supply)
    large = flow.steady_drop_pa(RIG.supply, 10e-6, supply)
    assert np.all(np.diff(small) > 0) and np.all(np.diff(large) > 0)
    assert np.all(large < small) and np.all(small < supply)


def test_tube_stiffens_in_extension_and_buckles_softly_past_rest_length():
    x = np.array([0.03, 0.05, 0.07, 0.09])
    k = np.diff(tube.elastic_force_n(RIG.tube, x)) / np.diff(x)
    assert k[2] > k[1] > k[0]  # Gent: strain stiffening towards the locking stretch
    k_folded = -tube.elastic_force_n(RIG.tube, np.array([-0.01]))[0] / 0.01
    assert 0 < k_folded < 0.2 * k[0]


def test_static_extension_at_250_kpa_is_several_tens_of_mm():
    x = tube.static_extension_m(RIG.tube, np.array([250e3 * RIG.tube.bore_area_m2]))[0]
    assert 0.025 < x < 0.07


def _shut_run_params(rig: RigPreset, viscous_n_s_per_m: float) -> dynamics.RunParams:
    """One 30 g run with no load, payload, dry friction or tilt (exhaust shut)."""
    one = np.ones(1)
    return dynamics.RunParams(
        mass_attached_kg=0.03 * one, mass_free_kg=0.03 * one, load_attached_n=0 * one,
        load_free_n=0 * one, payload_kg=0 * one, viscous_n_s_per_m=viscous_n_s_per_m * one,
        coulomb_n=0 * one, stiffness_scale=one, supply_abs_pa=(250e3 + P_ATM_PA) * one,
        fold_limit_m=rig.tube.fold_limit_m * one, tilt_friction=0 * one,
    )  # fmt: skip


def _closed_chamber(rig: RigPreset, x0: float, p0_gauge: float, t_end: float):
    """One frictionless, leak-free run with the exhaust shut: a pure gas-tube spring."""
    one = np.ones(1)
    params = _shut_run_params(rig, 0.0)
    state = dynamics.initial_state(rig, np.array([p0_gauge]), np.array([x0]))
    return dynamics.simulate(rig, params, state, lambda t, p: (None, 0 * one), t_end, 1 / 9600)


def test_closed_chamber_conserves_energy():
    """KE + tube strain energy + gas energy pV/(n-1) + atmosphere's p_atm V is constant
    (with an adiabatic wall: no leak, no heat exchange)."""
    chamber = dataclasses.replace(
        RIG.chamber, seal_leak_area_m2=0, thermal_time_constant_s=float("inf")
    )
    rig = dataclasses.replace(RIG, chamber=chamber)
    res = _closed_chamber(rig, 0.02, 250e3, 0.2)
    x = res.x_m[:, 0]
    p = res.p_abs_pa[:, 0]
    v = np.gradient(x, res.t_s)
    vol = rig.tube.bore_area_m2 * (rig.tube.rest_length_m + x) + rig.chamber.dead_volume_m3
    grid = np.linspace(x.min() - 1e-3, x.max() + 1e-3, 4001)
    force = tube.elastic_force_n(rig.tube, grid)
    strain = np.concatenate([[0], np.cumsum(0.5 * (force[1:] + force[:-1]) * np.diff(grid))])
    n = rig.chamber.polytropic_index
    energy = 0.5 * 0.03 * v**2 + np.interp(x, grid, strain) + p * vol / (n - 1) + P_ATM_PA * vol
    assert np.ptp(energy[5:-5]) < 1e-3 * np.mean(np.abs(energy))
    assert np.ptp(x) > 0.005  # it really oscillated


def test_a_held_hot_charge_cools_to_the_wall_with_the_thermal_time_constant():
    """A closed chamber's gas at 350 K relaxes to ambient as exp(-t / tau).

    A 1 L dead volume makes the tube's breathing negligible (< 0.5 % of V), so the
    temperature's excess is the Newton-cooling decay alone."""
    tau = RIG.chamber.thermal_time_constant_s
    chamber = dataclasses.replace(RIG.chamber, seal_leak_area_m2=0, dead_volume_m3=1e-3)
    rig = dataclasses.replace(RIG, chamber=chamber)
    one = np.ones(1)
    x0 = tube.static_extension_m(rig.tube, np.array([250e3 * rig.tube.bore_area_m2]))
    x, v, m, p = dynamics.initial_state(rig, np.array([250e3]), x0)
    hot_k = 350.0
    state = (x, v, m * T_AMBIENT_K / hot_k, p)  # same pressure, less gas: hotter
    params = _shut_run_params(rig, 5.0)  # damped: the tube settles as the gas cools
    res = dynamics.simulate(rig, params, state, lambda t, p: (None, 0 * one), 2 * tau, 1 / 2400)
    vol = rig.tube.bore_area_m2 * (rig.tube.rest_length_m + res.x_m[:, 0]) + 1e-3
    temp = res.p_abs_pa[:, 0] * vol / (res.mass_kg[:, 0] * R_AIR_J_PER_KG_K)
    for frac in (0.5, 1.0, 2.0):
        i = int(np.searchsorted(res.t_s, frac * tau))
        expected = T_AMBIENT_K + (hot_k - T_AMBIENT_K) * np.exp(-res.t_s[i] / tau)
        assert temp[i] == pytest.approx(expected, abs=0.5), frac


def test_a_long_prime_launches_as_a_settled_charge():
    """Filling heats the charge (about 330 K at 1 s); after 3 s of priming it has
    cooled to the wall, and the launch flies as the dataset's launches do, which
    start from gas at ambient temperature (nominal_height_mm)."""
    res = plant.simulate_launch([(0.0, "SUPPLY", 40.0), (3.0, "EXHAUST", 40.0)])
    nominal = plant.nominal_height_mm(40.0)
    assert res.height_mm == pytest.approx(nominal, abs=1.0)
    adiabatic = dataclasses.replace(
        RIG, chamber=dataclasses.replace(RIG.chamber, thermal_time_constant_s=float("inf"))
    )
    hot = plant.simulate_launch([(0.0, "SUPPLY", 40.0), (3.0, "EXHAUST", 40.0)], adiabatic)
    assert hot.height_mm > nominal + 2.5  # a charge still hot vents faster: the wall matters


def test_mass_is_conserved_through_an_exhaust():
    runs = procedure.SessionRuns()
    runs.add(**procedure.nominal_run(RIG, 64.0))
    dyn = procedure.run_dynamic(RIG, runs, validate({}))
    res = dyn.launch
    m = res.mass_kg[:, 0]
    assert m[-1] == pytest.approx(m[0] - res.vented_kg[0] + res.filled_kg[0], rel=1e-6)
    p0 = res.p_abs_pa[0, 0]
    vol0 = RIG.tube.bore_area_m2 * (RIG.tube.rest_length_m + res.x_m[0, 0])
    vol0 += RIG.chamber.dead_volume_m3
    assert m[0] == pytest.approx(p0 * vol0 / (R_AIR_J_PER_KG_K * T_AMBIENT_K))
    assert res.p_abs_pa[-1, 0] == pytest.approx(P_ATM_PA, abs=500)


@pytest.fixture(scope="module")
def nominal_contractions():
    """One scatter-free contraction per SOFD setting and the smallest/largest orifice."""
    runs = procedure.SessionRuns()
    for angle in (0.0, 32.0, 160.0):
        run = procedure.nominal_run(RIG, angle)
        run["kind"] = "sofd"
        runs.add(**run)
    dyn = procedure.run_dynamic(RIG, runs, validate({}))
    return dyn.contraction


def test_small_opening_rebounds_on_the_trapped_air_spring(nominal_contractions):
    res = nominal_contractions
    x = res.x_m[:, 0]
    d = np.diff(x)
    first_min = int(np.argmax((d[:-1] < 0) & (d[1:] >= 0))) + 1
    assert x[first_min] > 0  # the air spring stops it before rest length ...
    assert x[first_min:].max() - x[first_min] > 1e-3  # ... and the tube bounces back


def test_large_opening_overshoots_past_rest_length(nominal_contractions):
    res = nominal_contractions
    assert res.x_m[:, 2].min() < -0.010  # folds more than 10 mm past rest length
    assert res.x_m[:, 0].min() > res.x_m[:, 2].min()


def test_stroke_times_span_tens_to_hundreds_of_ms(nominal_contractions):
    res = nominal_contractions

    def t_half(col):
        x = res.x_m[:, col]
        return res.t_s[np.argmax(x < 0.5 * x[0])]

    assert t_half(2) < 0.05
    assert t_half(0) > 1.5 * t_half(2)


def test_launch_heights_rise_with_opening_and_saturate():
    h = plant.nominal_height_mm([0.0, 32.0, 64.0, 96.0, 128.0, 160.0])
    assert np.all(np.diff(h) > 0)
    assert 35 < h[0] < 70  # 0 % open still launches (leakage)
    assert h[5] - h[4] < 0.2 * (h[2] - h[1])  # saturates: mechanics, not flow, limit


def test_plant_launch_from_a_command_timeline():
    res = plant.simulate_launch([(0.0, "SUPPLY", 96.0), (1.2, "EXHAUST", 96.0)])
    assert res.separated and res.separation_time_s > 1.2
    assert res.pressure_kpa.max() == pytest.approx(250, abs=5)
    assert 90 < res.height_mm < 180
    late = plant.simulate_launch([(0.0, "SUPPLY", 0.0), (1.2, "EXHAUST", 160.0)])
    assert late.servo_deg[-1] == pytest.approx(160.0)
    assert late.height_mm < res.height_mm  # the gate was still opening during the stroke
