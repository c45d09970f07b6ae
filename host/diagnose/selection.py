"""Forward selection of causes: accept one only if held-out error AND BIC both fall
AND the data show the cause's own signature (and a claim about the opening predicts
the openings it was not fitted to).

Each round tries every remaining cause of the catalogue as an extension of the
current model (warm-started from its fit), and keeps the one with the lowest
BIC among those that also lower the cross-validated error, exclude "off" from
their interval and pass their signature's placebo test
(:mod:`host.diagnose.signatures`: a cost gain is not yet evidence of the cause). A cause
whose claim is about how strokes vary with the opening (``Signature.opening``: an
exhaust restriction, a blast leak) must also predict the launches with each angle held
out no worse than the model it extends, over the angles off the end stop:
leave-one-angle-out is the fold that breaks its covariate, a restriction that only
re-shapes the fit in-sample predicts a held-out opening worse, and at the end stop the
gate's seat, drawn afresh at every command, sets the area instead of the opening
(docs/DIAGNOSE.md, sections 3a and 3d). Drift-type causes
are cross-validated with blocks of consecutive sequence numbers, the others
leave one trial out; the current model is scored with the same folds. The BIC
uses the effective sample size of the base fit, fixed for all comparisons, so
that no candidate gains by changing its own noise estimate. p-values are not
used: residuals in time are autocorrelated and a p-value would count every
frame as independent evidence.

The diagnosis's ``selection`` section is built here (:func:`selection_report`),
its ``causes`` section beside it (:mod:`host.diagnose.causes`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from host.diagnose.crossval import cv_score
from host.diagnose.gain import held_out_heights_m, launch_errors
from host.diagnose.signatures import ALPHA, SignatureTest, signature_test
from host.jobs import Task, run_all
from host.models.causes import CATALOGUE, EXTENSIONS
from host.models.dynamic.fitting import (
    FitResult,
    fit,
    fit_multistart,
    lowest_cost,
    multistart_starts,
)
from host.models.dynamic.profile import Profile, profile_ci95
from host.models.dynamic.residuals import Selection, Weights, bic_of, residual_vector

MAX_CAUSES = 3
BIC_STRONG = 6.0
"""A cause must lower the BIC by more than 6: "strong" evidence on Kass and Raftery's
(1995) conventional scale for 2 ln(Bayes factor). A mere decrease (the textbook
rule) lets the model's own structural residuals pass for a cause on data with
none (docs/DIAGNOSE.md, section 3)."""
SCREEN_KEEP = 3
"""Candidates fully fitted per round: the best by the linearised score (see :func:`score`)."""
SCREEN_FRACTIONS = (0.005, 0.02, 0.08, 0.3)
"""Magnitudes tried by the screen, as fractions of each cause's range (:func:`score`)."""


def _off_excluded(name: str, value: float, lower_end: float | None) -> bool:
    """A cause's magnitude at ``value`` with an interval from ``lower_end`` excludes
    off: pinned at the top of its range, or the interval starts above off."""
    p = CATALOGUE[name].magnitude_param
    tol = 1e-6 * (p.upper - p.lower)
    if p.upper - value < tol:
        return True
    return lower_end is not None and lower_end > p.default + tol


