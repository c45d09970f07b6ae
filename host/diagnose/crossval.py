"""Held-out errors without a full refit per fold: steps from the full fit.

Leaving a fold f out of a least-squares fit moves the optimum by approximately
one Gauss-Newton step of the reduced problem, ``d = -(J_-f^T J_-f)^-1 J_-f^T
r_-f`` (at an exact full-data optimum this is ``(J^T J - J_f^T J_f)^-1 J_f^T
r_f``); the fold's linearised held-out residual is then ``r_f + J_f d``. That
costs no simulation at all, and it is what the selection's leave-one-trial-out
score uses. Where the fit is curved it breaks down: without the fold some
directions are nearly free, the step runs far along them and the linear
extrapolation of the fold's residuals with it (docs/DIAGNOSE.md, section 3d,
has the measurements). So the held-out errors the diagnosis reports, and
its held-out-openings rule, walk each fold's refit instead (:class:`_Fold`):
a few Levenberg-Marquardt steps with the full fit's Jacobian, each step's
residuals simulated, a step kept only where the kept data's cost falls
(benchmarks/held_out_check.py compares both with real refits). Parameters at a
bound are held fixed.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from host.models.dynamic.fitting import FitResult
from host.models.dynamic.residuals import Selection, residual_vector

RIDGE = 1e-9
PRIOR_GROUP = -999
"""Fold label of the prior pseudo-residuals: they are not data, never held out or scored."""


def residual_groups(result: FitResult, scheme: str, run_span: int = 2) -> np.ndarray:
    """Fold label of every residual of the fit's residual vector.

    ``trial``: leave-one-trial-out (contraction trial k and launch trial k share
    fold k). ``sequence``: blocked by sequence for causes that drift: within each
    block of consecutive runs at one setting, ``run_span`` consecutive runs are
    held out together (positions 0-1, 2-3, ...), so a drift shared by
    neighbouring runs cannot leak from a run into its held-out neighbour. Whole
    sequence ranges are not held out: that would remove every run of some
    settings and turn validation into extrapolation to unseen settings.
    """
    runs = result.model.runs
    if scheme == "sequence":
        blk = runs.block_pos // run_span
    else:
        trial_no = [t.trial for t in result.model.characterisation.dataset.contraction.trials]
        launch = result.model.characterisation.dataset.launch
        if launch is not None:
            trial_no += list(launch.trial)
        blk = np.array(trial_no)
    # every row goes in its run's fold (a launch's primed displacement with its
    # height, a trial's primed extension with its frames); priors never held out
    run = result.layout.run
    return np.where(run >= 0, blk[run], PRIOR_GROUP)


Simulate = Callable[[np.ndarray], "np.ndarray | None"]
"""Parameters -> the fit's residual vector there (None where the simulation failed)."""


def fit_residuals(result: FitResult) -> Simulate:
    """The fit's residual vector at any parameters: its model simulated, weighted with
    the fit's own (fixed) weights over all data, as ``result.residual_fit`` is."""
    model = result.model

    def simulate(theta: np.ndarray) -> np.ndarray | None:
        pred = model.predict(theta)
        r = residual_vector(model, pred, result.fit_weights, Selection.all(model))
        return r if pred.ok and np.all(np.isfinite(r)) else None

    return simulate


def held_out_residuals(
    result: FitResult,
    groups: np.ndarray,
    skip: tuple[int, ...] = (),
    simulations: int = 0,
    simulate: Simulate | None = None,
) -> np.ndarray:
    """Approximate held-out residual of every residual, fold by fold.

    Folds whose label is in ``skip`` are never held out (their residuals are
    returned as fitted). With ``simulations`` 0 a fold's held-out residual is the
    linearised step's (no simulation); with k > 0 the fold's refit is walked with up
    to k simulations (:class:`_Fold`) and its held-out residuals are simulated.
    ``simulate`` is :func:`fit_residuals` unless given.
    """
    jac = result.jac_fit
    r = result.residual_fit
    assert jac is not None and r is not None
    lo, hi = result.model.bounds()
    tol = 1e-6 * (hi - lo)
    free = ~((result.theta - lo <= tol) | (hi - result.theta <= tol))  # held: lo == hi
    j = jac[:, free]
    # normalise columns for conditioning
    norm = np.sqrt(np.sum(j**2, axis=0))
    norm[norm == 0] = 1.0
    j = j / norm
    jtj = j.T @ j
    out = r.copy()
    grad = j.T @ r
    sim = (simulate or fit_residuals(result)) if simulations > 0 else None
    for g in np.unique(groups):
        if g in skip or g == PRIOR_GROUP:
            continue
        m = groups == g
        jf = j[m]
        h = jtj - jf.T @ jf + RIDGE * np.eye(jtj.shape[0])
        if sim is not None:
            out[m] = _Fold(result, sim, free, norm, m, j[~m], h).walk(simulations)[m]
            continue
        # Gauss-Newton step of the fit without fold f, from the current point:
        # d = -(J_-f^T J_-f)^-1 J_-f^T r_-f (equal to (..)^-1 J_f^T r_f at an exact
        # optimum, and still right when the optimiser stopped on its budget)
        d = _newton_step(h, grad - jf.T @ r[m])
        out[m] = r[m] + jf @ d
    return out


