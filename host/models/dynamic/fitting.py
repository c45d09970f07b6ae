"""Least-squares fit of the dynamic model to contraction trajectories and launches.

Pooled over trials: every tracked frame of every contraction trial and every
launch height is one residual. The two kinds have different scales (sub-mm
tracking vs cm launch scatter), so each block is weighted by 1/sigma of its
own residuals. Frames of one trajectory are strongly autocorrelated (the
residual is model error, smooth in time), so the contraction block also gets an
effective sample size from the residuals' lag-1 autocorrelation rho:
``N_eff = N (1 - rho) / (1 + rho)``. The weights are set in two passes (start
scales, then the residuals of the first fit). The BIC and the covariance use
the same effective sample size, which is what keeps hundreds of correlated
frames from passing for hundreds of independent observations.

Uncertainty: ``cov = s^2 (J^T J)^-1`` from the weighted Jacobian at the optimum,
with ``s^2 = sum(r^2) / (N_eff - k)``. Intervals are +-1.96 sd, clipped to
bounds. Parameters are fitted in scaled units (each divided by a typical
magnitude) so finite-difference steps make sense for m^2 and kg alike.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from host.models.dynamic.model import DynamicModel, Prediction

START_SIGMA_CONTRACTION_M = 1.0e-3
START_SIGMA_LAUNCH_M = 5e-3
START_SIGMA_LAUNCH_PRIMED_M = 0.5e-3
"""Start scale of a launch's primed-displacement residual: payload placement moves
the primed cap by a fraction of a mm from launch to launch (re-estimated from
the residuals after the fit)."""
MIN_SIGMA_LAUNCH_PRIMED_M = 0.05e-3
"""Floor of that scale: the tracker's own noise on an average of ten frames."""
START_ESS_FRACTION = 0.02
DIFF_STEP = 1e-2
FRAME_STEP = 3
"""Every third tracked frame (320 Hz) enters the fit: at 960 Hz neighbouring frames carry
almost the same information (the effective sample size is a few % of N anyway)
and a third of the residual vector is a third of the linear algebra per iteration."""
STAGE_A_NFEV = 80
STAGE_A_TOL = 1e-8
POLISH_NFEV = 12
POLISH_TOL = 1e-8
"""The joint polish must not stop on a relative cost change: launches are a small
part of the total cost, and an improvement of the launch fit alone would look
like convergence. It is bounded by its evaluation budget instead."""


@dataclass
class Weights:
    sigma_contraction_m: float
    sigma_launch_m: float
    ess_fraction: float  # contraction N_eff / N
    sigma_launch_primed_m: float = START_SIGMA_LAUNCH_PRIMED_M
    launch_ess_fraction: float = 1.0  # launch N_eff / N (:func:`launch_ess_fraction`)

    def to_json(self) -> dict[str, float]:
        return {
            "sigma_contraction_mm": self.sigma_contraction_m * 1e3,
            "sigma_launch_mm": self.sigma_launch_m * 1e3,
            "contraction_ess_fraction": self.ess_fraction,
            "sigma_launch_primed_mm": self.sigma_launch_primed_m * 1e3,
            "launch_ess_fraction": self.launch_ess_fraction,
        }

    @staticmethod
    def from_json(doc: dict[str, float]) -> Weights:
        primed_mm = doc.get("sigma_launch_primed_mm", START_SIGMA_LAUNCH_PRIMED_M * 1e3)
        return Weights(
            doc["sigma_contraction_mm"] * 1e-3,
            doc["sigma_launch_mm"] * 1e-3,
            doc["contraction_ess_fraction"],
            primed_mm * 1e-3,
            doc.get("launch_ess_fraction", 1.0),
        )


@dataclass
class Selection:
    """Which data enter the fit (masks over contraction trials and launches)."""

    trials: np.ndarray  # bool per contraction trial
    launches: np.ndarray  # bool per launch

    @staticmethod
    def all(model: DynamicModel) -> Selection:
        return Selection(
            np.ones(model.runs.n_contraction, bool), np.ones(model.runs.n_launch, bool)
        )