@dataclass
class Candidate:
    """One candidate cause tried in one round."""

    name: str
    round: int
    result: FitResult
    bic: float
    bic_current: float
    cv: float
    cv_current: float
    scheme: str
    signature: SignatureTest | None = None
    opening_error: HeldOutOpenings | None = None  # leave-one-angle-out launch error
    opening_error_current: HeldOutOpenings | None = None  # the same of the model it extends
    profile: Profile | None = None  # its magnitude's profile, taken once it would be accepted

    @property
    def d_bic(self) -> float:
        return self.bic - self.bic_current

    @property
    def cv_gain(self) -> float:
        """Fraction of the current held-out error the cause removes."""
        return 1.0 - self.cv / self.cv_current if self.cv_current > 0 else 0.0

    @property
    def excludes_off(self) -> bool:
        """The magnitude's 95 % interval excludes the "off" value of the cause."""
        p = CATALOGUE[self.name].magnitude_param
        ci = self.result.ci95(p.name)
        return _off_excluded(self.name, self.result.value(p.name), ci[0] if ci else None)

    @property
    def profile_excludes_off(self) -> bool | None:
        """The magnitude's *profile* interval excludes "off" (None before it is taken).

        The covariance interval of :attr:`excludes_off` is the quadratic picture at
        the optimum; along a flat, curved valley the profile can reach "off" where
        the quadratic does not, and the profile is the interval the diagnosis
        reports. A cause is accepted only when the interval it reports excludes off.
        """
        if self.profile is None:
            return None
        return _off_excluded(self.name, self.profile.value, self.profile.ci95[0])

    @property
    def fits_better(self) -> bool:
        """The cost side of acceptance: held-out error and BIC fall, "off" excluded."""
        return self.cv < self.cv_current and self.d_bic < -BIC_STRONG and self.excludes_off

    @property
    def signature_passed(self) -> bool:
        return self.signature is not None and self.signature.passed

    @property
    def predicts_openings(self) -> bool:
        """A cause whose claim is about the opening (``Signature.opening``) predicts the
        launches at an angle held out no worse than the model it extends, over the
        angles off the end stop (over all angles where there is no stop or no other
        angle). At the stop the gate's seat sets the area, drawn afresh at every
        command, so the stop's held-out launches are predicted with another block's
        seat, and their error is the seat's, not the opening's (docs/DIAGNOSE.md,
        section 3d). Any other cause, or a dataset without launches, has nothing to
        show here."""
        w, wo = self.opening_error, self.opening_error_current
        if w is None or wo is None:
            return True
        if w.off_end_stop_percent is None or wo.off_end_stop_percent is None:
            return w.all_percent <= wo.all_percent
        return w.off_end_stop_percent <= wo.off_end_stop_percent

    @property
    def opening_errors(self) -> dict[str, float | None] | None:
        """``{without, with, without_off_end_stop, with_off_end_stop}``: the
        leave-one-angle-out launch errors behind :attr:`predicts_openings`
        (diagnosis.json); None where none was taken."""
        w, wo = self.opening_error, self.opening_error_current
        if w is None or wo is None:
            return None
        return {
            "without": wo.all_percent,
            "with": w.all_percent,
            "without_off_end_stop": wo.off_end_stop_percent,
            "with_off_end_stop": w.off_end_stop_percent,
        }

    @property
    def passes(self) -> bool:
        """Accepted if chosen: it fits better AND the data show its signature (and, for a
        claim about the opening, it predicts held-out openings no worse)."""
        return (
            self.fits_better
            and self.signature_passed
            and self.predicts_openings
            and self.profile_excludes_off is not False
        )


@dataclass
class SelectionResult:
    base: FitResult
    final: FitResult
    accepted: list[str]
    candidates: list[Candidate] = field(default_factory=list)
    reference_weights: Weights | None = None
    scores: dict[int, dict[str, float]] = field(default_factory=dict)


def _bic(result: FitResult, w: Weights) -> float:
    return bic_of(result.prediction, result.model, w, len(result.theta))


CANDIDATE_NFEV = 20


def _warm_start(current: FitResult, causes: tuple[str, ...]) -> tuple:
    """The extended model, started at the current optimum with the new cause just off.

    Starting at the nested model's optimum (the cause's parameters a hair above
    "off") and polishing all parameters jointly means the candidate's cost can
    only go down: a candidate never loses to the model it extends by landing in
    another basin.
    """
    model = current.model.with_causes(causes)
    theta = np.array([p.default + 1e-3 * (p.upper - p.lower) for p in model.params])
    prev = dict(zip(current.names, current.theta, strict=True))
    for i, name in enumerate(model.names):
        if name in prev:
            theta[i] = prev[name]
    return model, theta


def _candidate_tasks(current: FitResult, name: str) -> list[Task]:
    """The fits that make a candidate's result: a warm start, then the cold starts.

    The warm start (the cause just off at the nested optimum, all parameters
    polished) cannot lose to the nested model. But a cause that the base
    parameters partly absorb has its optimum in another basin, which a polish
    from the nested optimum does not reach (docs/DIAGNOSE.md, section 3,
    "Starting points"). So the extended model is also fitted from the same
    starting points as the base (:func:`multistart_starts`, the cause at its
    start value); :func:`_candidate_pick` keeps the lowest cost. Every fit is
    independent, so a round's fits run at once (:mod:`host.jobs`).
    """
    model, theta0 = _warm_start(current, (*current.model.causes, name))
    warm: Task = (fit, (model,), {"theta0": theta0, "staged": False, "max_nfev": CANDIDATE_NFEV})
    p = CATALOGUE[name].magnitude_param
    starts = multistart_starts(model, fixed={p.name: p.start})
    return [warm, *((fit, (model,), {"theta0": th}) for th in starts)]


def _candidate_pick(results: list[FitResult]) -> FitResult:
    """The candidate's fit from :func:`_candidate_tasks`' results: the cold starts'
    lowest cost, unless the warm start is at least as low."""
    warm, cold = results[0], lowest_cost(results[1:])
    return cold if cold.cost < warm.cost else warm


