"""Step 6 of the paper model: the discharge coefficient Co of each orifice meter.

The paper's search: score 1000 Co values evenly spaced in [0, 1] by how many
model points fall inside the measured mean +- sd band; then search 1000 values
between the 2nd- and 3rd-best Co of that pass and keep that pass's best. Ties
in the score are broken by the smaller sum of squared distances to the band
mean, then by the smaller Co, so the result is deterministic and, when the
band is degenerate (one trial: sd = 0), the search becomes a least-squares
grid search. If the 2nd- and 3rd-best coincide the second pass spans one
first-pass step either side of them.

The alternative (``--co-fit lsq``) minimises the sum of squared distances to
the band mean over Co in (0, 1] by nested grid refinement.

Both searches evaluate all candidates at once: the model's time axis scales as
1/Co, so one Co = 1 curve serves every candidate (see
:mod:`host.models.contraction`). Finally Co is fitted against radius with a
quintic, or the highest degree the number of radii allows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from host.models.band import Band
from host.models.contraction import QuasiStaticCurve
from host.models.polyfit import PolyFit, polyfit

SEARCH_POINTS = 1000
CO_DEGREE = 5
LSQ_REFINEMENTS = 4


@dataclass(frozen=True)
class CoSearch:
    """Result of the paper's two-pass search for one orifice meter."""

    co: float
    score: int
    n_points: int
    pass1_co: np.ndarray
    pass1_score: np.ndarray
    pass1_best: float
    second_interval: tuple[float, float]
    rmse_m: float


def _score(curve: QuasiStaticCurve, band: Band, co: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    model = curve.at_many(co, band.time_s)
    inside = (model >= band.lower_m) & (model <= band.upper_m)
    sse = np.sum((model - band.mean_m) ** 2, axis=1)
    return inside.sum(axis=1), sse


def _ranked(co: np.ndarray, score: np.ndarray, sse: np.ndarray) -> np.ndarray:
    # lexsort: last key is primary -> score descending, then sse, then co.
    return np.lexsort((co, sse, -score))


def paper_search(curve: QuasiStaticCurve, band: Band) -> CoSearch:
    """The paper's two-pass band-count search (see module docstring)."""
    co1 = np.linspace(0.0, 1.0, SEARCH_POINTS)
    score1, sse1 = _score(curve, band, co1)
    order = _ranked(co1, score1, sse1)
    lo, hi = sorted((float(co1[order[1]]), float(co1[order[2]])))
    if hi - lo < 1e-12:
        step = 1.0 / (SEARCH_POINTS - 1)
        lo, hi = max(lo - step, 0.0), min(hi + step, 1.0)
    co2 = np.linspace(lo, hi, SEARCH_POINTS)
    score2, sse2 = _score(curve, band, co2)
    best = _ranked(co2, score2, sse2)[0]
    return CoSearch(
        co=float(co2[best]),
        score=int(score2[best]),
        n_points=int(band.time_s.size),
        pass1_co=co1,
        pass1_score=score1,
        pass1_best=float(co1[order[0]]),
        second_interval=(lo, hi),
        rmse_m=float(np.sqrt(sse2[best] / band.time_s.size)),
    )


@dataclass(frozen=True)
class CoLsq:
    """Least-squares Co of one orifice meter, with its standard error."""

    co: float
    stderr: float | None
    rmse_m: float
    n_points: int


def lsq_search(curve: QuasiStaticCurve, band: Band) -> CoLsq:
    """Co minimising the squared distance of the model to the band mean.

    A 1000-value grid over (0, 1], then nested grids of 101 values spanning the
    best value's neighbours (four refinements: resolution ~1e-10). Every level
    is one vectorised evaluation, and it avoids importing an optimiser (scipy's
    import alone costs more than the whole fit).
    """
    grid = np.linspace(1e-4, 1.0, SEARCH_POINTS)
    for _ in range(1 + LSQ_REFINEMENTS):
        _, sse = _score(curve, band, grid)
        i = int(np.argmin(sse))
        best, best_sse = float(grid[i]), float(sse[i])
        lo = float(grid[max(i - 1, 0)])
        hi = float(grid[min(i + 1, grid.size - 1)])
        grid = np.linspace(lo, hi, 101)
    n = band.time_s.size
    h = max(1e-6, 1e-4 * best)
    jac = (curve.at(best + h, band.time_s) - curve.at(max(best - h, 0.0), band.time_s)) / (
        best + h - max(best - h, 0.0)
    )
    jj = float(jac @ jac)
    stderr = float(np.sqrt(best_sse / (n - 1) / jj)) if n > 1 and jj > 0 else None
    return CoLsq(co=best, stderr=stderr, rmse_m=float(np.sqrt(best_sse / n)), n_points=int(n))


def fit_co_vs_radius(radius_m: np.ndarray, co: np.ndarray) -> PolyFit:
    """Quintic Co(radius), or degree ``len(radii) - 1`` with fewer than 6 radii."""
    degree = int(min(CO_DEGREE, max(len(radius_m) - 1, 0)))
    return polyfit(np.asarray(radius_m, float), np.asarray(co, float), degree)


def co_at_radius(
    fit: PolyFit, radius_m: np.ndarray | float, r_lo: float, r_hi: float
) -> np.ndarray:
    """Co(radius) with the radius held to the measured range and Co to [0, 1].

    A quintic extrapolates wildly; the SOFD's effective radius may fall outside
    the orifice meters' range, so it is clamped to that range first.
    """
    r = np.clip(np.asarray(radius_m, float), r_lo, r_hi)
    return np.clip(fit(r), 0.0, 1.0)
