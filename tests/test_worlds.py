"""Foreign worlds (host/worlds): reproducible, loadable, physical, and their effects
move the data each in its own way while truth.json reports the comparable unit."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from host.bench.effects import EFFECTS as CATALOGUE
from host.dataset import load_dataset
from host.worlds import effects as fx
from host.worlds import gate as gates
from host.worlds import kernel, lab, session
from host.worlds.world import P_ATM_PA, draw

ROOT = Path(__file__).resolve().parents[1]
SEED = 11


@pytest.fixture(scope="module")
def base() -> lab.WorldSession:
    return lab.simulate_world(SEED)


def _by_run(ws: lab.WorldSession, kind: str) -> np.ndarray:
    return np.flatnonzero(ws.runs.kind == kind)


# ------------------------------------------------------------ the dataset


def test_same_seed_same_bytes_and_another_seed_another_world(tmp_path):
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    lab.generate(a, seed=5, trials=2)
    lab.generate(b, seed=5, trials=2)
    lab.generate(c, seed=6, trials=2)
    names = sorted(p.name for p in a.iterdir())
    assert "truth.json" in names and "README.md" in names
    for name in names:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert (a / "launch.csv").read_bytes() != (c / "launch.csv").read_bytes()
    assert (a / "rig.toml").read_bytes() != (c / "rig.toml").read_bytes()


def _check_loadable(directory: Path) -> None:
    ds = load_dataset(directory, require_launch=True)
    truth = json.loads((directory / "truth.json").read_text())
    heights = ds.launch.height_m * 1e3
    assert heights.min() > 3.0 and heights.max() < 230.0
    nominal = [truth["nominal_heights_mm"][k] for k in ("0", "32", "64", "96", "128", "160")]
    assert lab.looks_real(np.asarray(nominal) * 1e-3) is None
    # drop tests rise with the supply, for every device
    for drop in (ds.orifice_drop, ds.sofd_drop):
        for s in np.unique(drop.setting):
            k = drop.setting == s
            order = np.argsort(drop.supply_pa[k])
            means = np.convolve(drop.drop_pa[k][order], np.ones(6) / 6, mode="valid")
            assert means[-1] > means[0] + 20e3
    # strokes settle: the last tenth of each trial moves little
    for trial in ds.contraction.trials:
        tail = trial.displacement_m[-max(5, trial.displacement_m.size // 10) :]
        assert np.ptp(tail) < 3e-3


@pytest.mark.parametrize("seed", range(5))
def test_the_loader_accepts_worlds(tmp_path, seed):
    lab.generate(tmp_path / "w", seed=seed, trials=2)
    _check_loadable(tmp_path / "w")


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(5, 35))
def test_the_loader_accepts_worlds_over_many_seeds(tmp_path, seed):
    lab.generate(tmp_path / "w", seed=seed)
    _check_loadable(tmp_path / "w")


def test_structure_varies_between_worlds():
    worlds = [draw(s) for s in range(40)]
    st = [w.structure() for w in worlds]
    for key in ("gas_nodes", "linkage", "plate_mass_in_rig_toml", "static_sweep",
                "servo_approach", "static_pressure_column"):  # fmt: skip
        assert len({str(s[key]) for s in st}) > 1, key
    assert len({w.linkage.ratio for w in worlds}) > 5
    assert {len(w.habits.drop_supplies_kpa) for w in worlds} == {13, 15}


def test_rig_toml_states_the_ratio_and_sometimes_no_plate_mass():
    tomls = [lab.rig_toml(draw(s)) for s in range(30)]
    assert any("plate_mass_g" not in t["catapult"] for t in tomls)
    assert any("plate_mass_g" in t["catapult"] for t in tomls)
    assert any(t["catapult"]["plate_travel_per_stroke"] != 1.0 for t in tomls)
    assert all(t["tracking"]["frame_rate_hz"] == 960.0 for t in tomls)


def test_camera_clock_runs_off_its_nominal_rate(base):
    """The tracker stamps frames at the nominal rate; the true rate differs."""
    w = base.world
    assert 0 < abs(w.camera.rate_error) < 0.005
    c = base.tables["contraction"]
    k = c["sequence"] == 1
    stamps = c["time_s"][k]
    frames = np.diff(stamps) * 960.0
    assert np.allclose(frames, np.round(frames), atol=1e-6)  # whole nominal frames


# ------------------------------------------------------------ physics


def _one_run(ws: lab.WorldSession, j: int, **changes: float) -> np.ndarray:
    mat = session.kernel_runs(
        ws.world,
        ws.drawn.kw,
        ws.runs.select(np.arange(len(ws.runs)) == j),
        ws.drawn.w_max,
        ws.plan.extras.select(np.arange(len(ws.runs)) == j),
    )
    cols = kernel.layout().run
    for name, value in changes.items():
        mat[:, cols.index(name)] = value
    return mat  # fmt: skip


def test_gas_mass_is_conserved(base):
    o = base.sim.out
    err = np.abs(o["mass_start"] - o["mass_end"] - o["vented"])
    assert np.all(err < 1e-9 * o["mass_start"])
    assert np.all(o["vented"] > 0.5 * o["mass_start"] * 0.5)


def test_closed_still_chamber_relaxes_to_the_wall_temperature(base):
    """Clamped cap, valve never opening, no seal leak, gas 30 K warm: at fixed mass and
    volume p is proportional to T, so the pressure falls by T_wall / T0 and no more."""
    w = base.world
    t_wall = w.pneumatics.t_wall_k
    mat = _one_run(base, 0, clamped=1.0, t0=t_wall + 30.0, valve_late=50.0, t_end=20.0)
    kw = session.kernel_world_array(w, {"seal_area": 0.0, "h_max": 0.05})
    sim = kernel.simulate(kw, mat)
    tr = sim.trace(0)
    p_abs = tr["tube_gauge_pa"] + P_ATM_PA
    expected = p_abs[0] * t_wall / (t_wall + 30.0)
    assert p_abs[-1] == pytest.approx(expected, rel=2e-4)
    assert np.all(np.diff(p_abs) <= 1e-6 * p_abs[0])  # cools monotonically, never below
    half = np.interp(0.5 * (p_abs[0] + expected), p_abs[::-1], tr["t_s"][::-1])
    assert 0.05 < half < 5.0  # still-gas convection: a time constant of a fraction of a second
    assert sim.out["mass_start"][0] == pytest.approx(sim.out["mass_end"][0], rel=1e-12)


def test_static_sweep_deflating_lies_above_inflating():
    """Internal friction, creep and guide friction: on the way down the tube stays
    longer than on the way up at the same pressure (a hysteresis loop)."""
    for seed in range(40):
        w = draw(seed)
        if w.habits.static_deflate:
            break
    kw = session.kernel_world_array(w)
    table, w_max = session.static_test(w, kw)
    k = table["trial"] == 2
    p = table["true_pressure_kpa"][k]
    x = table["true_displacement_mm"][k]
    top = int(np.argmax(p))
    up_p, up_x = p[: top + 1], x[: top + 1]
    down_p, down_x = p[top:][::-1], x[top:][::-1]
    mid = np.linspace(50, 250, 9)
    gap = np.interp(mid, down_p, down_x) - np.interp(mid, up_p, up_x)
    assert np.all(gap > 0.2), gap
    assert w_max > 0


def test_static_first_trial_above_the_preconditioning_differs():
    """Mullins: above the highest pressure seen before the session, trial 1 loads the
    stiffer primary curve; trials 2 and 3 reload the softened one."""
    w = draw(3)
    w = dataclasses.replace(w, latex=dataclasses.replace(w.latex, precondition_pa=150e3))
    table, _ = session.static_test(w, session.kernel_world_array(w))
    up = table["true_pressure_kpa"] > 0
    at = lambda trial, p: table["true_displacement_mm"][  # noqa: E731
        (table["trial"] == trial) & up & np.isclose(table["true_pressure_kpa"], p, atol=4)
    ][0]
    assert at(2, 225) > at(1, 225) + 0.2


def test_backlash_makes_the_opening_depend_on_the_approach():
    w = draw(2)
    g = dataclasses.replace(w.gate, dead_band_deg=2.0, backlash_deg=2.0, overshoot=0.0)
    rng = np.random.default_rng(0)
    from_below = gates.Servo(g, rng)
    from_below.command(0.0)
    from_below.command(64.0)
    from_above = gates.Servo(g, rng)
    from_above.command(160.0)
    from_above.command(64.0)
    assert from_below.rack_deg == pytest.approx(62.0)
    assert from_above.rack_deg == pytest.approx(66.0)
    a_below = gates.opening(g, from_below.rack_deg, g.gap_m).open_area_m2
    a_above = gates.opening(g, from_above.rack_deg, g.gap_m).open_area_m2
    assert a_above > a_below * 1.02
    # re-commanding what it holds moves nothing
    assert not from_above.command(64.0) and from_above.rack_deg == pytest.approx(66.0)


@pytest.mark.parametrize("seed", range(4))
def test_gate_passes_more_the_more_it_opens(seed):
    """The open area grows and the seat leak's width shrinks with the angle, and the
    gate as a whole (drop test at 200 kPa) never passes less when opened further."""
    w = draw(seed)
    angles = np.linspace(-5, 160, 200)
    op = gates.opening(w.gate, angles, w.gate.gap_m)
    assert np.all(np.diff(op.open_area_m2) >= -1e-15)
    assert np.all(np.diff(op.leak_width_m) <= 1e-15)
    kw = session.kernel_world_array(w)
    dev = kernel.run_matrix(session.gate_rows(w, angles, np.full(angles.size, w.gate.gap_m),
                                              lift=False), angles.size)  # fmt: skip
    drop = kernel.steady_drop(kw, dev, np.full(angles.size, 200e3 + P_ATM_PA),
                              w.supply.fixture_area_m2)  # fmt: skip
    assert np.all(np.diff(drop) <= 1e-6 * drop[0])


def test_series_port_is_compressible_not_one_over_area_squared(base):
    """Two equal nozzles in series: the compressible intermediate pressure gives more
    flow than the incompressible 1/A^2 rule (0.707 A) when the first one chokes."""
    kw = base.drawn.kw.copy()
    names = kernel.layout().world
    area = 10e-6
    kw[names.index("port_area")] = area
    kw[names.index("cd_slope")] = 0.0
    dev = kernel.run_matrix({"device_area": area}, 1)[0]
    m, pc = kernel.exhaust_flow(kw, dev, 400e3, 293.0, P_ATM_PA)
    single, _ = kernel.exhaust_flow(kw, kernel.run_matrix({"device_area": 1.0}, 1)[0], 400e3,
                                    293.0, P_ATM_PA)  # fmt: skip
    assert P_ATM_PA < pc < 400e3
    assert 0.75 * single < m < 0.95 * single


# ------------------------------------------------------------ effects


def test_effect_names_are_the_catalogues():
    assert list(fx.EFFECTS) == list(CATALOGUE)
    for e in fx.EFFECTS.values():
        lo, hi = e.realistic
        assert e.limit[0] <= lo < hi <= e.limit[1]


def test_unknown_or_out_of_range_effects_are_input_errors():
    from host.errors import InputError

    with pytest.raises(InputError, match="valid effects"):
        fx.parse(["wobble=1"])
    with pytest.raises(InputError, match="outside"):
        fx.parse(["rack_drift=99"])
    with pytest.raises(InputError, match="NAME=MAGNITUDE"):
        fx.parse(["rack_drift"])


def _effect(name: str, magnitude: float, trials: int | None = None) -> lab.WorldSession:
    return lab.simulate_world(SEED, {name: magnitude}, trials=trials)


def _truth_effect(ws: lab.WorldSession, name: str) -> dict:
    return lab.truth(ws)["effects"][name]


def test_effects_leave_the_scatter_draws_alone(base):
    ws = _effect("payload_prestretch", 2.0)
    for key in ("rack_deg", "gap_m", "regulator_pa", "hold_n", "tilt", "fold_x_m"):
        assert np.array_equal(ws.runs.cols[key], base.runs.cols[key], equal_nan=True), key


def test_rack_drift_saturates_within_each_block(base):
    ws = _effect("rack_drift", 4.0)
    tr = _truth_effect(ws, "rack_drift")
    assert tr["magnitude"] == pytest.approx(4.0)
    assert tr["catalogue"]["equivalent"] == pytest.approx(4.0 / 7)
    launch = _by_run(ws, "launch")
    drift = (ws.runs.cols["rack_true_deg"] - base.runs.cols["rack_true_deg"])[launch]
    pos = ws.runs.cols["block_pos"][launch]
    per_pos = np.array([drift[pos == k].mean() for k in range(8)])
    assert per_pos[0] == 0 and per_pos[-1] == pytest.approx(4.0)
    steps = np.diff(per_pos)
    assert np.all(steps > 0) and steps[-1] < 0.5 * steps[0]  # levels off
    # heights at 20 % open follow it
    sel = launch[ws.runs.cols["setting"][launch] == 32.0]
    dh = ws.sim.out["height"][sel] - base.sim.out["height"][sel]
    assert dh[-1] > dh[0] + 1e-3


def test_supply_droop_follows_the_tank(base):
    ws = _effect("supply_droop", 6.0)
    tr = _truth_effect(ws, "supply_droop")
    assert tr["magnitude"] == pytest.approx(6.0, rel=1e-3)
    droop = base.runs.cols["supply_pa"] - ws.runs.cols["supply_pa"]
    assert droop.mean() == pytest.approx(6e3, rel=1e-3)
    pos = ws.runs.cols["block_pos"]
    assert droop[pos == 0].mean() < droop[pos >= 3].mean()  # recovers during the pauses
    assert tr["form_parameters"]["tank_volume_m3"] > 0
    # the launch gauge sees it
    la0, la1 = base.tables["launch"], ws.tables["launch"]
    assert la1["supply_kpa"].mean() < la0["supply_kpa"].mean() - 3.0


def test_valve_delay_shifts_the_stroke_by_its_comparable_delay(base):
    ws = _effect("valve_delay", 12.0, trials=2)
    tr = _truth_effect(ws, "valve_delay")
    assert tr["magnitude"] == pytest.approx(12.0, rel=0.08)
    assert tr["form_parameters"]["coil_tau_s"] > 0 and tr["form_parameters"]["ramp_s"] > 0
    c = ws.tables["contraction"]
    k = (c["valve"] == "sofd") & (c["setting"] == 160.0) & (c["trial"] == 1)
    x = c["displacement_mm"][k]
    t = c["time_s"][k]
    assert np.all(x[t < 0.004] > x[0] - 1.5)  # nothing moves while the coil charges


def test_softening_damage_saturates(base):
    ws = _effect("softening", 10.0)
    tr = _truth_effect(ws, "softening")
    assert tr["magnitude"] == pytest.approx(10.0)
    order = np.argsort(ws.runs.cols["sequence"])
    d = ws.runs.cols["damage"][order]
    assert d[0] == 0 and d[-1] == pytest.approx(0.10)
    assert np.all(np.diff(d) >= 0)
    first, second = d[len(d) // 2] - d[0], d[-1] - d[len(d) // 2]
    assert second < first  # Mullins-like: it slows down
    dx = ws.runs.cols["x0_m"] - base.runs.cols["x0_m"]
    assert dx[order[-1]] > dx[order[5]] > -1e-9  # a softer tube primes longer


def test_payload_prestretch_varies_per_placement_and_spares_contractions(base):
    ws = _effect("payload_prestretch", 3.0)
    tr = _truth_effect(ws, "payload_prestretch")
    assert tr["magnitude"] == pytest.approx(3.0)
    launch = _by_run(ws, "launch")
    extra = (ws.runs.cols["x0_m"] - base.runs.cols["x0_m"])[launch] * 1e3
    assert extra.mean() == pytest.approx(3.0, rel=1e-6)
    assert extra.std() > 0.2
    con = _by_run(ws, "orifice")
    assert np.array_equal(ws.runs.cols["x0_m"][con], base.runs.cols["x0_m"][con])


def test_exhaust_restriction_slows_large_openings_only_in_use(base):
    ws = _effect("exhaust_restriction", 0.06)
    tr = _truth_effect(ws, "exhaust_restriction")
    assert tr["magnitude"] == pytest.approx(0.06)
    assert tr["catalogue"]["equivalent"] == pytest.approx(0.94)
    assert tr["form_parameters"]["muffler_volume_m3"] > 0
    for key in ("orifice_drop", "sofd_drop", "static"):
        for col, v in base.tables[key].items():
            assert np.array_equal(ws.tables[key][col], v), (key, col)
    la0, la1 = base.tables["launch"], ws.tables["launch"]
    loss = [la0["height_mm"][la0["angle_deg"] == a].mean() - la1["height_mm"][la1["angle_deg"] == a]
            .mean() for a in (0.0, 160.0)]  # fmt: skip
    assert loss[1] > 5.0 and loss[1] > 3 * abs(loss[0])


def test_blast_leak_raises_small_openings_only_in_use(base):
    ws = _effect("blast_leak", 0.8, trials=3)
    tr = _truth_effect(ws, "blast_leak")
    assert tr["magnitude"] == pytest.approx(0.8, rel=0.05)
    assert tr["form_parameters"]["preload_n"] > 0
    small = lab.simulate_world(SEED, trials=3)
    for col, v in small.tables["sofd_drop"].items():
        assert np.array_equal(ws.tables["sofd_drop"][col], v), col
    la0, la1 = small.tables["launch"], ws.tables["launch"]
    gain = [la1["height_mm"][la1["angle_deg"] == a].mean() - la0["height_mm"][la0["angle_deg"] == a]
            .mean() for a in (0.0, 160.0)]  # fmt: skip
    assert gain[0] > 3.0 and abs(gain[1]) < 0.2 * gain[0]


def test_truth_maps_the_catalogues_magnitude_onto_the_comparable_unit():
    m = fx.catalogue_map("rack_drift", launch_trials=8, droop_share=0.7)
    assert fx.to_comparable(m, 0.5) == pytest.approx(3.5)
    m = fx.catalogue_map("exhaust_restriction", launch_trials=8, droop_share=0.7)
    assert fx.to_comparable(m, 0.9) == pytest.approx(0.1)
    m = fx.catalogue_map("supply_droop", launch_trials=8, droop_share=0.7)
    assert fx.to_comparable(m, 10.0) == pytest.approx(7.0)


# ------------------------------------------------------------ the command


def _host(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "host", *args], cwd=ROOT, capture_output=True,
                          text=True)  # fmt: skip


def test_command_writes_a_world_and_refuses_bad_input(tmp_path):
    out = tmp_path / "w"
    r = _host("bench", str(out), "--world", "random", "--seed", "3", "--trials", "2", "--quiet",
              "--effect", "rack_drift=3")  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "launch height" in r.stdout
    truth = json.loads((out / "truth.json").read_text())
    assert truth["kind"] == "foreign-world" and "rack_drift" in truth["effects"]
    readme = (out / "README.md").read_text()
    assert "--world random --seed 3 --effect rack_drift=3 --trials 2" in readme
    one = _host("bench", str(tmp_path / "x"), "--world", "random", "--trials", "1", "--effect",
                "rack_drift=3")  # fmt: skip
    assert one.returncode == 2 and "at least 2 launches" in one.stderr
    bad = _host("bench", str(tmp_path / "x"), "--world", "random", "--preset", "paper")
    assert bad.returncode == 2 and "alternatives" in bad.stderr
    bad = _host("bench", str(tmp_path / "x"), "--world", "random", "--effect", "rack_drift=-1")
    assert bad.returncode == 2 and "outside" in bad.stderr
    assert not (tmp_path / "x").exists()


PAPER_SEED7_TRIALS2_SHA256 = {
    "README.md": "eff8665c7803ea4b9015a8a912e8147be9c5f2232bc672e893f55eb4d95cefc6",
    "contraction.csv": "bd30c058998355da2f1760cb5f44df94663000f3c57501471e1e89acec988ca6",
    "launch.csv": "c4637cedc70b4aa61142d1e6d31a106e17da281f944dea998f2411a511fe18b5",
    "orifice_drop.csv": "2047451cd72746b6b37473ec349078e1aba6ebe56a21f33559de281ab1a6c124",
    "rig.toml": "9d148886016670ead74416a0cff148a0d67dd6879abf7eec98c5b6be1df6c437",
    "sofd_drop.csv": "c9ab6f27512231358f22b8d50194fd7818cae351e76093d2a4c0422956aadcd3",
    "static.csv": "f4af5d6366c8548734b3cd4b0ecc18596ba47326eb2c002ebaf27d8f95dbe749",
    "truth.json": "258ba3eb939be8b9771d82f33833abfd95eec7b0f6aec232263aa80dfb5f3dfb",
}
"""``host bench OUT --seed 7 --trials 2`` as main wrote it (commit 7b51275), before
--world existed: the preset path must not change by a byte."""


def test_preset_paper_output_is_unchanged(tmp_path):
    out = tmp_path / "p"
    r = _host("bench", str(out), "--seed", "7", "--trials", "2", "--quiet")
    assert r.returncode == 0, r.stderr
    got = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(out.iterdir())}
    assert got == PAPER_SEED7_TRIALS2_SHA256
    again = _host("bench", str(tmp_path / "q"), "--preset", "paper", "--seed", "7", "--trials",
                  "2", "--quiet")  # fmt: skip
    assert again.returncode == 0
    assert (tmp_path / "q" / "launch.csv").read_bytes() == (out / "launch.csv").read_bytes()


def test_kernel_layout_is_read_from_the_c_source():
    lay = kernel.layout()
    src = (ROOT / "host" / "worlds" / "physics.c").read_text()
    assert all(f"X({n.upper()})" in src for n in lay.world + lay.run + lay.out)
    with pytest.raises(KeyError, match="missing"):
        kernel.world_array({"p_atm": 1.0})
    assert math.isfinite(kernel.world_array(lab.session.kernel_world(draw(0)))[0])


def test_the_benchmark_sets_a_named_restriction_beside_the_worlds_exhaust_path() -> None:
    """benchmarks/foreign_worlds.py scores a null world's named ``exhaust_restriction``
    against the world's own exhaust path (fitting, hose, valve port in series, which its
    drop test does not include): both in mm2, the 3-node join counted only on 3 nodes;
    and the held-out launch error off the end stop is the mean over the other angles."""
    _benchmarks_importable()
    import foreign_worlds

    pn = {"nodes": 2, "join1_area_m2": 20e-6, "join2_area_m2": 10e-6, "port_area_m2": 15e-6}
    truth = {"effects": {}, "world": {"pneumatics": pn}}
    assert foreign_worlds.exhaust_path_m2(truth) == pytest.approx(12e-6)  # 1/20^2 + 1/15^2
    three = {"effects": {}, "world": {"pneumatics": {**pn, "nodes": 3}}}
    assert foreign_worlds.exhaust_path_m2(three) == pytest.approx(
        (1 / 144 + 1 / 100) ** -0.5 * 1e-6
    )
    cause = {
        "name": "exhaust_restriction",
        "magnitude": 0.8,
        "ci95": [0.7, 0.9],
        "comparable": {"value": 0.2, "ci95": [0.15, 0.25]},
    }
    by_angle = [
        {"angle_deg": 0.0, "error_percent": 40.0},
        {"angle_deg": 80.0, "error_percent": -2.0},
        {"angle_deg": 160.0, "error_percent": 4.0},
    ]
    launch = {"mean_abs_percent": 46 / 3, "max_abs_percent": 40.0, "by_angle": by_angle}
    gain = {"dynamic": {"launch": launch}}
    diagnosis = {"accepted": ["exhaust_restriction"], "causes": [cause], "gain": gain}
    r = foreign_worlds.score(diagnosis, truth, bore_area_m2=60e-6, end_stop_deg=0.0)
    assert r["dynamic_open_mean_pct"] == pytest.approx(3.0)  # the end stop left out
    assert r["named"] == "exhaust_restriction" and not r["correct"]
    assert r["restriction_mm2"] == pytest.approx(12.0)
    assert r["restriction_ci95_mm2"] == pytest.approx([9.0, 15.0])
    assert r["exhaust_path_mm2"] == pytest.approx(12.0)
    row = {"case": "none", "seed": 1, "bench_s": float("nan"), "diagnose_s": 0.0, **r}
    summary = foreign_worlds.report([row], ["none"], 0.0, 0)
    assert "false-positive rate on nulls: 1/1" in summary
    assert (
        "1 name exhaust_restriction: its area / the world's own exhaust path 1.00..1.00" in summary
    )
    assert "the path inside its interval on 1" in summary
    quiet = foreign_worlds.score({"accepted": [], "causes": [cause], "gain": {}}, truth, 60e-6)
    assert "restriction_mm2" not in quiet and quiet["correct"]


def test_the_benchmark_says_why_a_hidden_cause_was_missed() -> None:
    """An effect world whose hidden cause is not named first carries the conditions its
    entry failed: the diagnosis's ``refused_because``, derived by the same function for
    a diagnosis written without it, or "second" when another cause came first."""
    _benchmarks_importable()
    import foreign_worlds

    effect = {
        "magnitude": 4.6,
        "catalogue": {"equivalent": 0.65, "to_comparable": {"offset": 0.0, "scale": 7.0}},
    }
    truth = {"effects": {"rack_drift": effect}, "world": {}}
    screened = {"name": "rack_drift", "accepted": False, "magnitude": None,
                "evidence": {"delta_bic": None, "screen_score": 0.0}}  # fmt: skip
    r = foreign_worlds.score({"accepted": [], "causes": [screened], "gain": {}}, truth)
    assert [m["condition"] for m in r["missed_because"]] == ["screen"]
    written = {**screened, "evidence": {"refused_because": [{"condition": "bic", "why": "x"}]}}
    r = foreign_worlds.score({"accepted": [], "causes": [written], "gain": {}}, truth)
    assert r["missed_because"] == [{"condition": "bic", "why": "x"}]
    behind = {**screened, "accepted": True, "magnitude": 0.6, "ci95": [0.4, 0.8]}
    doc = {"accepted": ["softening", "rack_drift"], "causes": [behind], "gain": {}}
    r = foreign_worlds.score(doc, truth)
    assert r["missed_because"][0]["condition"] == "second" and not r["ranked_first"]
    hit = foreign_worlds.score({"accepted": ["rack_drift"], "causes": [behind], "gain": {}}, truth)
    assert hit["missed_because"] == [] and hit["ranked_first"]
    row = {"case": "rack_drift", "seed": 1, "bench_s": float("nan"), "diagnose_s": 0.0, **r}
    for key in ("dynamic", "dynamic_with_causes"):
        row[f"{key}_mean_pct"] = row[f"{key}_max_pct"] = None
    summary = foreign_worlds.report([row], ["rack_drift"], 0.0, 0)
    assert "missed, by the condition failed (a world can fail several): second 1" in summary
    assert "second: accepted, but behind another cause" in summary


def test_the_benchmark_weighs_each_rule_by_what_it_alone_decided() -> None:
    """A cause refused by one condition alone is counted against that condition: a
    false cause stopped, or the world's hidden cause lost; causes refused by several
    conditions, and accepted ones, are not counted."""
    _benchmarks_importable()
    import foreign_worlds

    def cause(name: str, *conditions: str, accepted: bool = False) -> dict:
        why = [{"condition": c, "why": c} for c in conditions]
        return {"name": name, "accepted": accepted, "evidence": {"refused_because": why}}

    mapping = {"offset": 0.0, "scale": 1.0}
    effect = {"magnitude": 1.0, "catalogue": {"equivalent": 1.0, "to_comparable": mapping}}
    truth = {"effects": {"blast_leak": effect}, "world": {}}
    null = {"effects": {}, "world": {}}
    leak_world = [
        cause("blast_leak", "openings"),
        cause("rack_drift", "openings"),
        cause("softening", "bic", "held_out"),
    ]
    null_world = [
        cause("exhaust_restriction", "openings"),
        cause("softening", accepted=True),
        cause("valve_delay", "signature"),
    ]
    rows = []
    for accepted, causes, world in (([], leak_world, truth), (["softening"], null_world, null)):
        r = foreign_worlds.score({"accepted": accepted, "causes": causes, "gain": {}}, world)
        rows.append({**r, "case": r["true"], "seed": 1})
    assert rows[0]["stopped_alone"] == [
        {"cause": "blast_leak", "condition": "openings", "hidden": True},
        {"cause": "rack_drift", "condition": "openings", "hidden": False},
    ]
    trade = foreign_worlds.rule_trade(rows)
    assert trade[2].split() == ["openings", "2", "/", "1"]
    assert trade[3].split() == ["signature", "1", "/", "0"]
    assert len(trade) == 4


def test_the_benchmark_rescores_kept_worlds_without_running_them(tmp_path: Path) -> None:
    """``--rescore DIR`` reads what ``--keep DIR`` left (a world and its diagnosis) and
    scores it again against the world's truth, the rig's end stop and bore included."""
    _benchmarks_importable()
    import foreign_worlds

    lab.generate(tmp_path / "none-5", seed=5, trials=2)
    by_angle = [
        {"angle_deg": 0.0, "error_percent": 30.0},
        {"angle_deg": 64.0, "error_percent": 1.0},
    ]
    launch = {"mean_abs_percent": 15.5, "max_abs_percent": 30.0, "by_angle": by_angle}
    diagnosis = {"accepted": [], "causes": [], "gain": {"dynamic": {"launch": launch}}}
    (tmp_path / "none-5-diagnosis").mkdir()
    (tmp_path / "none-5-diagnosis" / "diagnosis.json").write_text(json.dumps(diagnosis))
    results, cases = foreign_worlds.rescored([tmp_path])
    assert cases == ["none"]
    (r,) = results
    assert (r["case"], r["seed"], r["correct"]) == ("none", 5, True)
    assert r["dynamic_open_mean_pct"] == pytest.approx(1.0)  # rig.toml's end stop is 0 deg
    assert r["exhaust_path_mm2"] > 0
    assert "0/1" in foreign_worlds.report(results, cases, 0.0, 0)


def test_every_ablation_axis_changes_only_its_own_part_of_the_world() -> None:
    """benchmarks/foreign_ablation.py: each axis switches its physics off in the drawn
    world and leaves the rest as drawn (the parts it does not name are the same)."""
    _benchmarks_importable()
    import foreign_ablation

    from host.worlds.world import draw

    world = draw(SEED)
    parts = [f.name for f in dataclasses.fields(world)]
    for name, (_meaning, change) in foreign_ablation.AXES.items():
        ablated = change(world)
        changed = [p for p in parts if getattr(ablated, p) != getattr(world, p)]
        assert len(changed) == 1, (name, changed)
        assert (ablated.seed, ablated.attempt) == (world.seed, world.attempt)
    reseated = foreign_ablation.AXES["reseat"][1](world).gate
    assert reseated.gap_scatter == reseated.gap_scatter_stop == 0.0


def _benchmarks_importable() -> None:
    """benchmarks/ is scripts, not a package: put it on the path to import one."""
    path = str(Path(__file__).resolve().parents[1] / "benchmarks")
    if path not in sys.path:
        sys.path.insert(0, path)