@dataclass
class FitResult:
    model: DynamicModel
    theta: np.ndarray
    cov: np.ndarray | None
    weights: Weights
    prediction: Prediction
    cost: float
    n_contraction: int
    n_launch: int
    n_eff: float
    jac: np.ndarray | None = None  # weighted by the residual-based weights
    residual: np.ndarray | None = None
    jac_fit: np.ndarray | None = None  # weighted by the fixed fitting weights (comparable
    residual_fit: np.ndarray | None = None  # across models fitted with the same weights)
    nfev: int = 0
    extra: dict = field(default_factory=dict)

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


def _scales(model: DynamicModel) -> np.ndarray:
    return np.array([max(abs(p.start), 0.1 * (p.upper - p.lower), 1e-300) for p in model.params])


def contraction_residuals(model: DynamicModel, pred: Prediction) -> list[np.ndarray]:
    return [
        pred.contraction_m[i] - t.displacement_m
        for i, t in enumerate(model.rigging.dataset.contraction.trials)
    ]


def launch_residuals(model: DynamicModel, pred: Prediction) -> np.ndarray:
    launch = model.rigging.dataset.launch
    if launch is None:
        return np.zeros(0)
    return pred.height_m - launch.height_m


SIGMA_PRIMED_M = 0.3e-3
"""Scale of a primed-extension residual: tracking jitter over two frames plus the
static curve's own fit error (~0.15 + 0.25 mm)."""


def primed_residuals(model: DynamicModel, pred: Prediction) -> np.ndarray:
    """Per contraction trial: mean (model - data) over the frames before the valve moves.

    The primed extension is a static equilibrium read off each trial; its error is
    tracking noise, not the smooth model error of the stroke, so it gets its own
    block at the noise scale instead of the effective-sample-size discount. It is
    what carries a supply droop or a softening tube (both change the primed
    extension run by run).
    """
    index, valid, measured = model.rigging.primed_frames
    if index.shape[0] == 0:
        return np.zeros(0)
    simulated = np.array([c[i] for c, i in zip(pred.contraction_m, index, strict=True)])
    # padding adds exact zeros at the end of each row: the sums equal the per-trial
    # means' sums (a few frames, summed in order), so this is np.mean bit for bit
    err = np.where(valid, simulated - measured, 0.0)
    return err.sum(axis=1) / valid.sum(axis=1)


def launch_primed_measured(model: DynamicModel) -> np.ndarray:
    """Mask over launches: those whose primed displacement was tracked."""
    launch = model.rigging.dataset.launch
    if launch is None:
        return np.zeros(0, bool)
    return np.isfinite(launch.primed_m)


def launch_primed_residuals(model: DynamicModel, pred: Prediction) -> np.ndarray:
    """Per launch: simulated minus tracked primed displacement (NaN where not tracked).

    A launch's primed extension is where the static curve, the weight of plate and
    payload and any pre-stretch put the cap. From the heights alone a heavier
    plate stands in for a pre-stretch (the fit traded them at r = 0.987); the
    tracked primed displacement pins the extension itself.
    """
    launch = model.rigging.dataset.launch
    if launch is None or pred.launch_x0_m is None:
        return np.zeros(0)
    return pred.launch_x0_m - launch.primed_m


