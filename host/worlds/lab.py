"""Draw a world, run the lab's session on it, write a dataset plus truth.json."""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from host.constants import R_AIR_J_PER_KG_K
from host.dataset import writer
from host.errors import InputError
from host.worlds import camera, kernel, session
from host.worlds import effects as fx
from host.worlds import gate as gates
from host.worlds.session import Extras, Runs
from host.worlds.world import (
    DEG_PER_PERCENT,
    NOMINAL_FRAME_RATE_HZ,
    NOMINAL_LENGTH_M,
    NOMINAL_OD_M,
    NOMINAL_SUPPLY_PA,
    NOMINAL_WALL_M,
    ORIFICE_BORE_M,
    SERVO_MAX_DEG,
    SERVO_MIN_DEG,
    World,
    draw,
    stream,
)

TRUTH_VERSION = 1
MAX_ATTEMPTS = 60


# ------------------------------------------------------------ realism


def looks_real(heights_m: np.ndarray) -> str | None:
    """Why a world's scatter-free launches (0..100 % open) are not those of a working
    rig of the paper's kind, or None: a launch at every opening of roughly 10 to 200
    mm, rising with the opening (the gate must matter)."""
    h = np.asarray(heights_m) * 1e3
    if h[0] < 10.0:
        return f"0 % open launches {h[0]:.1f} mm (< 10)"
    if h.max() > 200.0:
        return f"launches reach {h.max():.0f} mm (> 200)"
    if h[-1] - h[0] < 25.0 or h[-1] < 1.4 * h[0]:
        return f"the gate hardly matters ({h[0]:.0f} to {h[-1]:.0f} mm)"
    if np.any(np.diff(h) < -3.0):
        return "heights fall with the opening"
    return None


@dataclass
class Drawn:
    world: World
    kw: np.ndarray  # kernel world without effects
    static: dict[str, np.ndarray]
    w_max: float
    nominal_m: np.ndarray
    rejected: list[str] = field(default_factory=list)


def draw_real_world(seed: int) -> Drawn:
    """The first draw of ``seed`` whose scatter-free launches look like a real rig's."""
    reasons = []
    for attempt in range(MAX_ATTEMPTS):
        world = draw(seed, attempt)
        kw = session.kernel_world_array(world)
        static, w_max = session.static_test(world, kw)
        nominal = session.nominal_launches(world)
        sim = kernel.simulate(kw, session.kernel_runs(world, kw, nominal, w_max, Extras()))
        why = looks_real(sim.out["height"])
        if why is None:
            return Drawn(world, kw, static, w_max, sim.out["height"], reasons)
        reasons.append(why)
    raise RuntimeError(f"seed {seed}: no realistic world in {MAX_ATTEMPTS} draws ({reasons[-3:]})")


# ------------------------------------------------------------ effects


@dataclass
class EffectPlan:
    """Effects switched on, their form parameters, and what they do to a session."""

    magnitudes: dict[str, float]
    forms: dict[str, dict[str, float]]
    extras: Extras
    world_extra: dict[str, float]
    comparable: dict[str, float] = field(default_factory=dict)


def t10_s(sim: kernel.Simulation, x0_m: np.ndarray) -> np.ndarray:
    """Time each run first gives up 10 % of its primed extension (interpolated)."""
    out = np.full(x0_m.size, np.nan)
    for k in range(x0_m.size):
        tr = sim.trace(k)
        below = np.flatnonzero(tr["x_m"] <= 0.9 * x0_m[k])
        if below.size and below[0] > 0:
            i = below[0]
            x1, x2, t1, t2 = tr["x_m"][i - 1], tr["x_m"][i], tr["t_s"][i - 1], tr["t_s"][i]
            out[k] = t1 + (0.9 * x0_m[k] - x1) * (t2 - t1) / (x2 - x1)
    return out


