"""Step 8 of the paper model: launch height by the paper's eq. 3.

h = (r v_max)^2 / (2 g) - r * stroke, with r the linkage ratio (plate travel
per actuator contraction), v_max the actuator's peak contraction speed and
stroke = primed displacement at the supply pressure minus the final
displacement (positive for a contraction). The plate rises by r * stroke while
it accelerates the payload, and the paper measures the flight height above the
plate's *final* position, hence the subtraction: the payload is treated as if it
left at v_max from the plate's initial position. That is the paper's own
(questionable) bookkeeping, kept on purpose as the baseline.
"""

from __future__ import annotations

import numpy as np

from host.constants import G_M_PER_S2


def launch_height_m(
    v_max_m_s: np.ndarray | float, stroke_m: np.ndarray | float, linkage_ratio: float
) -> np.ndarray:
    """Eq. 3: flight height above the plate's final position (m)."""
    v = linkage_ratio * np.asarray(v_max_m_s, float)
    return v * v / (2.0 * G_M_PER_S2) - linkage_ratio * np.asarray(stroke_m, float)
