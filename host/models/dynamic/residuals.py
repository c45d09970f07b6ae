"""The dynamic fit's residual vector: its blocks, their weights, its layout, the BIC.

Pooled over trials: every fitted frame of every contraction trial and every
launch height is one residual. The two kinds have different scales (sub-mm
tracking vs cm launch scatter), so each block is weighted by 1/sigma of its
own residuals. Frames of one trajectory are strongly autocorrelated (the
residual is model error, smooth in time), so the contraction block also gets an
effective sample size from the residuals' lag-1 autocorrelation rho:
``N_eff = N (1 - rho) / (1 + rho)``. The BIC and the covariance use the same
effective sample size, which is what keeps hundreds of correlated frames from
passing for hundreds of independent observations.

The vector is laid out in :data:`BLOCKS` order. :class:`ResidualLayout` is the
one statement of that layout (where each block sits, which run each row
belongs to); the fit, its covariance and the held-out errors of ``host
diagnose`` all read it instead of counting rows themselves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from host.models.dynamic.model import DynamicModel, Prediction

FRAME_STEP = 3
"""Every third tracked frame (320 Hz) enters the fit: at 960 Hz neighbouring frames carry
almost the same information (the effective sample size is a few % of N anyway)
and a third of the residual vector is a third of the linear algebra per iteration."""
START_SIGMA_CONTRACTION_M = 1.0e-3
START_SIGMA_LAUNCH_M = 5e-3
START_SIGMA_LAUNCH_PRIMED_M = 0.5e-3
"""Start scale of a launch's primed-displacement residual: payload placement moves
the primed cap by a fraction of a mm from launch to launch (re-estimated from
the residuals after the fit)."""
MIN_SIGMA_LAUNCH_PRIMED_M = 0.05e-3
"""Floor of that scale: the tracker's own noise on an average of ten frames."""
START_ESS_FRACTION = 0.02
SIGMA_PRIMED_M = 0.3e-3
"""Scale of a primed-extension residual: tracking jitter over two frames plus the
static curve's own fit error (~0.15 + 0.25 mm)."""

BLOCKS = ("contraction", "launch", "primed", "launch_primed", "priors")
"""The residual vector's blocks, in order (:class:`ResidualLayout`)."""


@dataclass
class Weights:
    """The scales that weight each block (fixed during a fit, re-estimated after it)."""

    sigma_contraction_m: float
    sigma_launch_m: float
    ess_fraction: float  # contraction N_eff / N
    sigma_launch_primed_m: float = START_SIGMA_LAUNCH_PRIMED_M
    launch_ess_fraction: float = 1.0  # launch N_eff / N (:func:`launch_ess_fraction`)

    @staticmethod
    def start() -> Weights:
        """The start scales a fit is weighted with unless it is given others."""
        return Weights(START_SIGMA_CONTRACTION_M, START_SIGMA_LAUNCH_M, START_ESS_FRACTION)

    @property
    def contraction_per_m(self) -> float:
        """Weight of one fitted contraction frame (1/m): sqrt(N_eff / N) / sigma."""
        return float(np.sqrt(self.ess_fraction) / self.sigma_contraction_m)

    def to_json(self) -> dict[str, float]:
        return {
            "sigma_contraction_mm": self.sigma_contraction_m * 1e3,
            "sigma_launch_mm": self.sigma_launch_m * 1e3,
            "contraction_ess_fraction": self.ess_fraction,
            "sigma_launch_primed_mm": self.sigma_launch_primed_m * 1e3,
            "launch_ess_fraction": self.launch_ess_fraction,
        }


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


@dataclass(frozen=True)
class ResidualLayout:
    """Where each block of :func:`residual_vector` sits, and whose row each row is.

    The blocks (:data:`BLOCKS`): ``contraction`` (every ``FRAME_STEP``-th frame of
    each selected trial, trial by trial), ``launch`` (the selected launch
    heights), ``primed`` (one primed extension per selected contraction trial),
    ``launch_primed`` (the selected launches whose primed displacement was
    tracked) and ``priors`` (one per gate-area correction). ``run`` is the run
    (index into ``model.runs``) of every row, -1 for a prior, which is not data.
    """

    contraction: slice
    launch: slice
    primed: slice
    launch_primed: slice
    priors: slice
    run: np.ndarray

    @property
    def size(self) -> int:
        return int(self.run.size)

    def count(self, block: str) -> int:
        """Rows of one block."""
        s: slice = getattr(self, block)
        return s.stop - s.start