def score(
    current: FitResult, name: str, project: Callable[[np.ndarray], float] | None = None
) -> float:
    """Cost reduction of the best magnitude on a coarse grid, the others re-fitted linearly.

    A cheap screen (four simulations per cause): the cause's magnitude is set
    to 0.5, 2, 8 and 30 % of its range with every other parameter at the
    current optimum, and each residual vector is projected off the span of
    the current fit's Jacobian (:func:`_refit_projector`): that is the cost
    after a Gauss-Newton re-fit of the other parameters, so a cause is scored
    by what the current parameters cannot absorb. The largest drop of that
    cost is the score.

    Why not simpler screens (docs/DIAGNOSE.md, section 3): a local
    (linearised) score test mis-ranks causes whose true magnitude is far from
    zero, because the current parameters absorb the first-order part of such a
    cause; holding the other parameters fixed mis-ranks a cause the current fit
    has partly imitated (any more of it raises the cost). The score only
    orders the candidates; acceptance is always decided on the full fit. A cause
    the current parameters absorb along a curved trade is invisible to any
    linearised re-fit; it says why (``Cause.screen_blind``) and is fitted in
    every round whatever its score (:func:`forward_select`).
    """
    drops = screen_drops(current, name, project)
    return max([0.0, *(max(held, refit) for _, held, refit in drops if held is not None)])


def screen_drops(
    current: FitResult,
    name: str,
    project: Callable[[np.ndarray], float] | None = None,
    fractions: tuple[float, ...] = SCREEN_FRACTIONS,
) -> list[tuple[float, float | None, float | None]]:
    """What :func:`score` takes its maximum of: at each fraction of the cause's range,
    ``(magnitude, held, refit)``: the cost drop from the cause off with every other
    parameter at the current optimum, and after the linear re-fit of them (None
    where the simulation failed). benchmarks/screen_check.py prints it over a
    wider grid."""
    model, theta0 = _warm_start(current, (*current.model.causes, name))
    p = CATALOGUE[name].magnitude_param
    i = model.names.index(p.name)
    w = current.fit_weights
    sel = Selection.all(model)
    project = project or _refit_projector(current)
    th = theta0.copy()
    th[i] = p.default
    r0 = residual_vector(model, model.predict(th), w, sel)
    c0, c0_refit = float(r0 @ r0), project(r0)
    out: list[tuple[float, float | None, float | None]] = []
    for frac in fractions:
        th[i] = p.default + frac * (p.upper - p.lower)
        r = residual_vector(model, model.predict(th), w, sel)
        if r.size == r0.size and np.all(np.isfinite(r)):
            out.append((float(th[i]), c0 - float(r @ r), c0_refit - project(r)))
        else:
            out.append((float(th[i]), None, None))
    return out


def _refit_projector(current: FitResult) -> Callable[[np.ndarray], float]:
    """``r -> |r - J d|^2`` minimised over ``d``: the cost after a linear re-fit.

    ``J`` is the current fit's Jacobian (fixed fitting weights, the same rows
    as :func:`residual_vector`) over its parameters not at a bound, as in the
    held-out errors. Its left singular vectors above a relative 1e-10 span the
    directions the current parameters can absorb (confounded pairs make ``J``
    nearly rank deficient, hence the SVD rather than QR). Without a Jacobian
    the plain cost is used.
    """
    jac = current.jac_fit
    if jac is None:
        return lambda r: float(r @ r)
    lo, hi = current.model.bounds()
    tol = 1e-6 * (hi - lo)
    free = ~((current.theta - lo < tol) | (hi - current.theta < tol))
    j = jac[:, free]
    norm = np.sqrt(np.sum(j**2, axis=0))
    j = j[:, norm > 0] / norm[norm > 0]
    u, s, _ = np.linalg.svd(j, full_matrices=False)
    basis = u[:, s > 1e-10 * s.max()] if s.size else u[:, :0]

    def cost(r: np.ndarray) -> float:
        rest = r - basis @ (basis.T @ r)
        return float(rest @ rest)

    return cost


