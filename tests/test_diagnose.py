"""host diagnose: unit checks, plus the hidden-effect, null and reference tests (slow).

The slow tests make datasets with the virtual bench (``host.bench.generate``)
and read its truth.json only to score the diagnosis; the library under test
never sees either.
"""

from __future__ import annotations

import numpy as np
import pytest
from diagnose_cases import (
    BENCH_EFFECTS,
    NULL_A,
    NULL_A_CASE,
    NULL_SEEDS,
    POOLED_KEY,
    REFERENCE,
    REFERENCE_CASE,
)

from host.diagnose.breakdown import (
    error_pattern,
    peak_speed_table,
    phase_labels,
    tracked_peak_speed_m_s,
)
from host.diagnose.crossval import held_out_residuals
from host.models.causes import CATALOGUE, EXTENSIONS, INHERENT


# --- fast ---------------------------------------------------------------------------
def test_catalogue_covers_inherent_dynamics_every_bench_effect_and_none() -> None:
    assert set(INHERENT) == {"air_spring", "overshoot"}
    assert set(BENCH_EFFECTS) <= set(EXTENSIONS)
    assert "none" in CATALOGUE
    for name, cause in CATALOGUE.items():
        assert cause.explanation and cause.signature, name
        assert cause.acts_on in {"contraction", "launch", "both"}
        # a candidate cause is one or two parameters, so its signature can be tested;
        # the inherent dynamics are part of every model compared and may hold more
        assert len(cause.params) <= (3 if cause.inherent else 2), name
        for p in cause.params:
            assert p.lower <= p.default <= p.upper and p.unit, (name, p.name)


def test_reported_units_go_through_the_report_map() -> None:
    """The restriction is fitted as (A_bore / A_open)^2 - 1 and reported as the fraction
    blocked; the map and its inverse agree and the sd goes through the local slope."""
    from host.models.causes.exhaust_restriction import CAUSE, fraction_blocked, inv2_excess

    p = CAUSE.magnitude_param
    assert p.reported(p.default) == 0.0
    for f in (0.1, 0.5, 0.737, 0.9):
        k = inv2_excess(f)
        assert p.reported(k) == pytest.approx(f)
        assert fraction_blocked(k) == pytest.approx(f)
        slope = (fraction_blocked(k * 1.0001) - fraction_blocked(k * 0.9999)) / (2e-4 * k)
        assert p.reported_sd(k, 1e-3 * k) == pytest.approx(1e-3 * k * slope, rel=1e-3)
    assert p.reported(p.upper) == pytest.approx(0.95)


def test_phases_follow_the_measured_stroke() -> None:
    from host.dataset import Trial

    t = np.linspace(0, 0.2, 200)
    x = 0.03 * np.exp(-t / 0.02) - 0.01 * np.sin(np.clip(t - 0.03, 0, None) * 40) * (t > 0.03)
    lab = phase_labels(Trial("sofd", 64.0, 1, t, x, 1, 2))
    assert lab[0] == "onset"
    assert "main_stroke" in set(lab)
    assert set(lab[x < 0]) == {"past_rest"}
    assert lab[-1] in {"rebound", "past_rest"}


def test_tracked_peak_speed_reads_through_the_marker_jitter() -> None:
    """A stroke at 1.5 m/s with 0.2 mm jitter at 960 fps: one frame's difference
    would read up to ~0.7 m/s high, five frames stay within 0.15 m/s."""
    from host.dataset import Trial

    rng = np.random.default_rng(3)
    t = np.arange(0, 0.05, 1 / 960)
    x = np.maximum(0.045 - 1.5 * t, 0.0) + rng.uniform(-2e-4, 2e-4, t.size)
    v = tracked_peak_speed_m_s(Trial("orifice", 1e-3, 1, t, x, 1, 2))
    assert 1.5 <= v <= 1.65
    one = np.max(np.abs(np.diff(x)) * 960)
    assert one > v  # what the five frames are for
    assert np.isnan(tracked_peak_speed_m_s(Trial("orifice", 1e-3, 1, t[:4], x[:4], 1, 2)))