def _droop(world: World, runs: Runs, form: dict[str, float], tank_m3: float) -> np.ndarray:
    """The regulator's shortfall at each run's prime (a tank refilled towards the line)."""
    c = runs.cols
    set_pa = NOMINAL_SUPPLY_PA + world.supply.gauge_bias_pa
    line = set_pa + form["dropout_margin_pa"] + form["line_headroom_pa"]
    x_guess = np.full(len(runs), 0.045)
    gas_kg = (set_pa * session.network_volume_m3(world, x_guess)
              / (R_AIR_J_PER_KG_K * world.pneumatics.t_wall_k))  # fmt: skip
    t_tank = world.pneumatics.t_wall_k
    p, t_prev, out = line, 0.0, np.zeros(len(runs))
    for j in np.argsort(c["time_s"], kind="stable"):
        p = line - (line - p) * math.exp(-(c["time_s"][j] - t_prev) / form["recovery_s"])
        out[j] = max(0.0, set_pa + form["dropout_margin_pa"] - p)
        p -= gas_kg[j] * R_AIR_J_PER_KG_K * t_tank / tank_m3
        t_prev = c["time_s"][j]
    return np.minimum(out, set_pa * 0.5)


def plan_effects(d: Drawn, runs: Runs, magnitudes: Mapping[str, float], trials: int | None,
                 say: Callable[[str], None]) -> EffectPlan:  # fmt: skip
    """Form parameters of every effect switched on, calibrated to its magnitude."""
    world, kw = d.world, d.kw
    forms = {name: fx.draw_form(name, stream(world.seed, f"effect/{name}")) for name in magnitudes}
    ex, extra = Extras(), {}
    plan = EffectPlan(dict(magnitudes), forms, ex, extra)
    c = runs.cols
    n = len(runs)
    sofd = runs.kind != "orifice"
    n_launch = trials or session.LAUNCH_TRIALS
    if "rack_drift" in magnitudes:
        f = forms["rack_drift"]
        if n_launch < 2:
            raise InputError("effect 'rack_drift' needs at least 2 launches per block (--trials)")
        ks = f["take_up_blasts"]
        total = magnitudes["rack_drift"]
        f["saturation_deg"] = total / (1.0 - math.exp(-(n_launch - 1) / ks))
        ex.drift_deg = np.where(sofd, f["saturation_deg"] * (1.0 - np.exp(-c["block_pos"] / ks)),
                                0.0)  # fmt: skip
        plan.comparable["rack_drift"] = total
    if "supply_droop" in magnitudes:
        f = forms["supply_droop"]
        want = magnitudes["supply_droop"] * 1e3
        lo, hi = 1e-5, 1.0  # tank volume, m3: bisection on the mean droop (falls with it)
        for _ in range(60):
            mid = math.sqrt(lo * hi)
            if _droop(world, runs, f, mid).mean() > want:
                lo = mid
            else:
                hi = mid
        f["tank_volume_m3"] = math.sqrt(lo * hi)
        ex.droop_pa = _droop(world, runs, f, f["tank_volume_m3"])
        plan.comparable["supply_droop"] = float(ex.droop_pa.mean() * 1e-3)
    if "softening" in magnitudes:
        f = forms["softening"]
        energy = session.primed_energy(world, kw, runs, d.w_max)
        ref = float(np.median(energy[runs.kind != "launch"]))
        cum = np.concatenate([[0.0], np.cumsum(energy / ref)[:-1]])  # cycles before each run
        order = np.argsort(c["sequence"])
        last = cum[order[-1]]
        loss = magnitudes["softening"] / 100.0
        f["reference_energy_j_m3"] = ref
        f["saturation"] = loss / (1.0 - math.exp(-last / f["energy_scale_runs"]))
        ex.damage = f["saturation"] * (1.0 - np.exp(-cum / f["energy_scale_runs"]))
        plan.comparable["softening"] = float(100.0 * ex.damage[order[-1]])
    if "payload_prestretch" in magnitudes:
        f = forms["payload_prestretch"]
        rng = stream(world.seed, "effect/payload_prestretch/placements")
        g = rng.gamma(f["gamma_shape"], 1.0, n)
        launch = runs.kind == "launch"
        mean_m = magnitudes["payload_prestretch"] * 1e-3
        ex.prestretch_m = np.where(launch, mean_m * g / g[launch].mean(), 0.0)
        plan.comparable["payload_prestretch"] = float(ex.prestretch_m[launch].mean() * 1e3)
    if "exhaust_restriction" in magnitudes:
        f = forms["exhaust_restriction"]
        nominal_bore = math.pi * (0.5 * NOMINAL_OD_M - NOMINAL_WALL_M) ** 2
        f["outlet_area_m2"] = magnitudes["exhaust_restriction"] * nominal_bore
        extra.update(muffler_volume=f["muffler_volume_m3"], muffler_area=f["outlet_area_m2"],
                     muffler_wall_area=6.0 * f["muffler_volume_m3"] ** (2.0 / 3.0))  # fmt: skip
        plan.comparable["exhaust_restriction"] = magnitudes["exhaust_restriction"]
    if "valve_delay" in magnitudes:
        _calibrate_valve(d, runs, plan, say)
    if "blast_leak" in magnitudes:
        _calibrate_lift(d, runs, plan, say)
    return plan


