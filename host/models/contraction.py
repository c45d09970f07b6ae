"""Step 5 of the paper model: the quasi-static contraction curve.

The actuator is assumed to stay on its static curve while it exhausts. The
internal (gauge) pressure is stepped down from the supply pressure to 0; each
step's duration is the volume the bore gives up (bore area x displacement
change) divided by the volumetric flow out at that step's pressure. Only the
bore's length changes (a perfect cylinder), and the air that the pressure drop
itself releases is ignored: both are the paper's simplifications, kept on
purpose.

The volumetric flow is eq. 1's mass flow divided by the density of the air
*inside* the actuator (upstream state): the volume the actuator loses is
measured at its own pressure. Each step uses its upper (starting) pressure, so
the first step - at the full supply pressure - has the largest flow and the
velocity is highest at the start, as the paper says; it also keeps every
step's flow positive (at 0 gauge there is no flow at all).

Because the flow is linear in Co, the curve's time axis scales exactly as 1/Co:
:func:`unit_curve` computes it once for Co = 1 and :meth:`QuasiStaticCurve.at`
evaluates any Co by rescaling time, which is what makes the 1000-value Co
searches cheap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from host.constants import P_ATM_PA
from host.models.flow import mass_flow_kg_s, upstream_density_kg_m3
from host.models.polyfit import PolyFit
from host.models.pressure_drop import DropLine

DEFAULT_STEPS = 400


@dataclass(frozen=True)
class QuasiStaticCurve:
    """Displacement vs time for Co = 1; ``time_s`` starts at 0 and increases.

    ``time_s[i]`` is when the internal pressure reaches ``pressure_pa[i]`` and
    the actuator ``displacement_m[i]``. A step with no outflow (drop line
    predicting no pressure difference) has infinite duration; the curve then
    stops there.
    """

    time_s: np.ndarray
    pressure_pa: np.ndarray
    displacement_m: np.ndarray

    def at(self, co: float, time_s: np.ndarray) -> np.ndarray:
        """Displacement at ``time_s`` for discharge coefficient ``co``.

        Before t = 0 the actuator is primed; after the curve ends it stays at the
        final displacement. Co = 0 never moves.
        """
        t = np.asarray(time_s, float)
        return np.interp(np.maximum(t, 0.0) * co, self._finite_t, self._finite_x)

    def at_many(self, co: np.ndarray, time_s: np.ndarray) -> np.ndarray:
        """``at`` for many Co at once: array of shape (len(co), len(time_s))."""
        scaled = np.asarray(co, float)[:, None] * np.maximum(np.asarray(time_s, float), 0.0)
        return np.interp(scaled.ravel(), self._finite_t, self._finite_x).reshape(scaled.shape)

    @property
    def _finite_t(self) -> np.ndarray:
        return self.time_s[np.isfinite(self.time_s)]

    @property
    def _finite_x(self) -> np.ndarray:
        return self.displacement_m[np.isfinite(self.time_s)]

    @property
    def duration_s(self) -> float:
        """Time (Co = 1) to exhaust to 0 gauge; infinite if the flow stalls."""
        return float(self.time_s[-1])

    def velocity_m_s(self, co: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """The differentiated curve: (step mid-times, dx/dt) for ``co``."""
        t = self._finite_t / co
        x = self._finite_x
        dt = np.diff(t)
        v = np.diff(x) / np.where(dt > 0, dt, np.inf)
        return 0.5 * (t[1:] + t[:-1]), v

    def v_max_m_s(self, co: float = 1.0) -> float:
        """Peak contraction speed (m/s, positive), from the differentiated curve."""
        _, v = self.velocity_m_s(co)
        return float(np.max(np.abs(v))) if v.size else 0.0


def unit_curve(
    static: PolyFit,
    drop: DropLine,
    area_m2: float,
    bore_area_m2: float,
    supply_pa: float,
    *,
    steps: int = DEFAULT_STEPS,
) -> QuasiStaticCurve:
    """The quasi-static contraction curve for Co = 1 (see module docstring)."""
    p = np.linspace(supply_pa, 0.0, steps + 1)
    x = static(p)
    pu = p[:-1] + P_ATM_PA
    pd = pu - drop.drop_pa(p[:-1])
    m_dot = mass_flow_kg_s(1.0, area_m2, pu, pd)
    q_m3_s = m_dot / upstream_density_kg_m3(pu)
    volume_m3 = bore_area_m2 * np.abs(np.diff(x))
    with np.errstate(divide="ignore"):
        dt = np.where(volume_m3 > 0, volume_m3 / np.where(q_m3_s > 0, q_m3_s, 0.0), 0.0)
    dt = np.where(np.isnan(dt), np.inf, dt)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    return QuasiStaticCurve(time_s=t, pressure_pa=p, displacement_m=x)
