"""The paper's eq. 1: compressible mass flow of air through an orifice.

Absolute pressures, standard constants for air (``host.constants``). Below the
critical pressure ratio the flow is choked: the formula is evaluated at the
critical ratio instead, so the flow is continuous at the switch and does not
rise further as the downstream pressure falls.
"""

from __future__ import annotations

import numpy as np

from host.constants import CRITICAL_PRESSURE_RATIO, GAMMA_AIR, R_AIR_J_PER_KG_K, T_AMBIENT_K


def mass_flow_kg_s(
    co: np.ndarray | float,
    area_m2: np.ndarray | float,
    pu_abs_pa: np.ndarray | float,
    pd_abs_pa: np.ndarray | float,
    *,
    k: float = GAMMA_AIR,
    r_j_per_kg_k: float = R_AIR_J_PER_KG_K,
    t_k: float = T_AMBIENT_K,
) -> np.ndarray:
    """Eq. 1: m_dot = Co A Pu sqrt(2k/((k-1) R T)) r^(1/k) sqrt(1 - r^((k-1)/k)).

    ``r = Pd/Pu``, clipped to ``[CRITICAL_PRESSURE_RATIO, 1]``: choked below the
    critical ratio, and zero flow (not a complex number) when the downstream
    pressure is not lower than the upstream one. Broadcasts over all arguments.
    """
    pu = np.asarray(pu_abs_pa, float)
    pd = np.asarray(pd_abs_pa, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(pu > 0, pd / pu, 1.0)
    ratio = np.clip(ratio, CRITICAL_PRESSURE_RATIO, 1.0)
    root = np.sqrt(2.0 * k / ((k - 1.0) * r_j_per_kg_k * t_k))
    shape = ratio ** (1.0 / k) * np.sqrt(np.clip(1.0 - ratio ** ((k - 1.0) / k), 0.0, None))
    return np.asarray(co, float) * np.asarray(area_m2, float) * pu * root * shape


def upstream_density_kg_m3(
    pu_abs_pa: np.ndarray | float, *, t_k: float = T_AMBIENT_K
) -> np.ndarray:
    """Ideal-gas density of the actuator's air, the state the exhausted volume leaves at."""
    return np.asarray(pu_abs_pa, float) / (R_AIR_J_PER_KG_K * t_k)
