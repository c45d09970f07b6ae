"""Least-squares polynomial fits that carry their own fit statistics.

Every fit of the paper model (static quadratic, drop lines, coefficient
quadratics, the Co quintic) is a polynomial; one helper keeps the statistics
(r2, rmse, coefficient standard errors) computed the same way everywhere, so
calibration.json reports comparable numbers. ``x`` is rescaled internally
before solving because SI values (Pa, m^2) make raw Vandermonde matrices
hopelessly ill-conditioned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PolyFit:
    """y = sum(coeffs[k] * x**k), ascending powers, with fit statistics.

    ``stderr`` is None when the fit has no residual degrees of freedom (an exact
    interpolation cannot estimate its own noise). ``through_origin`` fits force
    ``coeffs[0] = 0``.
    """

    coeffs: tuple[float, ...]
    stderr: tuple[float, ...] | None
    r2: float | None
    rmse: float
    n: int
    degree: int

    def __call__(self, x: np.ndarray | float) -> np.ndarray:
        x = np.asarray(x, float)
        y = np.zeros_like(x)
        for c in reversed(self.coeffs):
            y = y * x + c
        return y

    def derivative(self, x: np.ndarray | float) -> np.ndarray:
        x = np.asarray(x, float)
        y = np.zeros_like(x)
        for k in range(len(self.coeffs) - 1, 0, -1):
            y = y * x + k * self.coeffs[k]
        return y


def polyfit(x: np.ndarray, y: np.ndarray, degree: int, *, through_origin: bool = False) -> PolyFit:
    """Ordinary least squares of ``y`` on powers of ``x`` (0..degree, or 1..degree)."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    n = x.size
    scale = float(np.max(np.abs(x))) if n and np.max(np.abs(x)) > 0 else 1.0
    powers = np.arange(1 if through_origin else 0, degree + 1)
    design = (x[:, None] / scale) ** powers[None, :]
    beta, *_ = np.linalg.lstsq(design, y, rcond=None)
    resid = y - design @ beta
    dof = n - powers.size
    sse = float(resid @ resid)
    stderr_scaled: np.ndarray | None = None
    if dof > 0:
        s2 = sse / dof
        try:
            cov = s2 * np.linalg.inv(design.T @ design)
            stderr_scaled = np.sqrt(np.clip(np.diag(cov), 0.0, None))
        except np.linalg.LinAlgError:
            stderr_scaled = None
    unscale = scale ** powers.astype(float)
    coeffs = np.zeros(degree + 1)
    coeffs[powers] = beta / unscale
    stderr: tuple[float, ...] | None = None
    if stderr_scaled is not None:
        se = np.zeros(degree + 1)
        se[powers] = stderr_scaled / unscale
        stderr = tuple(float(v) for v in se)
    sst = float(np.sum((y - y.mean()) ** 2)) if n else 0.0
    r2 = 1.0 - sse / sst if sst > 0 else None
    return PolyFit(
        coeffs=tuple(float(c) for c in coeffs),
        stderr=stderr,
        r2=r2,
        rmse=float(np.sqrt(sse / n)) if n else 0.0,
        n=int(n),
        degree=degree,
    )