def launch_primed_mask(model: DynamicModel) -> np.ndarray:
    """Mask over launches: those whose primed displacement was tracked."""
    launch = model.characterisation.dataset.launch
    if launch is None:
        return np.zeros(0, bool)
    return np.isfinite(launch.primed_m)


def residual_layout(model: DynamicModel, sel: Selection) -> ResidualLayout:
    """The layout of ``residual_vector(model, ..., sel)``."""
    nc = model.runs.n_contraction
    trials = np.flatnonzero(sel.trials)
    frames = [
        model.characterisation.dataset.contraction.trials[i].displacement_m[::FRAME_STEP].size
        for i in trials
    ]
    rows = {
        "contraction": np.repeat(trials, frames).astype(int),
        "launch": nc + np.flatnonzero(sel.launches),
        "primed": trials,
        "launch_primed": nc + np.flatnonzero(sel.launches & launch_primed_mask(model)),
        "priors": np.full(model.gates.angles_deg.size, -1),
    }
    slices, start = {}, 0
    for name in BLOCKS:
        slices[name] = slice(start, start + rows[name].size)
        start += rows[name].size
    return ResidualLayout(**slices, run=np.concatenate([rows[n] for n in BLOCKS]))


def contraction_residuals(model: DynamicModel, pred: Prediction) -> list[np.ndarray]:
    return [
        pred.contraction_m[i] - t.displacement_m
        for i, t in enumerate(model.characterisation.dataset.contraction.trials)
    ]


def _contraction_block(
    model: DynamicModel, pred: Prediction, weights: Weights, sel: Selection
) -> list[np.ndarray]:
    """The ``contraction`` block: every ``FRAME_STEP``-th frame of the selected trials,
    weighted. From the prediction's concatenated curves when it has them (one
    subtraction and one gather, the same numbers as trial by trial)."""
    wc = weights.contraction_per_m
    flat = pred.contraction_flat_m
    char = model.characterisation
    if flat is not None and flat.size == char.tracked_flat_m.size:
        index, trial = char.strided_frames(FRAME_STEP)
        pick = index[np.asarray(sel.trials, bool)[trial]]
        return [(flat[pick] - char.tracked_flat_m[pick]) * wc]
    rc = contraction_residuals(model, pred)
    return [r[::FRAME_STEP] * wc for r, k in zip(rc, sel.trials, strict=True) if k]


def launch_residuals(model: DynamicModel, pred: Prediction) -> np.ndarray:
    launch = model.characterisation.dataset.launch
    if launch is None:
        return np.zeros(0)
    return pred.height_m - launch.height_m


def primed_residuals(model: DynamicModel, pred: Prediction) -> np.ndarray:
    """Per contraction trial: mean (model - data) over the frames before the valve moves.

    The primed extension is a static equilibrium read off each trial; its error is
    tracking noise, not the smooth model error of the stroke, so it gets its own
    block at the noise scale instead of the effective-sample-size discount. It is
    what carries a supply droop or a softening tube (both change the primed
    extension run by run).
    """
    index, valid, measured = model.characterisation.primed_frames
    if index.shape[0] == 0:
        return np.zeros(0)
    flat = pred.contraction_flat_m
    if flat is not None and flat.size:  # the same frames, gathered in one go
        at = model.characterisation.frame_starts[:, None] + index
        simulated = flat[np.minimum(at, flat.size - 1)]  # padding reads a frame it masks
    else:
        simulated = np.array([c[i] for c, i in zip(pred.contraction_m, index, strict=True)])
    # padding adds exact zeros at the end of each row: the sums equal the per-trial
    # means' sums (a few frames, summed in order), so this is np.mean bit for bit
    err = np.where(valid, simulated - measured, 0.0)
    return err.sum(axis=1) / valid.sum(axis=1)


