"""Step 7 of the paper model: the SOFD's effective area and Co at any servo angle.

The SOFD is not sealed, so its geometry does not give its flow area. Instead
the pressure-drop slope (the line above 50 kPa) measured at each servo angle is
turned into the orifice area that would have the same slope, by inverting the
orifice meters' slope(area) quadratic. That effective area gives an effective
radius and, through Co(radius), a discharge coefficient.

The flow through the SOFD uses the SOFD's *own* measured drop line at each
angle (its high-range slope equals the area quadratic's slope at the effective
area by construction; its intercept and low-range slope are measured rather
than extrapolated from the orifice meters, whose area range the SOFD exceeds
when wide open). Between the measured angles the effective area and the three
drop-line coefficients are interpolated linearly; outside them they are held at
the nearest measured angle's value.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from host.models.pressure_drop import AreaDropModel, DropFit, DropLine


@dataclass(frozen=True)
class SofdMap:
    """Measured angles, their effective areas (m^2) and drop lines, angle ascending."""

    angle_deg: np.ndarray
    area_m2: np.ndarray
    slope_high: np.ndarray
    intercept_pa: np.ndarray
    slope_low: np.ndarray

    def line_at(self, angle_deg: float) -> DropLine:
        """The SOFD's pressure-drop line at any angle (linear between measured angles)."""
        a = float(angle_deg)
        return DropLine(
            slope_high=float(np.interp(a, self.angle_deg, self.slope_high)),
            intercept_pa=float(np.interp(a, self.angle_deg, self.intercept_pa)),
            slope_low=float(np.interp(a, self.angle_deg, self.slope_low)),
        )

    def area_at(self, angle_deg: np.ndarray | float) -> np.ndarray:
        """Effective area at any angle (linear between measured angles)."""
        return np.interp(np.asarray(angle_deg, float), self.angle_deg, self.area_m2)

    def radius_at(self, angle_deg: np.ndarray | float) -> np.ndarray:
        """Radius of a circle with the effective area."""
        return np.sqrt(self.area_at(angle_deg) / np.pi)


def effective_area_m2(slope: float, area_model: AreaDropModel) -> float:
    """The orifice area whose drop slope (above 50 kPa) equals ``slope``."""
    return area_model.area_for_slope(slope)


def sofd_map(fits: list[DropFit], area_model: AreaDropModel) -> SofdMap:
    """Effective area at each measured SOFD angle (``fits``' settings are angles)."""
    angles = np.array([f.setting for f in fits], float)
    areas = np.array([effective_area_m2(f.line.slope_high, area_model) for f in fits])
    return SofdMap(
        angle_deg=angles,
        area_m2=areas,
        slope_high=np.array([f.line.slope_high for f in fits]),
        intercept_pa=np.array([f.line.intercept_pa for f in fits]),
        slope_low=np.array([f.line.slope_low for f in fits]),
    )
