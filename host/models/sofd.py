"""Step 7 of the paper model: the SOFD's effective area and Co at any servo angle.

The SOFD is not sealed, so its geometry does not give its flow area. Instead
the pressure-drop slope (the line above 50 kPa) measured at each servo angle is
turned into the orifice area that would have the same slope, by inverting the
orifice meters' slope(area) quadratic. That effective area gives an effective
radius and, through Co(radius), a discharge coefficient. Between the measured
angles the effective area is interpolated linearly; outside them it is held at
the nearest measured angle's value.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from host.models.pressure_drop import AreaDropModel, DropFit


@dataclass(frozen=True)
class SofdMap:
    """Measured angles and their effective areas (m^2), angle ascending."""

    angle_deg: np.ndarray
    area_m2: np.ndarray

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
    return SofdMap(angle_deg=angles, area_m2=areas)
