"""Held-out errors without refitting: one Newton step from the full fit per fold.

Leaving a fold f out of a least-squares fit moves the optimum by approximately
one Gauss-Newton step of the reduced problem, ``d = -(J_-f^T J_-f)^-1 J_-f^T
r_-f`` (at an exact full-data optimum this is ``(J^T J - J_f^T J_f)^-1 J_f^T
r_f``); the fold's held-out residual is then ``r_f + J_f d``. For a model
with a dozen global parameters fitted to thousands of residuals this is very
close to an exact refit (the benchmark benchmarks/diagnose_confusion.py reports
the check), and it costs no
simulation at all, which is what makes honest cross-validation affordable for
every candidate cause. Parameters at a bound are held fixed.
"""

from __future__ import annotations

import numpy as np

from host.models.dynamic.fitting import FitResult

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


def held_out_residuals(
    result: FitResult, groups: np.ndarray, skip: tuple[int, ...] = ()
) -> np.ndarray:
    """Approximate held-out residual of every residual, fold by fold.

    Folds whose label is in ``skip`` are never held out (their residuals are
    returned as fitted).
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
    for g in np.unique(groups):
        if g in skip or g == PRIOR_GROUP:
            continue
        m = groups == g
        jf = j[m]
        h = jtj - jf.T @ jf + RIDGE * np.eye(jtj.shape[0])
        # Gauss-Newton step of the fit without fold f, from the current point:
        # d = -(J_-f^T J_-f)^-1 J_-f^T r_-f (equal to (..)^-1 J_f^T r_f at an exact
        # optimum, and still right when the optimiser stopped on its budget)
        g_rest = grad - jf.T @ r[m]
        try:
            d = -np.linalg.solve(h, g_rest)
        except np.linalg.LinAlgError:
            d = -np.linalg.lstsq(h, g_rest, rcond=None)[0]
        out[m] = r[m] + jf @ d
    return out


def cv_score(result: FitResult, scheme: str) -> float:
    """Sum of squared held-out (weighted) residuals, the fit's own weights."""
    groups = residual_groups(result, scheme)
    ho = held_out_residuals(result, groups)
    return float(np.sum(ho[groups != PRIOR_GROUP] ** 2))
