"""Least-squares fit of the dynamic model to contraction trajectories and launches.

The objective is :func:`~host.models.dynamic.residuals.residual_vector` under fixed
weights (:class:`~host.models.dynamic.residuals.Weights`), so it does not move
under the optimiser; the residual scales and the effective sample sizes are
re-estimated from the fit's residuals afterwards, for the covariance and the BIC.

Uncertainty: ``cov = s^2 (J^T J)^-1`` from the weighted Jacobian at the optimum,
with ``s^2 = sum(r^2) / (N_eff - k)``. Intervals are +-1.96 sd, clipped to
bounds. Parameters are fitted in scaled units (each divided by a typical
magnitude) so finite-difference steps make sense for m^2 and kg alike. Profile
intervals are :mod:`host.models.dynamic.profile`'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import OptimizeResult, least_squares

from host.jobs import run_all
from host.models.dynamic.model import DynamicModel, Prediction
from host.models.dynamic.residuals import (
    ResidualLayout,
    Selection,
    Weights,
    bic_of,
    contraction_residuals,
    estimate_weights,
    residual_layout,
    residual_vector,
)

DIFF_STEP = 1e-2
STAGE_A_NFEV = 80
STAGE_A_TOL = 1e-8
POLISH_NFEV = 12
POLISH_TOL = 1e-8
"""The joint polish must not stop on a relative cost change: launches are a small
part of the total cost, and an improvement of the launch fit alone would look
like convergence. It is bounded by its evaluation budget instead."""
REANCHOR_M = 0.2e-3
REANCHOR_PASSES = 2
"""When the last polish moves the tracking offset by more than REANCHOR_M from where
the structure was fitted, the stages run again with the offset held there (at most
REANCHOR_PASSES times; the lower cost is kept): the structure found with a wrong
offset sits elsewhere in the Cd / trapped-air valley, and one polish does not walk
it back (tracks shifted by 0.9 mm came back 0.64 mm, tests/test_tracking_offset.py)."""
FINAL_NFEV = 30
"""Budget of the last polish, which releases the gate corrections and the tracking
offset: the offset moves the structure along the fit's Cd / trapped-air valley,
and with the joint polish's 12 evaluations the fit stopped short of its optimum
(a profile then found lower costs; tests/test_dynamic_model.py)."""


@dataclass
class FitResult:
    """A fit, named: parameters, covariance, weights, the residuals and their layout.

    ``weights`` are re-estimated from the fit's residuals (the covariance and
    the BIC use them); ``fit_weights`` are the fixed ones the objective was
    weighted with. ``jac_fit``/``residual_fit`` are weighted by ``fit_weights``
    (comparable across models fitted with the same weights, which is what the
    held-out errors need), ``jac``/``residual`` by ``weights``; all four are laid
    out as ``layout`` says.
    """

    model: DynamicModel
    theta: np.ndarray
    cov: np.ndarray | None
    weights: Weights
    fit_weights: Weights
    prediction: Prediction
    cost: float
    layout: ResidualLayout
    n_eff: float
    jac: np.ndarray | None = None
    residual: np.ndarray | None = None
    jac_fit: np.ndarray | None = None
    residual_fit: np.ndarray | None = None
    nfev: int = 0
    multistart: bool = False  # the best of :func:`fit_multistart`'s starts

    @property
    def n_contraction(self) -> int:
        """Contraction frames fitted."""
        return self.layout.count("contraction")

    @property
    def n_launch(self) -> int:
        """Launch heights fitted."""
        return self.layout.count("launch")

    @property
    def names(self) -> list[str]:
        return self.model.names

    def value(self, name: str) -> float:
        return float(self.theta[self.names.index(name)])

    def sd(self, name: str) -> float | None:
        if self.cov is None:
            return None
        v = self.cov[self.names.index(name), self.names.index(name)]
        return float(np.sqrt(v)) if np.isfinite(v) and v >= 0 else None

    def ci95(self, name: str) -> tuple[float, float] | None:
        sd = self.sd(name)
        if sd is None:
            return None
        p = self.model.params[self.names.index(name)]
        v = self.value(name)
        return (max(p.lower, v - 1.96 * sd), min(p.upper, v + 1.96 * sd))

    def correlation(self) -> np.ndarray | None:
        if self.cov is None:
            return None
        d = np.sqrt(np.clip(np.diag(self.cov), 1e-300, None))
        return self.cov / np.outer(d, d)

    def confounded(self, limit: float = 0.95) -> list[tuple[str, str, float]]:
        r = self.correlation()
        if r is None:
            return []
        out = []
        for i in range(len(self.names)):
            for j in range(i + 1, len(self.names)):
                if abs(r[i, j]) > limit:
                    out.append((self.names[i], self.names[j], float(r[i, j])))
        return out

    def bic(self) -> float:
        """BIC with effective sample sizes (Gaussian, sigma profiled per block)."""
        return bic_of(self.prediction, self.model, self.weights, len(self.theta))

    def contraction_rmse_m(self) -> float:
        """RMS of the fit's residual over every tracked frame of every contraction trial."""
        rc = np.concatenate(contraction_residuals(self.model, self.prediction))
        return float(np.sqrt(np.mean(rc**2)))