def test_peak_speed_table_pairs_each_meter_with_the_model() -> None:
    from types import SimpleNamespace

    from host.dataset import Trial

    t = np.arange(0, 0.1, 1 / 960)
    trials = {
        r: [Trial("orifice", r, k, t, np.maximum(0.04 - v * t, 0), k, 2) for k in (1, 2)]
        for r, v in ((0.5e-3, 0.5), (2e-3, 2.0))
    }
    contraction = SimpleNamespace(
        settings=lambda valve: sorted(trials), select=lambda valve, r: trials[r]
    )
    rows = peak_speed_table(SimpleNamespace(contraction=contraction), lambda r: 250.0 * r)  # type: ignore[arg-type]
    assert [r["radius_mm"] for r in rows] == pytest.approx([0.5, 2.0])
    assert [r["tracked_peak_m_s"] for r in rows] == pytest.approx([0.5, 2.0])
    assert [r["tracked_over_model"] for r in rows] == pytest.approx([4.0, 4.0])
    assert [r["trials"] for r in rows] == [2, 2]


def test_one_step_held_out_is_exact_for_a_linear_model() -> None:
    """For linear least squares the Gauss-Newton step is the exact refit."""
    from types import SimpleNamespace

    rng = np.random.default_rng(0)
    a = rng.normal(size=(60, 3))
    y = a @ np.array([1.0, -2.0, 0.5]) + rng.normal(0, 0.1, 60)
    beta = np.linalg.lstsq(a, y, rcond=None)[0]
    r = a @ beta - y
    groups = np.repeat(np.arange(6), 10)
    model = SimpleNamespace(bounds=lambda: (np.full(3, -10.0), np.full(3, 10.0)))
    fake = SimpleNamespace(jac_fit=a, residual_fit=r, theta=beta, model=model)
    ho = held_out_residuals(fake, groups)  # type: ignore[arg-type]
    for g in range(6):
        keep = groups != g
        b = np.linalg.lstsq(a[keep], y[keep], rcond=None)[0]
        np.testing.assert_allclose(ho[~keep], a[~keep] @ b - y[~keep], atol=1e-6)


def test_walked_held_out_follows_a_nonlinear_refit() -> None:
    """Where the fit is curved the linearised step misses the refit; the walk, simulated
    step by step, must land nearer it and never raise the kept rows' cost.

    A logistic rise whose turn sits in the last fold: held out, its rate is pinned only
    by the shoulder, and the linear step extrapolates the held-out rows far off.
    """
    from types import SimpleNamespace

    from scipy.optimize import least_squares

    x = np.linspace(0.0, 1.0, 60)
    groups = np.repeat(np.arange(6), 10)
    lo, hi = np.array([0.0, 0.0, 0.005]), np.array([5.0, 2.0, 1.0])

    def curve(th: np.ndarray) -> np.ndarray:
        return th[0] / (1.0 + np.exp(-(x - th[1]) / th[2]))

    y = curve(np.array([1.0, 0.85, 0.03])) + np.random.default_rng(1).normal(0, 0.02, x.size)

    def resid(th: np.ndarray) -> np.ndarray:
        return curve(th) - y

    th = least_squares(resid, [0.8, 0.8, 0.05], bounds=(lo, hi)).x
    jac = np.column_stack([(resid(th + 1e-7 * e) - resid(th)) / 1e-7 for e in np.eye(3)])
    model = SimpleNamespace(bounds=lambda: (lo, hi))
    fake = SimpleNamespace(jac_fit=jac, residual_fit=resid(th), theta=th, model=model)
    linear = held_out_residuals(fake, groups)  # type: ignore[arg-type]
    seen: list[np.ndarray] = []

    def simulate(theta: np.ndarray) -> np.ndarray:
        seen.append(theta)
        return resid(theta)

    walked = held_out_residuals(fake, groups, simulations=8, simulate=simulate)  # type: ignore[arg-type]
    assert len(seen) == 6 * 8
    assert all(np.all(t >= lo) and np.all(t <= hi) for t in seen)
    for g in range(6):
        out = groups == g
        refit = least_squares(lambda t, k=~out: resid(t)[k], th, bounds=(lo, hi)).x
        exact = resid(refit)[out]
        err_linear = np.abs(linear[out] - exact).max()
        err_walked = np.abs(walked[out] - exact).max()
        assert err_walked <= err_linear + 1e-9
    # the fold that holds the turn: the linear step is off by about the residual itself
    out = groups == 5
    refit = least_squares(lambda t: resid(t)[~out], th, bounds=(lo, hi)).x
    exact = resid(refit)[out]
    assert np.abs(linear[out] - exact).max() > 0.1
    assert np.abs(walked[out] - exact).max() < 0.3 * np.abs(linear[out] - exact).max()


