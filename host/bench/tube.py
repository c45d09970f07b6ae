"""The tube's elastic force and its static extension.

Extension (x > 0): the fibre wrap stops the tube from bulging, so the wall is
stretched axially with its circumference held (pure-shear kinematics:
lambda_1 = lambda, lambda_2 = 1, lambda_3 = 1/lambda). A Gent material gives the
nominal axial stress mu (lambda - lambda^-3) / (1 - (I1 - 3)/Jm): linear at small
strain and stiffening towards the locking stretch, as latex does.

Contraction past rest length (x < 0): the thin wall cannot carry compression,
so it buckles and folds on itself with a small stiffness, until the end cap
meets the housing (a stiff contact). That low branch is what lets a fast stroke
overshoot its rest length (the paper's Fig. 16).
"""

from __future__ import annotations

import numpy as np

from host.bench.preset import Tube


def elastic_force_n(
    tube: Tube,
    x_m: np.ndarray,
    stiffness_scale: np.ndarray | float = 1.0,
    fold_limit_m: np.ndarray | float | None = None,
) -> np.ndarray:
    """Force the tube pulls its end cap back with (positive when extended).

    ``fold_limit_m`` overrides the preset's fold depth per run: how the tube folds
    (one fold or two, which side) differs from stroke to stroke.
    """
    x = np.asarray(x_m, dtype=float)
    lam = 1.0 + np.maximum(x, 0.0) / tube.rest_length_m
    lam2 = lam * lam
    i1_minus_3 = lam2 + 1.0 / lam2 - 2.0
    denominator = np.maximum(1.0 - i1_minus_3 / tube.gent_jm, 0.02)
    gent = (tube.shear_modulus_pa * tube.wall_area_m2) * (lam - 1.0 / (lam2 * lam)) / denominator
    folded = tube.buckle_stiffness_n_per_m * np.minimum(x, 0.0)
    limit = tube.fold_limit_m if fold_limit_m is None else fold_limit_m
    contact = tube.fold_contact_n_per_m * np.minimum(x - limit, 0.0)
    return stiffness_scale * (gent + folded) + contact


def static_extension_m(
    tube: Tube,
    net_force_n: np.ndarray,
    stiffness_scale: np.ndarray | float = 1.0,
) -> np.ndarray:
    """Extension at which the elastic force balances ``net_force_n`` (bisection)."""
    f = np.asarray(net_force_n, dtype=float)
    scale = np.broadcast_to(np.asarray(stiffness_scale, dtype=float), f.shape)
    lo = np.full(f.shape, tube.fold_limit_m * 1.5)
    hi = np.full(f.shape, 3.0 * tube.rest_length_m)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        above = elastic_force_n(tube, mid, scale) > f
        hi = np.where(above, mid, hi)
        lo = np.where(above, lo, mid)
    return 0.5 * (lo + hi)