def _calibration_subset(runs: Runs, kinds: tuple[str, ...]) -> np.ndarray:
    """The first trial of every setting of the given kinds (cheap to simulate)."""
    return np.isin(runs.kind, kinds) & (runs.cols["block_pos"] == 0)


def _calibrate_valve(d: Drawn, runs: Runs, plan: EffectPlan, say: Callable[[str], None]) -> None:
    """The coil's time constant that gives the asked mean delay to 10 % of the stroke:
    a multiplicative secant on one trial per contraction setting, then measured on
    every contraction run against the same runs without the effect."""
    world = d.world
    want = plan.magnitudes["valve_delay"] * 1e-3
    f = plan.forms["valve_delay"]
    rng = stream(world.seed, "effect/valve_delay/stiction")
    threshold = np.clip(f["threshold"] * (1.0 + f["threshold_spread"] * rng.uniform(-1, 1,
                        len(runs))), 0.05, 0.95)  # fmt: skip
    ramp = f["ramp_share"] * want
    con = np.isin(runs.kind, ("orifice", "sofd"))
    sub = _calibration_subset(runs, ("orifice", "sofd"))
    kw = session.kernel_world_array(world, plan.world_extra)

    def late(tau: float) -> np.ndarray:
        return -tau * np.log1p(-threshold)  # the coil current reaches the threshold

    def delay(mask: np.ndarray, tau: float) -> float:
        part = runs.select(mask)
        fast = plan.extras.select(mask, valve_late_s=None, valve_ramp_s=0.0)
        slow = plan.extras.select(mask, valve_late_s=late(tau)[mask], valve_ramp_s=ramp)
        m0 = session.kernel_runs(world, kw, part, d.w_max, fast)
        m1 = session.kernel_runs(world, kw, part, d.w_max, slow)
        both = kernel.simulate(kw, np.vstack([m0, m1]))
        t = t10_s(both, np.concatenate([part.cols["x0_m"], part.cols["x0_m"]]))
        k = int(mask.sum())
        return float(np.nanmean(t[k:] - t[:k]))

    # the slow ramp alone already delays the stroke; the coil's lag adds the rest
    from_ramp = delay(sub, 0.0)
    tau = max(want - from_ramp, 0.1 * want) / max(-math.log1p(-f["threshold"]), 0.1)
    for _ in range(6):
        got = delay(sub, tau)
        say(f"valve_delay: coil time constant {tau * 1e3:.2f} ms gives {got * 1e3:.2f} ms")
        if abs(got - want) < 0.01 * want or got <= from_ramp:
            break
        tau *= max(want - from_ramp, 1e-5) / max(got - from_ramp, 1e-5)
    f["coil_tau_s"] = tau
    f["ramp_s"] = ramp
    plan.extras.valve_late_s = late(tau)
    plan.extras.valve_ramp_s = ramp
    plan.comparable["valve_delay"] = delay(con, tau) * 1e3


def _lift_comparable(sim: kernel.Simulation, small: np.ndarray) -> float:
    """Mean over the runs at small openings of (mean lift area over the stroke) /
    (mean gauge pressure at the gate over the stroke / 100 kPa), mm2 per 100 kPa."""
    o = sim.out
    ok = small & (o["vent_t_int"] > 0)
    area = o["lift_a_int"][ok] / o["vent_t_int"][ok]
    p = o["gate_p_int"][ok] / o["vent_t_int"][ok]
    return float(np.mean(area * 1e6 / (p / 100e3)))


BLAST_SMALL_OPENING_DEG = 40.0 * DEG_PER_PERCENT
"""Settings up to 40 % open: where blast_leak's comparable magnitude is taken."""


