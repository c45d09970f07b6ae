"""The dynamic model: known answers on data it simulated itself, determinism, numerics."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from host.dataset import load_dataset
from host.models.dynamic.fitting import fit
from host.models.dynamic.model import DynamicModel
from host.models.dynamic.rigging import rigging

TRUE = {
    "cd_small": 0.70,
    "cd_large": 0.60,
    "moving_mass_kg": 0.028,
    "viscous_n_s_per_m": 0.8,
    "coulomb_n": 0.1,
    "valve_open_s": 0.002,
    "plate_mass_kg": 0.07,
    "plate_viscous_n_s_per_m": 0.0,
    "dead_volume_m3": 35e-6,
    "polytropic_index": 1.25,
    "buckle_n_per_m": 80.0,
    "fold_limit_m": -0.021,
    "primed_offset_m": 0.0003,
}


@pytest.fixture(scope="session")
def skeleton(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A small bench dataset: only its structure (settings, frames, rig) is used."""
    from host.bench import generate

    out = tmp_path_factory.mktemp("dyn") / "skeleton"
    generate(out, preset="paper", effects={}, seed=3, trials=3)
    return out


WEIGHED = {**TRUE, "plate_viscous_n_s_per_m": 0.6}
"""With the plate weighed (rig.toml plate_mass_g), its guide friction is fitted."""


def _self_simulated(
    skeleton: Path, dest: Path, noise_m: float = 0.0, seed: int = 0, weighed: bool = False
) -> Path:
    """Replace the tracked displacements and launch heights by the model's own output.

    ``weighed``: rig.toml gives the plate's mass (TRUE's) and launch.csv the primed
    displacements; otherwise neither (the plate's mass is fitted).
    """
    shutil.copytree(skeleton, dest)
    (dest / "truth.json").unlink(missing_ok=True)
    rig_lines = [
        line
        for line in (dest / "rig.toml").read_text().splitlines()
        if not line.startswith("plate_mass_g")
    ]
    if weighed:
        at = rig_lines.index("[catapult]") + 1
        rig_lines.insert(at, f"plate_mass_g = {TRUE['plate_mass_kg'] * 1e3:g}")
    (dest / "rig.toml").write_text("\n".join(rig_lines) + "\n")
    ds = load_dataset(dest)
    model = DynamicModel(rigging(ds))
    truth = WEIGHED if weighed else TRUE
    theta = np.array([truth[n] for n in model.names])
    pred = model.predict(theta)
    rng = np.random.default_rng(seed)
    lines = ["valve,setting,trial,time_s,displacement_mm,sequence"]
    for t, x in zip(ds.contraction.trials, pred.contraction_m, strict=True):
        xm = x + rng.normal(0, noise_m, x.size) if noise_m else x
        setting = f"{t.setting * 1e3:.4f}" if t.valve == "orifice" else f"{t.setting:g}"
        for ti, xi in zip(t.time_s, xm, strict=True):
            lines.append(f"{t.valve},{setting},{t.trial},{ti:.6f},{xi * 1e3:.5f},{t.sequence}")
    (dest / "contraction.csv").write_text("\n".join(lines) + "\n")
    la = ds.launch
    assert la is not None
    lines = ["angle_deg,trial,height_mm,sequence,supply_kpa,payload_g,primed_displacement_mm"]
    assert pred.launch_x0_m is not None
    for i in range(la.angle_deg.size):
        primed = f"{pred.launch_x0_m[i] * 1e3:.4f}" if weighed else ""
        lines.append(
            f"{la.angle_deg[i]:g},{la.trial[i]},{pred.height_m[i] * 1e3:.4f},{la.sequence[i]},"
            f"{la.supply_pa[i] * 1e-3:.3f},{la.payload_kg[i] * 1e3:g},{primed}"
        )
    (dest / "launch.csv").write_text("\n".join(lines) + "\n")
    return dest


