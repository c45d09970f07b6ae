"""The dynamic model: known answers on data it simulated itself, determinism, numerics."""

from __future__ import annotations

import json
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from host.dataset import load_dataset
from host.models.dynamic.characterisation import characterise
from host.models.dynamic.fitting import FitResult, fit
from host.models.dynamic.model import DynamicModel
from host.models.dynamic.profile import PROFILE_CHI2_95, profile_ci95

TRUE = {
    "cd_small": 0.70,
    "cd_large": 0.60,
    "moving_mass_kg": 0.028,
    "viscous_n_s_per_m": 0.8,
    "coulomb_n": 0.1,
    "valve_open_s": 0.002,
    "plate_mass_kg": 0.07,
    "plate_viscous_n_s_per_m": 0.0,
    "plate_coulomb_n": 0.0,
    "dead_volume_m3": 35e-6,
    "polytropic_index": 1.25,
    "buckle_n_per_m": 80.0,
    "fold_limit_m": -0.021,
    "fold_damping_n_s_per_m": 20.0,
    "buckled_damping_n_s_per_m": 0.0,
    "primed_offset_m": 0.0003,
    "tracking_offset_m": 0.0004,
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
    skeleton: Path,
    dest: Path,
    noise_m: float = 0.0,
    seed: int = 0,
    weighed: bool = False,
    causes: tuple[str, ...] = (),
    **override: float,
) -> Path:
    """Replace the tracked displacements and launch heights by the model's own output.

    ``weighed``: rig.toml gives the plate's mass (TRUE's) and launch.csv the primed
    displacements; otherwise neither, and the plate's mass is fitted. ``causes``:
    extensions simulated beyond the inherent dynamics (their values in ``override``).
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
    model = DynamicModel(characterise(ds))
    model = model.with_causes((*model.causes, *causes))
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


@pytest.fixture(scope="session")
def self_fit(self_data: Path) -> FitResult:
    """The staged fit to the self-simulated data, made once: three tests read it (a fit
    costs ~10 s; the determinism test makes its own second one to compare)."""
    return fit(DynamicModel(characterise(load_dataset(self_data))))


def test_recovers_its_own_parameters(self_data: Path, self_fit: FitResult) -> None:
    """Fitted to its own (noisy) output, the model returns the parameters it was run with.

    Well-identified parameters must come back within 10 % (fold limit within 1 mm);
    the confounded Cd / dead volume / polytropic index through what they predict.
    """
    ds = load_dataset(self_data)
    res = self_fit
    for name in ("moving_mass_kg", "viscous_n_s_per_m", "plate_mass_kg"):
        assert res.value(name) == pytest.approx(TRUE[name], rel=0.10), name
    # the dead volume trades against Cd and the polytropic index (|r| ~ 0.95): 20 %
    assert res.value("dead_volume_m3") == pytest.approx(TRUE["dead_volume_m3"], rel=0.20)
    assert abs(res.value("fold_limit_m") - TRUE["fold_limit_m"]) < 1e-3
    # the folded wall of these data loses nothing: the loss the fit adds stays small
    assert res.value("buckled_damping_n_s_per_m") < 0.3
    # the camera's origin: the stroke ends at rest, so the offset is read off them
    assert abs(res.value("tracking_offset_m") - TRUE["tracking_offset_m"]) < 0.1e-3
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


def test_a_pinned_parameter_stays_where_it_is_pinned(self_data: Path) -> None:
    model = DynamicModel(characterise(load_dataset(self_data)))
    pinned = model.pinned_at("moving_mass_kg", 0.031)
    lo, hi = pinned.bounds()
    i = model.names.index("moving_mass_kg")
    assert lo[i] == hi[i] == 0.031
    assert model.bounds()[0][i] < model.bounds()[1][i]  # the original is untouched
    res = fit(pinned, staged=False, max_nfev=5)
    assert res.value("moving_mass_kg") == 0.031


@pytest.mark.slow
def test_profile_interval_reaches_the_threshold_at_its_ends(self_fit: FitResult) -> None:
    """At each end of the profile interval, refitting with the parameter pinned
    there raises the objective by about chi2(1, 95 %) in units of the fit's
    residual variance; for a well-identified parameter the interval is close to
    the covariance one."""
    res = self_fit
    name = "moving_mass_kg"
    prof = profile_ci95(res, name)
    lo, hi = prof.ci95
    assert lo < res.value(name) < hi
    assert prof.open_ends == (False, False)
    i = res.model.names.index(name)
    for end in (lo, hi):
        theta0 = prof.reference_theta.copy()
        theta0[i] = end
        pinned = res.model.pinned_at(name, end)
        at = fit(pinned, theta0=theta0, weights=res.weights, staged=False, max_nfev=60)
        rise = 2.0 * (at.cost - prof.reference_cost) / prof.s2
        assert 0.6 * PROFILE_CHI2_95 < rise < 1.6 * PROFILE_CHI2_95, (end, rise)
    c_lo, c_hi = res.ci95(name)
    assert 0.5 < (hi - lo) / (c_hi - c_lo) < 2.0, (prof.ci95, (c_lo, c_hi))


@pytest.mark.slow
def test_a_profile_that_finds_a_lower_cost_restarts_from_it(
    self_fit: FitResult, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A reference polish that stops short (here: given one evaluation, from a value
    four sd off the optimum) leaves pinned points below its cost. The profile then
    polishes again from the lowest of them and reports that optimum, its interval
    around it: the value the interval is about is the fit's again, not the start's."""
    import host.models.dynamic.profile as profile

    res = self_fit
    name = "moving_mass_kg"
    i = res.model.names.index(name)
    off = res.theta.copy()
    off[i] += 4.0 * res.sd(name)
    real_fit, calls = profile.fit, []

    def short_first_polish(model, **kw):
        calls.append(kw.get("max_nfev"))
        if len(calls) == 1:  # the first reference polish only
            kw["max_nfev"] = 1
        return real_fit(model, **kw)

    monkeypatch.setattr(profile, "fit", short_first_polish)
    prof = profile.profile_ci95(replace(res, theta=off), name)
    assert prof.restarts, "the stopped-short reference was not restarted"
    assert prof.restarts[0][0] == pytest.approx(off[i])  # the first reference, stuck
    lo, hi = prof.ci95
    assert lo < prof.value < hi
    assert lo < res.value(name) < hi  # back around the real optimum
    assert abs(prof.value - res.value(name)) < abs(off[i] - res.value(name)) / 4
    assert prof.lower_cost_at is None