def _scales(model: DynamicModel) -> np.ndarray:
    return np.array([max(abs(p.start), 0.1 * (p.upper - p.lower), 1e-300) for p in model.params])


def launch_only(model: DynamicModel) -> np.ndarray:
    """Mask of parameters that only launches see (the plate, launch-only causes)."""
    names = model.launch_only_names()
    return np.array([n in names for n in model.names])


def gate_params(model: DynamicModel) -> np.ndarray:
    """Mask of the gate-area corrections (:mod:`host.models.dynamic.gate_areas`)."""
    names = {p.name for p in model.gates.params}
    return np.array([n in names for n in model.names])


def tracking_param(model: DynamicModel) -> np.ndarray:
    """Mask of the tracking offset, which a staged fit holds (at 0) until its last polish.

    Released earlier, it trades against the primed offset and the tube's stiffness:
    on one foreign world, fitted with the contraction trajectories alone (stage A), it
    went to +0.95 mm while the primed offset went to its -3 mm bound, and the
    launches were left with no flight at four of six angles (docs/DYNAMIC_MODEL.md,
    "Tracking offset"). Like the gate corrections it then refines the structural
    optimum instead of steering it.
    """
    return np.array([n == "tracking_offset_m" for n in model.names])


FOLD_LOSS = "buckled_damping_n_s_per_m"
"""The folding wall's loss (``overshoot``), which a staged fit started without it holds
at 0 until the last polish (:func:`late_if_off`)."""


def late_if_off(model: DynamicModel, theta: np.ndarray) -> np.ndarray:
    """Mask of the folding loss when ``theta`` starts it at its default (no loss).

    From that start the structure is found as it was without the term and the loss
    only refines it, so a rig whose folded wall loses little is fitted as before
    (data/reference: Table I unchanged at its printed precision). Where the loss is
    large the fit needs another basin, a stiffer folded wall whose bounce the loss
    damps, which a polish from the lossless optimum does not reach: one start of
    :func:`fit_multistart` begins there (:data:`MULTISTART_FOLD_LOSS`).
    """
    return np.array(
        [n == FOLD_LOSS and theta[i] == p.default
         for i, (n, p) in enumerate(zip(model.names, model.params, strict=True))]
    )  # fmt: skip


def _solve(
    model: DynamicModel,
    theta: np.ndarray,
    free: np.ndarray,
    sel: Selection,
    w: Weights,
    max_nfev: int,
    tol: float,
):
    """Least squares over the ``free`` parameters, the others held at ``theta``."""
    lo, hi = model.bounds()
    scale = _scales(model)
    use_c = bool(sel.trials.any())
    use_l = bool(sel.launches.any())
    fixed = theta.copy()

    def full(z: np.ndarray) -> np.ndarray:
        th = fixed.copy()
        th[free] = z * scale[free]
        return th

    last: dict[str, object] = {}

    def evaluate(z: np.ndarray, only=None, base=None) -> tuple[np.ndarray, Prediction]:
        pred = model.predict(full(z), contractions=use_c, launches=use_l, only=only, base=base)
        r = residual_vector(model, pred, w, sel)
        if not pred.ok or not np.all(np.isfinite(r)):
            return np.full(r.size, 1e3), pred
        return r, pred

    def fun(z: np.ndarray) -> np.ndarray:
        r, pred = evaluate(z)
        last.update(z=z.copy(), r=r, pred=pred)
        return r

    zlo, zhi = lo[free] / scale[free], hi[free] / scale[free]
    seen = [model.runs_seen_by(n) for n in np.array(model.names)[free]]

    def jac(z: np.ndarray) -> np.ndarray:
        """Forward differences as least_squares takes them (same steps, bounds flip),
        but a parameter that only some runs see re-simulates only those runs."""
        if "z" not in last or not np.array_equal(last["z"], z):
            fun(z)
        r0, pred0 = last["r"], last["pred"]
        h = forward_steps(z, zlo, zhi)
        out = np.empty((r0.size, z.size))
        for j in range(z.size):
            zj = z.copy()
            zj[j] += h[j]
            if seen[j] is None:
                rj, _ = evaluate(zj)
            else:
                rj, _ = evaluate(zj, only=seen[j], base=pred0)
            out[:, j] = (rj - r0) / (zj[j] - z[j])
        return out

    z0 = np.clip(theta[free] / scale[free], zlo, zhi)
    res = least_squares(
        fun,
        z0,
        jac=jac,
        bounds=(zlo, zhi),
        method="trf",
        x_scale="jac",
        max_nfev=max_nfev,
        xtol=tol,
        ftol=tol,
    )
    return full(res.x), res