def residual_vector(
    model: DynamicModel, pred: Prediction, weights: Weights, sel: Selection
) -> np.ndarray:
    """Weighted residuals, in blocks: contraction frames (every FRAME_STEP-th),
    launch heights, primed extensions of the contraction trials, tracked primed
    displacements of the launches (where launch.csv has them), priors.

    The priors (:meth:`DynamicModel.prior_residuals`) are already in units of
    their sd and are not data: cross-validation never holds them out.
    """
    rc = contraction_residuals(model, pred)
    wc = np.sqrt(weights.ess_fraction) / weights.sigma_contraction_m
    parts = [r[::FRAME_STEP] * wc for r, keep in zip(rc, sel.trials, strict=True) if keep]
    rl = launch_residuals(model, pred)[sel.launches] / weights.sigma_launch_m
    rp = primed_residuals(model, pred)[sel.trials] / SIGMA_PRIMED_M
    primed = sel.launches & launch_primed_measured(model)
    rq = launch_primed_residuals(model, pred)[primed] / weights.sigma_launch_primed_m
    return np.concatenate([*parts, rl, rp, rq, prior_residuals(model, pred)])


def prior_residuals(model: DynamicModel, pred: Prediction) -> np.ndarray:
    if pred.theta is None:
        raise ValueError("a prediction without its parameters has no prior residuals")
    return model.prior_residuals(pred.theta)


def lag1(residuals: list[np.ndarray]) -> float:
    num = sum(float(np.dot(r[1:], r[:-1])) for r in residuals if r.size > 2)
    den = sum(float(np.dot(r, r)) for r in residuals if r.size > 2)
    return float(np.clip(num / den, 0.0, 0.999)) if den > 0 else 0.0


def launch_ess_fraction(residual: np.ndarray, group: np.ndarray) -> float:
    """Effective fraction of launches, from the residuals' correlation within an angle.

    Launch scatter is independent from launch to launch, but the model's own error
    at an angle is shared by every launch there: a residual pattern by angle is one
    observation per angle, not one per launch. The intra-class correlation
    ``icc`` of the residuals grouped by commanded angle (one-way ANOVA estimator,
    clipped to [0, 1]) gives the design effect ``1 + (m - 1) icc`` for groups of
    ``m`` launches, and N_eff = N / design effect. It matters for causes that act
    on launches: a drift that raises the heights with block position also moves
    each angle's mean, and without the discount six angle means counted as
    dozens of launches (a null bench dataset, seed 1, scored a rack drift at
    dBIC -5.9 against the -6 threshold).
    """
    labels = np.unique(group)
    if residual.size < 3 or labels.size < 2:
        return 1.0
    sizes = np.array([np.count_nonzero(group == g) for g in labels], float)
    if np.any(sizes < 2):
        return 1.0
    means = np.array([residual[group == g].mean() for g in labels])
    within = float(np.mean([residual[group == g].var(ddof=1) for g in labels]))
    m = float(sizes.mean())
    between = max(float(means.var(ddof=1)) - within / m, 0.0)
    icc = between / (between + within) if between + within > 0 else 0.0
    return 1.0 / (1.0 + (m - 1.0) * icc)


def estimate_weights(model: DynamicModel, pred: Prediction, sel: Selection) -> Weights:
    rc = [r for r, k in zip(contraction_residuals(model, pred), sel.trials, strict=True) if k]
    allc = np.concatenate(rc) if rc else np.zeros(1)
    rho = lag1(rc)
    rl = launch_residuals(model, pred)[sel.launches]
    sig_l = float(np.sqrt(np.mean(rl**2))) if rl.size else START_SIGMA_LAUNCH_M
    rq = launch_primed_residuals(model, pred)[sel.launches & launch_primed_measured(model)]
    sig_q = float(np.sqrt(np.mean(rq**2))) if rq.size else START_SIGMA_LAUNCH_PRIMED_M
    launch = model.rigging.dataset.launch
    angles = launch.angle_deg[sel.launches] if launch is not None else np.zeros(0)
    return Weights(
        sigma_contraction_m=max(float(np.sqrt(np.mean(allc**2))), 1e-5),
        sigma_launch_m=max(sig_l, 0.5e-3),
        ess_fraction=max((1 - rho) / (1 + rho), 1e-3),
        sigma_launch_primed_m=max(sig_q, MIN_SIGMA_LAUNCH_PRIMED_M),
        launch_ess_fraction=launch_ess_fraction(rl, angles),
    )