def _nested_cv(current: FitResult, extended: FitResult, name: str, scheme: str) -> float:
    """Held-out error of the model *without* the cause, evaluated at the extended fit.

    Both held-out errors are then Gauss-Newton steps from the same point with
    the same Jacobian (less the cause's columns), so the comparison is not
    swayed by how far each optimiser happened to get within its budget
    (docs/DIAGNOSE.md, section 3).
    """
    model = extended.model
    cause_params = {p.name for p in CATALOGUE[name].params}
    keep = np.array([n not in cause_params for n in model.names])
    theta = extended.theta.copy()
    for i, p in enumerate(model.params):
        if p.name in cause_params:
            theta[i] = p.default
    r0 = residual_vector(model, model.predict(theta), extended.fit_weights, Selection.all(model))
    assert extended.jac_fit is not None
    # the linearisation crossval reads: the nested model at the extended fit's point
    nested = replace(
        extended,
        model=current.model,
        theta=theta[keep],
        jac_fit=extended.jac_fit[:, keep],
        residual_fit=r0,
    )
    return cv_score(nested, scheme)


@dataclass(frozen=True)
class HeldOutOpenings:
    """Launch error with each angle held out, mean |%| of the angles' mean heights (the
    gain table's figure): over all angles, and over those off the end stop (None when
    no other angle was launched)."""

    all_percent: float
    off_end_stop_percent: float | None


def opening_error(result: FitResult) -> HeldOutOpenings | None:
    """:class:`HeldOutOpenings` of a fit; None without launches."""
    ds = result.model.characterisation.dataset
    if ds.launch is None:
        return None
    e = launch_errors(
        ds.launch.height_m, ds.launch.angle_deg, held_out_heights_m(result), ds.rig.servo_min_deg
    )
    return HeldOutOpenings(e["mean_abs_percent"], e["mean_abs_percent_off_end_stop"])


def scheme_of(name: str) -> str:
    """Cross-validation folds for a cause: leave-one-trial-out for every cause.

    Trial k is the k-th run of every block, so leaving it out removes one
    position from each block and a within-block drift is still predicted for
    it from the other positions. Holding out blocks of consecutive runs
    (``crossval.residual_groups(..., "sequence")``) is noisier than a drift's
    own signal with the one-step approximation (docs/DIAGNOSE.md, section 3).
    """
    del name
    return "trial"


def to_fit(scores: dict[str, float], keep: int = SCREEN_KEEP) -> list[str]:
    """The causes a round fits in full, from their screen ``scores``: the ``keep``
    best, then every other cause the screen is blind to (``Cause.screen_blind``), in
    score order."""
    order = sorted(scores, key=lambda n: -scores[n])
    return order[:keep] + [n for n in order[keep:] if CATALOGUE[n].screen_blind]


def forward_select(
    base: FitResult,
    *,
    candidates: tuple[str, ...] = EXTENSIONS,
    max_causes: int = MAX_CAUSES,
    keep: int = SCREEN_KEEP,
    progress: Callable[[str], None] | None = None,
    jobs: int = 1,
) -> SelectionResult:
    """Forward selection from ``base`` (module docstring). ``jobs`` worker processes
    fit each round's candidates at once; the result does not depend on ``jobs``."""
    say = progress or (lambda _m: None)
    if not base.multistart:
        # candidates are also fitted from cold starts (_candidate_tasks); the nested
        # model must get the same starts, or a candidate wins by its basin alone
        again = fit_multistart(base.model, jobs=jobs)
        base = again if again.cost < base.cost else base
    w_ref = base.weights
    current = base
    accepted: list[str] = []
    tried: list[Candidate] = []
    screened: dict[int, dict[str, float]] = {}
    for rnd in range(1, max_causes + 1):
        remaining = [c for c in candidates if c not in accepted]
        if not remaining:
            break
        round_candidates = []
        bic_cur = _bic(current, w_ref)
        project = _refit_projector(current)  # one SVD per round, shared by the causes
        scores = {name: score(current, name, project) for name in remaining}
        for name in remaining:
            say(f"diagnose: round {rnd} score {name}: {scores[name]:.2f}")
        screened[rnd] = {n: scores[n] for n in sorted(remaining, key=lambda n: -scores[n])}
        names = to_fit(screened[rnd], keep)
        tasks = [_candidate_tasks(current, name) for name in names]
        flat = run_all([t for ts in tasks for t in ts], jobs)
        fitted, at = {}, 0
        for name, ts in zip(names, tasks, strict=True):
            fitted[name] = _candidate_pick(flat[at : at + len(ts)])
            at += len(ts)
        opening_current = opening_error(current)
        for name in names:
            res = fitted[name]
            scheme = scheme_of(name)
            about_opening = CATALOGUE[name].signature.opening
            t = Candidate(
                name=name,
                round=rnd,
                result=res,
                bic=_bic(res, w_ref),
                bic_current=bic_cur,
                cv=cv_score(res, scheme),
                cv_current=_nested_cv(current, res, name, scheme),
                scheme=scheme,
                signature=signature_test(res, name),
                opening_error=opening_error(res) if about_opening else None,
                opening_error_current=opening_current if about_opening else None,
            )
            sig = t.signature
            sig_text = (
                f"signature p {sig.p:.3f} ({'shown' if sig.passed else 'not shown'})"
                if sig.testable and sig.p is not None
                else f"signature untestable ({sig.reason})"
            )
            opening = t.opening_errors
            opening_text = ""
            if opening:
                opening_text = (
                    f", openings held out {opening['without']:.1f} -> {opening['with']:.1f} %"
                )
                if opening["with_off_end_stop"] is not None:
                    opening_text += (
                        f" (off the end stop {opening['without_off_end_stop']:.1f} -> "
                        f"{opening['with_off_end_stop']:.1f} %)"
                    )
            say(
                f"diagnose: round {rnd} {name}: dBIC {t.d_bic:+.1f}, held-out error "
                f"{-100 * t.cv_gain:+.1f} %, {sig_text}{opening_text}"
            )
            round_candidates.append(t)
        tried.extend(round_candidates)
        best = _profiled_best(round_candidates, say, jobs)
        if best is None:
            break
        accepted.append(best.name)
        current = best.result
    return SelectionResult(base, current, accepted, tried, w_ref, screened)