def launch_primed_residuals(model: DynamicModel, pred: Prediction) -> np.ndarray:
    """Per launch: simulated minus tracked primed displacement (NaN where not tracked).

    A launch's primed extension is where the static curve, the weight of plate and
    payload and any pre-stretch put the cap. From the heights alone a heavier
    plate stands in for a pre-stretch (the two are nearly interchangeable:
    docs/DIAGNOSE.md, "Known limits"); the tracked primed displacement pins the
    extension itself.
    """
    launch = model.characterisation.dataset.launch
    if launch is None or pred.launch_x0_m is None:
        return np.zeros(0)
    return pred.launch_x0_m - launch.primed_m


def prior_residuals(model: DynamicModel, pred: Prediction) -> np.ndarray:
    if pred.theta is None:
        raise ValueError("a prediction without its parameters has no prior residuals")
    return model.prior_residuals(pred.theta)


def residual_vector(
    model: DynamicModel, pred: Prediction, weights: Weights, sel: Selection
) -> np.ndarray:
    """Weighted residuals of the selected data, laid out as :func:`residual_layout` says.

    The priors (:meth:`DynamicModel.prior_residuals`) are already in units of
    their sd and are not data: cross-validation never holds them out.
    """
    blocks = {
        "contraction": _contraction_block(model, pred, weights, sel),
        "launch": [launch_residuals(model, pred)[sel.launches] / weights.sigma_launch_m],
        "primed": [primed_residuals(model, pred)[sel.trials] / SIGMA_PRIMED_M],
        "launch_primed": [
            launch_primed_residuals(model, pred)[sel.launches & launch_primed_mask(model)]
            / weights.sigma_launch_primed_m
        ],
        "priors": [prior_residuals(model, pred)],
    }
    return np.concatenate([r for name in BLOCKS for r in blocks[name]])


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
    each angle's mean, and without the discount six angle means would count as
    dozens of launches (docs/DIAGNOSE.md, section 3).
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
    """The block scales and effective sample sizes of a prediction's residuals."""
    rc = [r for r, k in zip(contraction_residuals(model, pred), sel.trials, strict=True) if k]
    allc = np.concatenate(rc) if rc else np.zeros(1)
    rho = lag1(rc)
    rl = launch_residuals(model, pred)[sel.launches]
    sig_l = float(np.sqrt(np.mean(rl**2))) if rl.size else START_SIGMA_LAUNCH_M
    rq = launch_primed_residuals(model, pred)[sel.launches & launch_primed_mask(model)]
    sig_q = float(np.sqrt(np.mean(rq**2))) if rq.size else START_SIGMA_LAUNCH_PRIMED_M
    launch = model.characterisation.dataset.launch
    angles = launch.angle_deg[sel.launches] if launch is not None else np.zeros(0)
    return Weights(
        sigma_contraction_m=max(float(np.sqrt(np.mean(allc**2))), 1e-5),
        sigma_launch_m=max(sig_l, 0.5e-3),
        ess_fraction=max((1 - rho) / (1 + rho), 1e-3),
        sigma_launch_primed_m=max(sig_q, MIN_SIGMA_LAUNCH_PRIMED_M),
        launch_ess_fraction=launch_ess_fraction(rl, angles),
    )


def bic_of(pred: Prediction, model: DynamicModel, weights: Weights, k: int) -> float:
    """BIC with effective sample sizes (Gaussian, sigma profiled per block), all data."""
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
    rq = launch_primed_residuals(model, pred)[launch_primed_mask(model)]
    if rq.size:
        total += rq.size * np.log(max(float(rq @ rq) / rq.size, 1e-30))
        n_eff += rq.size
    # the priors' -2 log density (their sd is known, so no log-sse term)
    total += float(np.sum(prior_residuals(model, pred) ** 2))
    return float(total + k * np.log(n_eff))