def test_fit_is_deterministic(self_data: Path, self_fit: FitResult) -> None:
    """A second fit, from a freshly loaded dataset and a new model, lands on the first
    one's parameters bit for bit."""
    again = fit(DynamicModel(characterise(load_dataset(self_data))))
    assert np.array_equal(again.theta, self_fit.theta)


def test_step_halving_changes_little(skeleton: Path) -> None:
    """The fixed RK4 step is small enough: halving it moves curves and heights < 0.05 mm,
    the strokes that bounce off the fold contact included (steps that may reach it are
    split into substeps, and the contact's damping ramps in, so its force is continuous;
    with the damping switched on at the fold limit the bounce moved by 0.26 mm)."""
    import host.models.dynamic.model as m

    ds = load_dataset(skeleton)
    model = DynamicModel(characterise(ds))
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
    bounced = [c.min() < TRUE["fold_limit_m"] for c in coarse.contraction_m]
    assert any(bounced) and not all(bounced)  # the skeleton has both kinds of stroke
    assert np.max(np.abs(d)) < 0.05e-3
    assert np.max(np.abs(coarse.height_m - fine.height_m)) < 0.05e-3


def test_buckled_damping_acts_only_while_folded(skeleton: Path) -> None:
    """The folding wall's loss acts past rest length and nowhere else: a hard stroke is
    bit-identical until it first folds, then loses its bounce; a strong loss leaves it
    creeping back to rest from its deepest fold instead of rebounding past rest."""
    ds = load_dataset(skeleton)
    model = DynamicModel(characterise(ds))
    t = np.arange(0.0, 0.4, 1e-3)

    def stroke(c_b: float) -> np.ndarray:
        theta = _theta(model, buckled_damping_n_s_per_m=c_b)
        return model.contraction_at(theta, "sofd", 160.0, t)

    free, lossy, creeping = stroke(0.0), stroke(0.5), stroke(40.0)
    # the sample before the first fold is the last the loss cannot have touched
    folds = int(np.argmax(free < 0.0))
    assert folds > 0 and free.min() < -5e-3  # the stroke folds the tube deeply
    np.testing.assert_array_equal(free[:folds], lossy[:folds])
    np.testing.assert_array_equal(free[:folds], creeping[:folds])
    # the swing back above where the stroke ends, after its deepest fold, shrinks with
    # the loss (5.5 mm without, 3.0 mm at 0.5 N s/m on this rig)
    rebound = [x[int(np.argmin(x)) :].max() - x[-1] for x in (free, lossy)]
    assert rebound[0] > 1.5 * rebound[1] > 1.5e-3
    # strong loss: from its deepest fold the cap only creeps back (no swing past rest)
    deepest = int(np.argmin(creeping))
    assert np.all(np.diff(creeping[deepest:]) >= -1e-9)


