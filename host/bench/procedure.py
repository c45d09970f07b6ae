"""The paper's measurement procedure, run on the virtual rig.

Order of a session (the ``sequence`` numbering counts only the dynamic runs):
static characterisation and the steady drop tests first (they are not in the
sequence), then the tracked contractions (orifice meters, then the SOFD
settings), then the launches. Each setting is a block of consecutive trials.

Trial-to-trial scatter is physical and drawn per run (see
:class:`host.bench.preset.Scatter`): the servo's deadband leaves the rack a little
off its commanded position, the gate seats a little differently (leak area; much
more so when the rack is driven onto its end stop at 0 deg), the regulator
settles anywhere in its hysteresis band, guide friction varies, the payload is
placed by hand (primed extension a little off equilibrium) and off-centre (plate
tilt: friction that grows with the linkage tension), and the folded tube takes
one of two fold patterns. Nothing is added to a height.

Effects (:mod:`host.bench.effects`) enter here as changes to these per-run
values, except the exhaust-path ones, which :func:`run_dynamic` applies.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from host.bench import dynamics, flow, noise, tube
from host.bench.preset import RigPreset
from host.constants import G_M_PER_S2, P_ATM_PA

STEPS_PER_FRAME = 2
"""RK4 steps per video frame (1/1920 s): heights change < 0.01 mm if halved."""


def sofd_angles_deg(rig: RigPreset, percents: tuple[float, ...]) -> np.ndarray:
    return np.asarray(percents, dtype=float) * rig.sofd.deg_per_percent_open


@dataclass
class SessionRuns:
    """Dynamic runs, one entry per run, as parallel lists (then arrays)."""

    kind: list[str] = field(default_factory=list)  # orifice | sofd | launch | nominal
    setting: list[float] = field(default_factory=list)  # radius mm or commanded deg
    trial: list[int] = field(default_factory=list)
    sequence: list[int] = field(default_factory=list)  # 0 for the nominal runs
    block_pos: list[int] = field(default_factory=list)
    angle_true_deg: list[float] = field(default_factory=list)
    device_area_m2: list[float] = field(default_factory=list)
    supply_pa: list[float] = field(default_factory=list)
    leak_scale: list[float] = field(default_factory=list)
    coulomb_n: list[float] = field(default_factory=list)
    prestretch_m: list[float] = field(default_factory=list)
    tilt_friction: list[float] = field(default_factory=list)
    fold_limit_m: list[float] = field(default_factory=list)

    def add(self, **values: float | int | str) -> None:
        for key, value in values.items():
            getattr(self, key).append(value)

    def __len__(self) -> int:
        return len(self.kind)


def static_table(rig: RigPreset, seed: int) -> dict[str, np.ndarray]:
    """Held pressures 0..300 kPa, 3 trials: displacement sensor reading.

    Pressure rises between readings, so guide friction holds the end cap a little
    short of the frictionless equilibrium; at the start of the session the tube
    has its full stiffness.
    """
    rng = noise.stream(seed, "static")
    proc = rig.protocol
    p_set = np.tile(np.asarray(proc.static_pressures_pa), proc.static_trials)
    trials = np.repeat(np.arange(1, proc.static_trials + 1), len(proc.static_pressures_pa))
    p_true = np.where(p_set > 0, p_set + rng.normal(0, rig.scatter.supply_pa / 3, p_set.shape), 0)
    force = np.maximum(p_true * rig.tube.bore_area_m2 - rig.guide.coulomb_n, 0.0)
    x = tube.static_extension_m(rig.tube, force)
    x_meas = x + rng.normal(0.0, rig.noise.displacement_m, x.shape)
    return {"trial": trials, "pressure_kpa": p_set * 1e-3, "displacement_mm": x_meas * 1e3}


def _drop_rows(
    rig: RigPreset, rng: np.random.Generator, areas_m2: np.ndarray, n_trials: int
) -> dict[str, np.ndarray]:
    """Steady pressure drop at each supply pressure for each device area column."""
    supplies = np.asarray(rig.protocol.drop_supplies_pa)
    n_dev = areas_m2.shape[0]
    s_true = supplies[None, None, :] + rng.normal(
        0, rig.scatter.supply_pa, (n_dev, n_trials, supplies.size)
    )
    s_true = np.where(supplies[None, None, :] > 0, s_true, 0.0)
    drop = flow.steady_drop_pa(rig.supply, areas_m2[:, :, None], s_true)
    s_meas = noise.gauge(rng, s_true, rig.noise.supply_gauge_pa)
    d_meas = noise.gauge(rng, drop, rig.noise.differential_pa)
    trials = np.broadcast_to(np.arange(1, n_trials + 1)[None, :, None], drop.shape)
    return {
        "trial": trials.ravel(),
        "supply_kpa": s_meas.ravel() * 1e-3,
        "drop_kpa": d_meas.ravel() * 1e-3,
        "shape": np.asarray(drop.shape),
    }


def orifice_drop_table(rig: RigPreset, seed: int) -> dict[str, np.ndarray]:
    rng = noise.stream(seed, "orifice_drop")
    radii = np.asarray(rig.orifice.radii_m)
    n = rig.protocol.drop_trials
    area = flow.orifice_effective_area_m2(rig.orifice, radii)[:, None] * np.ones((1, n))
    rows = _drop_rows(rig, rng, area, n)
    shape = tuple(rows.pop("shape"))
    rows["radius_mm"] = np.broadcast_to(radii[:, None, None] * 1e3, shape).ravel()
    return rows


def sofd_drop_angles_deg(rig: RigPreset) -> np.ndarray:
    proc = rig.protocol
    percents = sorted(set(proc.sofd_percent) | set(proc.sofd_drop_extra_percent))
    return sofd_angles_deg(rig, tuple(percents))


def sofd_drop_table(rig: RigPreset, seed: int) -> dict[str, np.ndarray]:
    """The SOFD at each angle: the servo is re-commanded for every trial."""
    rng = noise.stream(seed, "sofd_drop")
    angles = sofd_drop_angles_deg(rig)
    n = rig.protocol.drop_trials
    true = angles[:, None] + rng.normal(0, rig.scatter.rack_deg, (angles.size, n))
    leak = np.maximum(1.0 + rng.normal(0, rig.scatter.leak_area_rel, true.shape), 0.2)
    area = flow.sofd_effective_area_m2(rig.sofd, true, leak)
    rows = _drop_rows(rig, rng, area, n)
    shape = tuple(rows.pop("shape"))
    rows["angle_deg"] = np.broadcast_to(angles[:, None, None], shape).ravel()
    return rows


def session_runs(
    rig: RigPreset, effects: dict[str, float], seed: int, trials: int | None
) -> SessionRuns:
    """Every dynamic run of the session with its physical scatter and effects."""
    rng = noise.stream(seed, "runs")
    sc = rig.scatter
    proc = rig.protocol
    n_con = trials or proc.contraction_trials
    n_launch = trials or proc.launch_trials
    runs = SessionRuns()
    seq = 0

    def uniform(sd: float) -> float:
        """Bounded scatter (a deadband, a clearance): uniform with standard deviation sd."""
        return rng.uniform(-1.0, 1.0) * sd * math.sqrt(3.0)

    def common(pos: int, launch: bool, level_pa: float) -> dict[str, float]:
        droop = effects["supply_droop"] * 1e3 * (1.0 - 0.6**pos)
        # The folded tube settles into one of two fold patterns (Fig. 16).
        fold_mode = 1.0 if rng.uniform() < 0.5 else -1.0
        # Payload off-centre by a point uniform on a disc: tilt friction grows with
        # the offset's radius, sqrt(u) x the largest offset.
        tilt = sc.tilt_friction * math.sqrt(rng.uniform()) if launch else 0.0
        return {
            # The regulator settles anywhere in its hysteresis band.
            "supply_pa": level_pa - droop + uniform(sc.supply_pa),
            "coulomb_n": rig.guide.coulomb_n * max(1.0 + uniform(sc.coulomb_rel), 0.1),
            "fold_limit_m": rig.tube.fold_limit_m + fold_mode * sc.fold_limit_m,
            "tilt_friction": tilt,
        }

    def gate(angle: float, extra_deg: float) -> dict[str, float]:
        true = angle + uniform(sc.rack_deg) + extra_deg
        at_stop = angle <= rig.sofd.servo_min_deg + 0.5
        rel = sc.leak_area_rel_closed if at_stop else sc.leak_area_rel
        leak = max(1.0 + uniform(rel), 0.2)
        area = float(flow.sofd_effective_area_m2(rig.sofd, true, leak))
        return {"angle_true_deg": true, "leak_scale": leak, "device_area_m2": area}

    levels = proc.supply_levels_pa or (rig.supply.pressure_pa,)
    # trials are numbered on across the levels, so (setting, trial) names one run
    for li, level in enumerate(levels):
        for radius in rig.orifice.radii_m:
            area = float(flow.orifice_effective_area_m2(rig.orifice, radius))
            for k in range(n_con):
                seq += 1
                runs.add(kind="orifice", setting=radius * 1e3, trial=li * n_con + k + 1,
                         sequence=seq, block_pos=k, angle_true_deg=math.nan,
                         device_area_m2=area, leak_scale=1.0, prestretch_m=0.0,
                         **common(k, False, level))  # fmt: skip
        for angle in sofd_angles_deg(rig, proc.sofd_percent):
            for k in range(n_con):
                seq += 1
                runs.add(kind="sofd", setting=float(angle), trial=li * n_con + k + 1,
                         sequence=seq, block_pos=k, prestretch_m=0.0, **gate(angle, 0.0),
                         **common(k, False, level))  # fmt: skip
    for li, level in enumerate(levels):
        for angle in sofd_angles_deg(rig, proc.sofd_percent):
            for k in range(n_launch):
                seq += 1
                pre = uniform(sc.prestretch_m) + effects["payload_prestretch"] * 1e-3
                runs.add(kind="launch", setting=float(angle), trial=li * n_launch + k + 1,
                         sequence=seq, block_pos=k, prestretch_m=pre,
                         **gate(angle, effects["rack_drift"] * k),
                         **common(k, True, level))  # fmt: skip
    # Scatter-free, effect-free launches: the truth the diagnosis tests compare to.
    for angle in sofd_angles_deg(rig, proc.sofd_percent):
        runs.add(**nominal_run(rig, float(angle)))
    return runs


def nominal_run(rig: RigPreset, angle_deg: float) -> dict[str, float | int | str]:
    """A launch with every scatter source at its mean and no effect."""
    return {
        "kind": "nominal",
        "setting": angle_deg,
        "trial": 0,
        "sequence": 0,
        "block_pos": 0,
        "angle_true_deg": angle_deg,
        "device_area_m2": float(flow.sofd_effective_area_m2(rig.sofd, angle_deg)),
        "supply_pa": rig.supply.pressure_pa,
        "leak_scale": 1.0,
        "coulomb_n": rig.guide.coulomb_n,
        "prestretch_m": 0.0,
        "tilt_friction": 2.0 / 3.0 * rig.scatter.tilt_friction,  # mean of sqrt(u) x max
        "fold_limit_m": rig.tube.fold_limit_m,
    }


def run_params(
    rig: RigPreset,
    launch: np.ndarray,
    coulomb_n: np.ndarray,
    supply_pa: np.ndarray,
    stiffness_scale: np.ndarray,
    fold_limit_m: np.ndarray,
    tilt_friction: np.ndarray,
) -> dynamics.RunParams:
    """Each run's masses, loads and friction (arrays over runs; ``launch`` bool per run).

    A launch carries the plate and the payload through the linkage, and the
    actuator stands vertical, so the end cap, plate and payload weigh on it; the
    contraction runs lie horizontal on the guide rods. The plate's guide adds
    its viscous friction to a launch's.
    """
    cat, gd = rig.catapult, rig.guide
    r = cat.travel_ratio
    g = G_M_PER_S2
    m_att = np.where(
        launch, gd.moving_mass_kg + r * r * (cat.plate_kg + cat.payload_kg), gd.moving_mass_kg
    )
    m_free = np.where(launch, gd.moving_mass_kg + r * r * cat.plate_kg, gd.moving_mass_kg)
    load_att = np.where(launch, (gd.moving_mass_kg + r * (cat.plate_kg + cat.payload_kg)) * g, 0)
    load_free = np.where(launch, (gd.moving_mass_kg + r * cat.plate_kg) * g, 0)
    viscous = gd.viscous_n_s_per_m + np.where(launch, r * r * cat.plate_viscous_n_s_per_m, 0)
    return dynamics.RunParams(
        mass_attached_kg=m_att,
        mass_free_kg=m_free,
        load_attached_n=load_att,
        load_free_n=load_free,
        payload_kg=np.where(launch, cat.payload_kg, 0.0),
        viscous_n_s_per_m=viscous,
        coulomb_n=coulomb_n,
        stiffness_scale=stiffness_scale,
        supply_abs_pa=supply_pa + P_ATM_PA,
        fold_limit_m=fold_limit_m,
        tilt_friction=tilt_friction,
        travel_ratio=r,
    )


@dataclass
class DynamicResult:
    """All runs of the session: launch outcomes and the contraction traces."""

    runs: SessionRuns
    n_sequence: int
    x0_m: np.ndarray
    stiffness_scale: np.ndarray
    height_m: np.ndarray  # nan for contraction runs
    launch: dynamics.Result | None  # the launch + nominal runs, in ``launch_index`` order
    launch_index: np.ndarray
    contraction: dynamics.Result | None  # contraction runs, in ``contraction_index`` order
    contraction_index: np.ndarray


def run_dynamic(rig: RigPreset, runs: SessionRuns, effects: dict[str, float]) -> DynamicResult:
    """Integrate every run of the session, vectorised: one batch of contractions
    (long records, for the slowest orifice) and one of launches (short)."""
    kind = np.asarray(runs.kind)
    launch = (kind == "launch") | (kind == "nominal")
    nominal = kind == "nominal"
    sofd_like = kind != "orifice"
    seq = np.asarray(runs.sequence, dtype=float)
    n_seq = max(int(seq.max()), 1)
    ch, tb = rig.chamber, rig.tube

    stiffness = 1.0 - np.where(nominal, 0.0, effects["softening"] / 100.0 * seq / n_seq)
    coulomb = np.asarray(runs.coulomb_n)
    supply = np.asarray(runs.supply_pa)
    params = run_params(
        rig, launch, coulomb, supply, stiffness, np.asarray(runs.fold_limit_m),
        np.asarray(runs.tilt_friction),
    )  # fmt: skip
    load_att = params.load_attached_n
    force = np.maximum(supply * tb.bore_area_m2 + load_att - coulomb, 0.0)
    x0 = tube.static_extension_m(tb, force, stiffness) + np.asarray(runs.prestretch_m)
    state0 = dynamics.initial_state(rig, supply, x0)

    device = np.asarray(runs.device_area_m2)
    delay = np.where(nominal, 0.0, effects["valve_delay"] * 1e-3)
    blocked = np.where(nominal, 0.0, effects["exhaust_restriction"])
    restriction = np.where(blocked > 0, (1.0 - blocked) * tb.bore_area_m2, 1.0)
    blast = np.where(sofd_like & ~nominal, effects["blast_leak"] * 1e-6 / 100e3, 0.0)
    fixed = flow.series_area_m2(ch.valve_area_m2, restriction)
    dt = 1.0 / (rig.noise.frame_rate_hz * STEPS_PER_FRAME)

    def batch(
        mask: np.ndarray,
        t_end: float,
        step: float,
        state: tuple[np.ndarray, ...] | None = None,
        t0: float = 0.0,
    ) -> tuple[dynamics.Result | None, np.ndarray]:
        idx = np.flatnonzero(mask)
        if idx.size == 0:
            return None, idx
        sub = dynamics.RunParams(
            **{k: (v[idx] if isinstance(v, np.ndarray) else v) for k, v in vars(params).items()}
        )
        dev, bl, fx, dl = device[idx], blast[idx], fixed[idx], delay[idx]
        has_blast = bool(np.any(bl > 0))

        seal = ch.seal_leak_area_m2
        steady = flow.series_area_m2(dev, fx) + seal  # valve open, no blast lift
        t_open = float(dl.max(initial=0.0)) + ch.valve_opening_s

        def areas(t: float, p_abs: np.ndarray) -> tuple[None, np.ndarray]:
            if t >= t_open and not has_blast:
                return None, steady  # the common case: nothing changes any more
            valve = np.clip((t - dl) / ch.valve_opening_s, 0.0, 1.0)
            a_dev = dev + bl * np.maximum(p_abs - P_ATM_PA, 0.0) if has_blast else dev
            return None, valve * flow.series_area_m2(a_dev, fx) + seal

        st = state if state is not None else tuple(s[idx] for s in state0)
        t_stop = t_end + float(dl.max(initial=0.0))
        return dynamics.simulate(rig, sub, st, areas, t_stop, step, t0_s=t0), idx

    launch_res, launch_idx = batch(launch, rig.protocol.launch_record_s, dt)
    # Contractions: every run for the first part at the fine step; the few still
    # venting (the smallest orifices) carry on alone at a coarser step, which
    # their slow strokes do not need finer.
    fast_end = rig.protocol.contraction_fast_s
    con_res, con_idx = batch(~launch, fast_end, dt)
    if con_res is not None:
        busy = _busy(con_res, since_s=fast_end - 0.1)
        if busy.any():
            more = np.zeros(len(runs), bool)
            more[con_idx[busy]] = True
            st = tuple(s[busy] for s in con_res.final_state)
            tail, _ = batch(
                more, rig.protocol.contraction_record_max_s, 2 * dt, st, float(con_res.t_s[-1])
            )
            con_res = _extend(con_res, tail, busy)
    height = np.full(len(runs), np.nan)
    if launch_res is not None:
        height[launch_idx] = launch_res.height_m()
    return DynamicResult(
        runs, n_seq, x0, stiffness, height, launch_res, launch_idx, con_res, con_idx
    )


def _busy_mask(res: dynamics.Result) -> np.ndarray:
    """(n_steps, n_runs): still venting (above 1 kPa) or still moving (> 5 mm/s)."""
    gauge = res.p_abs_pa - P_ATM_PA
    return (gauge > 1e3) | (np.abs(np.gradient(res.x_m, res.t_s, axis=0)) > 5e-3)


def _busy(res: dynamics.Result, since_s: float) -> np.ndarray:
    """Runs that were busy at any time after ``since_s``."""
    return _busy_mask(res)[res.t_s > since_s].any(axis=0)


def _extend(head: dynamics.Result, tail: dynamics.Result, busy: np.ndarray) -> dynamics.Result:
    """Append ``tail`` (the busy runs, continued) to ``head``; settled runs hold still."""
    n_tail = tail.t_s.size - 1

    def join(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        rest = np.repeat(a[-1:], n_tail, axis=0)
        rest[:, busy] = b[1:]
        return np.concatenate([a, rest])

    vented = head.vented_kg.copy()
    vented[busy] += tail.vented_kg
    filled = head.filled_kg.copy()
    filled[busy] += tail.filled_kg
    return dataclasses.replace(
        head,
        t_s=np.concatenate([head.t_s, tail.t_s[1:]]),
        x_m=join(head.x_m, tail.x_m),
        p_abs_pa=join(head.p_abs_pa, tail.p_abs_pa),
        mass_kg=join(head.mass_kg, tail.mass_kg),
        vented_kg=vented,
        filled_kg=filled,
    )


def record_windows_s(rig: RigPreset, dyn: DynamicResult) -> dict[tuple[str, float], float]:
    """How long each contraction setting is filmed: until its slowest trial has
    vented (below 1 kPa) and come to rest, plus a margin; at least 0.25 s."""
    res = dyn.contraction
    runs = dyn.runs
    out: dict[tuple[str, float], float] = {}
    if res is None:
        return out
    busy_all = _busy_mask(res)
    for col, j in enumerate(dyn.contraction_index):
        busy = busy_all[:, col]
        last = res.t_s[np.flatnonzero(busy)[-1]] if busy.any() else 0.0
        need = min(max(0.25, math.ceil((last + 0.08) / 0.05) * 0.05), float(res.t_s[-1]))
        key = (runs.kind[j], runs.setting[j])
        out[key] = max(out.get(key, 0.0), need)
    return out


def contraction_table(rig: RigPreset, dyn: DynamicResult, seed: int) -> dict[str, np.ndarray]:
    """Tracked displacement of every contraction run at 960 fps."""
    rng = noise.stream(seed, "tracking")
    names = ("valve", "setting", "trial", "time_s", "displacement_mm", "sequence")
    cols: dict[str, list[np.ndarray]] = {k: [] for k in names}
    res = dyn.contraction
    runs = dyn.runs
    nz = rig.noise
    windows = record_windows_s(rig, dyn)
    for col, j in enumerate(dyn.contraction_index):
        kind = runs.kind[j]
        duration = windows[(kind, runs.setting[j])]
        t, x = noise.track(rng, res.t_s, res.x_m[:, col], nz.frame_rate_hz, duration,
                           nz.marker_jitter_m, nz.dropped_frame_prob)  # fmt: skip
        n = t.size
        cols["valve"].append(np.full(n, 0 if kind == "orifice" else 1))
        cols["setting"].append(np.full(n, runs.setting[j]))
        cols["trial"].append(np.full(n, runs.trial[j]))
        cols["sequence"].append(np.full(n, runs.sequence[j]))
        cols["time_s"].append(t)
        cols["displacement_mm"].append(x * 1e3)
    out = {k: np.concatenate(v) for k, v in cols.items()}
    if rig.protocol.supply_levels_pa:
        # a session over several supply levels reads the gauge before each stroke
        # (its own stream: a one-level session's draws do not shift)
        gauge = noise.stream(seed, "contraction_gauge")
        supply = np.asarray(runs.supply_pa)[np.asarray(dyn.contraction_index)]
        reading = noise.gauge(gauge, supply, nz.supply_gauge_pa) * 1e-3
        frames = [c.size for c in cols["time_s"]]
        out["supply_kpa"] = np.repeat(reading, frames)
    return out


PRIMED_FRAMES = 10
"""Frames of the launch video before the exhaust that the primed displacement
averages (~10 ms at 960 fps: the cap is at rest there)."""


def launch_table(rig: RigPreset, dyn: DynamicResult, seed: int) -> dict[str, np.ndarray]:
    """Launch heights (no added noise: the scatter is physical) and supply readings."""
    rng = noise.stream(seed, "launch_gauge")
    sel = np.asarray(dyn.runs.kind) == "launch"
    supply = np.asarray(dyn.runs.supply_pa)[sel]
    # the launch video's frames before the exhaust: the primed cap, averaged
    # over PRIMED_FRAMES tracked frames (their own stream, so this column shifts
    # no other draw of a seed)
    tracker = noise.stream(seed, "launch_primed")
    primed_sd = rig.noise.marker_jitter_m / math.sqrt(PRIMED_FRAMES)
    primed = dyn.x0_m[sel] + tracker.normal(0.0, primed_sd, int(sel.sum()))
    return {
        "angle_deg": np.asarray(dyn.runs.setting)[sel],
        "trial": np.asarray(dyn.runs.trial)[sel],
        "height_mm": dyn.height_m[sel] * 1e3,
        "sequence": np.asarray(dyn.runs.sequence)[sel],
        "supply_kpa": noise.gauge(rng, supply, rig.noise.supply_gauge_pa) * 1e-3,
        "payload_g": np.full(int(sel.sum()), rig.catapult.payload_kg * 1e3),
        "primed_displacement_mm": primed * 1e3,
    }
