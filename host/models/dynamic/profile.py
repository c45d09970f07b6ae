"""Profile intervals of the dynamic fit: refit everything else with one parameter pinned.

The covariance interval (:mod:`host.models.dynamic.fitting`) is the quadratic
picture at the optimum; :func:`profile_ci95` walks the objective itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from host.models.dynamic.fitting import FitResult, fit

PROFILE_CHI2_95 = 3.841458820694124
"""chi-square quantile, 1 degree of freedom, 95 %: a profile interval's threshold."""
PROFILE_NFEV = 60
"""Budget of one profile point's polish (a warm start a few sd from the optimum)."""
PROFILE_STEPS = 5
"""Outward steps per side (1.96, 3.92, ... sd from the estimate) before giving up."""


@dataclass(frozen=True)
class Profile:
    """A profile interval and the points that found it."""

    ci95: tuple[float, float]
    open_ends: tuple[bool, bool]  # the threshold was not crossed on that side
    points: tuple[tuple[float, float], ...]  # (value, delta chi-square), SI
    lower_cost_at: float | None  # a pinned value the fit had missed a lower cost at
    reference_theta: np.ndarray  # the fit polished under its re-estimated weights
    reference_cost: float
    s2: float  # residual variance of the reference, objective units


def profile_ci95(result: FitResult, name: str) -> Profile:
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
    as 0 and is reported (``lower_cost_at``).
    """
    lo_b, hi_b = result.model.bounds()
    i = result.model.names.index(name)
    weights = result.weights
    ref = fit(result.model, theta0=result.theta, weights=weights, staged=False,
              max_nfev=PROFILE_NFEV)  # fmt: skip
    v0 = float(ref.theta[i])
    s2 = 2.0 * ref.cost / max(result.n_eff - ref.theta.size, 1.0)
    sd = result.sd(name) or 0.1 * (hi_b[i] - lo_b[i])
    points: list[tuple[float, float]] = [(v0, 0.0)]
    lowest: tuple[float, float | None] = (ref.cost, None)

    def rise(value: float) -> float:
        nonlocal lowest
        theta0 = ref.theta.copy()
        theta0[i] = value
        pinned = ref.model.pinned_at(name, value)
        r = fit(pinned, theta0=theta0, weights=weights, staged=False, max_nfev=PROFILE_NFEV)
        if r.cost < lowest[0]:
            lowest = (r.cost, value)
        d = max(2.0 * (r.cost - ref.cost) / s2, 0.0)
        points.append((value, d))
        return d

    ends, open_ends = [], []
    for sign, bound in ((-1.0, float(lo_b[i])), (1.0, float(hi_b[i]))):
        v_in, d_in, step = v0, 0.0, 1.96 * max(sd, 1e-12 * max(abs(v0), 1.0))
        end, is_open = bound, True
        for _ in range(PROFILE_STEPS):
            v = float(np.clip(v0 + sign * step, lo_b[i], hi_b[i]))
            if v == v_in:
                break  # at the bound already
            d = rise(v)
            if d >= PROFILE_CHI2_95:
                f = (np.sqrt(PROFILE_CHI2_95) - np.sqrt(d_in)) / (np.sqrt(d) - np.sqrt(d_in))
                end, is_open = v_in + f * (v - v_in), False
                break
            v_in, d_in = v, d
            step *= 2.0
        else:
            end = v_in  # not crossed within the steps: the farthest point tried
        ends.append(end)
        open_ends.append(is_open)
    return Profile(
        ci95=(min(ends), max(ends)),
        open_ends=(open_ends[0], open_ends[1]),
        points=tuple(sorted(points)),
        lower_cost_at=lowest[1],
        reference_theta=ref.theta,
        reference_cost=ref.cost,
        s2=s2,
    )