@pytest.mark.slow
def test_recovers_a_folding_loss(skeleton: Path, tmp_path: Path) -> None:
    """Data whose folded wall loses 4 N s/m: the multistart fit reads the loss back
    (within 25 %) and the strokes' ends with it; the fit without the loss cannot."""
    from host.models.dynamic.fitting import fit_multistart
    from host.models.dynamic.residuals import Weights

    data = _self_simulated(skeleton, tmp_path / "lossy", noise_m=0.2e-3,
                           buckled_damping_n_s_per_m=4.0)  # fmt: skip
    ds = load_dataset(data)
    model = DynamicModel(characterise(ds))
    w = Weights.start()
    lossy = fit_multistart(model)
    lossless = fit(model.pinned_at("buckled_damping_n_s_per_m", 0.0), weights=w)
    assert lossy.value("buckled_damping_n_s_per_m") == pytest.approx(4.0, rel=0.25)

    def rmse(res: FitResult) -> float:
        pairs = zip(res.prediction.contraction_m, ds.contraction.trials, strict=True)
        r = np.concatenate([p - t.displacement_m for p, t in pairs])
        return float(np.sqrt(np.mean(r**2)))

    assert rmse(lossy) < 0.4e-3 < rmse(lossless)


def test_closed_exhaust_holds_the_primed_state(skeleton: Path) -> None:
    ds = load_dataset(skeleton)
    model = DynamicModel(characterise(ds))
    theta = _theta(model)
    theta[model.names.index("cd_small")] = 0.3
    t = np.linspace(0, 0.01, 20)
    x = model.contraction_at(theta, "orifice", 0.425e-3, t)
    # 10 ms through the smallest meter: the tube has barely started to move
    assert abs(x[-1] - x[0]) < 1.5e-3
    # the primed state: the static curve at the supply pressure, plus the fitted offset
    static = characterise(ds).elastic.extension_at(ds.rig.supply_pressure_pa * ds.rig.bore_area_m2)
    assert x[0] == pytest.approx(static + TRUE["primed_offset_m"], abs=1e-6)


