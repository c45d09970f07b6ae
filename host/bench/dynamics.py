"""The coupled chamber-tube-payload equations, integrated for many runs at once.

State per run: end-cap extension x [m], its velocity v [m/s], gas mass m [kg]
and absolute pressure p [Pa]. The equations:

    V      = A_bore (L0 + x) + V_dead
    T      = p V / (m R)
    dm/dt  = mdot_in - mdot_out
    dp/dt  = n / V (R T_s mdot_in - R T mdot_out) - n p A_bore v / V      (polytropic)
    M dv/dt = (p - p_atm) A_bore - F_tube(x) - F_friction(v) + F_load

The trapped-air spring is the last term of dp/dt: when the tube contracts faster
than the exhaust can empty it, the gas is compressed, its pressure pushes the
end cap back out and the tube rebounds (paper Fig. 15). Nothing special-cases
it. For a launch, M and F_load include the plate, the linkage and the payload
while the payload touches the plate; the contact force is
N = m_payload (g - r a) (r = plate travel / contraction, a = dv/dt), and the
payload leaves when N reaches zero. Its separation velocity and position are
recorded, then the plate carries on alone until it stops (its final position).

Integration: classic fixed-step RK4, vectorised over runs with numpy, so the
whole procedure (~120 runs) costs one loop of a few thousand steps.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from host.bench import flow, tube
from host.bench.preset import RigPreset
from host.constants import G_M_PER_S2, P_ATM_PA, R_AIR_J_PER_KG_K, T_AMBIENT_K

Areas = Callable[[float, np.ndarray], tuple[np.ndarray | None, np.ndarray]]
"""(t, p_abs) -> (fill area or None when no run fills, exhaust area) per run, in m2."""


@dataclass
class RunParams:
    """Per-run physical parameters (arrays of length n_runs)."""

    mass_attached_kg: np.ndarray
    mass_free_kg: np.ndarray
    load_attached_n: np.ndarray
    load_free_n: np.ndarray
    payload_kg: np.ndarray  # 0 for a contraction run
    viscous_n_s_per_m: np.ndarray
    coulomb_n: np.ndarray
    stiffness_scale: np.ndarray
    supply_abs_pa: np.ndarray  # regulator pressure for fill flows
    fold_limit_m: np.ndarray  # fold depth of this stroke (negative)
    tilt_friction: np.ndarray  # guide friction per newton of tube tension, payload on
    travel_ratio: float = 1.0


@dataclass
class Result:
    """Traces and launch events."""

    t_s: np.ndarray  # (n_steps + 1,)
    x_m: np.ndarray  # (n_steps + 1, n_runs)
    p_abs_pa: np.ndarray  # (n_steps + 1, n_runs)
    mass_kg: np.ndarray  # (n_steps + 1, n_runs)
    separated: np.ndarray  # bool (n_runs,)
    t_sep_s: np.ndarray
    x_sep_m: np.ndarray
    v_sep_up_m_s: np.ndarray  # payload's upward velocity at separation
    x_final_m: np.ndarray  # plate's end-of-stroke extension (first stop after separation)
    vented_kg: np.ndarray  # integrated outflow, for the mass balance check
    filled_kg: np.ndarray  # integrated inflow
    final_state: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]  # x, v, m, p

    def height_m(self) -> np.ndarray:
        """Flight height above the plate's final position (paper eq. 3, exact form).

        apex = y_sep + v_sep^2 / (2 g); height = apex - y_final, with y the plate
        height (up) = r (x0 - x). So height = v^2/(2g) - r (x_sep - x_final): the
        plate's travel after separation is subtracted, as in the paper. A payload
        whose apex stays below the plate's final position never clears the plate
        (the plate catches it): height 0, as a video would show.
        """
        r = self.travel_ratio
        h = self.v_sep_up_m_s**2 / (2.0 * G_M_PER_S2) - r * (self.x_sep_m - self.x_final_m)
        return np.where(self.separated, np.maximum(h, 0.0), 0.0)

    travel_ratio: float = 1.0


def initial_state(
    rig: RigPreset, p_gauge_pa: np.ndarray, x_m: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Primed state at rest: gas at ambient temperature and the given pressure."""
    p = np.asarray(p_gauge_pa, dtype=float) + P_ATM_PA
    vol = rig.tube.bore_area_m2 * (rig.tube.rest_length_m + x_m) + rig.chamber.dead_volume_m3
    m = p * vol / (R_AIR_J_PER_KG_K * T_AMBIENT_K)
    return np.array(x_m, dtype=float), np.zeros_like(p), m, p