def test_screen_projection_is_the_cost_after_a_linear_refit() -> None:
    """The screen scores a residual by what the current parameters cannot absorb: the
    projector must equal the residual cost of an exact linear least-squares re-fit,
    hold parameters at a bound fixed, and survive a rank-deficient Jacobian."""
    from types import SimpleNamespace

    from host.diagnose.selection import _refit_projector

    rng = np.random.default_rng(1)
    a = rng.normal(size=(80, 4))
    a[:, 2] = 2.0 * a[:, 1]  # a perfectly confounded pair
    theta = np.array([0.5, 0.5, 0.5, 0.0])  # the last one sits on its lower bound
    model = SimpleNamespace(bounds=lambda: (np.zeros(4), np.ones(4)))
    project = _refit_projector(SimpleNamespace(jac_fit=a, theta=theta, model=model))
    for _ in range(5):
        r = rng.normal(size=80)
        d = np.linalg.lstsq(a[:, :3], r, rcond=None)[0]
        rest = r - a[:, :3] @ d
        assert project(r) == pytest.approx(float(rest @ rest), rel=1e-9)
    # a residual the parameters can fully absorb costs nothing after the re-fit
    assert project(a[:, :3] @ np.array([1.0, -1.0, 3.0])) == pytest.approx(0.0, abs=1e-18)
    # the column at its bound is not re-fitted: its direction stays in the cost
    assert project(a[:, 3]) > 0.5 * float(a[:, 3] @ a[:, 3])


def test_a_cause_the_screen_is_blind_to_is_fitted_whatever_its_score() -> None:
    """A round fits its screen's best three and, beyond them, every cause that declares
    the screen blind to it (a muffler on foreign world 563308, seed 2038, scored 0.00
    at every magnitude, and its fit found 0.944 blocked against a truth of 0.935)."""
    from host.diagnose.selection import SCREEN_KEEP, to_fit
    from host.models.causes import CATALOGUE, EXTENSIONS

    blind = [n for n in EXTENSIONS if CATALOGUE[n].screen_blind]
    assert blind == ["exhaust_restriction"]
    scores = {n: float(len(EXTENSIONS) - i) for i, n in enumerate(EXTENSIONS)}
    scores["exhaust_restriction"] = 0.0  # the screen's worst
    chosen = to_fit(scores)
    best = sorted((n for n in scores if n != "exhaust_restriction"), key=lambda n: -scores[n])
    assert chosen == [*best[:SCREEN_KEEP], "exhaust_restriction"]
    # among the best already: fitted once, in its place
    scores["exhaust_restriction"] = 100.0
    assert to_fit(scores) == ["exhaust_restriction", *best[: SCREEN_KEEP - 1]]
    # a cause the screen sees is still cut by its score
    assert "blast_leak" not in to_fit({**scores, "blast_leak": -1.0})
    assert to_fit({"rack_drift": 1.0, "softening": 2.0}, keep=1) == ["softening"]


def test_a_cause_is_accepted_only_if_its_profile_interval_excludes_off(monkeypatch) -> None:
    """The covariance interval is a pre-filter; the round's passing candidates are then
    profiled in BIC order and the first whose profile interval excludes off is accepted.
    One whose profile reaches off (world 695477, seed 2037: a supply droop of 5.5
    [0, 9.4] kPa accepted on its covariance interval) is refused and reported so."""
    import numpy as np

    from host.diagnose import selection
    from host.diagnose.selection import Candidate, ranking
    from host.models.dynamic.profile import Profile

    def prof(lo: float, hi: float, value: float) -> Profile:
        return Profile((lo, hi), value, (lo == 0.0, False), (), None, (), np.zeros(1), 1.0, 1.0)

    profiles = {"supply_droop": prof(0.0, 9.4e3, 5.5e3), "rack_drift": prof(0.38, 1.04, 0.72)}
    seen = []

    def fake_profile(result, name, *, jobs=1):
        seen.append(name)
        return profiles["supply_droop" if name == "supply_droop_pa" else "rack_drift"]

    monkeypatch.setattr(selection, "profile_ci95", fake_profile)

    def cand(name: str, bic: float, rnd: int = 2) -> Candidate:
        return Candidate(name, rnd, None, bic, 0.0, 1.0, 2.0, "trial")  # type: ignore[arg-type]

    droop, rack = cand("supply_droop", -30.0), cand("rack_drift", -20.0)
    other = cand("softening", 5.0)
    # a negative BIC passes every other condition here; the profile decides the rest
    monkeypatch.setattr(Candidate, "fits_better", property(lambda self: self.bic < 0))
    monkeypatch.setattr(Candidate, "signature_passed", property(lambda self: True))
    assert droop.profile_excludes_off is None and droop.passes  # not profiled yet
    said: list[str] = []
    best = selection._profiled_best([other, rack, droop], said.append, 1)
    assert best is rack and seen == ["supply_droop_pa", "rack_drift_deg"]  # in BIC order
    assert droop.profile_excludes_off is False and not droop.passes
    assert rack.profile_excludes_off is True and rack.passes
    assert other.profile is None  # it did not pass: never profiled
    assert any("supply_droop refused: its profile interval [0, 9.4] reaches off" in m for m in said)
    # nothing passes once the profiles refuse them all
    profiles["rack_drift"] = prof(0.0, 1.04, 0.72)
    assert selection._profiled_best([cand("rack_drift", -20.0)], said.append, 1) is None
    # the report shows the candidate whose profile refused it, not its first-round one
    first = cand("supply_droop", 2.0, rnd=1)
    sel = selection.SelectionResult(None, None, ["rack_drift"], [first, droop, rack], None, {})  # type: ignore[arg-type]
    assert ranking(sel) == [rack, droop]