@pytest.mark.parametrize("x0", [np.nan, 1e308, -1e308, 1e30])
def test_kernel_survives_a_diverging_run(skeleton: Path, x0: float) -> None:
    """A primed state of NaN or a huge extension (damaged data, a wild trial step) ends
    the run as not ok; it used to index the elastic table out of bounds (segfault)."""
    from host.models.causes.base import SharedInputs
    from host.models.dynamic import integrate

    model = DynamicModel(characterise(load_dataset(skeleton)))
    values = dict(zip(model.names, _theta(model), strict=True))
    shared = SharedInputs(polytropic_index=1.2, dead_volume_m3=20e-6)
    glob = model._globals(values, shared, False)
    runs = integrate.run_matrix(2)
    c = integrate.col
    for j, x in enumerate((0.03, x0)):
        runs[j, c("x0_m")] = x
        runs[j, c("p0_abs_pa")] = 350e3
        runs[j, c("area_m2")] = 5e-6
        runs[j, c("mass_attached_kg")] = runs[j, c("mass_free_kg")] = 0.03
        runs[j, c("rho_ref_kg_m3")] = 4.0
        runs[j, c("stiffness_scale")] = 1.0
    res = integrate.simulate(glob, runs, 0.05, 5e-4, 1)
    assert not res.ok


def test_plugin_returns_json_ready_modelfit(self_data: Path) -> None:
    from host.models.dynamic.plugin import fit as plugin_fit
    from host.models.interface import CalibrateOptions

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
    from host.models.dynamic.residuals import Weights

    dest = _self_simulated(skeleton, tmp_path / "gate", noise_m=0.2e-3, gate_area_0deg=0.08)
    res = fit(DynamicModel(characterise(load_dataset(dest))), weights=Weights(0.2e-3, 1e-3, 1.0))
    assert res.value("gate_area_0deg") == pytest.approx(0.08, abs=0.025)
    others = [res.value(n) for n in res.names if n.startswith("gate_area_") and "_0deg" not in n]
    assert max(abs(v) for v in others) < 0.03
    lo, hi = res.ci95("gate_area_0deg")
    assert lo < 0.08 < hi


def test_gate_area_columns_re_simulate_only_their_runs_bit_for_bit(skeleton: Path) -> None:
    """A Jacobian column of a gate-area correction simulates the runs at its angle only
    and takes the rest from the base prediction; the result must equal a full run."""
    from host.models.dynamic.residuals import Selection, Weights, residual_vector

    model = DynamicModel(characterise(load_dataset(skeleton)))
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


def test_a_weighed_plate_is_held_and_its_friction_fitted(skeleton: Path, tmp_path: Path) -> None:
    """rig.toml's plate_mass_g is held exactly; the plate friction it unmasks comes back.

    Without a weighed plate the friction is held at 0 (the fitted mass carries it)."""
    dest = _self_simulated(
        skeleton, tmp_path / "w", noise_m=0.2e-3, weighed=True, plate_coulomb_n=1.0
    )
    ds = load_dataset(dest)
    assert ds.rig.plate_mass_kg == pytest.approx(TRUE["plate_mass_kg"])
    assert ds.launch is not None and ds.launch.has_primed
    model = DynamicModel(characterise(ds))
    assert model.held() == {"plate_mass_kg": pytest.approx(TRUE["plate_mass_kg"])}
    res = fit(model)
    assert res.value("plate_mass_kg") == TRUE["plate_mass_kg"]
    assert res.sd("plate_mass_kg") == 0.0
    assert res.value("plate_coulomb_n") == pytest.approx(1.0, rel=0.15)
    assert res.value("plate_viscous_n_s_per_m") < 0.2
    assert np.max(np.abs(res.prediction.height_m - ds.launch.height_m)) < 2e-3
    unweighed = DynamicModel(characterise(load_dataset(_self_simulated(skeleton, tmp_path / "u"))))
    assert unweighed.held() == {"plate_viscous_n_s_per_m": 0.0, "plate_coulomb_n": 0.0}
    lo, hi = unweighed.bounds()
    for name in ("plate_viscous_n_s_per_m", "plate_coulomb_n"):
        i = unweighed.names.index(name)
        assert lo[i] == hi[i] == 0.0