def simulate(
    rig: RigPreset,
    params: RunParams,
    state0: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    areas: Areas,
    t_end_s: float,
    dt_s: float,
    release_s: float = 0.0,
    t0_s: float = 0.0,
) -> Result:
    """Integrate all runs from ``state0`` to ``t_end_s`` with RK4 steps of ``dt_s``.

    The payload can leave the plate only from ``release_s`` on: while the tube is
    being primed the plate moves down, and a payload lifted off by a fast fill
    lands again; only the exhaust stroke launches it.
    """
    a_bore = rig.tube.bore_area_m2
    l0 = rig.tube.rest_length_m
    v_dead = rig.chamber.dead_volume_m3
    n_poly = rig.chamber.polytropic_index
    r_gas = R_AIR_J_PER_KG_K
    g = G_M_PER_S2
    ratio = params.travel_ratio
    t_supply = T_AMBIENT_K

    x, v, m, p = (np.array(s, dtype=float) for s in state0)
    n_runs = x.size
    attached = params.payload_kg > 0
    has_payload = attached.copy()
    separated = np.zeros(n_runs, bool)
    stopped = np.zeros(n_runs, bool)
    t_sep = np.full(n_runs, np.nan)
    x_sep = np.full(n_runs, np.nan)
    v_sep = np.zeros(n_runs)
    x_final = np.full(n_runs, np.nan)
    vented = np.zeros(n_runs)
    filled = np.zeros(n_runs)

    n_steps = max(round((t_end_s - t0_s) / dt_s), 0)
    t_trace = t0_s + np.arange(n_steps + 1) * dt_s
    x_tr = np.empty((n_steps + 1, n_runs))
    p_tr = np.empty((n_steps + 1, n_runs))
    m_tr = np.empty((n_steps + 1, n_runs))

    supply_abs = params.supply_abs_pa
    zero = np.zeros(n_runs)
    g_tube = rig.tube
    fold = params.fold_limit_m
    scale = params.stiffness_scale
    viscous = params.viscous_n_s_per_m
    eps = rig.guide.coulomb_smoothing_m_per_s
    fold_damping = g_tube.fold_damping_n_s_per_m  # the folded stack is lossy
    # Newton cooling towards the wall: at fixed volume and mass p is proportional to
    # T, so the gas's pressure relaxes towards m R T_wall / V with the time constant.
    cooling_rate = 1.0 / rig.chamber.thermal_time_constant_s
    t_wall = T_AMBIENT_K

    def deriv(t, x, v, m, p, mass, load, tilt):
        vol = a_bore * (l0 + x) + v_dead
        temp = p * vol / (m * r_gas)
        a_fill, a_exh = areas(t, p)
        mdot_out, t_out = flow.mass_flow_kg_s(a_exh, p, temp, P_ATM_PA, t_supply)
        if a_fill is None:
            mdot_in, heat = zero, -t_out * mdot_out
        else:
            mdot_in, t_in = flow.mass_flow_kg_s(a_fill, supply_abs, t_supply, p, temp)
            heat = t_in * mdot_in - t_out * mdot_out
        dm = mdot_in - mdot_out
        dp = n_poly / vol * (r_gas * heat - p * a_bore * v)
        dp = dp + cooling_rate * (m * r_gas * t_wall / vol - p)
        tension = tube.elastic_force_n(g_tube, x, scale, fold)
        # An off-centre payload tilts the plate; the linkage tension then presses the
        # guide bushes sideways, so that friction grows with the tension.
        coulomb = params.coulomb_n + tilt * np.abs(tension)
        force = (
            (p - P_ATM_PA) * a_bore
            - tension
            - (viscous + fold_damping * (x < fold)) * v
            - coulomb * np.tanh(v / eps)
            + load
        )
        return v, force / mass, dm, dp, mdot_in, mdot_out

    for i in range(n_steps):
        t = t_trace[i]
        x_tr[i], p_tr[i], m_tr[i] = x, p, m
        mass = np.where(attached, params.mass_attached_kg, params.mass_free_kg)
        load = np.where(attached, params.load_attached_n, params.load_free_n)
        tilt = np.where(attached, params.tilt_friction, 0.0)
        k1 = deriv(t, x, v, m, p, mass, load, tilt)
        leaving = attached & (ratio * k1[1] > g)
        if t >= release_s and leaving.any():
            attached &= ~leaving
            separated |= leaving
            t_sep[leaving] = t
            x_sep[leaving] = x[leaving]
            v_sep[leaving] = -ratio * v[leaving]
            mass = np.where(attached, params.mass_attached_kg, params.mass_free_kg)
            load = np.where(attached, params.load_attached_n, params.load_free_n)
            tilt = np.where(attached, params.tilt_friction, 0.0)
            k1 = deriv(t, x, v, m, p, mass, load, tilt)
        h2 = 0.5 * dt_s
        k2 = deriv(
            t + h2, x + h2 * k1[0], v + h2 * k1[1], m + h2 * k1[2], p + h2 * k1[3], mass, load, tilt
        )
        k3 = deriv(
            t + h2, x + h2 * k2[0], v + h2 * k2[1], m + h2 * k2[2], p + h2 * k2[3], mass, load, tilt
        )
        k4 = deriv(
            t + dt_s,
            x + dt_s * k3[0],
            v + dt_s * k3[1],
            m + dt_s * k3[2],
            p + dt_s * k3[3],
            mass,
            load,
            tilt,
        )
        w = dt_s / 6.0
        x = x + w * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v = v + w * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        m = m + w * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
        p = p + w * (k1[3] + 2 * k2[3] + 2 * k3[3] + k4[3])
        filled += w * (k1[4] + 2 * k2[4] + 2 * k3[4] + k4[4])
        vented += w * (k1[5] + 2 * k2[5] + 2 * k3[5] + k4[5])
        # The plate's stroke ends when it stops rising after the payload has left.
        ending = separated & ~stopped & (v >= 0.0)
        if ending.any():
            x_final[ending] = x[ending]
            stopped |= ending
    x_tr[n_steps], p_tr[n_steps], m_tr[n_steps] = x, p, m
    still = separated & ~stopped
    x_final[still] = np.minimum(x_tr[:, still].min(axis=0), x[still])
    del has_payload
    return Result(
        t_s=t_trace,
        x_m=x_tr,
        p_abs_pa=p_tr,
        mass_kg=m_tr,
        separated=separated,
        t_sep_s=t_sep,
        x_sep_m=x_sep,
        v_sep_up_m_s=v_sep,
        x_final_m=x_final,
        vented_kg=vented,
        filled_kg=filled,
        final_state=(x, v, m, p),
        travel_ratio=ratio,
    )