def bic_of(pred: Prediction, model: DynamicModel, weights: Weights, k: int) -> float:
    rc = contraction_residuals(model, pred)
    rc = [r[::FRAME_STEP] for r in rc]
    n_c = sum(r.size for r in rc)
    sse_c = sum(float(r @ r) for r in rc)
    rl = launch_residuals(model, pred)
    neff_c = n_c * weights.ess_fraction
    total = neff_c * np.log(max(sse_c / max(n_c, 1), 1e-30))
    n_eff = neff_c
    if rl.size:
        neff_l = rl.size * weights.launch_ess_fraction
        total += neff_l * np.log(max(float(rl @ rl) / rl.size, 1e-30))
        n_eff += neff_l
    rp = primed_residuals(model, pred)
    if rp.size:
        total += rp.size * np.log(max(float(rp @ rp) / rp.size, 1e-30))
        n_eff += rp.size
    rq = launch_primed_residuals(model, pred)[launch_primed_measured(model)]
    if rq.size:
        total += rq.size * np.log(max(float(rq @ rq) / rq.size, 1e-30))
        n_eff += rq.size
    # the priors' -2 log density (their sd is known, so no log-sse term)
    total += float(np.sum(prior_residuals(model, pred) ** 2))
    return float(total + k * np.log(n_eff))


def launch_only(model: DynamicModel) -> np.ndarray:
    """Mask of parameters that only launches see (the plate, launch-only causes)."""
    names = model.launch_only_names()
    return np.array([n in names for n in model.names])


def gate_params(model: DynamicModel) -> np.ndarray:
    """Mask of the gate-area corrections (:mod:`host.models.dynamic.gate_areas`)."""
    names = {p.name for p in model.gates.params}
    return np.array([n in names for n in model.names])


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
    released from the start they steered the structural fit into other basins).
    ``staged=False`` is one joint polish from ``theta0``, corrections included.
    Weights are fixed scales (``Weights``) so the
    objective does not move under the optimiser; the residual scales and the
    effective sample size are re-estimated afterwards for the covariance and
    the BIC.
    """
    sel = selection or Selection.all(model)
    lo, hi = model.bounds()
    theta = model.start() if theta0 is None else np.clip(np.asarray(theta0, float), lo, hi)
    w = weights or Weights(START_SIGMA_CONTRACTION_M, START_SIGMA_LAUNCH_M, START_ESS_FRACTION)
    lmask = launch_only(model)
    # staged fits hold the gate-area corrections at their start (the prior's mean,
    # the drop test taken as exact) until the last stage: the nuisance parameters
    # then refine the structural optimum instead of steering the structural fit
    # into a basin they imitate
    hold = gate_params(model) if staged else np.zeros(theta.size, bool)
    movable = lo < hi  # a held parameter (measured on the rig) has equal bounds
    nfev = 0
    no_l = Selection(sel.trials, np.zeros_like(sel.launches))
    no_c = Selection(np.zeros_like(sel.trials), sel.launches)
    stage_a = ~lmask & ~hold & movable
    if staged and sel.trials.any() and stage_a.any():
        theta, res = _solve(model, theta, stage_a, no_l, w, STAGE_A_NFEV, STAGE_A_TOL)
        nfev += res.nfev
    if staged and sel.launches.any() and (lmask & movable).any():
        theta, res = _solve(model, theta, lmask & movable, no_c, w, max_nfev, 1e-6)
        nfev += res.nfev
    everything = movable
    budget = max_nfev if not staged else POLISH_NFEV
    theta, res = _solve(model, theta, everything & ~hold, sel, w, budget, POLISH_TOL)
    nfev += res.nfev
    if hold.any():
        theta, res = _solve(model, theta, everything, sel, w, budget, POLISH_TOL)
        nfev += res.nfev
    scale = _scales(model)
    pred = model.predict(theta)
    w_est = estimate_weights(model, pred, sel)
    rc = contraction_residuals(model, pred)
    n_c = int(sum(r[::FRAME_STEP].size for r, k in zip(rc, sel.trials, strict=True) if k))
    n_l = int(np.count_nonzero(sel.launches))
    n_q = int(np.count_nonzero(sel.launches & launch_primed_measured(model)))
    n_eff = n_c * w_est.ess_fraction + n_l * w_est.launch_ess_fraction + n_q
    # held parameters: zero Jacobian columns, reported as at a bound (no variance)
    jac_all = np.zeros((res.fun.size, theta.size))
    jac_all[:, movable] = res.jac
    at_bound = np.ones(theta.size, bool)
    at_bound[movable] = np.abs(res.active_mask) > 0
    # covariance with the residual-based scales: rescale the Jacobian blocks
    jac = jac_all / scale[None, :]
    n_cr = int(sum(r[::FRAME_STEP].size for r, k in zip(rc, sel.trials, strict=True) if k))
    fac = np.ones(jac.shape[0])
    fac[:n_cr] = (np.sqrt(w_est.ess_fraction) / w_est.sigma_contraction_m) / (
        np.sqrt(w.ess_fraction) / w.sigma_contraction_m
    )
    fac[n_cr : n_cr + n_l] = w.sigma_launch_m / w_est.sigma_launch_m
    n_p = int(np.count_nonzero(sel.trials))
    q0 = n_cr + n_l + n_p
    fac[q0 : q0 + n_q] = w.sigma_launch_primed_m / w_est.sigma_launch_primed_m
    jac = jac * fac[:, None]
    resid = res.fun * fac
    k = theta.size
    cov = None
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
        cov = None
    return FitResult(
        model=model,
        theta=theta,
        cov=cov,
        weights=w_est,
        prediction=pred,
        cost=float(res.cost),
        n_contraction=n_c,
        n_launch=n_l,
        n_eff=float(n_eff),
        jac=jac,
        residual=resid,
        nfev=nfev,
        extra={
            "fit_weights": w.to_json(),
            "fit_sigma_launch_m": w.sigma_launch_m,
            "fit_contraction_weight_per_m": np.sqrt(w.ess_fraction) / w.sigma_contraction_m,
        },
        jac_fit=jac_all / scale[None, :],
        residual_fit=res.fun.copy(),
    )


MULTISTART_POLYTROPIC = (1.35,)
"""Extra starting values of the polytropic index for :func:`fit_multistart`.

