"""Step 3 of the paper model: pressure drop across a restriction vs supply pressure.

For each orifice meter (and each SOFD angle) the drop is fitted as a line in the
supply pressure at p >= 50 kPa and as a slope-only line (through the origin)
below 50 kPa, as the paper does. The slopes and the intercept of the orifice
meters are then fitted as quadratics in orifice area, so any area - in
particular the SOFD's *effective* area - gets its own pressure-drop line.
Pressures are gauge, in Pa.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from host.dataset import DropData
from host.errors import InputError
from host.models.polyfit import PolyFit, polyfit

BREAKPOINT_PA = 50_000.0
"""Supply pressure that separates the paper's two drop lines."""


@dataclass(frozen=True)
class DropLine:
    """drop = slope_low p below the breakpoint, slope_high p + intercept_pa above it.

    The paper's two lines need not meet at the breakpoint; the model keeps that.
    """

    slope_high: float
    intercept_pa: float
    slope_low: float

    def drop_pa(self, supply_pa: np.ndarray | float) -> np.ndarray:
        p = np.asarray(supply_pa, float)
        return np.where(
            p >= BREAKPOINT_PA, self.slope_high * p + self.intercept_pa, self.slope_low * p
        )


@dataclass(frozen=True)
class DropFit:
    """One restriction's drop line with the fits it came from."""

    setting: float
    line: DropLine
    high: PolyFit
    low: PolyFit | None


def fit_drop_line(
    supply_pa: np.ndarray, drop_pa: np.ndarray, *, what: str, file: str | Path
) -> tuple[DropLine, PolyFit, PolyFit | None]:
    """Fit the two-piece drop line of one restriction (one orifice radius or SOFD angle).

    The line above 50 kPa is required (it carries the slope that later gives the
    SOFD's effective area); it needs two distinct supply pressures there. The
    slope-only line below 50 kPa falls back to the high-range slope when there
    are no points with 0 < p < 50 kPa (documented in docs/PAPER_MODEL.md).
    """
    high = supply_pa >= BREAKPOINT_PA
    if np.unique(supply_pa[high]).size < 2:
        raise InputError(
            f"{what} needs pressure-drop points at two or more supply pressures >= 50 kPa; "
            f"found {np.unique(supply_pa[high]).size}",
            file=file,
        )
    fit_high = polyfit(supply_pa[high], drop_pa[high], 1)
    low = (~high) & (supply_pa > 0)
    fit_low = None
    if np.any(low):
        fit_low = polyfit(supply_pa[low], drop_pa[low], 1, through_origin=True)
        slope_low = fit_low.coeffs[1]
    else:
        slope_low = fit_high.coeffs[1]
    line = DropLine(
        slope_high=fit_high.coeffs[1], intercept_pa=fit_high.coeffs[0], slope_low=slope_low
    )
    return line, fit_high, fit_low


def fit_drops(data: DropData, *, file: str | Path, label: str) -> list[DropFit]:
    """A :class:`DropFit` per setting of one drop file, settings ascending."""
    fits = []
    for setting in data.settings():
        rows = data.select(setting)
        shown = f"{setting * 1e3:g} mm" if data.setting_unit == "m" else f"{setting:g} deg"
        line, high, low = fit_drop_line(
            rows.supply_pa, rows.drop_pa, what=f"{label} {shown}", file=file
        )
        fits.append(DropFit(setting=setting, line=line, high=high, low=low))
    return fits


@dataclass(frozen=True)
class AreaDropModel:
    """Quadratics in orifice area (m^2) of the drop line's slopes and intercept."""

    slope_high: PolyFit
    intercept: PolyFit
    slope_low: PolyFit
    area_min_m2: float
    area_max_m2: float

    def line(self, area_m2: float) -> DropLine:
        """The pressure-drop line of an orifice of any area."""
        return DropLine(
            slope_high=float(self.slope_high(area_m2)),
            intercept_pa=float(self.intercept(area_m2)),
            slope_low=float(self.slope_low(area_m2)),
        )

    def area_for_slope(self, slope: float) -> float:
        """Invert slope_high(area): the area whose high-range drop slope is ``slope``.

        A quadratic has up to two roots; the physical one is the non-negative
        root closest to the measured orifice areas. When no root exists (the
        slope lies beyond the quadratic's extremum) the extremum's area is
        returned, the closest the fitted curve gets.
        """
        c0, c1, c2 = (*self.slope_high.coeffs, 0.0, 0.0)[:3]
        span = max(self.area_max_m2, 1e-12)
        # Solve in units of the largest measured area to keep the numbers O(1).
        a, b, c = c2 * span**2, c1 * span, c0 - slope
        if abs(a) < 1e-12 * max(abs(b), abs(c), 1e-300):
            roots = [] if b == 0 else [-c / b]
        else:
            disc = b * b - 4 * a * c
            if disc < 0:
                vertex = -b / (2 * a)
                return float(max(vertex, 0.0) * span)
            sq = np.sqrt(disc)
            roots = [(-b - sq) / (2 * a), (-b + sq) / (2 * a)]
        lo, hi = self.area_min_m2 / span, 1.0
        candidates = [r for r in roots if r >= 0]
        if not candidates:
            return 0.0
        best = min(candidates, key=lambda r: (max(lo - r, r - hi, 0.0), r))
        return float(best * span)


MIN_RADII_FOR_QUADRATIC = 3


def fit_area_model(fits: list[DropFit], *, file: str | Path) -> AreaDropModel:
    """Quadratic fits of slope_high, intercept and slope_low against orifice area.

    ``fits`` are the orifice meters' drop fits, whose ``setting`` is the radius (m).
    """
    if len(fits) < 2:
        raise InputError(
            f"the drop-vs-area fits need at least 2 orifice meters, found {len(fits)}",
            file=file,
        )
    degree = 2 if len(fits) >= MIN_RADII_FOR_QUADRATIC else 1
    area = np.array([np.pi * f.setting**2 for f in fits])
    return AreaDropModel(
        slope_high=polyfit(area, np.array([f.line.slope_high for f in fits]), degree),
        intercept=polyfit(area, np.array([f.line.intercept_pa for f in fits]), degree),
        slope_low=polyfit(area, np.array([f.line.slope_low for f in fits]), degree),
        area_min_m2=float(area.min()),
        area_max_m2=float(area.max()),
    )