def test_refusals_name_each_failed_condition_with_its_figure() -> None:
    from host.diagnose.causes import REFUSAL_CONDITIONS, refusals

    passing = {
        "delta_bic": -20.0,
        "held_out_error_removed_percent": 12.0,
        "fits_better": True,
        "excludes_off": True,
        "signature_test": {"testable": True, "passed": True, "gain": 3.0, "p": 0.025,
                           "alpha": 0.05},
        "predicts_openings": True,
        "launch_error_angle_held_out_percent": None,
    }  # fmt: skip

    def codes(**change: object) -> list[str]:
        return [r["condition"] for r in refusals({**passing, **change})]

    # met every condition: only another cause's lower BIC can have kept it out
    assert codes() == ["round"]
    assert codes(delta_bic=None, screen_score=0.0) == ["screen"]
    assert codes(fits_better=False, held_out_error_removed_percent=-2.9) == ["held_out"]
    assert codes(fits_better=False, delta_bic=-3.9) == ["bic"]
    assert codes(fits_better=False, excludes_off=False) == ["interval"]
    assert codes(fits_better=False) == ["interval"]  # a diagnosis without excludes_off
    untestable = {"testable": False, "passed": False, "reason_untestable": "no primed rows"}
    assert codes(signature_test=untestable) == ["signature_untestable"]
    shown = {"testable": True, "passed": False, "gain": 1.0, "p": 0.275, "alpha": 0.05}
    assert codes(signature_test=shown) == ["signature"]
    opening = {"without": 2.61, "with": 4.66, "without_off_end_stop": 1.94,
               "with_off_end_stop": 2.01}  # fmt: skip
    refused = refusals(
        {**passing, "predicts_openings": False, "launch_error_angle_held_out_percent": opening}
    )
    assert refused == [
        {
            "condition": "openings",
            "why": "predicts the launches at a held-out angle worse off the end stop "
            "(1.94 -> 2.01 %)",
        }
    ]
    # the covariance interval excluded off, the profile (what is reported) did not
    profile = refusals({**passing, "profile_excludes_off": False, "ci95_profile": [0.0, 9.41]})
    assert profile == [
        {"condition": "interval", "why": "its 95 % profile interval [0, 9.41] reaches off"}
    ]
    assert codes(profile_excludes_off=True) == ["round"]
    several = codes(fits_better=False, delta_bic=7.3, signature_test=shown, predicts_openings=False)
    assert several == ["bic", "signature", "openings"]
    every = {"screen", "held_out", "bic", "interval", "signature_untestable", "signature",
             "openings", "round"}  # fmt: skip
    assert set(REFUSAL_CONDITIONS) == every


def test_error_pattern_signs() -> None:
    rows = [
        {"angle_deg": 16.0 * p / 10, "percent_open": p, "error_percent": e}
        for p, e in ((0, 16.0), (20, 24.0), (40, -28.0), (60, -11.0), (80, -1.0), (100, -9.0))
    ]
    pat = error_pattern(rows)
    assert pat["over_predicts_low"] and pat["under_predicts_high"]


