"""The bench as a plant for the firmware simulator: actuator commands in, a launch out.

The firmware only switches the 3/2 valve and sets the SOFD servo. Here those
commands drive the same physics as the dataset's launches, with two things the
procedure does not need: priming is simulated (the regulated supply fills the tube
through the fill path's restriction, so an early exhaust launches from a partly
primed tube), and the servo moves at the SG90's finite speed, so an exhaust
commanded before the servo arrives vents through the angle it has reached.

``simulate_launch`` returns the payload's flight height above the plate's final
position (the dataset's ``height_mm`` convention), its separation time and the
traces. ``nominal_height_mm`` is the scatter-free launch height of the procedure
(the primed state at the static equilibrium), the value truth.json lists.

Effects honoured here: ``valve_delay``, ``exhaust_restriction`` and
``blast_leak`` (they act within one launch). The session effects (``rack_drift``,
``supply_droop``, ``softening``, ``payload_prestretch``) depend on a run's place
in a session and are only simulated by the dataset procedure.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from host.bench import dynamics, flow, noise, procedure, tube
from host.bench import effects as fx
from host.bench.preset import PRESETS, RigPreset
from host.constants import P_ATM_PA
from host.errors import InputError

VALVE_STATES = ("SUPPLY", "EXHAUST")
Command = tuple[float, str, float]
"""(time s, valve "SUPPLY" | "EXHAUST", servo angle deg) from that time on."""


@dataclass
class PlantResult:
    height_mm: float  # flight height above the plate's final position; 0 if no launch
    separated: bool
    separation_time_s: float  # nan when the payload never left the plate
    t_s: np.ndarray
    pressure_kpa: np.ndarray  # gauge
    extension_mm: np.ndarray  # actuator extension from rest length
    plate_mm: np.ndarray  # plate height, up, from its position at t = 0
    servo_deg: np.ndarray  # where the servo (and the rack) actually is


def _rig(preset: str | RigPreset) -> RigPreset:
    if isinstance(preset, RigPreset):
        return preset
    if preset not in PRESETS:
        raise InputError(f"unknown preset {preset!r}; valid presets: {', '.join(PRESETS)}")
    return PRESETS[preset]


def _check(commands: Sequence[Command], rig: RigPreset) -> list[Command]:
    if not commands:
        raise InputError("plant: the command timeline is empty")
    out = []
    last = -math.inf
    for t, valve, angle in commands:
        if valve not in VALVE_STATES:
            raise InputError(f"plant: valve state {valve!r}; expected SUPPLY or EXHAUST")
        if t < last:
            raise InputError("plant: command times go backwards")
        if not rig.sofd.servo_min_deg <= angle <= rig.sofd.servo_max_deg:
            raise InputError(
                f"plant: servo angle {angle} outside "
                f"{rig.sofd.servo_min_deg:g}..{rig.sofd.servo_max_deg:g} deg"
            )
        last = t
        out.append((float(t), valve, float(angle)))
    return out


def servo_trace_deg(
    rig: RigPreset, commands: Sequence[Command], t_s: np.ndarray, start_deg: float
) -> np.ndarray:
    """Servo angle over time: slews towards each new command at the SG90's speed."""
    rate = math.degrees(1.0 / rig.sofd.servo_s_per_rad)  # deg/s
    angle = np.empty_like(t_s)
    pos, t_prev, target = start_deg, t_s[0], start_deg
    k = 0
    for i, t in enumerate(t_s):
        while k < len(commands) and commands[k][0] <= t:
            target = commands[k][2]
            k += 1
        step = rate * (t - t_prev)
        pos = pos + float(np.clip(target - pos, -step, step))
        angle[i] = pos
        t_prev = t
    return angle