def test_tracked_primed_displacement_separates_prestretch_from_plate(
    skeleton: Path, tmp_path: Path
) -> None:
    """A 4 mm payload pre-stretch in the model's own output, the plate weighed and the
    launches' primed displacements tracked: the fit reads the pre-stretch back, and the
    launch primed block is what carries it (its residuals vanish at the truth).
    Without the block (bench data, docs/DIAGNOSE.md) the plate's mass absorbed it."""
    from host.models.dynamic.residuals import launch_primed_residuals

    dest = _self_simulated(skeleton, tmp_path / "ps", noise_m=0.2e-3, weighed=True,
                           causes=("payload_prestretch",), prestretch_m=0.004)  # fmt: skip
    ds = load_dataset(dest)
    plain = DynamicModel(characterise(ds))
    model = plain.with_causes((*plain.causes, "payload_prestretch"))
    truth = model.predict(_theta(model, prestretch_m=0.004))
    assert np.max(np.abs(launch_primed_residuals(model, truth))) < 1e-6
    res = fit(model)
    # the tracked block pins what the camera reads of the launches' primed extension:
    # pre-stretch plus the offset every run shares plus the tracking offset, to the
    # um; the two offsets themselves come from the noisy contraction trials
    pinned = sum(res.value(n) for n in ("prestretch_m", "primed_offset_m", "tracking_offset_m"))
    truth_pinned = 0.004 + TRUE["primed_offset_m"] + TRUE["tracking_offset_m"]
    assert pinned == pytest.approx(truth_pinned, abs=5e-6)
    assert res.value("prestretch_m") == pytest.approx(0.004, abs=0.1e-3)
    lo, hi = res.ci95("prestretch_m")
    assert hi - lo < 0.2e-3 and lo > 0.0035


def test_launch_only_columns_re_simulate_only_the_launches_bit_for_bit(skeleton: Path) -> None:
    """The plate and the launch-only causes are seen by launches alone; a Jacobian column
    of theirs simulates the launches and must equal a full prediction exactly."""
    from host.models.dynamic.residuals import Selection, Weights, residual_vector

    base_model = DynamicModel(characterise(load_dataset(skeleton)))
    model = base_model.with_causes((*base_model.causes, "payload_prestretch", "rack_drift"))
    theta = _theta(model, prestretch_m=0.001, rack_drift_deg=0.3)
    base = model.predict(theta)
    w = Weights(1e-3, 5e-3, 0.02)
    sel = Selection.all(model)
    names = model.launch_only_names()
    assert {"plate_mass_kg", "plate_viscous_n_s_per_m", "plate_coulomb_n", "prestretch_m",
            "rack_drift_deg"} <= names  # fmt: skip
    for name in sorted(names):
        th = theta.copy()
        th[model.names.index(name)] += 0.01 * max(abs(th[model.names.index(name)]), 0.01)
        seen = model.runs_seen_by(name)
        assert seen is not None and np.array_equal(seen, model.runs.is_launch)
        full = model.predict(th)
        local = model.predict(th, only=seen, base=base)
        assert np.array_equal(residual_vector(model, full, w, sel),
                              residual_vector(model, local, w, sel)), name  # fmt: skip
        assert np.array_equal(full.launch_x0_m, local.launch_x0_m)
        assert not np.array_equal(full.height_m, base.height_m), name


@given(
    st.lists(
        st.tuples(st.integers(0, 12), st.floats(-0.01, 0.06, allow_nan=False)),
        min_size=2,
        max_size=40,
    )
)
def test_monotone_means_pool_backward_steps_only(points: list[tuple[int, float]]) -> None:
    """Per-pressure means made non-decreasing: one value per level, sorted levels, the
    count-weighted mean kept, and means already in order left exactly as they were."""
    from host.models.dynamic.characterisation import monotone_means

    p = np.array([25e3 * k for k, _ in points])
    x = np.array([v for _, v in points])
    levels, means = monotone_means(p, x)
    assert np.array_equal(levels, np.unique(p))
    assert np.all(np.diff(means) >= -1e-15)
    counts = np.array([np.count_nonzero(p == q) for q in levels])
    assert float(means @ counts) == pytest.approx(float(x.sum()), abs=1e-12)
    raw = np.array([x[p == q].mean() for q in levels])
    if np.all(np.diff(raw) >= 0):
        np.testing.assert_allclose(means, raw, rtol=0, atol=1e-15)