# --- slow: datasets from the virtual bench ---------------------------------------------
@pytest.fixture(scope="session")
def pooled_diagnoses(request: pytest.FixtureRequest) -> dict:
    """Every diagnosis the selected slow tests read (tests/diagnose_cases.py): started
    in the background when collection finished (conftest.py), awaited here.

    Keys: the effect's name -> (magnitude, seed, truth, diagnosis), REFERENCE_CASE
    -> {doc, files, same} (``host diagnose`` run as a user runs it), ("null", seed) ->
    the causes accepted there."""
    pooled = request.config.stash[POOLED_KEY]
    return pooled.results(request.session.items)


@pytest.mark.slow
@pytest.mark.parametrize("effect", BENCH_EFFECTS)
def test_hidden_effect_is_named_first(effect: str, pooled_diagnoses: dict) -> None:
    mag, seed, truth, doc = pooled_diagnoses[effect]
    first = doc["causes"][0]
    assert first["name"] == effect and first["accepted"], (effect, mag, seed, doc["accepted"])
    paper = doc["gain"]["paper"]["launch"]["mean_abs_percent"]
    extended = doc["gain"]["dynamic_with_causes"]["launch"]["mean_abs_percent"]
    assert extended <= 0.5 * paper
    true = truth["effects"][effect]
    lo, hi = first["ci95"] or (first["magnitude"], first["magnitude"])
    found = lo <= true <= hi or abs(first["magnitude"] - true) <= 0.3 * true
    assert found, (first, true)
    # accepted because the data show its signature: it beat every placebo but one
    sig = first["evidence"]["signature_test"]
    assert sig["testable"] and sig["passed"], sig
    # a claim about the opening predicts the launches at an angle held out no worse
    # than the model without it, off the end stop, where the opening and not the gate's
    # re-seated seat sets the area; other causes carry no such figure
    opening = first["evidence"]["launch_error_angle_held_out_percent"]
    from host.models.causes import CATALOGUE

    if CATALOGUE[effect].signature.opening:
        assert opening["with_off_end_stop"] <= opening["without_off_end_stop"], opening
    else:
        assert opening is None
    assert first["evidence"]["predicts_openings"]
    assert first["evidence"]["refused_because"] == []
    # a cause the screen is blind to is fitted in every round whatever its score, and
    # says why; the others carry no reason
    fitted = [c for c in doc["causes"] if c["magnitude"] is not None]
    assert "exhaust_restriction" in {c["name"] for c in fitted}
    for c in fitted:
        assert c["evidence"]["screen_blind"] == CATALOGUE[c["name"]].screen_blind, c["name"]
    # an accepted cause leaves no discrepancy beyond the noise
    assert not doc["discrepancy"]["present"], doc["discrepancy"]["statement"]
    # a named cause's interval is its profile (docs/DIAGNOSE.md, section 4-5)
    assert first["evidence"]["ci95_method"] == "profile"
    assert first["evidence"]["profile_open_ends"] == [False, False]
    assert any(p["ci95"] == first["ci95"] for p in first["parameters"])  # the magnitude's
    from types import SimpleNamespace

    from host.diagnose.report import markdown

    page = markdown(SimpleNamespace(doc=doc), [])  # type: ignore[arg-type]
    row = next(line for line in page.splitlines() if line.startswith(f"| 1 | `{effect}` |"))
    assert row.split(" | ")[4].endswith("(profile)"), row
    # the report shows a claim about the opening against the held-out openings
    if opening:  # (other fitted candidates about the opening may be listed there too)
        _, heading, openings = page.partition("## Held-out openings")
        assert heading and f"| `{effect}` | " in openings.split("\n## ")[0]


@pytest.mark.slow
def test_null_datasets_accept_no_bench_effect(pooled_diagnoses: dict) -> None:
    """Ten seeds without a hidden effect: no bench effect may be accepted (FP rate 0)."""
    assert len(NULL_SEEDS) >= 10
    false = [(seed, c) for seed in NULL_SEEDS for c in pooled_diagnoses["null", seed]["accepted"]]
    assert false == []
    # a clean bench dataset is fitted within its own noise: no discrepancy to report
    present = [
        (seed, pooled_diagnoses["null", seed]["discrepancy"]["statement"])
        for seed in NULL_SEEDS
        if pooled_diagnoses["null", seed]["discrepancy"]["present"]
    ]
    assert present == []


