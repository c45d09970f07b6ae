"""The signature test's arithmetic and the discrepancy's noise estimates (fast checks).

The slow checks (a cause refused on data/foreign/null-a and on a bench dataset
whose launch heights carry an error no cause holds; every hidden effect's
signature shown; no discrepancy on the clean bench nulls) are in
tests/test_diagnose.py, on the pooled diagnoses.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from host.diagnose import discrepancy, signatures
from host.models.causes import CATALOGUE, EXTENSIONS
from host.models.causes.base import Permute, SignFlip
from host.models.dynamic.residuals import BLOCKS
from host.models.dynamic.runs import RunTable


def _runs() -> RunTable:
    """Two contraction blocks of 4 trials and two launch blocks of 3, in session order."""
    valve = np.array(["orifice"] * 4 + ["sofd"] * 4 + ["sofd"] * 6, dtype=object)
    setting = np.array([1e-3] * 4 + [32.0] * 4 + [0.0] * 3 + [64.0] * 3)
    n = setting.size
    pos = np.array([0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 0, 1, 2])
    seq = np.arange(n)
    return RunTable(
        is_launch=np.array([False] * 8 + [True] * 6),
        valve=valve,
        setting=setting,
        sequence=seq,
        block_pos=pos,
        session_frac=seq / (n - 1),
        p0_gauge_pa=np.full(n, 2e5),
        p0_measured=np.zeros(n, bool),
        payload_kg=np.where(np.arange(n) >= 8, 0.1, 0.0),
        t_end_s=np.zeros(n),
    )


def test_every_extension_states_a_testable_claim() -> None:
    for name in EXTENSIONS:
        sig = CATALOGUE[name].signature
        assert sig.placebo is not None, name
        assert sig.evidence and set(sig.evidence) <= set(BLOCKS), name
        assert set(sig.needs) <= set(BLOCKS), name
        assert CATALOGUE[name].comparable is not None, name
    for name in ("air_spring", "overshoot", "none"):
        assert CATALOGUE[name].signature.placebo is None


def test_gain_is_the_cost_a_linear_refit_saves() -> None:
    rng = np.random.default_rng(0)
    jac = rng.normal(size=(60, 4))
    col = rng.normal(size=60)
    r = rng.normal(size=60) + 0.7 * col
    basis = signatures._projector(jac)

    def refit_cost(a: np.ndarray) -> float:
        d, *_ = np.linalg.lstsq(a, r, rcond=None)
        rest = r - a @ d
        return float(rest @ rest)

    resid = r - basis @ (basis.T @ r)
    expected = refit_cost(jac) - refit_cost(np.column_stack([jac, col]))
    assert signatures._gain(col, resid, basis) == pytest.approx(expected, rel=1e-9)
    # a direction the others already span saves nothing
    assert signatures._gain(jac @ np.array([1.0, -2.0, 0.5, 3.0]), resid, basis) == pytest.approx(
        0.0, abs=1e-9
    )


def test_block_permutation_keeps_each_block_values_and_breaks_their_order() -> None:
    runs = _runs()
    rng = np.random.default_rng(1)
    blocks = signatures.block_ids(runs)
    assert blocks.tolist() == [0] * 4 + [1] * 4 + [2] * 3 + [3] * 3
    moved = False
    for _ in range(10):
        out = signatures._permuted_runs(runs, Permute("block_pos", "block"), rng)
        for b in np.unique(blocks):
            k = blocks == b
            assert sorted(out.block_pos[k]) == sorted(runs.block_pos[k])
        moved |= bool(np.any(out.block_pos != runs.block_pos))
        assert np.array_equal(out.setting, runs.setting)
    assert moved


def test_kind_permutation_exchanges_whole_blocks_within_their_kind() -> None:
    runs = _runs()
    rng = np.random.default_rng(2)
    seen = set()
    for _ in range(20):
        out = signatures._permuted_runs(runs, Permute("session_frac", "kind"), rng)
        # contraction runs take contraction values, launches launch values
        assert set(out.session_frac[:8]) <= set(runs.session_frac[:8])
        assert set(out.session_frac[8:]) <= set(runs.session_frac[8:])
        seen.add(tuple(np.round(out.session_frac[:4], 6)))
    assert len(seen) == 2  # the orifice block sat first or second


def test_sign_units() -> None:
    runs = _runs()
    per_block = signatures._sign_units(runs, SignFlip(runs="sofd", per="block"))
    assert per_block[:4].tolist() == [-1] * 4  # orifice runs keep their effect
    assert len(set(per_block[4:8])) == 1 and len(set(per_block[8:])) == 2
    per_run = signatures._sign_units(runs, SignFlip(runs="launch", per="run"))
    assert per_run[:8].tolist() == [-1] * 8 and len(set(per_run[8:])) == 6


def test_p_value_and_pass() -> None:
    t = signatures.SignatureTest("x", "", (), "", True, gain=5.0)
    t.placebo_gains = np.arange(39.0) * 0.1  # all below 5
    assert t.p == pytest.approx(1 / 40) and t.passed
    t.placebo_gains[:2] = 6.0  # two placebos at or above: p = 3/40 > 0.05
    assert t.p == pytest.approx(3 / 40) and not t.passed
    untestable = signatures.SignatureTest("x", "", (), "", False, reason="no rows")
    assert untestable.p is None and not untestable.passed


def _trial(t: np.ndarray, x: np.ndarray) -> SimpleNamespace:
    return SimpleNamespace(time_s=t, displacement_m=x, valve="sofd", setting=32.0)


def test_noise_estimates_read_the_scatter_not_the_stroke() -> None:
    rng = np.random.default_rng(3)
    t = np.linspace(0, 0.5, 400)
    stroke = 0.05 * np.exp(-(((t - 0.1) / 0.03) ** 2))  # smooth, fast motion
    jitter = 2e-4
    trials = [_trial(t, stroke + rng.normal(0, jitter, t.size)) for _ in range(5)]
    assert discrepancy._jitter_m(trials) == pytest.approx(jitter, rel=0.15)
    assert discrepancy._replicate_scatter_m(trials) == pytest.approx(jitter, rel=0.1)
    assert discrepancy._replicate_scatter_m(trials[:1]) is None
    # misfit beyond the noise: RMSE^2 = noise^2 + misfit^2
    assert discrepancy._excess(5.0, 3.0) == pytest.approx(4.0)
    assert discrepancy._excess(2.0, 3.0) == 0.0


@pytest.mark.parametrize("seed", [3, pytest.param(8, marks=pytest.mark.slow)])
def test_comparable_units_agree_with_the_foreign_worlds(tmp_path, seed: int) -> None:
    """Each cause's Comparable (host/models/causes) against the worlds' map from the
    catalogue's unit (truth.json): the same number for the same catalogue magnitude.
    The diagnosis never imports host.worlds; the two definitions meet only here."""
    import json

    from host.dataset import load_dataset
    from host.models.dynamic.characterisation import characterise
    from host.models.dynamic.model import DynamicModel
    from host.worlds import lab
    from host.worlds.effects import EFFECTS, to_comparable

    out = tmp_path / "w"
    effects = {name: float(np.mean(EFFECTS[name].realistic)) for name in EFFECTS}
    lab.generate(out, seed=seed, effects=effects, trials=3)
    truth = json.loads((out / "truth.json").read_text())
    runs = DynamicModel(characterise(load_dataset(out))).runs
    for name in EFFECTS:
        mapping = truth["effects"][name]["catalogue"]["to_comparable"]
        comp = CATALOGUE[name].comparable
        assert comp is not None and comp.unit == EFFECTS[name].unit, name
        for value in (0.0, 0.7, 2.0):
            assert comp.of(value, runs) == pytest.approx(to_comparable(mapping, value)), name


def test_a_parameter_at_a_bound_other_than_off_is_flagged() -> None:
    from host.diagnose.parameters import at_bounds

    drift = CATALOGUE["rack_drift"].params[0]  # 0..5 deg per launch, off at 0
    leak = CATALOGUE["blast_leak"].params[0]
    model = SimpleNamespace(params=(drift, leak))
    at_top = SimpleNamespace(model=model, theta=np.array([drift.upper, leak.lower]))
    flags = at_bounds(at_top, {drift.name, leak.name})
    # the drift ran to its upper bound; the leak sits at "off", which is not a flag
    assert [(f["parameter"], f["bound"]) for f in flags] == [(drift.name, "upper")]
    assert flags[0]["bound_value"] == pytest.approx(drift.reported(drift.upper))
    inside = SimpleNamespace(model=model, theta=np.array([0.5 * drift.upper, leak.start]))
    assert at_bounds(inside, {drift.name, leak.name}) == []


def test_launch_errors_off_the_end_stop_leave_out_the_stop_only() -> None:
    """The gain table's mean off the end stop: every angle but rig.toml's servo_min_deg."""
    from host.diagnose.gain import launch_errors

    angles = np.repeat([0.0, 40.0, 80.0], 2)
    measured = np.repeat([0.05, 0.10, 0.20], 2)
    predicted = measured * np.repeat([1.5, 0.9, 1.04], 2)
    e = launch_errors(measured, angles, predicted, end_stop_deg=0.0)
    assert e["mean_abs_percent"] == pytest.approx((50 + 10 + 4) / 3)
    assert e["mean_abs_percent_off_end_stop"] == pytest.approx(7.0)
    assert launch_errors(measured, angles, predicted)["mean_abs_percent_off_end_stop"] is None
    only = launch_errors(measured[:2], angles[:2], predicted[:2], end_stop_deg=0.0)
    assert only["mean_abs_percent_off_end_stop"] is None


def test_a_claim_about_the_opening_must_predict_held_out_openings() -> None:
    """Leave-one-angle-out breaks the covariate of a claim about the opening: such a
    cause passes only if the launches, each angle held out, come out no worse than
    without it, off the end stop where there is one (at the stop the seat sets the
    area, and each command re-seats it). A cause with no such claim, or a dataset
    without launches, carries no figure and is not held to it."""
    from host.diagnose.selection import Candidate, HeldOutOpenings
    from host.models.causes import CATALOGUE

    assert CATALOGUE["exhaust_restriction"].signature.opening
    assert CATALOGUE["blast_leak"].signature.opening
    assert not CATALOGUE["rack_drift"].signature.opening

    def cand(with_: float | None, without: float | None, off=(None, None)) -> Candidate:
        w = None if with_ is None else HeldOutOpenings(with_, off[0])
        wo = None if without is None else HeldOutOpenings(without, off[1])
        return Candidate("exhaust_restriction", 1, None, 0.0, 0.0, 1.0, 2.0, "trial",  # type: ignore[arg-type]
                         opening_error=w, opening_error_current=wo)  # fmt: skip

    assert cand(5.0, 5.4).predicts_openings
    assert cand(5.4, 5.4).predicts_openings
    assert not cand(10.6, 5.4).predicts_openings
    assert cand(None, None).predicts_openings
    # a gain at the end stop alone (its seat, drawn afresh at every command) is refused:
    # world 806079 (seed 2030): 7.4 -> 5.2 % over all angles, 1.6 -> 2.1 % off the stop
    assert not cand(5.2, 7.4, off=(2.1, 1.6)).predicts_openings
    assert cand(2.9, 7.2, off=(2.7, 5.3)).predicts_openings
    assert cand(5.0, 5.4, off=(None, None)).predicts_openings  # launched at the stop only
    # ... and a loss at the end stop alone is the seat's too: the bench's hidden exhaust
    # restriction, walked, 3.20 -> 3.31 % over all angles and 2.95 -> 2.56 % off the stop
    assert cand(3.31, 3.20, off=(2.56, 2.95)).predicts_openings
    assert not cand(3.31, 3.20, off=(2.96, 2.95)).predicts_openings
    assert cand(5.2, 7.4, off=(2.1, 1.6)).opening_errors == {
        "without": 7.4, "with": 5.2, "without_off_end_stop": 1.6, "with_off_end_stop": 2.1,
    }  # fmt: skip