def simulate_launch(
    commands: Sequence[Command],
    preset: str | RigPreset = "paper",
    effects: Mapping[str, float] | None = None,
    seed: int | None = None,
    duration_after_s: float = 0.4,
    supply_pa: float | None = None,
) -> PlantResult:
    """Run a command timeline on the launch rig (payload on the plate).

    The rig starts at rest, unpressurised, servo at the first command's angle.
    ``seed`` draws one launch's physical scatter (deadband, seat leak, friction,
    tilt, fold pattern, regulator); None gives the scatter-free rig.
    ``supply_pa`` (gauge) primes from another source than the regulated supply:
    a tank at the pressure it and the tube settle at (:mod:`host.bench.tank`).
    """
    rig = _rig(preset)
    eff = fx.validate(effects or {})
    cmds = _check(commands, rig)
    sc, cat, gd, ch, tb, sofd = (rig.scatter, rig.catapult, rig.guide, rig.chamber,
                                 rig.tube, rig.sofd)  # fmt: skip
    r = cat.travel_ratio

    # without a seed, the scatter-free launch of the procedure (every source at its mean)
    nominal = procedure.nominal_run(rig, cmds[-1][2])
    rack_offset, leak_scale = 0.0, float(nominal["leak_scale"])
    coulomb, tilt = float(nominal["coulomb_n"]), float(nominal["tilt_friction"])
    fold, supply = float(nominal["fold_limit_m"]), float(nominal["supply_pa"])
    if supply_pa is not None:
        supply = float(supply_pa)
    if seed is not None:
        rng = noise.stream(seed, "plant")
        rack_offset = rng.uniform(-1, 1) * sc.rack_deg * math.sqrt(3)
        leak_rel = sc.leak_area_rel_closed if cmds[-1][2] <= 0.5 else sc.leak_area_rel
        leak_scale = max(1.0 + rng.uniform(-1, 1) * leak_rel * math.sqrt(3), 0.2)
        coulomb = gd.coulomb_n * max(1.0 + rng.normal(0, sc.coulomb_rel), 0.1)
        tilt = sc.tilt_friction * math.sqrt(rng.uniform())
        fold = tb.fold_limit_m + (1.0 if rng.uniform() < 0.5 else -1.0) * sc.fold_limit_m
        supply = supply + rng.normal(0, sc.supply_pa)

    one = np.ones(1)
    params = procedure.run_params(
        rig, np.ones(1, bool), coulomb * one, supply * one, one, fold * one, tilt * one
    )
    x_rest = tube.static_extension_m(tb, params.load_attached_n)
    state0 = dynamics.initial_state(rig, np.zeros(1), x_rest)

    dt = 1.0 / (rig.noise.frame_rate_hz * procedure.STEPS_PER_FRAME)
    t_end = cmds[-1][0] + duration_after_s + eff["valve_delay"] * 1e-3
    t_grid = np.arange(round(t_end / dt) + 1) * dt
    servo = servo_trace_deg(rig, cmds, t_grid, cmds[0][2]) + rack_offset
    blocked = eff["exhaust_restriction"]
    restriction = (1.0 - blocked) * tb.bore_area_m2 if blocked > 0 else 1.0
    fixed = float(flow.series_area_m2(ch.valve_area_m2, restriction))
    blast = eff["blast_leak"] * 1e-6 / 100e3
    delay = eff["valve_delay"] * 1e-3
    fill_area = rig.supply.fill_area_m2 * one
    seal = ch.seal_leak_area_m2 * one

    # The valve state and the gate area on the time grid (zero-order hold per step).
    k_cmd = np.searchsorted([c[0] for c in cmds], t_grid, side="right") - 1
    k_cmd = np.maximum(k_cmd, 0)
    supplying = np.array([cmds[k][1] == "SUPPLY" for k in k_cmd])
    # When did the current exhaust start? (the last SUPPLY -> EXHAUST switch)
    since = np.zeros_like(t_grid)
    start = 0.0
    for i in range(t_grid.size):
        if supplying[i]:
            start = math.inf
        elif start == math.inf or i == 0:
            start = t_grid[i]
        since[i] = start
    gate_area = flow.sofd_effective_area_m2(sofd, servo, leak_scale)
    exhausts = [c[0] for i, c in enumerate(cmds) if c[1] == "EXHAUST" and i > 0
                and cmds[i - 1][1] == "SUPPLY"]  # fmt: skip
    release = min(exhausts) if exhausts else 0.0

    def areas(t: float, p_abs: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
        i = min(int(t / dt + 1e-6), t_grid.size - 1)
        if supplying[i]:
            return fill_area, seal
        opening = min(max((t - since[i] - delay) / ch.valve_opening_s, 0.0), 1.0)
        dev = gate_area[i] + blast * np.maximum(p_abs - P_ATM_PA, 0.0)
        return None, opening * dev * fixed / np.sqrt(dev * dev + fixed * fixed) + seal

    # Priming is slow and smooth: integrate it at a coarser step (2 x dt, still
    # well inside RK4's stability for the friction law), then the launch at dt.
    t_switch = dt * math.floor(release / (2 * dt)) * 2 if release > 0 else 0.0
    if t_switch > 0:
        prime = dynamics.simulate(rig, params, state0, areas, t_switch, 2 * dt, release_s=math.inf)
        state0 = prime.final_state
    res = dynamics.simulate(rig, params, state0, areas, t_end, dt, release_s=release, t0_s=t_switch)
    t_s, x, p = res.t_s, res.x_m[:, 0], res.p_abs_pa[:, 0]
    if t_switch > 0:
        t_s = np.concatenate([prime.t_s[:-1], t_s])
        x = np.concatenate([prime.x_m[:-1, 0], x])
        p = np.concatenate([prime.p_abs_pa[:-1, 0], p])
    height = float(res.height_m()[0])
    return PlantResult(
        height_mm=height * 1e3,
        separated=bool(res.separated[0]),
        separation_time_s=float(res.t_sep_s[0]),
        t_s=t_s,
        pressure_kpa=(p - P_ATM_PA) * 1e-3,
        extension_mm=x * 1e3,
        plate_mm=r * (x[0] - x) * 1e3,
        servo_deg=np.interp(t_s, t_grid, servo),
    )


def nominal_height_mm(angle_deg: float | Sequence[float], preset: str | RigPreset = "paper"):
    """Scatter-free launch height (mm) at servo angle(s), primed at the supply pressure.

    The same computation as truth.json's ``nominal_heights_mm``: the tube starts at
    its static equilibrium with the payload on, the valve opens at t = 0.
    """
    rig = _rig(preset)
    angles = np.atleast_1d(np.asarray(angle_deg, dtype=float))
    sofd = rig.sofd
    if np.any((angles < sofd.servo_min_deg) | (angles > sofd.servo_max_deg)):
        raise InputError(f"servo angle outside {sofd.servo_min_deg:g}..{sofd.servo_max_deg:g} deg")
    runs = procedure.SessionRuns()
    for angle in angles:
        runs.add(**procedure.nominal_run(rig, float(angle)))
    dyn = procedure.run_dynamic(rig, runs, fx.validate({}))
    heights = dyn.height_m * 1e3
    return float(heights[0]) if np.ndim(angle_deg) == 0 else heights
