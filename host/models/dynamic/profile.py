"""Profile intervals of the dynamic fit: refit everything else with one parameter pinned.

The covariance interval (:mod:`host.models.dynamic.fitting`) is the quadratic
picture at the optimum; :func:`profile_ci95` walks the objective itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from host.jobs import run_all
from host.models.dynamic.fitting import FitResult, fit
from host.models.dynamic.residuals import Weights

PROFILE_CHI2_95 = 3.841458820694124
"""chi-square quantile, 1 degree of freedom, 95 %: a profile interval's threshold."""
PROFILE_NFEV = 60
"""Budget of one profile point's polish (a warm start a few sd from the optimum)."""
PROFILE_STEPS = 5
"""Outward steps per side (1.96, 3.92, ... sd from the estimate) before giving up."""
PROFILE_RESTARTS = 2
"""Times a profile restarts from a pinned point that cost less than its reference."""


@dataclass(frozen=True)
class Profile:
    """A profile interval and the points that found it."""

    ci95: tuple[float, float]
    value: float  # the parameter at the reference, the optimum the interval is about
    open_ends: tuple[bool, bool]  # the threshold was not crossed on that side
    points: tuple[tuple[float, float], ...]  # (value, delta chi-square), SI
    lower_cost_at: float | None  # a pinned value still below the reference's cost
    restarts: tuple[tuple[float, float], ...]  # (reference value, restarted from), SI
    reference_theta: np.ndarray  # the fit polished under its re-estimated weights
    reference_cost: float
    s2: float  # residual variance of the reference, objective units


def profile_ci95(result: FitResult, name: str, *, jobs: int = 1) -> Profile:
    """95 % profile interval of one parameter: refit everything else with it pinned.

    The covariance interval is the quadratic picture at the optimum. Along the
    discharge / trapped-air valley the least-squares surface is curved and
    nearly flat, and the picture fails: a value outside the covariance interval
    can refit to a cost no higher than the fit's (docs/DIAGNOSE.md, section 4-5).

    The objective is the one the covariance describes: the residuals weighted
    by the fit's re-estimated scales (``result.weights``), so the fit is first
    polished under them (the reference). The statistic is the rise over the
    reference, ``2 (cost - cost_ref) / s2`` with ``s2 = 2 cost_ref / (n_eff - k)``,
    so in the quadratic limit the two intervals agree. The interval ends where
    it reaches chi2(1, 95 %), found by stepping out from the reference value in
    1.96-sd steps, doubling, and interpolating in its square root (linear in the
    value for a quadratic profile). A point below the reference's cost counts
    as 0: the reference stopped short in a flat, curved valley, so the profile is
    polished again from the lowest such point and walked afresh (at most
    :data:`PROFILE_RESTARTS` times, each kept in ``restarts``); ``value`` is the
    final reference's, the optimum the interval is about, and ``lower_cost_at``
    a point still below it when the restarts ran out. The two sides are
    independent walks: ``jobs`` worker processes walk them at once
    (:mod:`host.jobs`).
    """
    lo_b, hi_b = result.model.bounds()
    i = result.model.names.index(name)
    weights = result.weights
    sd = result.sd(name) or 0.1 * (hi_b[i] - lo_b[i])
    start, restarts = result.theta, []
    for attempt in range(PROFILE_RESTARTS + 1):
        ref = fit(result.model, theta0=start, weights=weights, staged=False,
                  max_nfev=PROFILE_NFEV)  # fmt: skip
        v0 = float(ref.theta[i])
        s2 = 2.0 * ref.cost / max(result.n_eff - ref.theta.size, 1.0)
        step = 1.96 * max(sd, 1e-12 * max(abs(v0), 1.0))
        sides = [
            (_walk, (ref, name, sign, bound, step, weights, s2), {})
            for sign, bound in ((-1.0, float(lo_b[i])), (1.0, float(hi_b[i])))
        ]
        walks = run_all(sides, jobs)
        points: list[tuple[float, float]] = [(v0, 0.0)]
        lowest: tuple[float, float | None, np.ndarray | None] = (ref.cost, None, None)
        for _end, _open, visited in walks:  # in the serial order: the lower side first
            for value, d, cost, theta in visited:
                points.append((value, d))
                if cost < lowest[0]:
                    lowest = (cost, value, theta)
        if lowest[2] is None or attempt == PROFILE_RESTARTS:
            break
        # the reference stopped short in the valley: a pinned point cost less, so the
        # optimum lies past it; polish again from there and profile that optimum
        restarts.append((v0, float(lowest[1])))
        start = lowest[2]
    ends = [w[0] for w in walks]
    return Profile(
        ci95=(min(ends), max(ends)),
        value=v0,
        open_ends=(walks[0][1], walks[1][1]),
        points=tuple(sorted(points)),
        lower_cost_at=lowest[1],
        restarts=tuple(restarts),
        reference_theta=ref.theta,
        reference_cost=ref.cost,
        s2=s2,
    )


def _walk(
    ref: FitResult,
    name: str,
    sign: float,
    bound: float,
    step: float,
    weights: Weights,
    s2: float,
) -> tuple[float, bool, list[tuple[float, float, float, np.ndarray]]]:
    """One side of a profile: (end, open, [(value, delta chi-square, cost, theta)] in
    visit order).

    Steps out from the reference value by ``step``, doubling, until the rise
    crosses the threshold (the end is interpolated in its square root), the
    bound is reached, or :data:`PROFILE_STEPS` steps are used (the end is then
    the farthest point tried and the side is open).
    """
    lo_b, hi_b = ref.model.bounds()
    i = ref.model.names.index(name)
    v0 = float(ref.theta[i])
    visited: list[tuple[float, float, float, np.ndarray]] = []
    v_in, d_in = v0, 0.0
    for _ in range(PROFILE_STEPS):
        v = float(np.clip(v0 + sign * step, lo_b[i], hi_b[i]))
        if v == v_in:
            return bound, True, visited  # at the bound already
        theta0 = ref.theta.copy()
        theta0[i] = v
        pinned = ref.model.pinned_at(name, v)
        r = fit(pinned, theta0=theta0, weights=weights, staged=False, max_nfev=PROFILE_NFEV)
        d = max(2.0 * (r.cost - ref.cost) / s2, 0.0)
        visited.append((v, d, r.cost, r.theta))
        if d >= PROFILE_CHI2_95:
            f = (np.sqrt(PROFILE_CHI2_95) - np.sqrt(d_in)) / (np.sqrt(d) - np.sqrt(d_in))
            return v_in + f * (v - v_in), False, visited
        v_in, d_in = v, d
        step *= 2.0
    return v_in, True, visited
