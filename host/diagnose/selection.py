"""Forward selection of causes: accept one only if held-out error AND BIC both fall.

Each round tries every remaining cause of the catalogue as an extension of the
current model (warm-started from its fit), and keeps the one with the lowest
BIC among those that also lower the cross-validated error. Drift-type causes
are cross-validated with blocks of consecutive sequence numbers, the others
leave one trial out; the current model is scored with the same folds. The BIC
uses the effective sample size of the base fit, fixed for all comparisons, so
that no candidate gains by changing its own noise estimate. p-values are not
used: residuals in time are autocorrelated and a p-value would count every
frame as independent evidence.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from host.diagnose.crossval import cv_score
from host.models.causes import CATALOGUE, EXTENSIONS
from host.models.dynamic.fitting import FitResult, Weights, bic_of, fit

MAX_CAUSES = 3
SCREEN_KEEP = 3
"""Candidates fully fitted per round: the best by the linearised score (see :func:`score`)."""
SCREEN_STEP = 0.05
"""Finite-difference step of the score, as a fraction of the parameter's range."""


@dataclass
class Trial:
    """One candidate tried in one round."""

    name: str
    round: int
    result: FitResult
    bic: float
    bic_current: float
    cv: float
    cv_current: float
    scheme: str

    @property
    def d_bic(self) -> float:
        return self.bic - self.bic_current

    @property
    def cv_gain(self) -> float:
        """Fraction of the current held-out error the cause removes."""
        return 1.0 - self.cv / self.cv_current if self.cv_current > 0 else 0.0

    @property
    def passes(self) -> bool:
        return self.cv < self.cv_current and self.bic < self.bic_current


@dataclass
class SelectionResult:
    base: FitResult
    final: FitResult
    accepted: list[str]
    trials: list[Trial] = field(default_factory=list)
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


def score(current: FitResult, name: str) -> float:
    """Linearised cost reduction if ``name`` were added (a score / Lagrange-multiplier test).

    The cause's column of the Jacobian (one simulation, a small step up from
    "off") is projected onto what the current parameters cannot already
    explain; the reduction is ``(j.r)^2 / (j.j)`` of the projected column, and
    zero if the cost only falls for a negative (unphysical) magnitude. It ranks
    the candidates so that only the promising ones are refitted in full; the
    acceptance itself is always decided on the full fit.
    """
    model, theta0 = _warm_start(current, (*current.model.causes, name))
    p = CATALOGUE[name].magnitude_param
    i = model.names.index(p.name)
    base_th = theta0.copy()
    base_th[i] = p.default
    h = SCREEN_STEP * (p.upper - p.lower)
    up = base_th.copy()
    up[i] = p.default + h
    from host.models.dynamic.fitting import Selection, residual_vector

    w = _fit_weights(current)
    sel = Selection.all(model)
    r0 = residual_vector(model, model.predict(base_th), w, sel)
    r1 = residual_vector(model, model.predict(up), w, sel)
    if r0.size != r1.size or not (np.all(np.isfinite(r0)) and np.all(np.isfinite(r1))):
        return 0.0
    col = (r1 - r0) / h
    jac = current.jac_fit
    if jac is None or jac.shape[0] != col.size:
        return 0.0
    norm = np.sqrt(np.sum(jac**2, axis=0))
    norm[norm == 0] = 1.0
    q, _ = np.linalg.qr(jac / norm)
    perp = col - q @ (q.T @ col)
    jj = float(perp @ perp)
    if jj <= 0:
        return 0.0
    step = -float(perp @ r0) / jj
    if step <= 0:
        return 0.0
    return float(perp @ r0) ** 2 / jj


def _fit_weights(result: FitResult) -> Weights:
    fw = result.extra.get("fit_weights")
    if not fw:
        return result.weights
    return Weights(
        fw["sigma_contraction_mm"] * 1e-3,
        fw["sigma_launch_mm"] * 1e-3,
        fw["contraction_ess_fraction"],
    )


def scheme_of(name: str) -> str:
    return "sequence" if CATALOGUE[name].blocked_cv else "trial"


def forward_select(
    base: FitResult,
    *,
    candidates: tuple[str, ...] = EXTENSIONS,
    max_causes: int = MAX_CAUSES,
    keep: int = SCREEN_KEEP,
    progress: Callable[[str], None] | None = None,
) -> SelectionResult:
    say = progress or (lambda _m: None)
    w_ref = base.weights
    current = base
    accepted: list[str] = []
    tried: list[Trial] = []
    cv_cache: dict[tuple[int, str], float] = {}
    screened: dict[int, dict[str, float]] = {}
    for rnd in range(1, max_causes + 1):
        remaining = [c for c in candidates if c not in accepted]
        if not remaining:
            break
        round_trials = []
        bic_cur = _bic(current, w_ref)
        scores = {name: score(current, name) for name in remaining}
        for name in remaining:
            say(f"diagnose: round {rnd} score {name}: {scores[name]:.2f}")
        order = sorted(remaining, key=lambda n: -scores[n])
        screened[rnd] = {n: scores[n] for n in order}
        for name in order[:keep]:
            model, theta0 = _warm_start(current, (*current.model.causes, name))
            res = fit(model, theta0=theta0, staged=False, max_nfev=CANDIDATE_NFEV)
            scheme = scheme_of(name)
            key = (id(current), scheme)
            if key not in cv_cache:
                cv_cache[key] = cv_score(current, scheme)
            t = Trial(
                name=name,
                round=rnd,
                result=res,
                bic=_bic(res, w_ref),
                bic_current=bic_cur,
                cv=cv_score(res, scheme),
                cv_current=cv_cache[key],
                scheme=scheme,
            )
            say(
                f"diagnose: round {rnd} {name}: dBIC {t.d_bic:+.1f}, held-out error "
                f"{-100 * t.cv_gain:+.1f} %"
            )
            round_trials.append(t)
        tried.extend(round_trials)
        passing = [t for t in round_trials if t.passes]
        if not passing:
            break
        best = min(passing, key=lambda t: t.bic)
        accepted.append(best.name)
        current = best.result
    return SelectionResult(base, current, accepted, tried, w_ref, screened)


def ranking(sel: SelectionResult) -> list[Trial]:
    """Accepted causes in acceptance order, then the rest by their first-round dBIC."""
    first = {t.name: t for t in sel.trials if t.round == 1}
    chosen = []
    for name in sel.accepted:
        chosen.append(next(t for t in sel.trials if t.name == name and t.passes))
    rest = sorted((t for n, t in first.items() if n not in sel.accepted), key=lambda t: t.d_bic)
    return chosen + rest


def magnitude(result: FitResult, name: str) -> tuple[float, float | None, float | None]:
    """(value, ci_lo, ci_hi) of a cause's magnitude parameter in its reported unit."""
    p = CATALOGUE[name].magnitude_param
    v = result.value(p.name) * p.scale
    ci = result.ci95(p.name)
    if ci is None:
        return v, None, None
    return v, ci[0] * p.scale, ci[1] * p.scale