def test_elastic_law_passes_through_the_static_tests_means(skeleton: Path) -> None:
    """F_el inverted at each held pressure gives that pressure's mean extension (the
    curve is the static test itself, not a fitted quadratic), and it is monotone."""
    ds = load_dataset(skeleton)
    law = characterise(ds).elastic
    a = ds.rig.bore_area_m2
    x_at = law.extension_at(law.pressure_pa * a)
    np.testing.assert_allclose(x_at, law.extension_m, atol=2e-6)
    levels = np.unique(ds.static.pressure_pa)
    raw = np.array([ds.static.displacement_m[ds.static.pressure_pa == q].mean() for q in levels])
    assert np.all(np.diff(raw) > 0)  # this test's data need no pooling
    np.testing.assert_allclose(law.extension_m, raw, atol=1e-7)
    assert np.all(np.diff(law.force_n) > 0)
    assert law.force(law.x_min_m) == pytest.approx(0.0, abs=1e-9)


@given(
    st.lists(
        st.tuples(st.integers(1, 12), st.integers(0, 12)),  # per trial: top level, levels back down
        min_size=1,
        max_size=4,
    )
)
def test_inflating_keeps_each_trials_rising_sweep(sweeps: list[tuple[int, int]]) -> None:
    """Per trial, in file order: the rows up to its first highest pressure are the
    rising sweep, whatever follows them (a sweep back down, a repeat of the top)."""
    from host.dataset import StaticData

    trial, pressure, expect = [], [], []
    for t, (top, down) in enumerate(sweeps, start=1):
        up = [25e3 * k for k in range(top + 1)]
        back = [25e3 * max(top - 1 - k, 0) for k in range(down)]
        trial += [t] * (len(up) + len(back))
        pressure += up + back
        expect += [True] * len(up) + [False] * len(back)
    n = len(trial)
    static = StaticData(np.array(trial), np.array(pressure), np.zeros(n))
    assert static.inflating().tolist() == expect
    assert static.looped_trials() == sum(1 for _, down in sweeps if down > 0)


def _with_static_rows(skeleton: Path, dest: Path, edit) -> Path:
    """A copy of ``skeleton`` whose static.csv rows are ``edit(rows)`` (csv dicts)."""
    import csv

    shutil.copytree(skeleton, dest)
    path = dest / "static.csv"
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(edit(rows))
    return dest


def test_elastic_law_reads_the_rising_sweep_only(skeleton: Path, tmp_path: Path) -> None:
    """A static test that sweeps back down reads the latex's longer unloading branch;
    the law that predicts primed (inflated) states is the rising one, unchanged by it.
    Pooled, the down sweep here would move the curve by half its 2 mm gap."""
    from host.models.dynamic.characterisation import monotone_means

    def loop(rows: list[dict[str, str]]) -> list[dict[str, str]]:
        out = []
        for t in sorted({r["trial"] for r in rows}, key=int):
            up = [r for r in rows if r["trial"] == t]
            down = [
                {**r, "displacement_mm": f"{float(r['displacement_mm']) + 2.0:.3f}"}
                for r in reversed(up[:-1])
            ]
            out += up + down
        return out

    looped = _with_static_rows(skeleton, tmp_path / "looped", loop)
    plain = characterise(load_dataset(skeleton)).elastic
    ds = load_dataset(looped)
    assert ds.static.looped_trials() == np.unique(ds.static.trial).size
    law = characterise(ds).elastic
    assert np.array_equal(law.force_n, plain.force_n)
    assert law.x_min_m == plain.x_min_m and law.dx_m == plain.dx_m
    _, pooled = monotone_means(ds.static.pressure_pa, ds.static.displacement_m)
    assert np.median(pooled - plain.extension_m) == pytest.approx(1e-3, abs=0.1e-3)


