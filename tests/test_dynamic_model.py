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
    "dead_volume_m3": 35e-6,
    "polytropic_index": 1.25,
    "buckle_n_per_m": 80.0,
    "fold_limit_m": -0.021,
    "primed_offset_m": 0.0003,
}


def _theta(model: DynamicModel, **override: float) -> np.ndarray:
    """TRUE for the base parameters, 0 (the drop test taken as exact) for the gate areas."""
    values = {**TRUE, **override}
    return np.array([values.get(n, 0.0) if n.startswith("gate_area_") else values[n]
                     for n in model.names])  # fmt: skip


@pytest.fixture(scope="session")
def skeleton(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A small bench dataset: only its structure (settings, frames, rig) is used."""
    from host.bench import generate

    out = tmp_path_factory.mktemp("dyn") / "skeleton"
    generate(out, preset="paper", effects={}, seed=3, trials=3)
    return out


def _self_simulated(
    skeleton: Path, dest: Path, noise_m: float = 0.0, seed: int = 0, **override: float
) -> Path:
    """Replace the tracked displacements and launch heights by the model's own output."""
    shutil.copytree(skeleton, dest)
    (dest / "truth.json").unlink(missing_ok=True)
    ds = load_dataset(dest)
    model = DynamicModel(rigging(ds))
    theta = _theta(model, **override)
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
    lines = ["angle_deg,trial,height_mm,sequence,supply_kpa,payload_g"]
    for i in range(la.angle_deg.size):
        lines.append(
            f"{la.angle_deg[i]:g},{la.trial[i]},{pred.height_m[i] * 1e3:.4f},{la.sequence[i]},"
            f"{la.supply_pa[i] * 1e-3:.3f},{la.payload_kg[i] * 1e3:g}"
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


def test_fit_is_deterministic(self_data: Path) -> None:
    ds = load_dataset(self_data)
    a = fit(DynamicModel(rigging(ds)))
    b = fit(DynamicModel(rigging(ds)))
    assert np.array_equal(a.theta, b.theta)


def test_step_halving_changes_little(skeleton: Path) -> None:
    """The fixed RK4 step is small enough: halving it moves curves < 0.2 mm, heights < 0.1 mm."""
    import host.models.dynamic.model as m

    ds = load_dataset(skeleton)
    model = DynamicModel(rigging(ds))
    theta = _theta(model)
    coarse = model.predict(theta)
    dt, stride = m.DT_S, m.STRIDE
    try:
        m.DT_S, m.STRIDE = dt / 2, stride * 2
        fine = model.predict(theta)
    finally:
        m.DT_S, m.STRIDE = dt, stride
    d = np.concatenate(
        [a - b for a, b in zip(coarse.contraction_m, fine.contraction_m, strict=True)]
    )
    assert np.max(np.abs(d)) < 0.2e-3
    assert np.max(np.abs(coarse.height_m - fine.height_m)) < 0.1e-3


def test_closed_exhaust_holds_the_primed_state(skeleton: Path) -> None:
    ds = load_dataset(skeleton)
    model = DynamicModel(rigging(ds))
    theta = _theta(model)
    theta[model.names.index("cd_small")] = 0.3
    t = np.linspace(0, 0.01, 20)
    x = model.contraction_at(theta, "orifice", 0.425e-3, t)
    # 10 ms through the smallest meter: the tube has barely started to move
    assert abs(x[-1] - x[0]) < 1.5e-3
    # the primed state: the static curve at the supply pressure, plus the fitted offset
    static = rigging(ds).elastic.extension_m(ds.rig.supply_pressure_pa * ds.rig.bore_area_m2)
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


def test_gate_area_corrections_are_read_from_the_runs_at_their_angle(
    skeleton: Path, tmp_path: Path
) -> None:
    """The model's own output with the closed gate's area 8 % above its drop-test
    value (4 prior sd on this drop test): the fit puts the correction on that angle
    (the contraction runs there see it) and leaves the other angles near 0.

    The prior is weighed against the data at the fit's fixed scales, which are
    bench-like (1 mm, 2 % effective frames); this dataset is white 0.2 mm noise,
    so the fit is given its scales (with the defaults it reads 0.018: the data
    count 1250x less than they should against the prior)."""
    from host.models.dynamic.fitting import Weights

    dest = _self_simulated(skeleton, tmp_path / "gate", noise_m=0.2e-3, gate_area_0deg=0.08)
    res = fit(DynamicModel(rigging(load_dataset(dest))), weights=Weights(0.2e-3, 1e-3, 1.0))
    assert res.value("gate_area_0deg") == pytest.approx(0.08, abs=0.025)
    others = [res.value(n) for n in res.names if n.startswith("gate_area_") and "_0deg" not in n]
    assert max(abs(v) for v in others) < 0.03
    lo, hi = res.ci95("gate_area_0deg")
    assert lo < 0.08 < hi


def test_gate_area_columns_re_simulate_only_their_runs_bit_for_bit(skeleton: Path) -> None:
    """A Jacobian column of a gate-area correction simulates the runs at its angle only
    and takes the rest from the base prediction; the result must equal a full run."""
    from host.models.dynamic.fitting import Selection, Weights, residual_vector

    model = DynamicModel(rigging(load_dataset(skeleton)))
    theta = _theta(model)
    base = model.predict(theta)
    w = Weights(1e-3, 5e-3, 0.02)
    sel = Selection.all(model)
    gates = [n for n in model.names if n.startswith("gate_area_")]
    assert len(gates) == 6
    for name in gates:
        th = theta.copy()
        th[model.names.index(name)] += 0.01
        seen = model.runs_seen_by(name)
        assert seen is not None and 0 < np.count_nonzero(seen) < seen.size
        full = residual_vector(model, model.predict(th), w, sel)
        local = residual_vector(model, model.predict(th, only=seen, base=base), w, sel)
        assert np.array_equal(full, local), name
        assert not np.array_equal(full, residual_vector(model, base, w, sel))
    assert model.runs_seen_by("cd_small") is None


def test_forward_steps_follow_scipys_rules() -> None:
    """Our Jacobian takes SciPy's 2-point steps for a relative ``diff_step`` (so the
    optimiser's path is the one least_squares would take), bounds included."""
    from scipy.optimize._numdiff import _adjust_scheme_to_bounds, _compute_absolute_step

    from host.models.dynamic.fitting import DIFF_STEP, forward_steps

    rng = np.random.default_rng(5)
    lo = np.array([-1.0, 0.0, 0.0, -2.0, 0.0, -1.0])
    hi = np.array([1.0, 1.0, 3.0, 2.0, 1e-3, 1.0])
    for _ in range(200):
        z = rng.uniform(lo, hi)
        z[rng.uniform(size=z.size) < 0.2] = 0.0
        z[rng.uniform(size=z.size) < 0.1] = hi[0] - 1e-9  # near the upper bound
        z = np.clip(z, lo, hi)
        h = _compute_absolute_step(DIFF_STEP, z, np.zeros(3), "2-point")
        h, _ = _adjust_scheme_to_bounds(z, h, 1, "1-sided", lo, hi)
        np.testing.assert_array_equal(forward_steps(z, lo, hi), h)