def _calibrate_lift(d: Drawn, runs: Runs, plan: EffectPlan, say: Callable[[str], None]) -> None:
    """Lid stiffness that gives the asked extra leak per 100 kPa (multiplicative secant;
    the extra area is nearly proportional to 1 / stiffness until the lid hits its stop)."""
    world = d.world
    f = plan.forms["blast_leak"]
    want = plan.magnitudes["blast_leak"]
    closed = math.pi * world.gate.port_radius_m**2
    width = 2 * math.pi * world.gate.port_radius_m + world.gate.side_width_m
    f["preload_n"] = f["threshold_pa"] * closed
    k = f["curtain_cd"] * width * max(100e3 * closed - f["preload_n"], 1e-3) / (want * 1e-6)
    plan.extras.lift = True
    small = (runs.kind != "orifice") & (runs.cols["setting"] <= BLAST_SMALL_OPENING_DEG + 1e-9)
    sub = _calibration_subset(runs, ("sofd", "launch")) & small

    def measure(mask: np.ndarray, stiffness: float) -> float:
        extra = {**plan.world_extra, "lift_f0": f["preload_n"], "lift_k": stiffness,
                 "lift_max": f["lift_stop_m"], "lift_cd": f["curtain_cd"]}  # fmt: skip
        kw = session.kernel_world_array(world, extra)
        mat = session.kernel_runs(world, kw, runs.select(mask), d.w_max, plan.extras.select(mask))
        return _lift_comparable(kernel.simulate(kw, mat), np.ones(int(mask.sum()), bool))

    for _ in range(8):
        got = measure(sub, k)
        say(f"blast_leak: lid stiffness {k:.3g} N/m gives {got:.3f} mm2 per 100 kPa")
        if abs(got - want) < 0.01 * want or got <= 0:
            break
        k *= got / want
    f["stiffness_n_per_m"] = k
    plan.world_extra.update(lift_f0=f["preload_n"], lift_k=k, lift_max=f["lift_stop_m"],
                            lift_cd=f["curtain_cd"])  # fmt: skip
    plan.comparable["blast_leak"] = measure(small, k)


# ------------------------------------------------------------ session


@dataclass
class WorldSession:
    drawn: Drawn
    plan: EffectPlan
    runs: Runs
    sim: kernel.Simulation
    tables: dict[str, dict[str, np.ndarray]]
    trials: int | None

    @property
    def world(self) -> World:
        return self.drawn.world


def record_duration_s(t_last_s: np.ndarray) -> float:
    """How long a setting is filmed: until its slowest trial has settled, plus 0.1 s,
    in whole 50 ms, at least 0.3 s."""
    need = math.ceil((float(np.max(t_last_s)) + 0.1) / 0.05) * 0.05
    return min(max(need, 0.3), session.CONTRACTION_T_END_S)


def contraction_table(world: World, runs: Runs, sim: kernel.Simulation) -> dict[str, np.ndarray]:
    rng = stream(world.seed, "tracking")
    cols: dict[str, list] = {k: [] for k in ("valve", "setting", "trial", "time_s",
                                              "displacement_mm", "sequence")}  # fmt: skip
    con = np.flatnonzero(runs.kind != "launch")
    for key in dict.fromkeys(zip(runs.kind[con], runs.cols["setting"][con], strict=True)):
        sel = con[(runs.kind[con] == key[0]) & (runs.cols["setting"][con] == key[1])]
        duration = record_duration_s(sim.out["t_last"][sel])
        for j in sel:
            t, x = camera.film(world.camera, rng, sim.trace(j), duration)
            cols["valve"].append(np.full(t.size, key[0]))
            cols["setting"].append(np.full(t.size, key[1]))
            cols["trial"].append(np.full(t.size, runs.cols["trial"][j]))
            cols["sequence"].append(np.full(t.size, runs.cols["sequence"][j]))
            cols["time_s"].append(t)
            cols["displacement_mm"].append(x * 1e3)
    return {k: np.concatenate(v) for k, v in cols.items()}