def test_elastic_law_of_a_static_test_swept_down_only(skeleton: Path, tmp_path: Path) -> None:
    """A lab that steps each trial down from the top has no rising sweep beyond its
    first row: the law then reads the one branch the test holds, all its rows (and no
    loop is reported)."""
    down = _with_static_rows(
        skeleton,
        tmp_path / "down",
        lambda rows: sorted(rows, key=lambda r: (int(r["trial"]), -float(r["pressure_kpa"]))),
    )
    ds = load_dataset(down)
    assert ds.static.inflating().all() and ds.static.looped_trials() == 0
    law = characterise(ds).elastic
    plain = characterise(load_dataset(skeleton)).elastic
    np.testing.assert_allclose(law.extension_m, plain.extension_m, atol=1e-12)


def test_launch_ess_counts_a_shared_error_per_angle_once() -> None:
    """Launch residuals grouped by angle: independent scatter keeps (almost) every
    launch; an error shared by all launches at an angle counts once per angle."""
    from host.models.dynamic.residuals import launch_ess_fraction

    rng = np.random.default_rng(11)
    group = np.repeat(np.arange(6), 8)
    independent = [launch_ess_fraction(rng.normal(size=48), group) for _ in range(200)]
    assert np.mean(independent) > 0.85
    shared = np.repeat(rng.normal(0, 5.0, 6), 8) + rng.normal(0, 0.1, 48)
    assert launch_ess_fraction(shared, group) == pytest.approx(1 / 8, rel=0.05)
    half = np.repeat(np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0]), 8)
    noise = np.tile(np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0]), 6)
    # between-angle variance 1.2 - within/m, within 8/7: icc = 1.057 / 2.2
    icc = (1.2 - (8 / 7) / 8) / (1.2 - (8 / 7) / 8 + 8 / 7)
    assert launch_ess_fraction(half + noise, group) == pytest.approx(1 / (1 + 7 * icc))
    assert launch_ess_fraction(np.zeros(48), group) == 1.0
    assert launch_ess_fraction(rng.normal(size=6), np.arange(6)) == 1.0  # one launch per angle


@given(
    st.lists(st.floats(-50, 50, allow_nan=False), min_size=4, max_size=60),
    st.integers(2, 6),
)
def test_launch_ess_fraction_is_a_fraction(values: list[float], n_groups: int) -> None:
    from host.models.dynamic.residuals import launch_ess_fraction

    r = np.array(values)
    group = np.arange(r.size) % n_groups
    f = launch_ess_fraction(r, group)
    m = r.size / n_groups
    assert 1.0 / max(m, 1.0) - 1e-9 <= f <= 1.0


def test_primed_block_is_the_per_trial_mean_over_the_primed_frames(skeleton: Path) -> None:
    """The vectorised primed block (padded rows) equals, bit for bit, the mean of
    (model - data) over each trial's frames up to PRIMED_WINDOW_S, or its first two
    frames when none is that early."""
    import dataclasses
    from types import SimpleNamespace

    from host.models.dynamic.characterisation import PRIMED_WINDOW_S
    from host.models.dynamic.residuals import primed_residuals

    ds = load_dataset(skeleton)
    late = ds.contraction.trials[0]  # tracking starts late: the first two frames count
    late = dataclasses.replace(late, time_s=late.time_s + 0.01)
    trials = (late, *ds.contraction.trials[1:])
    ds = dataclasses.replace(ds, contraction=dataclasses.replace(ds.contraction, trials=trials))
    model = SimpleNamespace(characterisation=characterise(ds))
    rng = np.random.default_rng(5)
    curves = [t.displacement_m + rng.normal(0, 1e-4, t.time_s.size) for t in trials]
    # trial by trial, and gathered from the concatenated curves (a whole prediction)
    trialwise = SimpleNamespace(contraction_m=curves, contraction_flat_m=None)
    whole = SimpleNamespace(contraction_m=curves, contraction_flat_m=np.concatenate(curves))
    got = primed_residuals(model, trialwise)  # type: ignore[arg-type]
    gathered = primed_residuals(model, whole)  # type: ignore[arg-type]
    assert np.array_equal(gathered, got)
    want = []
    for t, c in zip(trials, curves, strict=True):
        m = t.time_s <= PRIMED_WINDOW_S
        if not m.any():
            m = np.arange(t.time_s.size) < 2
        want.append(np.mean(c[m] - t.displacement_m[m]))
    assert np.array_equal(got, np.array(want))
    assert model.characterisation.primed_frames[1][0].sum() == 2