def _newton_step(h: np.ndarray, g: np.ndarray) -> np.ndarray:
    try:
        return -np.linalg.solve(h, g)
    except np.linalg.LinAlgError:
        return -np.linalg.lstsq(h, g, rcond=None)[0]


WALK_SIMULATIONS = 6
"""Simulations a walked fold may spend (:meth:`_Fold.walk`)."""
WALK_DAMPING = 1e-3
"""Levenberg damping of a walk's first trial step, in the normalised coordinates
(each Jacobian column of unit norm over all data); x10 after a rejected step, /10
after an accepted one."""


class _Fold:
    """One fold's refit walked by simulation: Levenberg-Marquardt steps with the full
    fit's Jacobian (frozen, the fold's rows removed) and simulated residuals.

    The linearised step of :func:`held_out_residuals` breaks down where the fit is
    far from linear: with a fold out, the directions the fold alone pinned are
    nearly free, the undamped step runs far along them (simulated there, the kept
    rows' cost rises), and the fold's residuals extrapolated linearly along it are
    far from any refit's (docs/DIAGNOSE.md, section 3d). Damping shortens the step
    along the directions the kept rows pin weakly first; a step is accepted only
    where the kept rows' simulated cost falls, as in a refit, and the held-out
    residuals are simulated at the end point.
    """

    def __init__(
        self,
        result: FitResult,
        simulate: Simulate,
        free: np.ndarray,
        norm: np.ndarray,
        held: np.ndarray,
        j_kept: np.ndarray,
        h: np.ndarray,
    ) -> None:
        self.result, self.simulate = result, simulate
        self.free, self.norm, self.held = free, norm, held
        self.j_kept, self.h = j_kept, h
        self.lo, self.hi = result.model.bounds()

    def residuals(self, d: np.ndarray) -> np.ndarray | None:
        """Simulated fit residuals at the full fit's point moved by ``d`` (None: failed)."""
        theta = np.asarray(self.result.theta, float).copy()
        theta[self.free] = np.clip(
            theta[self.free] + d / self.norm, self.lo[self.free], self.hi[self.free]
        )
        r = self.simulate(theta)
        return r if r is not None and r.size == self.held.size else None

    def kept_cost(self, r: np.ndarray) -> float:
        return float(np.sum(r[~self.held] ** 2))

    def walk(self, simulations: int = WALK_SIMULATIONS) -> np.ndarray:
        """The residuals at the last accepted step of a damped walk (the fit's own
        residuals when no step lowers the kept rows' cost)."""
        r_here = self.result.residual_fit
        assert r_here is not None
        here = np.zeros(self.h.shape[0])
        cost = self.kept_cost(r_here)
        grad = self.j_kept.T @ r_here[~self.held]
        damping = WALK_DAMPING
        eye = np.eye(self.h.shape[0])
        for _ in range(simulations):
            step = _newton_step(self.h + damping * eye, grad)
            r_try = self.residuals(here + step)
            cost_try = self.kept_cost(r_try) if r_try is not None else np.inf
            if cost_try < cost:
                here, r_here, cost = here + step, r_try, cost_try
                grad = self.j_kept.T @ r_here[~self.held]
                damping /= 10.0
            else:
                damping *= 10.0
        return r_here


def cv_score(result: FitResult, scheme: str) -> float:
    """Sum of squared held-out (weighted) residuals, the fit's own weights."""
    groups = residual_groups(result, scheme)
    ho = held_out_residuals(result, groups)
    return float(np.sum(ho[groups != PRIOR_GROUP] ** 2))