@pytest.fixture(scope="session")
def self_data(skeleton: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _self_simulated(skeleton, tmp_path_factory.mktemp("dyn") / "self", noise_m=0.2e-3)


def test_recovers_its_own_parameters(self_data: Path) -> None:
    """Fitted to its own (noisy) output, the model returns the parameters it was run with.

    Well-identified parameters must come back within 10 % (fold limit within 1 mm);
    the confounded Cd / dead volume / polytropic index through what they predict.
    """
    ds = load_dataset(self_data)
    res = fit(DynamicModel(rigging(ds)))
    for name in ("moving_mass_kg", "viscous_n_s_per_m", "plate_mass_kg"):
        assert res.value(name) == pytest.approx(TRUE[name], rel=0.10), name
    # the dead volume trades against Cd and the polytropic index (|r| ~ 0.95): 20 %
    assert res.value("dead_volume_m3") == pytest.approx(TRUE["dead_volume_m3"], rel=0.20)
    assert abs(res.value("fold_limit_m") - TRUE["fold_limit_m"]) < 1e-3
    rms = np.sqrt(
        np.mean(
            np.concatenate(
                [
                    p - t.displacement_m
                    for p, t in zip(
                        res.prediction.contraction_m, ds.contraction.trials, strict=True
                    )
                ]
            )
            ** 2
        )
    )
    assert rms < 0.4e-3
    assert ds.launch is not None
    assert np.max(np.abs(res.prediction.height_m - ds.launch.height_m)) < 2e-3


def test_a_weighed_plate_is_held_and_its_friction_fitted(skeleton: Path, tmp_path: Path) -> None:
    """rig.toml's plate_mass_g is held exactly; the plate friction it unmasks comes back.

    Without a weighed plate the friction is held at 0 (the fitted mass carries it).
    """
    ds = load_dataset(_self_simulated(skeleton, tmp_path / "w", noise_m=0.2e-3, weighed=True))
    assert ds.rig.plate_mass_kg == pytest.approx(TRUE["plate_mass_kg"])
    assert ds.launch is not None and ds.launch.has_primed
    model = DynamicModel(rigging(ds))
    assert model.held() == {"plate_mass_kg": pytest.approx(TRUE["plate_mass_kg"])}
    res = fit(model)
    assert res.value("plate_mass_kg") == TRUE["plate_mass_kg"]
    assert res.sd("plate_mass_kg") == 0.0
    assert res.value("plate_viscous_n_s_per_m") == pytest.approx(0.6, rel=0.15)
    assert np.max(np.abs(res.prediction.height_m - ds.launch.height_m)) < 2e-3
    unweighed = DynamicModel(rigging(load_dataset(_self_simulated(skeleton, tmp_path / "u"))))
    assert unweighed.held() == {"plate_viscous_n_s_per_m": 0.0}
    lo, hi = unweighed.bounds()
    i = unweighed.names.index("plate_viscous_n_s_per_m")
    assert lo[i] == hi[i] == 0.0


def test_fit_is_deterministic(self_data: Path) -> None:
    ds = load_dataset(self_data)
    a = fit(DynamicModel(rigging(ds)))
    b = fit(DynamicModel(rigging(ds)))
    assert np.array_equal(a.theta, b.theta)


def test_step_halving_changes_little(skeleton: Path) -> None:
    """The fixed RK4 step is small enough: halving it moves heights and the strokes that
    stay clear of the fold contact by < 0.05 mm; a stroke that bounces off the stiff,
    lossless contact by < 0.5 mm (measured 0.43 mm; docs/DYNAMIC_MODEL.md says why the
    contact is not substepped)."""
    import host.models.dynamic.model as m

    ds = load_dataset(skeleton)
    model = DynamicModel(rigging(ds))
    theta = np.array([TRUE[n] for n in model.names])
    coarse = model.predict(theta)
    dt, stride = m.DT_S, m.STRIDE
    try:
        m.DT_S, m.STRIDE = dt / 2, stride * 2
        fine = model.predict(theta)
    finally:
        m.DT_S, m.STRIDE = dt, stride
    clear, bounced = [], []
    for a, b in zip(coarse.contraction_m, fine.contraction_m, strict=True):
        touches = a.min() < TRUE["fold_limit_m"] + 1e-3
        (bounced if touches else clear).append(float(np.max(np.abs(a - b))))
    assert clear and bounced  # the skeleton has both kinds of stroke
    assert max(clear) < 0.05e-3
    assert max(bounced) < 0.5e-3
    assert np.max(np.abs(coarse.height_m - fine.height_m)) < 0.05e-3


def test_closed_exhaust_holds_the_primed_state(skeleton: Path) -> None:
    ds = load_dataset(skeleton)
    model = DynamicModel(rigging(ds))
    theta = np.array([TRUE[n] for n in model.names])
    theta[model.names.index("cd_small")] = 0.3
    t = np.linspace(0, 0.01, 20)
    x = model.contraction_at(theta, "orifice", 0.425e-3, t)
    # 10 ms through the smallest meter: the tube has barely started to move
    assert abs(x[-1] - x[0]) < 1.5e-3
    # the primed state: the static curve at the supply pressure, plus the fitted offset
    static = rigging(ds).elastic.extension_at(ds.rig.supply_pressure_pa * ds.rig.bore_area_m2)
    assert x[0] == pytest.approx(static + TRUE["primed_offset_m"], abs=1e-6)


def test_plugin_returns_json_ready_modelfit(self_data: Path) -> None:
    from host.calibrate.api import CalibrateOptions
    from host.models.dynamic import fit as plugin_fit

    ds = load_dataset(self_data)
    mf = plugin_fit(ds, CalibrateOptions(model="dynamic"), lambda _m: None)
    json.dumps(mf.parameters, allow_nan=False)
    json.dumps(mf.statistics, allow_nan=False)
    h = mf.height_m(np.array([[0.0, 64.0], [128.0, 160.0]]))
    assert h.shape == (2, 2)
    assert np.all(h > 0)
    x = mf.contraction_m("sofd", 64.0, np.linspace(0, 0.3, 50))
    assert x.shape == (50,)
    for p in mf.parameters.values():
        assert {"value", "unit", "sd", "ci95"} <= set(p)


def test_reused_runs_are_bit_identical_to_fresh_ones(skeleton: Path) -> None:
    """The integrator's row cache: after a launch-only change, contraction rows come
    from the cache; every output equals a fresh integration exactly."""
    from host.models.dynamic import integrate

    model = DynamicModel(rigging(load_dataset(skeleton)))
    theta = model.start()
    changed = theta.copy()
    changed[model.names.index("primed_offset_m")] += 1e-4
    changed_launch = theta.copy()
    changed_launch[model.names.index("plate_viscous_n_s_per_m")] = 0.3  # held in bounds only
    for th in (changed, changed_launch):
        integrate.clear_cache()
        model.predict(theta)
        warm = model.predict(th)
        integrate.clear_cache()
        cold = model.predict(th)
        for a, b in zip(warm.contraction_m, cold.contraction_m, strict=True):
            assert np.array_equal(a, b)
        assert np.array_equal(warm.height_m, cold.height_m)
    integrate.clear_cache()
    first = model.predict(theta)
    n_cached = len(integrate._CACHE)
    again = model.predict(theta)
    assert len(integrate._CACHE) == n_cached > 0
    assert np.array_equal(first.height_m, again.height_m)
