"""The paper's protocol, run on a foreign world by a lab with its own habits.

Order (``sequence`` numbers the dynamic runs): static test; orifice and SOFD drop
tests; contractions through each orifice meter, then through the SOFD at 0..100 %
open; launches at 0..100 % open. Each setting is a block of consecutive trials.
The session has a clock: runs of a block are spaced by the time it takes to
reset and prime, blocks by the time it takes to change the setting.

Every run's scatter is physical and drawn here: where the servo leaves the rack
(dead band, lash, approach), how the gate re-seats, where in its band the
regulator settles, how long the prime lasts (so how far the latex has crept and
the gas has cooled), where friction stopped the cap, how the payload sits, how
the tube folds. The effects (host/worlds/effects.py) enter as changes to these
per-run values or to the world's kernel parameters.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from host.constants import P_ATM_PA, R_AIR_J_PER_KG_K
from host.worlds import gate as gates
from host.worlds import kernel
from host.worlds.world import (
    DEG_PER_PERCENT,
    NOMINAL_SUPPLY_PA,
    ORIFICE_RADII_M,
    SERVO_MAX_DEG,
    World,
    kernel_world,
    stream,
)

STATIC_PRESSURES_PA = tuple(25e3 * i for i in range(13))
STATIC_TRIALS = 3
DROP_TRIALS = 3
CONTRACTION_TRIALS = 5
LAUNCH_TRIALS = 8
SOFD_PERCENT = (0.0, 20.0, 40.0, 60.0, 80.0, 100.0)
SOFD_DROP_PERCENT = tuple(10.0 * i for i in range(11))
CONTRACTION_T_END_S = 1.6
LAUNCH_T_END_S = 0.4
"""The paper's protocol (docs/BENCH.md, "Protocol"): the same in every world."""


def sofd_angles(percents: tuple[float, ...]) -> np.ndarray:
    return np.asarray(percents) * DEG_PER_PERCENT


def meter_cd(world: World, radius_m: np.ndarray) -> np.ndarray:
    """Discharge coefficient of a drilled plate: thick-plate-like for small holes."""
    m = world.meters
    r0 = ORIFICE_RADII_M[0]
    return m.cd_large + (m.cd_small - m.cd_large) * np.exp(-(radius_m - r0) / m.cd_scale_m)


def meter_radii(world: World) -> np.ndarray:
    return np.asarray(ORIFICE_RADII_M) + np.asarray(world.meters.radius_error_m)


# ------------------------------------------------------------------ static


def static_test(world: World, kw: np.ndarray) -> tuple[dict[str, np.ndarray], float]:
    """Held pressures 0..300 kPa (and back down, if this lab records it), 3 trials.

    Before the session the tube was preconditioned to ``precondition_pa`` and
    rested, so the test starts on the Mullins-softened curve up to that point
    and on the primary curve above it. Returns the table and the largest strain
    energy the tube has seen by the end (what the runs' softening refers to).
    """
    rng = stream(world.seed, "static")
    hb, sp, cam = world.habits, world.supply, world.camera
    up = list(STATIC_PRESSURES_PA)
    sweep = up + (up[-2::-1] if hb.static_deflate else [])
    setpoints, trials, holds = [], [], []
    for trial in range(1, STATIC_TRIALS + 1):
        setpoints += sweep
        trials += [trial] * len(sweep)
        holds += [hb.static_dwell_s] * len(sweep)
        # the pause at 0 kPa between trials (no reading)
        setpoints.append(0.0)
        trials.append(0)
        holds.append(60.0)
    setpoints_a = np.asarray(setpoints)
    band = rng.uniform(-1.0, 1.0, setpoints_a.size) * sp.regulator_band_pa
    true_p = np.where(setpoints_a > 0, setpoints_a + sp.gauge_bias_pa + band, 0.0)
    pre = kernel.primed(kw, p0_gauge=np.array([world.latex.precondition_pa]), launch=np.zeros(1),
                        hold=np.zeros(1), relax1=np.zeros(1), relax2=np.zeros(1),
                        damage=np.zeros(1), w_max=np.zeros(1))  # fmt: skip
    state = np.array([0.0, 0.0, 0.0, -1.0, float(pre["energy"][0])])
    x, state = kernel.static_sweep(kw, true_p, np.full(true_p.size, 1.0), np.asarray(holds), state)
    read = np.asarray(trials) > 0
    x_read = x[read] + rng.normal(0.0, cam.static_noise_m, int(read.sum()))
    if hb.static_reads_gauge:
        p_col = np.maximum(true_p[read] - sp.gauge_bias_pa
                           + rng.normal(0.0, cam.gauge_noise_pa, int(read.sum())), 0.0)  # fmt: skip
    else:
        p_col = setpoints_a[read]
    table = {
        "trial": np.asarray(trials)[read],
        "pressure_kpa": p_col * 1e-3,
        "displacement_mm": x_read * 1e3,
        "true_pressure_kpa": true_p[read] * 1e-3,
        "true_displacement_mm": x[read] * 1e3,
    }
    return table, float(state[4])