def launch_table(world: World, runs: Runs, sim: kernel.Simulation) -> dict[str, np.ndarray]:
    rng = stream(world.seed, "launch_readings")
    sel = np.flatnonzero(runs.kind == "launch")
    c = runs.cols
    height = camera.height_reading(world.camera, rng, sim.out["height"][sel])
    supply = c["supply_pa"][sel] - world.supply.gauge_bias_pa
    supply = np.maximum(supply + rng.normal(0, world.camera.gauge_noise_pa, sel.size), 0.0)
    primed = camera.primed_reading(world.camera, rng, c["x0_m"][sel])
    return {
        "angle_deg": c["setting"][sel],
        "trial": c["trial"][sel],
        "height_mm": height * 1e3,
        "sequence": c["sequence"][sel],
        "supply_kpa": supply * 1e-3,
        "payload_g": np.full(sel.size, round(world.linkage.payload_kg * 1e3, 1)),
        "primed_displacement_mm": primed * 1e3,
    }


def simulate_world(
    seed: int,
    effects: Mapping[str, float] | None = None,
    trials: int | None = None,
    progress: Callable[[str], None] | None = None,
    exhaust_path: bool = True,
) -> WorldSession:
    """Draw world ``seed`` and run the whole protocol on it; nothing is written.

    ``exhaust_path``: the lab also drop-tests its exhaust path without the gate
    (``exhaust_drop.csv``); without it the dataset is what the contract requires."""
    say = progress or (lambda _m: None)
    mags = fx.validate(effects or {})
    if trials is not None and not 1 <= int(trials) <= 50:
        raise InputError(f"--trials {trials}: expected 1..50")
    say(f"drawing world {seed}")
    d = draw_real_world(seed)
    world = d.world
    servo = gates.Servo(world.gate, stream(seed, "servo"))
    say("drop tests")
    orifice = session.orifice_drop(world, d.kw)
    sofd = session.sofd_drop(world, d.kw, servo)
    runs = session.layout_runs(trials)
    session.scatter(world, runs, servo)
    plan = plan_effects(d, runs, mags, trials, say)
    kw = session.kernel_world_array(world, plan.world_extra)
    mat = session.kernel_runs(world, kw, runs, d.w_max, plan.extras)
    say(f"integrating {len(runs)} runs")
    sim = kernel.simulate(kw, mat)
    say("filming")
    tables = {
        "static": d.static,
        "orifice_drop": orifice,
        "sofd_drop": sofd,
        "contraction": contraction_table(world, runs, sim),
        "launch": launch_table(world, runs, sim),
    }
    if exhaust_path:
        tables["exhaust_drop"] = session.exhaust_drop(world, d.kw)
    return WorldSession(d, plan, runs, sim, tables, trials)


# ------------------------------------------------------------ writing


def rig_toml(world: World) -> dict:
    """What this lab's rig.toml says: nominal parts, weighed masses, stated ratio."""
    hb, lk = world.habits, world.linkage
    actuator: dict[str, float] = {
        "tube_outer_diameter_mm": NOMINAL_OD_M * 1e3,
        "tube_wall_mm": NOMINAL_WALL_M * 1e3,
        "tube_length_mm": NOMINAL_LENGTH_M * 1e3,
    }
    if hb.weighs_cap:
        actuator["moving_mass_g"] = round(world.guide.cap_mass_kg * 1e3, 1)
    catapult: dict[str, float] = {
        "payload_mass_g": round(lk.payload_kg * 1e3, 1),
        "plate_travel_per_stroke": float(lk.ratio),
    }
    if hb.weighs_plate:
        catapult["plate_mass_g"] = round(lk.plate_kg * 1e3, 1)
    return {
        "name": world.name,
        "actuator": actuator,
        "supply": {"pressure_kpa": NOMINAL_SUPPLY_PA * 1e-3},
        "orifice_meter": {"bore_radius_mm": ORIFICE_BORE_M * 1e3},
        "sofd": {
            "servo_min_deg": SERVO_MIN_DEG,
            "servo_max_deg": SERVO_MAX_DEG,
            "deg_per_percent_open": DEG_PER_PERCENT,
        },
        "catapult": catapult,
        "tracking": {"frame_rate_hz": NOMINAL_FRAME_RATE_HZ},
    }