def test_residual_layout_names_every_row_of_the_residual_vector(
    skeleton: Path, tmp_path: Path
) -> None:
    """The layout's slices hold exactly the blocks residual_vector writes, in BLOCKS
    order, and each row's run is the trial or launch it was computed from; for the
    full selection and for one that leaves a trial and some launches out."""
    from host.models.dynamic.residuals import (
        BLOCKS,
        FRAME_STEP,
        SIGMA_PRIMED_M,
        Selection,
        Weights,
        launch_primed_residuals,
        launch_residuals,
        primed_residuals,
        residual_layout,
        residual_vector,
    )

    ds = load_dataset(_self_simulated(skeleton, tmp_path / "lay", noise_m=0.2e-3, weighed=True))
    model = DynamicModel(characterise(ds))
    assert ds.launch is not None
    pred = model.predict(_theta(model, primed_offset_m=0.0005))
    w = Weights(1e-3, 5e-3, 0.02, 0.4e-3)
    nc = model.runs.n_contraction
    trials = np.ones(nc, bool)
    trials[2] = False
    launches = np.arange(model.runs.n_launch) % 3 != 0
    for sel in (Selection.all(model), Selection(trials, launches)):
        lay = residual_layout(model, sel)
        r = residual_vector(model, pred, w, sel)
        assert lay.size == r.size
        starts = [getattr(lay, b).start for b in BLOCKS]
        stops = [getattr(lay, b).stop for b in BLOCKS]
        assert starts[0] == 0 and stops[-1] == r.size and starts[1:] == stops[:-1]
        kept = np.flatnonzero(sel.trials)
        frames = [ds.contraction.trials[i].displacement_m[::FRAME_STEP].size for i in kept]
        assert np.array_equal(lay.run[lay.contraction], np.repeat(kept, frames))
        assert np.array_equal(lay.run[lay.primed], kept)
        assert np.array_equal(lay.run[lay.launch], nc + np.flatnonzero(sel.launches))
        assert np.all(lay.run[lay.priors] == -1) and lay.count("priors") == 6
        assert lay.count("launch_primed") == np.count_nonzero(sel.launches)
        np.testing.assert_array_equal(
            r[lay.launch], launch_residuals(model, pred)[sel.launches] / w.sigma_launch_m
        )
        np.testing.assert_array_equal(
            r[lay.primed], primed_residuals(model, pred)[sel.trials] / SIGMA_PRIMED_M
        )
        q = launch_primed_residuals(model, pred)[sel.launches] / w.sigma_launch_primed_m
        np.testing.assert_array_equal(r[lay.launch_primed], q)
        first = ds.contraction.trials[0]
        np.testing.assert_array_equal(
            r[: frames[0]],
            (pred.contraction_m[0] - first.displacement_m)[::FRAME_STEP] * w.contraction_per_m,
        )


def test_causes_write_only_fields_the_model_reads(skeleton: Path) -> None:
    """Every cause applies to the typed run inputs (slotted: a misspelt field raises),
    and the dynamic model's own runs table is what it reads."""
    from host.models.causes import CATALOGUE, RunInputs

    model = DynamicModel(characterise(load_dataset(skeleton)))
    for name, cause in CATALOGUE.items():
        inp = RunInputs.of(model.runs, model.characterisation.dataset.rig.bore_area_m2)
        cause.apply(inp, {p.name: p.start for p in cause.params})
        assert inp.runs is model.runs, name
    inp = RunInputs.of(model.runs, 1.0)
    with pytest.raises(AttributeError):
        inp.shared.dead_volume = 1.0  # type: ignore[attr-defined]