def _profiled_best(
    round_candidates: list[Candidate], say: Callable[[str], None], jobs: int
) -> Candidate | None:
    """The round's passing candidate with the lowest BIC whose magnitude's profile
    interval excludes off: each in BIC order is profiled until one does (the profile
    is kept on the candidate, for the report)."""
    for t in sorted((t for t in round_candidates if t.passes), key=lambda t: t.bic):
        mp = CATALOGUE[t.name].magnitude_param
        say(f"diagnose: profile interval of {t.name}")
        t.profile = profile_ci95(t.result, mp.name, jobs=jobs)
        if t.profile_excludes_off:
            return t
        lo, hi = (mp.reported(v) for v in t.profile.ci95)
        say(f"diagnose: {t.name} refused: its profile interval [{lo:.3g}, {hi:.3g}] reaches off")
    return None


def ranking(sel: SelectionResult) -> list[Candidate]:
    """Accepted causes in acceptance order (the candidate of the round that accepted
    it), then the rest by dBIC: each one's first-round candidate, or the candidate
    whose profile refused it when there is one (that is the decision to report)."""
    first = {t.name: t for t in sel.candidates if t.round == 1}
    refused = {t.name: t for t in sel.candidates if t.profile_excludes_off is False}
    chosen = []
    for name in sel.accepted:
        won = [t for t in sel.candidates if t.name == name and t.profile_excludes_off]
        chosen.append(won[-1] if won else next(t for t in sel.candidates if t.name == name))
    rest = {**first, **refused}
    return chosen + sorted(
        (t for n, t in rest.items() if n not in sel.accepted), key=lambda t: t.d_bic
    )


def magnitude(result: FitResult, name: str) -> tuple[float, float | None, float | None]:
    """(value, ci_lo, ci_hi) of a cause's magnitude parameter in its reported unit."""
    p = CATALOGUE[name].magnitude_param
    v = p.reported(result.value(p.name))
    ci = result.ci95(p.name)
    if ci is None:
        return v, None, None
    return v, p.reported(ci[0]), p.reported(ci[1])


SELECTION_RULE = (
    "accept a cause only if it lowers the held-out error (leave-one-trial-out) AND the "
    f"BIC by more than {BIC_STRONG:g} (effective sample size), its 95 % interval (the "
    "covariance's, then the profile's) excludes off, AND its signature test passes (its "
    "gain on its evidence beats its placebos', "
    f"p <= {ALPHA:g}), AND, for a claim about the opening, it predicts the launches with "
    "each angle held out no worse off the end stop (over all angles without one); "
    "forward, best "
    "BIC first"
)


def selection_report(sel: SelectionResult) -> dict[str, Any]:
    """The ``selection`` section: the rule, every round's candidates, the sample size."""
    return {
        "rule": SELECTION_RULE,
        "rounds": [
            {
                "round": t.round,
                "name": t.name,
                "delta_bic": t.d_bic,
                "held_out_error_removed_percent": 100 * t.cv_gain,
                "fits_better": t.fits_better,
                "signature_p": t.signature.p if t.signature is not None else None,
                "signature_passed": t.signature_passed,
                "launch_error_angle_held_out_percent": t.opening_errors,
                "predicts_openings": t.predicts_openings,
                "passes": t.passes,
            }
            for t in sel.candidates
        ],
        "effective_sample_size": sel.base.n_eff,
    }
