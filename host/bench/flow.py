"""Compressible orifice flow, the SOFD gate geometry, and the steady drop test.

The bench's own implementation (it may not share code with the fitted models).
Flow through an effective area A from p_up to p_down (absolute) is the isentropic
nozzle law, choked below the critical pressure ratio. Near equal pressures the
square-root law has an infinite slope, which makes any explicit integrator ring;
below a 0.5 % pressure difference the law is replaced by its secant (a linear,
laminar-like branch), which is continuous and changes the flow by < 0.1 %.
"""

from __future__ import annotations

import math

import numpy as np

from host.bench.preset import OrificeMeters, Sofd, Supply
from host.constants import (
    CRITICAL_PRESSURE_RATIO,
    GAMMA_AIR,
    P_ATM_PA,
    R_AIR_J_PER_KG_K,
    T_AMBIENT_K,
)

_G = GAMMA_AIR
_B = CRITICAL_PRESSURE_RATIO
_LIN = 0.995  # pressure ratio above which the linear branch takes over


_INV_G = 1.0 / _G
_PSI_C = 2.0 * _G / (_G - 1.0)


def _psi(ratio: np.ndarray) -> np.ndarray:
    """Dimensionless flow function of the downstream/upstream pressure ratio.

    psi = sqrt(2 g/(g-1) (r^(2/g) - r^((g+1)/g))), constant (choked) below the
    critical ratio. Written with one power, r^(1/g), because this runs in the
    integrator's inner loop.
    """
    r = np.clip(ratio, _B, 1.0)
    q = r**_INV_G
    return np.sqrt(_PSI_C * np.maximum(q * (q - r), 0.0))


_PSI_LIN = float(_psi(np.array(_LIN)))
_LIN_SLOPE = _PSI_LIN / (1.0 - _LIN)


def mass_flow_kg_s(
    area_m2: np.ndarray | float,
    p_a_pa: np.ndarray | float,
    t_a_k: np.ndarray | float,
    p_b_pa: np.ndarray | float,
    t_b_k: np.ndarray | float = T_AMBIENT_K,
) -> tuple[np.ndarray, np.ndarray]:
    """Mass flow from side a to side b (negative when it runs from b to a).

    Returns (mass flow, temperature of the gas that flows): the upstream side's
    temperature, which is what the energy equation needs (enthalpy carried).
    """
    p_a = np.asarray(p_a_pa, dtype=float)
    p_b = np.asarray(p_b_pa, dtype=float)
    forward = p_a >= p_b
    hi = np.maximum(p_a, p_b)
    ratio = np.minimum(p_a, p_b) / np.maximum(hi, 1.0)
    psi = np.where(ratio > _LIN, _LIN_SLOPE * (1.0 - ratio), _psi(ratio))
    t_up = np.where(forward, t_a_k, t_b_k)
    flow = np.asarray(area_m2) * hi * psi / np.sqrt(R_AIR_J_PER_KG_K * t_up)
    return np.where(forward, flow, -flow), t_up


def series_area_m2(*areas_m2: np.ndarray | float) -> np.ndarray:
    """Effective area of restrictions in series (1/A^2 adds, exact when incompressible)."""
    inv = sum(1.0 / np.maximum(np.asarray(a, dtype=float), 1e-12) ** 2 for a in areas_m2)
    return 1.0 / np.sqrt(inv)


def segment_area_m2(radius_m: float, height_m: np.ndarray) -> np.ndarray:
    """Area of a circular port of ``radius_m`` uncovered by a straight gate edge.

    ``height_m`` is how far the gate edge has moved past the port's near edge
    (0 = closed, 2 r = fully open).
    """
    h = np.clip(np.asarray(height_m, dtype=float), 0.0, 2.0 * radius_m)
    r = radius_m
    return r * r * np.arccos(1.0 - h / r) - (r - h) * np.sqrt(np.maximum(2.0 * r * h - h * h, 0))


def sofd_geometric_area_m2(sofd: Sofd, angle_deg: np.ndarray | float) -> np.ndarray:
    """Open port area at a servo angle: rack travel = pinion radius x angle."""
    travel = sofd.pinion_radius_m * np.radians(np.asarray(angle_deg, dtype=float))
    return segment_area_m2(sofd.port_radius_m, travel - sofd.gate_overlap_m)


def sofd_effective_area_m2(
    sofd: Sofd, angle_deg: np.ndarray | float, leak_scale: np.ndarray | float = 1.0
) -> np.ndarray:
    """Effective flow area: discharge coefficient x open area, plus the gate's seat leak."""
    geo = sofd_geometric_area_m2(sofd, angle_deg)
    return sofd.discharge_coefficient * geo + sofd.leak_area_m2 * np.asarray(leak_scale)


def orifice_discharge(meters: OrificeMeters, radius_m: np.ndarray | float) -> np.ndarray:
    """Discharge coefficient of a meter: falls smoothly with radius (thicker jets)."""
    u = np.asarray(radius_m, dtype=float) / meters.bore_radius_m
    return meters.discharge_small + (meters.discharge_large - meters.discharge_small) * u**2


def orifice_effective_area_m2(meters: OrificeMeters, radius_m: np.ndarray | float) -> np.ndarray:
    r = np.asarray(radius_m, dtype=float)
    return orifice_discharge(meters, r) * math.pi * r * r


def equivalent_orifice_area_m2(meters: OrificeMeters, effective_area_m2: float) -> float:
    """The paper's "effective area" of a device: pi r^2 of the orifice meter that
    passes the same flow (same drop line). It leaves out the discharge coefficient,
    which the paper fits separately, so it is larger than ``effective_area_m2``."""
    lo, hi = 1e-6, 5e-3
    for _ in range(60):
        r = 0.5 * (lo + hi)
        if float(orifice_effective_area_m2(meters, r)) < effective_area_m2:
            lo = r
        else:
            hi = r
    return math.pi * r * r


def steady_drop_pa(supply: Supply, area_m2: np.ndarray, supply_gauge_pa: np.ndarray) -> np.ndarray:
    """Pressure difference across a device in the steady drop test.

    The test fixture: the regulated supply, read at the device's inlet, feeds the
    device under test (an orifice meter or the SOFD), which discharges into the
    fixture's outlet (a short body and a flow meter, a fixed restriction) and then
    to atmosphere. In steady state the mass flow through the device equals the
    flow through the outlet; the measured drop is inlet minus the pressure between
    the two. A small device takes nearly the whole supply; a device as open as the
    outlet only part of it. The isentropic temperature drop through the device is
    recovered in the fixture (isenthalpic), so both flows start at ambient.
    Solved by bisection on the intermediate pressure (monotone), vectorised.
    """
    area = np.asarray(area_m2, dtype=float)
    p_s = np.asarray(supply_gauge_pa, dtype=float) + P_ATM_PA
    area, p_s = np.broadcast_arrays(area, p_s)
    lo = np.full(p_s.shape, P_ATM_PA)
    hi = p_s.copy()
    t = T_AMBIENT_K
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        through = mass_flow_kg_s(area, p_s, t, mid)[0]
        out = mass_flow_kg_s(supply.drop_reference_area_m2, mid, t, P_ATM_PA)[0]
        more = through > out  # the middle fills: its pressure is higher than mid
        lo = np.where(more, mid, lo)
        hi = np.where(more, hi, mid)
    return p_s - 0.5 * (lo + hi)