def forward_steps(z: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Forward-difference steps: ``DIFF_STEP`` relative to |z| (sqrt(eps) x max(1, |z|)
    where z is 0), flipped backwards where the forward step would leave the bounds.
    These are SciPy's own rules for ``diff_step`` with the 2-point scheme, so the
    optimiser's path does not depend on who computes the Jacobian."""
    sign = np.where(z >= 0, 1.0, -1.0)
    h = DIFF_STEP * sign * np.abs(z)
    dx = (z + h) - z
    h = np.where(dx == 0, np.sqrt(np.finfo(float).eps) * sign * np.maximum(1.0, np.abs(z)), h)
    out = (z + h < lo) | (z + h > hi)
    fits = np.abs(h) <= np.maximum(z - lo, hi - z)
    h = np.where(out & fits, -h, h)
    up = (hi - z >= z - lo) & ~fits
    return np.where(up, hi - z, np.where(~fits, -(z - lo), h))


def fit(
    model: DynamicModel,
    *,
    theta0: np.ndarray | None = None,
    weights: Weights | None = None,
    selection: Selection | None = None,
    max_nfev: int = 40,
    staged: bool = True,
) -> FitResult:
    """Fit ``model``'s parameters to the selected data.

    Staged, because each stage is cheap and well conditioned: (A) everything the
    contraction runs see, on the contraction trajectories alone; (B) the
    launch-only parameters (plate mass, launch-only causes) on the launch
    heights; (C) a joint polish of all parameters on all data, whose Jacobian
    also gives the covariance. The gate-area corrections are held at their start
    through (A)-(C) and released in (D), a last joint polish (docs/DYNAMIC_MODEL.md:
    released from the start they steered the structural fit into other basins), and
    so are the tracking offset (:func:`tracking_param`) and a folding loss started
    off (:func:`late_if_off`).
    ``staged=False`` is one joint polish from ``theta0``, corrections included.
    Weights are fixed scales (``Weights``) so the
    objective does not move under the optimiser; the residual scales and the
    effective sample size are re-estimated afterwards for the covariance and
    the BIC.
    """
    sel = selection or Selection.all(model)
    lo, hi = model.bounds()
    theta = model.start() if theta0 is None else np.clip(np.asarray(theta0, float), lo, hi)
    w = weights or Weights.start()
    lmask = launch_only(model)
    # staged fits hold the gate-area corrections at their start (the prior's mean,
    # the drop test taken as exact) and the tracking offset (at 0) until the last
    # stage: the nuisance parameters then refine the structural optimum instead of
    # steering the structural fit into a basin they imitate
    hold = (gate_params(model) | tracking_param(model)) if staged else np.zeros(theta.size, bool)
    if staged:
        hold = hold | late_if_off(model, theta)
    movable = lo < hi  # a held parameter (measured on the rig) has equal bounds
    no_l = Selection(sel.trials, np.zeros_like(sel.launches))
    no_c = Selection(np.zeros_like(sel.trials), sel.launches)
    stage_a = ~lmask & ~hold & movable
    budget = max_nfev if not staged else POLISH_NFEV

    def stages(theta: np.ndarray) -> tuple[np.ndarray, OptimizeResult, int]:
        nfev = 0
        if staged and sel.trials.any() and stage_a.any():
            theta, res = _solve(model, theta, stage_a, no_l, w, STAGE_A_NFEV, STAGE_A_TOL)
            nfev += res.nfev
        if staged and sel.launches.any() and (lmask & movable).any():
            theta, res = _solve(model, theta, lmask & movable, no_c, w, max_nfev, 1e-6)
            nfev += res.nfev
        theta, res = _solve(model, theta, movable & ~hold, sel, w, budget, POLISH_TOL)
        nfev += res.nfev
        if hold.any():
            last = budget if not staged else FINAL_NFEV
            theta, res = _solve(model, theta, movable, sel, w, last, POLISH_TOL)
            nfev += res.nfev
        return theta, res, nfev

    start = theta
    theta, res, nfev = stages(start)
    # the structure was found with the offset held at its start; when the last polish
    # moved it far, find the structure again with the offset held where it went
    track = np.flatnonzero(tracking_param(model) & movable)
    passes = REANCHOR_PASSES if staged and track.size else 0
    for _ in range(passes):
        i = int(track[0])
        if abs(theta[i] - start[i]) <= REANCHOR_M:
            break
        start = start.copy()
        start[i] = theta[i]
        again, res_again, n = stages(start)
        nfev += n
        if res_again.cost < res.cost:
            theta, res = again, res_again
    scale = _scales(model)
    pred = model.predict(theta)
    w_est = estimate_weights(model, pred, sel)
    layout = residual_layout(model, sel)
    assert res.fun.size == layout.size
    n_eff = (
        layout.count("contraction") * w_est.ess_fraction
        + layout.count("launch") * w_est.launch_ess_fraction
        + layout.count("launch_primed")
    )
    # held parameters: zero Jacobian columns, reported as at a bound (no variance)
    jac_all = np.zeros((res.fun.size, theta.size))
    jac_all[:, movable] = res.jac
    at_bound = np.ones(theta.size, bool)
    at_bound[movable] = np.abs(res.active_mask) > 0
    # covariance with the residual-based scales: rescale the Jacobian blocks
    jac = jac_all / scale[None, :]
    fac = np.ones(jac.shape[0])
    fac[layout.contraction] = w_est.contraction_per_m / w.contraction_per_m
    fac[layout.launch] = w.sigma_launch_m / w_est.sigma_launch_m
    fac[layout.launch_primed] = w.sigma_launch_primed_m / w_est.sigma_launch_primed_m
    jac = jac * fac[:, None]
    resid = res.fun * fac
    return FitResult(
        model=model,
        theta=theta,
        cov=covariance(jac, resid, n_eff, at_bound),
        weights=w_est,
        fit_weights=w,
        prediction=pred,
        cost=float(res.cost),
        layout=layout,
        n_eff=float(n_eff),
        jac=jac,
        residual=resid,
        nfev=nfev,
        jac_fit=jac_all / scale[None, :],
        residual_fit=res.fun.copy(),
    )


def covariance(
    jac: np.ndarray, resid: np.ndarray, n_eff: float, at_bound: np.ndarray
) -> np.ndarray | None:
    """``s^2 (J^T J)^-1`` over the parameters not at a bound (0 for those at one).

    ``s^2 = sum(r^2) / (N_eff - k)``; None when the normal matrix cannot be inverted.
    """
    k = jac.shape[1]
    try:
        # in column-normalised coordinates: SI columns differ by ten orders of
        # magnitude, and a pseudo-inverse would silently zero the small ones
        norm = np.sqrt(np.sum(jac**2, axis=0))
        norm[norm == 0] = 1.0
        jn = jac / norm
        jtj = jn.T @ jn
        s2 = float(resid @ resid) / max(n_eff - k, 1.0)
        active = at_bound
        inv = np.linalg.pinv(jtj[np.ix_(~active, ~active)], rcond=1e-12)
        cov = np.full((k, k), np.nan)
        cov[np.ix_(~active, ~active)] = s2 * inv / np.outer(norm[~active], norm[~active])
        cov[active, :] = 0.0
        cov[:, active] = 0.0
    except np.linalg.LinAlgError:
        return None
    return cov


MULTISTART_POLYTROPIC = (1.35,)
"""Extra starting values of the polytropic index for :func:`fit_multistart`.

The contractions fix the exhaust time, which trades discharge (``cd_small``,
``cd_large``) against trapped-air stiffness (``polytropic_index``, dead volume):
the least-squares surface has several basins along that valley, and which one
the staged fit reaches from ``model.start()`` can be decided by rounding
(docs/DIAGNOSE.md, section 3, "Starting points"). One start near the adiabatic
end of the range (the default starts at 1.2) reaches the other basin."""


MULTISTART_FOLD_LOSS = 3.0
"""Start of the folding loss (N s/m) of :func:`fit_multistart`'s lossy fit: about
critical damping of a ~30 g cap on a ~100 N/m folded wall (``2 sqrt(k m)``)."""

FOLD_LOSS_BIC = 10.0
"""How much lower the lossy fit's BIC must be, beyond the extra parameter's
``log N_eff``, for :func:`fit_multistart` to keep it: strong evidence (a Bayes factor
of ~150). Below that the folded wall is taken as lossless, which is the model every
bench dataset and data/reference were diagnosed with before the term."""


def multistart_starts(
    model: DynamicModel,
    *,
    theta0: np.ndarray | None = None,
    fixed: dict[str, float] | None = None,
) -> list[np.ndarray]:
    """The starting points of :func:`fit_multistart`, in the order it tries them.

    ``fixed`` overrides start values (a cause's magnitude).
    """
    base_start = model.start() if theta0 is None else np.asarray(theta0, float).copy()
    for name, value in (fixed or {}).items():
        base_start[model.names.index(name)] = value
    starts = [base_start]
    if "polytropic_index" in model.names:
        i = model.names.index("polytropic_index")
        for n in MULTISTART_POLYTROPIC:
            th = base_start.copy()
            th[i] = n
            starts.append(th)
    return starts


def lowest_cost(results: list[FitResult]) -> FitResult:
    """The first of the lowest-cost fits (ties go to the earlier start), marked multistart."""
    best: FitResult | None = None
    for res in results:
        if best is None or res.cost < best.cost:
            best = res
    assert best is not None
    best.multistart = True
    return best


def fit_multistart(
    model: DynamicModel,
    *,
    theta0: np.ndarray | None = None,
    fixed: dict[str, float] | None = None,
    jobs: int = 1,
) -> FitResult:
    """The lowest-cost staged fit over a few starting points (see MULTISTART_POLYTROPIC),
    with the folded wall's structure chosen by the data (:data:`FOLD_LOSS_BIC`): the
    lossless fit is the result, with the loss pinned at 0 (the candidates fitted on it
    keep the pin), unless one more fit with the loss, started lossy, beats it strongly.

    Used by ``host diagnose``, whose comparisons between nested models are only
    meaningful if each is fitted to its own optimum, not to whichever basin a
    single start happened to fall in. ``fixed`` overrides start values (a
    cause's magnitude). ``host calibrate`` keeps the single fit for speed. The
    starts are independent fits: ``jobs`` worker processes fit them at once
    (:mod:`host.jobs`; the result does not depend on ``jobs``).
    """
    i = model.names.index(FOLD_LOSS) if FOLD_LOSS in model.names else None
    lo, hi = model.bounds()
    if i is None or lo[i] == hi[i]:
        starts = multistart_starts(model, theta0=theta0, fixed=fixed)
        return lowest_cost(run_all([(fit, (model,), {"theta0": th}) for th in starts], jobs))
    # the folded wall's structure: lossless (the loss held at 0, the fit as it was before
    # the term) unless a lossy fit, started in the lossy basin, beats it strongly
    lossless = model.pinned_at(FOLD_LOSS, 0.0)
    starts = multistart_starts(lossless, theta0=theta0, fixed=fixed)
    lossy_start = starts[-1].copy()
    lossy_start[i] = MULTISTART_FOLD_LOSS
    tasks = [(fit, (lossless,), {"theta0": th}) for th in starts]
    tasks.append((fit, (model,), {"theta0": lossy_start}))
    results = run_all(tasks, jobs)
    best, lossy = lowest_cost(results[:-1]), results[-1]
    w = best.weights
    gain = bic_of(best.prediction, lossless, w, best.theta.size) - bic_of(
        lossy.prediction, model, w, lossy.theta.size
    )
    if gain > FOLD_LOSS_BIC + float(np.log(max(best.n_eff, 2.0))):
        lossy.multistart = True
        return lossy
    return best