The contractions fix the exhaust time, which trades discharge (``cd_small``,
``cd_large``) against trapped-air stiffness (``polytropic_index``, dead volume):
the least-squares surface has several basins along that valley, and which one
the staged fit reaches from ``model.start()`` is decided by rounding (a 1e-15
relative change of one drop-test ratio moved a bench fit from cost 220 to 253).
One start near the adiabatic end of the range (the default starts at 1.2)
reaches the other basin on the data measured (data/reference: cost 194.6 ->
190.4)."""


def fit_multistart(
    model: DynamicModel,
    *,
    theta0: np.ndarray | None = None,
    fixed: dict[str, float] | None = None,
) -> FitResult:
    """The lowest-cost staged fit over a few starting points (see MULTISTART_POLYTROPIC).

    Used by ``host diagnose``, whose comparisons between nested models are only
    meaningful if each is fitted to its own optimum, not to whichever basin a
    single start happened to fall in. ``fixed`` overrides start values (a
    cause's magnitude). ``host calibrate`` keeps the single fit for speed.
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
    best: FitResult | None = None
    for th in starts:
        res = fit(model, theta0=th)
        if best is None or res.cost < best.cost:
            best = res
    assert best is not None
    best.extra["multistart"] = True
    return best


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
    nearly flat, and the picture fails: on a bench dataset with a 1.49 mm2 per
    100 kPa blast leak the covariance gave 1.97 [1.62, 2.32], while pinning the
    leak at 1.49 and refitting the rest cost *less* than the fit (the dead
    volume slid from 46 to 34 cm3).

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
