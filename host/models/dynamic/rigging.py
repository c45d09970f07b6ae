"""What the dynamic model takes from the characterisation tests, before any fit.

Two things come from the static and drop tests, with no free parameter:

* the elastic force law. At equilibrium the bore's pressure force balances the
  tube, ``p A_bore = F_el(x)``, so the static curve ``x(p)`` (the paper
  pipeline's pooled quadratic, reused) inverted gives ``F_el(x)`` directly. It
  is tabulated on a uniform grid for the kernel.
* every restriction's effective area *relative to the drop test's reference
  restriction*. In the drop test the regulator feeds a chamber through a fixed
  reference restriction and the chamber vents through the device; in steady
  state the two mass flows are equal. With the same compressible nozzle law the
  chamber model uses, each measured (supply, drop) pair fixes the ratio
  ``A_device / A_ref``; it is fitted per device by least squares on the drop.
  The absolute scale ``A_ref`` is then a single fitted parameter of the
  dynamic model (the contraction trajectories fix it). This keeps the areas
  consistent with the chamber's flow law, which a linear drop-slope mapping
  is not near the choked regime.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from host.constants import CRITICAL_PRESSURE_RATIO, GAMMA_AIR, P_ATM_PA
from host.dataset import Dataset, DropData
from host.models.polyfit import PolyFit
from host.models.static_fit import fit_static

MIN_DROP_SUPPLY_PA = 50e3
"""Drop points below this supply carry little information on the area ratio."""

ELASTIC_POINTS = 400


def _psi(ratio: np.ndarray) -> np.ndarray:
    """Isentropic nozzle flow function (choked below the critical ratio)."""
    g = GAMMA_AIR
    r = np.clip(ratio, CRITICAL_PRESSURE_RATIO, 1.0)
    return np.sqrt(np.maximum(2 * g / (g - 1) * (r ** (2 / g) - r ** ((g + 1) / g)), 0.0))


def _flux(p_up: np.ndarray, p_down: np.ndarray) -> np.ndarray:
    """Mass flow per unit area (isothermal upstream at ambient; constant factors dropped)."""
    return p_up * _psi(p_down / p_up)


def drop_predicted_pa(area_ratio: float, supply_gauge_pa: np.ndarray) -> np.ndarray:
    """Chamber gauge pressure of the drop test for a device of ``area_ratio`` x A_ref."""
    p_s = np.asarray(supply_gauge_pa, float) + P_ATM_PA
    lo = np.full(p_s.shape, P_ATM_PA)
    hi = p_s.copy()
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        more = _flux(p_s, mid) > area_ratio * _flux(mid, np.full(mid.shape, P_ATM_PA))
        lo = np.where(more, mid, lo)
        hi = np.where(more, hi, mid)
    return 0.5 * (lo + hi) - P_ATM_PA


def fit_area_ratio(supply_pa: np.ndarray, drop_pa: np.ndarray) -> tuple[float, float]:
    """(ratio, relative sd) of one device from its drop points (least squares in log ratio)."""
    use = supply_pa >= MIN_DROP_SUPPLY_PA
    if np.count_nonzero(use) < 2:
        use = supply_pa > 0
    s, d = supply_pa[use], drop_pa[use]

    def cost(log_ratio: float) -> float:
        return float(np.sum((drop_predicted_pa(np.exp(log_ratio), s) - d) ** 2))

    res = minimize_scalar(cost, bounds=(np.log(1e-3), np.log(1e3)), method="bounded",
                          options={"xatol": 1e-5})
    lr = float(res.x)
    h = 1e-3
    curv = (cost(lr + h) - 2 * cost(lr) + cost(lr - h)) / h**2
    dof = max(s.size - 1, 1)
    s2 = cost(lr) / dof
    sd = float(np.sqrt(2 * s2 / curv)) if curv > 0 else float("nan")
    return float(np.exp(lr)), sd


@dataclass(frozen=True)
class AreaRatios:
    """Effective area / A_ref per setting of one drop file, settings ascending."""

    setting: np.ndarray
    ratio: np.ndarray
    rel_sd: np.ndarray

    def at(self, setting: np.ndarray | float) -> np.ndarray:
        """Ratio at any setting: linear between measured settings, held outside."""
        return np.interp(np.asarray(setting, float), self.setting, self.ratio)


def area_ratios(drop: DropData) -> AreaRatios:
    settings = drop.settings()
    out = [fit_area_ratio(drop.select(s).supply_pa, drop.select(s).drop_pa) for s in settings]
    return AreaRatios(
        setting=np.array(settings, float),
        ratio=np.array([o[0] for o in out]),
        rel_sd=np.array([o[1] for o in out]),
    )


@dataclass(frozen=True)
class ElasticLaw:
    """F_el(x) = A_bore p_static(x) on a uniform grid, from x(p = 0) upward."""

    x_min_m: float
    dx_m: float
    force_n: np.ndarray
    static: PolyFit

    def force(self, x_m: np.ndarray | float, buckle_n_per_m: float = 0.0) -> np.ndarray:
        x = np.asarray(x_m, float)
        grid = self.x_min_m + self.dx_m * np.arange(self.force_n.size)
        inside = np.interp(x, grid, self.force_n)
        slope = (self.force_n[-1] - self.force_n[-2]) / self.dx_m
        above = self.force_n[-1] + slope * (x - grid[-1])
        below = buckle_n_per_m * (x - self.x_min_m)
        return np.where(x < self.x_min_m, below, np.where(x > grid[-1], above, inside))

    def extension_m(self, force_n: np.ndarray | float) -> np.ndarray:
        """Inverse: the extension where the elastic force equals ``force_n`` (>= 0)."""
        f = np.asarray(force_n, float)
        grid = self.x_min_m + self.dx_m * np.arange(self.force_n.size)
        slope = (self.force_n[-1] - self.force_n[-2]) / self.dx_m
        inside = np.interp(f, self.force_n, grid)
        above = grid[-1] + (f - self.force_n[-1]) / slope
        return np.where(f > self.force_n[-1], above, inside)


def elastic_law(dataset: Dataset) -> ElasticLaw:
    """Tabulate the inverted static curve from 0 to 1.6x the highest static pressure.

    Beyond the characterised range the quadratic is continued only while it
    keeps rising; a turning point would mean a negative stiffness, which is an
    artefact of the fit, so the table stops there (the kernel extrapolates its
    last slope).
    """
    static = fit_static(dataset.static)
    a_bore = dataset.rig.bore_area_m2
    p_top = 1.6 * float(np.max(dataset.static.pressure_pa))
    p = np.linspace(0.0, p_top, 4000)
    x = static(p)
    rising = np.diff(x) > 0
    if not rising.all():
        stop = int(np.argmin(rising)) + 1
        p, x = p[:stop], x[:stop]
    grid = np.linspace(x[0], x[-1], ELASTIC_POINTS)
    force = a_bore * np.interp(grid, x, p)
    return ElasticLaw(
        x_min_m=float(grid[0]), dx_m=float(grid[1] - grid[0]), force_n=force, static=static
    )


@dataclass(frozen=True)
class Rigging:
    """Everything fixed before the dynamic fit: rig constants, elastic law, area ratios."""

    dataset: Dataset
    elastic: ElasticLaw
    orifice: AreaRatios
    sofd: AreaRatios


def rigging(dataset: Dataset) -> Rigging:
    return Rigging(
        dataset=dataset,
        elastic=elastic_law(dataset),
        orifice=area_ratios(dataset.orifice_drop),
        sofd=area_ratios(dataset.sofd_drop),
    )