# ------------------------------------------------------------- drop tests


def _device_rows(n: int, **cols: np.ndarray | float) -> np.ndarray:
    return kernel.run_matrix(cols, n)


def _drop_readings(world: World, rng: np.random.Generator, supplies_kpa: np.ndarray,
                   drop_at: Callable[[np.ndarray, float], np.ndarray],
                   ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """(supply reading, drop reading) in Pa at nominal supplies; ``drop_at(supply_abs,
    fixture_area)`` is the true drop of what is tested (devices, or the exhaust path)."""
    sp, cam = world.supply, world.camera
    n = supplies_kpa.size
    set_pa = supplies_kpa * 1e3
    true = np.where(set_pa > 0, set_pa + sp.gauge_bias_pa
                    + rng.uniform(-1, 1, n) * sp.regulator_band_pa, 0.0)  # fmt: skip
    drop = drop_at(true + P_ATM_PA, sp.fixture_area_m2)
    supply_read = np.maximum(true - sp.gauge_bias_pa + rng.normal(0, cam.gauge_noise_pa, n), 0.0)
    drop_read = np.maximum(drop + rng.normal(0.0, cam.differential_noise_pa, n), 0.0)
    return supply_read, drop_read


def orifice_drop(world: World, kw: np.ndarray) -> dict[str, np.ndarray]:
    rng = stream(world.seed, "orifice_drop")
    supplies = np.asarray(world.habits.drop_supplies_kpa)
    radii = meter_radii(world)
    area = meter_cd(world, radii) * math.pi * radii**2
    nominal = np.asarray(ORIFICE_RADII_M)
    k, t, s = np.meshgrid(np.arange(radii.size), np.arange(1, DROP_TRIALS + 1), supplies,
                          indexing="ij")  # fmt: skip
    k, t, s = k.ravel(), t.ravel(), s.ravel()
    dev = _device_rows(k.size, device_area=area[k], device_sharp=1.0)
    supply, drop = _drop_readings(world, rng, s, partial(kernel.steady_drop, kw, dev))
    return {"radius_mm": nominal[k] * 1e3, "trial": t, "supply_kpa": supply * 1e-3,
            "drop_kpa": drop * 1e-3}  # fmt: skip


def exhaust_drop(world: World, kw: np.ndarray) -> dict[str, np.ndarray]:
    """The exhaust path's drop test: the gate taken off the valve's exhaust port, the
    supply on the tube's end fitting, the drop across fitting, hose, valve body and
    port read like the gate's (docs/DATASET.md, ``exhaust_drop.csv``). Its own stream,
    so drawing it changes no other measurement of the world."""
    rng = stream(world.seed, "exhaust_drop")
    supplies = np.asarray(world.habits.drop_supplies_kpa)
    t, s = np.meshgrid(np.arange(1, DROP_TRIALS + 1), supplies, indexing="ij")
    t, s = t.ravel(), s.ravel()
    supply, drop = _drop_readings(world, rng, s, partial(kernel.path_drop, kw))
    return {"trial": t, "supply_kpa": supply * 1e-3, "drop_kpa": drop * 1e-3}


def gate_rows(world: World, rack_deg: np.ndarray, gap_m: np.ndarray, lift: bool) -> dict:
    """The kernel's device columns for gate positions (and, with lift, the covered area)."""
    op = gates.opening(world.gate, rack_deg, gap_m)
    cols = {
        "device_area": world.gate.cd0 * op.open_area_m2,
        "device_sharp": 1.0,
        "slot_width": op.leak_width_m,
        "slot_gap": gap_m,
    }
    if lift:
        cols["lift_area"] = op.covered_area_m2
    return cols


def sofd_drop(world: World, kw: np.ndarray, servo: gates.Servo) -> dict[str, np.ndarray]:
    """The gate at 0, 10, ..., 100 % open, re-commanded for every trial the lab's way:
    angle by angle via home or park, or trial by trial in rising sweeps."""
    rng = stream(world.seed, "sofd_drop")
    supplies = np.asarray(world.habits.drop_supplies_kpa)
    angles = sofd_angles(SOFD_DROP_PERCENT)
    order = (
        [(a, t) for t in range(1, DROP_TRIALS + 1) for a in angles]
        if world.habits.servo_approach == "sweep"
        else [(a, t) for a in angles for t in range(1, DROP_TRIALS + 1)]
    )
    rack, gap, ang, tri = [], [], [], []
    for a, t in order:
        servo.go(float(a), world.habits.servo_approach)
        rack.append(servo.rack_deg)
        gap.append(servo.gap_m)
        ang.append(a)
        tri.append(t)
    rack_a, gap_a = np.asarray(rack), np.asarray(gap)
    n_s = supplies.size
    cols = gate_rows(world, np.repeat(rack_a, n_s), np.repeat(gap_a, n_s), lift=False)
    dev = _device_rows(rack_a.size * n_s, **cols)
    supply, drop = _drop_readings(world, rng, np.tile(supplies, rack_a.size),
                                  partial(kernel.steady_drop, kw, dev))  # fmt: skip
    return {"angle_deg": np.repeat(ang, n_s), "trial": np.repeat(tri, n_s),
            "supply_kpa": supply * 1e-3, "drop_kpa": drop * 1e-3,
            "rack_deg": np.repeat(rack_a, n_s)}  # fmt: skip


# ------------------------------------------------------------------- runs


@dataclass
class Runs:
    """The dynamic runs of a session as columns (one entry per run)."""

    cols: dict[str, np.ndarray] = field(default_factory=dict)
    kind: np.ndarray = field(default_factory=lambda: np.array([], dtype=object))

    def __len__(self) -> int:
        return int(self.kind.size)

    def select(self, mask: np.ndarray) -> Runs:
        return Runs({k: v[mask] for k, v in self.cols.items()}, self.kind[mask])


def layout_runs(trials: int | None) -> Runs:
    """Kinds, settings, trials, sequence numbers and blocks of a session's runs."""
    n_con = trials or CONTRACTION_TRIALS
    n_launch = trials or LAUNCH_TRIALS
    kind, setting, trial, block, pos = [], [], [], [], []
    b = 0
    for r in ORIFICE_RADII_M:
        for k in range(n_con):
            kind.append("orifice"), setting.append(r * 1e3), trial.append(k + 1)
            block.append(b), pos.append(k)
        b += 1
    for kinds, n in (("sofd", n_con), ("launch", n_launch)):
        for a in sofd_angles(SOFD_PERCENT):
            for k in range(n):
                kind.append(kinds), setting.append(float(a)), trial.append(k + 1)
                block.append(b), pos.append(k)
            b += 1
    n = len(kind)
    return Runs(
        {
            "setting": np.asarray(setting, float),
            "trial": np.asarray(trial),
            "sequence": np.arange(1, n + 1),
            "block": np.asarray(block),
            "block_pos": np.asarray(pos),
        },
        np.asarray(kind, dtype=object),
    )


def clock(world: World, runs: Runs) -> np.ndarray:
    """Session time of each run's exhaust [s]: resets within a block, pauses between,
    a longer one before the launches (the rig is stood up and the plate fitted)."""
    rng = stream(world.seed, "clock")
    sp = world.supply
    t, out = 0.0, np.zeros(len(runs))
    prev_block, prev_kind = -1, None
    for j in range(len(runs)):
        b, k = runs.cols["block"][j], runs.kind[j]
        if j > 0:
            if b == prev_block:
                t += sp.run_spacing_s * rng.uniform(0.8, 1.2)
            elif k == "launch" and prev_kind != "launch":
                t += rng.uniform(300.0, 900.0)
            else:
                t += sp.block_pause_s * rng.uniform(0.7, 1.3)
        out[j] = t
        prev_block, prev_kind = b, k
    return out


def network_volume_m3(world: World, x_m: np.ndarray) -> np.ndarray:
    """Gas volume the supply fills at a primed extension (tube, hose, valve body)."""
    pn, tb = world.pneumatics, world.latex
    return (tb.bore_area_m2 * (tb.rest_length_m + x_m) + pn.cap_volume_m3 + pn.hose_volume_m3
            + pn.valve_volume_m3)  # fmt: skip


def prime_state(world: World, prime_s: np.ndarray, p0_gauge: np.ndarray) -> dict[str, np.ndarray]:
    """What the prime leaves: each Prony branch's share of its loading still held
    (a ramp over the fill, then a hold), and the gas temperature (the fill's heat,
    cooling by still-gas convection)."""
    tb, pn, sp = world.latex, world.pneumatics, world.supply
    hold = np.maximum(prime_s - sp.fill_s, 0.0)

    def left(tau: float) -> np.ndarray:
        return tau / sp.fill_s * (1.0 - math.exp(-sp.fill_s / tau)) * np.exp(-hold / tau)

    rho = (p0_gauge + P_ATM_PA) / (R_AIR_J_PER_KG_K * pn.t_wall_k)
    cv = R_AIR_J_PER_KG_K / 0.4
    tau_th = rho * cv * (0.5 * tb.bore_radius_m) / (pn.h_still_w_m2k * pn.heat_scale)
    return {
        "relax1": left(tb.prony_tau1_s),
        "relax2": left(tb.prony_tau2_s),
        "t0": pn.t_wall_k + sp.fill_heating_k * np.exp(-hold / tau_th),
    }


@dataclass
class Extras:
    """What the effects change, filled by host/worlds/lab.py."""

    drift_deg: np.ndarray | None = None  # per run, added to the rack after the blasts
    droop_pa: np.ndarray | None = None
    damage: np.ndarray | None = None
    prestretch_m: np.ndarray | None = None
    valve_late_s: np.ndarray | None = None
    valve_ramp_s: float = 0.0
    lift: bool = False

    def select(self, mask: np.ndarray, **changes: object) -> Extras:
        """The same effects for a subset of the runs (and ``changes`` on top)."""
        values = {k: (v[mask] if isinstance(v, np.ndarray) else v) for k, v in vars(self).items()}
        return Extras(**{**values, **changes})


def scatter(world: World, runs: Runs, servo: gates.Servo) -> None:
    """Draw every run's physical scatter into ``runs.cols`` (before any effect)."""
    rng = stream(world.seed, "runs")
    gd, lk, tb, sp = world.guide, world.linkage, world.latex, world.supply
    n = len(runs)
    c = runs.cols
    launch = runs.kind == "launch"
    sofd = runs.kind != "orifice"
    c["time_s"] = clock(world, runs)
    # the servo: a new command at each SOFD block, held through it
    rack = np.full(n, np.nan)
    gap = np.zeros(n)
    for b in np.unique(c["block"][sofd]):
        sel = np.flatnonzero(c["block"] == b)
        servo.go(float(c["setting"][sel[0]]), world.habits.servo_approach)
        rack[sel], gap[sel] = servo.rack_deg, servo.gap_m
    # between blasts the holding servo hunts inside its band and the gate re-seats
    c["rack_deg"] = rack + world.gate.hunt_deg * rng.uniform(-1, 1, n)
    c["gap_m"] = gap * (1.0 + 0.5 * world.gate.gap_scatter * rng.uniform(-1, 1, n))
    c["regulator_pa"] = rng.uniform(-1, 1, n) * sp.regulator_band_pa
    c["prime_s"] = sp.prime_s * rng.uniform(0.9, 1.1, n)
    c["coulomb_scale"] = 1.0 + gd.coulomb_scatter * rng.uniform(-1, 1, n)
    stick = rng.uniform(size=n)
    c["hold_n"] = stick * gd.coulomb_n * gd.static_ratio * c["coulomb_scale"]
    c["hold_n"] += np.where(launch, lk.ratio * lk.plate_coulomb_n * rng.uniform(size=n), 0.0)
    c["fold_x_m"] = tb.fold_limit_m + tb.fold_scatter_m * rng.uniform(-1, 1, n)
    c["tilt"] = np.where(launch, lk.tilt_max * np.sqrt(rng.uniform(size=n)), 0.0)
    # placing the payload leaves the cap a little long (pressed) or short (it settled
    # back against friction): no bias, a payload that pre-stretches is an effect
    c["placement_m"] = np.where(launch, lk.placement_m * rng.uniform(-1, 1, n), 0.0)


def nominal_launches(world: World) -> Runs:
    """Scatter-free, effect-free launches at the six settings: every scatter source at
    its mean, the rack where the lab's approach leaves it on average."""
    angles = sofd_angles(SOFD_PERCENT)
    n = angles.size
    gd, lk, tb, sp = world.guide, world.linkage, world.latex, world.supply
    prev = np.concatenate([[SERVO_MAX_DEG], angles[:-1]])
    direction = [gates.approach(world.habits.servo_approach, a, p) for a, p in zip(angles, prev,
                 strict=True)]  # fmt: skip
    runs = Runs(
        {
            "setting": angles,
            "trial": np.zeros(n, int),
            "sequence": np.zeros(n, int),
            "block": np.arange(n),
            "block_pos": np.zeros(n, int),
            "time_s": np.zeros(n),
            "rack_deg": np.array([gates.mean_rack_deg(world.gate, a, d)
                                  for a, d in zip(angles, direction, strict=True)]),
            "gap_m": np.full(n, world.gate.gap_m),
            "regulator_pa": np.zeros(n),
            "prime_s": np.full(n, sp.prime_s),
            "coulomb_scale": np.ones(n),
            "hold_n": np.full(n, 0.5 * (gd.coulomb_n * gd.static_ratio + lk.ratio
                                        * lk.plate_coulomb_n)),
            "fold_x_m": np.full(n, tb.fold_limit_m),
            "tilt": np.full(n, 2.0 / 3.0 * lk.tilt_max),
            "placement_m": np.zeros(n),
        },
        np.full(n, "launch", dtype=object),
    )  # fmt: skip
    return runs


def kernel_runs(world: World, kw: np.ndarray, runs: Runs, w_max: float, ex: Extras) -> np.ndarray:
    """The kernel's run matrix: devices, primed states, valve, friction; effects applied."""
    c = runs.cols
    n = len(runs)
    launch = runs.kind == "launch"
    orifice = runs.kind == "orifice"
    sp = world.supply
    p0 = NOMINAL_SUPPLY_PA + sp.gauge_bias_pa + c["regulator_pa"]
    if ex.droop_pa is not None:
        p0 = p0 - ex.droop_pa
    c["supply_pa"] = p0
    prime = prime_state(world, c["prime_s"], p0)
    damage = ex.damage if ex.damage is not None else np.zeros(n)
    c["damage"] = damage
    st = kernel.primed(kw, p0_gauge=p0, launch=launch.astype(float), hold=c["hold_n"],
                       relax1=prime["relax1"], relax2=prime["relax2"], damage=damage,
                       w_max=np.full(n, w_max))  # fmt: skip
    x0 = st["x0"] + c["placement_m"] + (ex.prestretch_m if ex.prestretch_m is not None else 0.0)
    c["x0_m"] = x0
    c["t0_k"] = prime["t0"]
    rack = c["rack_deg"] + (ex.drift_deg if ex.drift_deg is not None else 0.0)
    c["rack_true_deg"] = np.where(orifice, np.nan, rack)
    gate = gate_rows(world, np.where(orifice, 0.0, rack), c["gap_m"], ex.lift)
    radii = np.interp(c["setting"] * 1e-3, ORIFICE_RADII_M, meter_radii(world))
    meter_area = meter_cd(world, radii) * math.pi * radii**2
    device = np.where(orifice, meter_area, gate["device_area"])
    c["device_area_m2"] = device
    cols = {
        "launch": launch.astype(float),
        "x0": x0,
        "q1": st["q1"],
        "q2": st["q2"],
        "z0": 1.0,
        "p0": p0 + P_ATM_PA,
        "t0": prime["t0"],
        "w_max": w_max,
        "damage": damage,
        "device_area": device,
        "device_sharp": 1.0,
        "slot_width": np.where(orifice, 0.0, gate["slot_width"]),
        "slot_gap": np.where(orifice, 0.0, gate["slot_gap"]),
        "fold_x": c["fold_x_m"],
        "coulomb_scale": c["coulomb_scale"],
        "tilt": c["tilt"],
        "t_end": np.where(launch, LAUNCH_T_END_S, CONTRACTION_T_END_S),
    }
    if ex.lift:
        cols["lift_area"] = np.where(orifice, 0.0, gate["lift_area"])
    if ex.valve_late_s is not None:
        cols["valve_late"] = ex.valve_late_s
        cols["valve_ramp"] = ex.valve_ramp_s
    return kernel.run_matrix(cols, n)


def primed_energy(world: World, kw: np.ndarray, runs: Runs, w_max: float) -> np.ndarray:
    """Strain energy of each run's primed state without any effect (for the damage law)."""
    c = runs.cols
    p0 = NOMINAL_SUPPLY_PA + world.supply.gauge_bias_pa + c["regulator_pa"]
    prime = prime_state(world, c["prime_s"], p0)
    n = len(runs)
    st = kernel.primed(kw, p0_gauge=p0, launch=(runs.kind == "launch").astype(float),
                       hold=c["hold_n"], relax1=prime["relax1"], relax2=prime["relax2"],
                       damage=np.zeros(n), w_max=np.full(n, w_max))  # fmt: skip
    return st["energy"]


def kernel_world_array(world: World, extra: dict[str, float] | None = None) -> np.ndarray:
    return kernel.world_array(kernel_world(world, extra))