@pytest.mark.slow
@pytest.mark.skipif(not NULL_A.is_dir(), reason="data/foreign/null-a not present")
def test_foreign_null_names_no_cause_and_reports_the_discrepancy(pooled_diagnoses: dict) -> None:
    """A rig we did not build, nothing hidden: its misfit lowers a cause's cost (the
    premise: before the signature test, rack_drift was named here), and the signature
    test refuses every such cause; what is left is reported as a discrepancy."""
    doc = pooled_diagnoses[NULL_A_CASE]
    assert doc["accepted"] == []
    fitted = [c for c in doc["causes"] if c["evidence"].get("signature_test")]
    better = [c for c in fitted if c["evidence"]["fits_better"]]
    assert better, "no cause lowers the cost here any more: the refusal is not tested"
    for c in better:
        assert not c["evidence"]["signature_test"]["passed"], c["name"]
        refused = {r["condition"] for r in c["evidence"]["refused_because"]}
        assert refused & {"signature", "signature_untestable"}, (c["name"], refused)
    # every cause not accepted says which condition of the rule refused it
    from host.diagnose.causes import REFUSAL_CONDITIONS

    for c in doc["causes"]:
        codes = {r["condition"] for r in c["evidence"]["refused_because"]}
        assert codes and codes <= set(REFUSAL_CONDITIONS), (c["name"], codes)
    disc = doc["discrepancy"]
    assert disc["present"] and disc["contraction_beyond_noise"]
    assert disc["contraction"]["misfit_over_noise"] > 1.0
    assert disc["where"]["contraction_groups"]
    assert disc["closest"] in {c["name"] for c in fitted}
    from types import SimpleNamespace

    from host.diagnose.report import markdown, summary_line

    assert "unexplained discrepancy" in summary_line(doc)
    page = markdown(SimpleNamespace(doc=doc), ["discrepancy.png"])  # type: ignore[arg-type]
    assert "## Unexplained discrepancy" in page and "![discrepancy.png]" in page
    assert "Why the others were not accepted:" in page
    assert "## Signature tests" in page


@pytest.mark.slow
@pytest.mark.skipif(not REFERENCE.is_dir(), reason="data/reference not present")
def test_reference_attributes_the_error_to_inherent_dynamics(pooled_diagnoses: dict) -> None:
    ref = pooled_diagnoses[REFERENCE_CASE]
    # the CLI wrote the report, its figures and diagnosis.json, which is what --json printed
    figures = [
        "contractions.png",
        "discrepancy.png",
        "launch.png",
        "peak_speed.png",
        "residuals.png",
    ]
    assert ref["files"] == sorted(["diagnosis.json", "report.md", "selection.png", *figures])
    assert ref["same"]
    doc = ref["doc"]
    dyn = doc["gain"]["dynamic"]["launch"]
    assert dyn["mean_abs_percent"] <= 3.0
    # no hidden effect: every SOFD angle's area in use agrees with its drop test
    # within the drop test's own scatter, and the report shows the comparison
    gates = doc["gate_areas"]
    assert [g["angle_deg"] for g in gates] == [0.0, 32.0, 64.0, 96.0, 128.0, 160.0]
    assert all(abs(g["z"]) < 3.0 for g in gates), gates
    from types import SimpleNamespace

    from host.diagnose.report import markdown

    page = markdown(SimpleNamespace(doc=doc), [])  # type: ignore[arg-type]
    assert "## SOFD areas in use against the drop test" in page
    assert f"| 32 | {gates[1]['area_change_percent']:+.1f} |" in page
    assert [c for c in doc["accepted"] if c in BENCH_EFFECTS] == []
    # why the paper model falls short on bench data: the quasi-static curve that
    # matches a meter's stroke timing moves 2.1-6 times slower than the tracked tube
    speeds = doc["where_wrong"]["paper"]["peak_speed"]
    assert len(speeds) == 8
    assert all(r["tracked_over_model"] > 1.5 for r in speeds), speeds
    assert "## Peak contraction speed: paper model against the tracked strokes" in page
    att = doc["attribution"]
    # the half of the paper's pattern the bench reproduces: under-prediction at high
    # openings, which the dynamic model's overshoot past rest length removes
    assert att["paper_under_predicts_high_openings"]
    assert "overshoot" in att["attributed_to"]
    assert abs(att["dynamic_high_mean_error_percent"]) < 0.25 * abs(
        att["paper_high_mean_error_percent"]
    )
    if att["paper_over_predicts_low_openings"]:
        assert set(att["attributed_to"]) == {"air_spring", "overshoot"}
    else:
        pytest.xfail(
            "the paper model under-predicts the bench's low openings instead of "
            f"over-predicting them (docs/DIAGNOSE.md, Known limits): {att}"
        )