def _tables(ws: WorldSession) -> dict[str, list[writer.Column]]:
    t = ws.tables
    s, o, d, c, la = t["static"], t["orifice_drop"], t["sofd_drop"], t["contraction"], t["launch"]
    hb = ws.world.habits
    launch: list[writer.Column] = [
        ("angle_deg", la["angle_deg"], "%.1f"),
        ("trial", la["trial"], "%d"),
        ("height_mm", la["height_mm"], "%.2f"),
        ("sequence", la["sequence"], "%d"),
    ]
    if hb.records_supply:
        launch.append(("supply_kpa", la["supply_kpa"], "%.2f"))
    if hb.records_payload:
        launch.append(("payload_g", la["payload_g"], "%.1f"))
    if hb.records_primed:
        launch.append(("primed_displacement_mm", la["primed_displacement_mm"], "%.3f"))
    p_fmt = "%.2f" if hb.static_reads_gauge else "%.1f"
    return {
        "static.csv": [
            ("trial", s["trial"], "%d"),
            ("pressure_kpa", s["pressure_kpa"], p_fmt),
            ("displacement_mm", s["displacement_mm"], "%.3f"),
        ],
        "orifice_drop.csv": [
            ("radius_mm", o["radius_mm"], "%.4f"),
            ("trial", o["trial"], "%d"),
            ("supply_kpa", o["supply_kpa"], "%.2f"),
            ("drop_kpa", o["drop_kpa"], "%.2f"),
        ],
        "sofd_drop.csv": [
            ("angle_deg", d["angle_deg"], "%.1f"),
            ("trial", d["trial"], "%d"),
            ("supply_kpa", d["supply_kpa"], "%.2f"),
            ("drop_kpa", d["drop_kpa"], "%.2f"),
        ],
        "contraction.csv": [
            ("valve", c["valve"], "%s"),
            ("setting", c["setting"], "%.4f"),
            ("trial", c["trial"], "%d"),
            ("time_s", c["time_s"], "%.6f"),
            ("displacement_mm", c["displacement_mm"], "%.3f"),
            ("sequence", c["sequence"], "%d"),
        ],
        "launch.csv": launch,
        **(
            {
                "exhaust_drop.csv": [
                    ("trial", t["exhaust_drop"]["trial"], "%d"),
                    ("supply_kpa", t["exhaust_drop"]["supply_kpa"], "%.2f"),
                    ("drop_kpa", t["exhaust_drop"]["drop_kpa"], "%.2f"),
                ]
            }
            if "exhaust_drop" in t
            else {}
        ),
    }


def _clean(value: object) -> object:
    """JSON-ready, floats to 10 significant digits (stable bytes per seed)."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [_clean(v) for v in value]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        v = float(value)
        return None if not math.isfinite(v) else float(f"{v:.10g}")
    return value


def truth(ws: WorldSession) -> dict:
    """The world's structure, every hidden parameter, each effect in both units."""
    runs, sim, plan = ws.runs, ws.sim, ws.plan
    c = runs.cols
    n_launch = ws.trials or session.LAUNCH_TRIALS
    pos = c["block_pos"]
    droop_share = float(np.mean(1.0 - 0.6**pos))
    effects = {}
    for name, requested in plan.magnitudes.items():
        meta = fx.EFFECTS[name]
        mapping = fx.catalogue_map(name, launch_trials=n_launch, droop_share=droop_share)
        value = plan.comparable[name]
        effects[name] = {
            "magnitude": value,
            "unit": meta.described,
            "requested": requested,
            "catalogue": {
                "unit": meta.catalogue_unit,
                "to_comparable": mapping,
                "equivalent": (value - mapping["offset"]) / mapping["scale"],
            },
            "form": meta.form,
            "form_parameters": plan.forms[name],
        }
    launch = runs.kind == "launch"
    mass_err = np.abs(sim.out["mass_start"] - sim.out["mass_end"] - sim.out["vented"])
    per_run = {
        "kind": runs.kind.tolist(),
        "setting": c["setting"],
        "trial": c["trial"],
        "sequence": c["sequence"],
        "time_s": c["time_s"],
        "rack_true_deg": c["rack_true_deg"],
        "seat_gap_mm": np.where(runs.kind == "orifice", np.nan, c["gap_m"] * 1e3),
        "device_area_mm2": c["device_area_m2"] * 1e6,
        "supply_kpa": c["supply_pa"] * 1e-3,
        "primed_extension_mm": c["x0_m"] * 1e3,
        "gas_temperature_k": c["t0_k"],
        "friction_hold_n": c["hold_n"],
        "fold_limit_mm": c["fold_x_m"] * 1e3,
        "tilt_friction": c["tilt"],
        "damage": c["damage"],
        "height_mm": np.where(launch, sim.out["height"] * 1e3, np.nan),
        "settled_s": np.where(launch, np.nan, sim.out["t_last"]),
    }
    angles = session.sofd_angles(session.SOFD_PERCENT)
    return _clean(
        {
            "truth_version": TRUTH_VERSION,
            "kind": "foreign-world",
            "seed": ws.world.seed,
            "structure": ws.world.structure(),
            "world": ws.world.as_dict(),
            "rejected_draws": ws.drawn.rejected,
            "effects": effects,
            "nominal_heights_mm": {f"{a:g}": h * 1e3 for a, h in zip(angles, ws.drawn.nominal_m,
                                                                  strict=True)},
            "checks": {"gas_mass_balance_max_kg": float(mass_err.max()),
                       "gas_mass_start_max_kg": float(sim.out["mass_start"].max())},
            "runs": per_run,
        }
    )  # fmt: skip


def readme(ws: WorldSession) -> str:
    world, plan = ws.world, ws.plan
    cmd = f"python -m host bench OUT --world random --seed {world.seed}"
    cmd += "".join(f" --effect {k}={v:g}" for k, v in plan.magnitudes.items())
    if ws.trials:
        cmd += f" --trials {ws.trials}"
    if "exhaust_drop" not in ws.tables:
        cmd += " --no-exhaust-drop"
    st = world.structure()
    la = ws.tables["launch"]
    lines = [
        "# Foreign-world dataset (synthesized)",
        "",
        "**None of this data was measured.** A rig drawn at random from a family of",
        "iPAM rigs whose physics was written independently of this project's virtual",
        "bench and models (`host/worlds/`, docs/BENCH.md \"Foreign worlds\"): same parts",
        "and protocol as the paper, its own structure, parameters and lab habits.",
        "",
        "Regenerate, byte for byte (OUT = this directory):",
        "",
        f"    {cmd}",
        "",
        "Structure: " + "; ".join(f"{k} = {v}" for k, v in st.items()) + ".",
        "",
        "Hidden effects: "
        + (", ".join(f"`{k}` = {v:g} {fx.EFFECTS[k].unit} ({fx.EFFECTS[k].meaning})"
                     for k, v in plan.magnitudes.items())
           if plan.magnitudes else "none") + ".",
        "`truth.json` holds every hidden parameter; the tools never read it.",
        "",
        "| % open | launch mean / sd (mm) |",
        "|---|---|",
    ]  # fmt: skip
    for a in session.sofd_angles(session.SOFD_PERCENT):
        h = la["height_mm"][np.isclose(la["angle_deg"], a)]
        sd = f"{h.std(ddof=1):.1f}" if h.size > 1 else "-"
        lines.append(f"| {a / DEG_PER_PERCENT:g} | {h.mean():.1f} / {sd} |")
    lines.append("")
    return "\n".join(lines)


def generate(
    out_dir: str | Path,
    seed: int = 0,
    effects: Mapping[str, float] | None = None,
    trials: int | None = None,
    progress: bool = False,
    exhaust_path: bool = True,
) -> WorldSession:
    """Simulate world ``seed`` and write ``out_dir`` (dataset + truth.json) atomically
    (``exhaust_path``: :func:`simulate_world`'s)."""
    start = time.perf_counter()

    def say(msg: str) -> None:
        if progress:
            print(f"host bench: {msg} ({time.perf_counter() - start:.1f} s)", file=sys.stderr)

    ws = simulate_world(seed, effects, trials, say, exhaust_path)
    text = json.dumps(truth(ws), sort_keys=True, indent=1) + "\n"
    writer.write_dataset(
        out_dir,
        rig=rig_toml(ws.world),
        tables=_tables(ws),
        extra_files={"truth.json": text, "README.md": readme(ws)},
    )
    say(f"wrote {out_dir}")
    return ws
