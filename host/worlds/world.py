"""A foreign world: one rig's structure and hidden parameters, drawn at random.

Each dataclass is one subsystem of a real iPAM rig of the paper's kind, built by
someone else: the same nominal parts (tube 12.77 x 1.59 x 70 mm, SG90 gate, 3/2
solenoid valve, eight orifice meters, 100 g payload) put together with their own
hoses, fittings, print and linkage, measured with their own sensors and habits.
:func:`draw` picks every structural choice and every parameter from a realistic
range; the comment beside each range says where it comes from. SI units.

The physics of these parameters is in ``physics.c``; this module only describes
and draws them, and :func:`kernel_world` packs them for the kernel.
"""

from __future__ import annotations

import dataclasses
import math
import zlib
from dataclasses import dataclass

import numpy as np

from host.constants import (
    CRITICAL_PRESSURE_RATIO,
    G_M_PER_S2,
    GAMMA_AIR,
    P_ATM_PA,
    R_AIR_J_PER_KG_K,
)

NOMINAL_OD_M = 12.77e-3
NOMINAL_WALL_M = 1.59e-3
NOMINAL_LENGTH_M = 0.070
NOMINAL_PAYLOAD_KG = 0.100
NOMINAL_SUPPLY_PA = 250e3
ORIFICE_BORE_M = 2.125e-3
ORIFICE_RADII_M = tuple(round(0.425e-3 + i * (2.125e-3 - 0.425e-3) / 7, 9) for i in range(8))
SERVO_MIN_DEG, SERVO_MAX_DEG, DEG_PER_PERCENT = 0.0, 160.0, 1.6
NOMINAL_FRAME_RATE_HZ = 960.0
"""The parts list every world shares (the paper's rig, as its builders would buy it)."""


def stream(seed: int, purpose: str) -> np.random.Generator:
    """An independent generator per (seed, purpose): switching an effect on, or
    drawing one more number for one purpose, leaves every other draw alone."""
    return np.random.default_rng([int(seed) & 0xFFFFFFFF, zlib.crc32(purpose.encode())])


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


@dataclass(frozen=True)
class Latex:
    """The fibre-wrapped tube: geometry, hyperelastic law, softening, losses, fold."""

    outer_diameter_m: float  # nominal 12.77 mm, extruded tubing tolerance +-2 %
    wall_m: float  # nominal 1.59 mm, +-5 %
    rest_length_m: float  # cut to 70 mm by hand, +-1 mm
    mu1_pa: float  # Ogden term 1 (the bulk of the small-strain stiffness)
    alpha1: float
    mu2_pa: float  # Ogden term 2 (strain stiffening towards the fibres' lock)
    alpha2: float
    mullins_r: float  # Ogden-Roxburgh: 1/r is the softening at zero strain
    mullins_m: float  # Ogden-Roxburgh: energy scale of the softening, / W_max
    precondition_pa: float  # highest pressure the tube saw before the session
    hyst_fraction: float  # internal friction, fraction of the elastic force
    hyst_force_n: float  # internal friction of the fibre wrap, constant part
    hyst_length_m: float  # displacement over which the friction reverses
    prony_g1: float  # fast viscoelastic branch: stiffness share, time constant
    prony_tau1_s: float
    prony_g2: float  # slow branch (creep during a held pressure)
    prony_tau2_s: float
    buckle_force_n: float  # folded wall past rest length: plateau force ...
    buckle_length_m: float  # ... reached over this much contraction
    buckle_damping_n_s_per_m: float  # the folding wall's loss
    fold_limit_m: float  # depth at which the folded stack meets the housing
    fold_scatter_m: float  # how much that depth varies stroke to stroke (+-)
    contact_k: float  # Hunt-Crossley contact, F = k d^1.5 (1 + c d')
    contact_c: float

    @property
    def bore_radius_m(self) -> float:
        return 0.5 * self.outer_diameter_m - self.wall_m

    @property
    def bore_area_m2(self) -> float:
        return math.pi * self.bore_radius_m**2

    @property
    def wall_area_m2(self) -> float:
        return math.pi * ((0.5 * self.outer_diameter_m) ** 2 - self.bore_radius_m**2)


@dataclass(frozen=True)
class Guide:
    """Linear guide of the end cap (and the housing that moves with it)."""

    cap_mass_kg: float  # end cap + housing + marker
    viscous_n_s_per_m: float
    coulomb_n: float  # sliding friction
    static_ratio: float  # static / sliding friction (Stribeck)
    stribeck_m_per_s: float  # speed over which static friction fades
    coulomb_scatter: float  # run to run, relative, uniform +-


@dataclass(frozen=True)
class Pneumatics:
    """Gas path: tube, fittings, hose, valve body, exhaust port; heat exchange."""

    nodes: int  # 2: tube | hose + valve body; 3: tube | hose | valve body
    cap_volume_m3: float  # void in the end caps and barb
    join1_area_m2: float  # tube end fitting (effective, Cd included)
    hose_volume_m3: float
    hose_diameter_m: float
    hose_length_m: float
    join2_area_m2: float  # hose into the valve body (3-node worlds)
    valve_volume_m3: float  # valve body, manifold, silencer thread
    port_area_m2: float  # the 3/2 valve's exhaust port (effective)
    valve_dead_s: float  # coil current rise before the spool moves
    valve_open_s: float  # spool travel
    seal_area_m2: float  # end-cap seal leak to atmosphere
    cd_slope: float  # sharp-edged orifices: Cd0 (1 + slope (1 - p_down/p_up))
    heat_scale: float  # wall heat transfer x (fibres, roughness, entry effects)
    h_still_w_m2k: float  # natural convection of still gas
    t_wall_k: float  # lab (and wall, and supply) temperature
    low_dp_fraction: float  # below this pressure difference / p_up flow turns laminar

    @property
    def hose_wall_area_m2(self) -> float:
        return math.pi * self.hose_diameter_m * self.hose_length_m

    @property
    def valve_wall_area_m2(self) -> float:
        return 6.0 * self.valve_volume_m3 ** (2.0 / 3.0)


@dataclass(frozen=True)
class Gate:
    """The SOFD: rack-and-pinion straight-edged gate across a round port; the SG90."""

    port_radius_m: float
    pinion_radius_m: float
    overlap_m: float  # gate past the port's near edge at 0 deg (negative: a slit)
    cd0: float  # discharge coefficient of the uncovered segment
    gap_m: float  # seat clearance of this print (the leak's slot height)
    gap_scatter: float  # re-seating, relative, uniform +-, gate held by the servo
    gap_scatter_stop: float  # the same, rack driven onto its end stop
    land_m: float  # seal land the leak crosses
    side_width_m: float  # leak path along the gate's guides, besides the port's rim
    slot_cd: float
    dead_band_deg: float  # SG90 controller dead band (total width)
    backlash_deg: float  # gear train lash at the output
    overshoot: float  # fraction of the dead band the motor coasts past its stop
    hunt_deg: float  # the holding servo hunts within its band: run to run, uniform +-


@dataclass(frozen=True)
class Meters:
    """The eight orifice plates as drilled: true radius and discharge coefficient."""

    radius_error_m: tuple[float, ...]  # drill tolerance per plate
    cd_small: float  # thick-plate-like small holes
    cd_large: float  # thin sharp-edged large holes
    cd_scale_m: float  # radius over which Cd goes from one to the other


@dataclass(frozen=True)
class Linkage:
    """Catapult: plate, linkage and payload on the vertical actuator."""

    ratio: float  # plate travel per unit contraction at mid stroke (rig.toml states it)
    kappa: float  # change of that ratio over the lever's span (0: direct drive)
    span_m: float
    x_mid_m: float
    plate_kg: float
    plate_viscous_n_s_per_m: float
    plate_coulomb_n: float
    tilt_max: float  # friction per N of payload contact force, payload at the plate's edge
    placement_m: float  # placing the payload leaves the cap off its rest by up to +-this
    payload_kg: float


@dataclass(frozen=True)
class Supply:
    """Regulator, gauges and the drop-test fixture; the session's timing."""

    gauge_bias_pa: float  # the lab gauge reads true - bias; every setpoint is set by it
    regulator_band_pa: float  # where in its hysteresis band the regulator settles, +-
    fixture_area_m2: float  # drop-test fixture outlet (body + flow meter)
    prime_s: float  # how long each run is primed before the exhaust
    fill_s: float  # the part of the prime during which the tube fills
    fill_heating_k: float  # gas temperature rise of a fill (compression)
    run_spacing_s: float  # between runs of a block
    block_pause_s: float  # between blocks (changing the setting)


@dataclass(frozen=True)
class Camera:
    """High-speed camera and tracker; the static sensor; the differential gauge."""

    rate_error: float  # true frame rate / nominal - 1
    exposure_s: float
    jitter_m: float  # marker centroid noise
    blur_jitter: float  # extra noise per metre of smear (|v| exposure)
    drop_prob: float  # probability a frame starts a run of lost frames
    drop_burst: float  # mean length of such a run
    marker_offset_m: float  # constant offset of the tracked point from the cap
    scale_error: float  # pixel calibration error (relative)
    height_noise_m: float  # reading the payload's apex and the plate
    static_noise_m: float  # static displacement sensor
    differential_noise_pa: float  # drop test differential sensor
    gauge_noise_pa: float  # supply gauge reading


@dataclass(frozen=True)
class Habits:
    """How this lab runs the paper's protocol and what it writes down."""

    static_deflate: bool  # the static sweep also records the way down
    static_reads_gauge: bool  # pressure_kpa is the gauge's reading (else the setpoint)
    static_dwell_s: float
    drop_supplies_kpa: tuple[float, ...]
    servo_approach: str  # "home": via 0 deg; "park": via 160 deg; "sweep": from the last
    records_supply: bool
    records_payload: bool
    records_primed: bool
    weighs_plate: bool
    weighs_cap: bool


@dataclass(frozen=True)
class World:
    """One complete foreign rig."""

    seed: int
    attempt: int  # draws rejected before this one (see lab.looks_real)
    latex: Latex
    guide: Guide
    pneumatics: Pneumatics
    gate: Gate
    meters: Meters
    linkage: Linkage
    supply: Supply
    camera: Camera
    habits: Habits

    @property
    def name(self) -> str:
        return f"foreign-world-{self.seed}"

    def structure(self) -> dict[str, object]:
        """The structural choices, for truth.json and the README."""
        pn, lk, hb = self.pneumatics, self.linkage, self.habits
        return {
            "gas_nodes": pn.nodes,
            "topology": "tube | hose | valve body" if pn.nodes == 3 else "tube | hose + valve body",
            "linkage": "direct" if lk.kappa == 0 and lk.ratio == 1.0 else "lever",
            "plate_travel_per_stroke": lk.ratio,
            "plate_mass_in_rig_toml": hb.weighs_plate,
            "moving_mass_in_rig_toml": hb.weighs_cap,
            "static_sweep": "up and down" if hb.static_deflate else "up",
            "static_pressure_column": "gauge reading" if hb.static_reads_gauge else "setpoint",
            "servo_approach": hb.servo_approach,
            "launch_columns": [
                c
                for c, on in (
                    ("supply_kpa", hb.records_supply),
                    ("payload_g", hb.records_payload),
                    ("primed_displacement_mm", hb.records_primed),
                )
                if on
            ],
        }

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def draw(seed: int, attempt: int = 0) -> World:
    """Draw a world's structure and parameters (attempt > 0: a redraw)."""
    rng = stream(seed, f"world/{attempt}")
    u = rng.uniform

    od = NOMINAL_OD_M * (1 + u(-0.02, 0.02))
    wall = NOMINAL_WALL_M * (1 + u(-0.05, 0.05))
    # Natural-rubber latex: initial shear modulus of a latex tube with a
    # silicone skin, 160-260 kPa; Ogden exponents as fitted to rubber
    # (Treloar-type data: a main term near 1.3-2.5, a stiffening term 4-6).
    alpha1 = u(1.4, 2.4)
    mu_shear = u(160e3, 260e3)
    alpha2 = u(4.5, 6.0)
    mu2 = u(0.5e3, 6e3)
    mu1 = (2 * mu_shear - mu2 * alpha2) / alpha1
    latex = Latex(
        outer_diameter_m=od,
        wall_m=wall,
        rest_length_m=NOMINAL_LENGTH_M + u(-1e-3, 1e-3),
        mu1_pa=mu1,
        alpha1=alpha1,
        mu2_pa=mu2,
        alpha2=alpha2,
        mullins_r=u(4.0, 12.0),  # preconditioned latex: 8-25 % softer at small strain
        mullins_m=u(0.2, 0.6),
        precondition_pa=u(240e3, 340e3),  # trial inflations before the session
        hyst_fraction=u(0.005, 0.03),  # gum latex: a quasi-static loss of a few per cent
        hyst_force_n=u(0.03, 0.25),
        hyst_length_m=u(2e-3, 6e-3),
        prony_g1=u(0.05, 0.25),  # rubber relaxation: 5-25 % in the ms range
        prony_tau1_s=_log_uniform(rng, 3e-3, 25e-3),
        prony_g2=u(0.02, 0.10),  # creep over seconds
        prony_tau2_s=_log_uniform(rng, 0.5, 5.0),
        buckle_force_n=u(0.3, 1.5),
        buckle_length_m=u(2e-3, 6e-3),
        buckle_damping_n_s_per_m=u(2.0, 10.0),
        fold_limit_m=u(-26e-3, -16e-3),
        fold_scatter_m=u(0.3e-3, 1.2e-3),
        contact_k=u(10.0, 30.0) / (1e-3) ** 1.5,  # 10-30 N at 1 mm into the stack
        contact_c=u(0.5, 3.0),
    )
    guide = Guide(
        cap_mass_kg=u(0.014, 0.040),
        viscous_n_s_per_m=u(0.1, 0.8),
        coulomb_n=u(0.05, 0.30),
        static_ratio=u(1.0, 1.6),
        stribeck_m_per_s=u(0.005, 0.03),
        coulomb_scatter=u(0.1, 0.35),
    )
    nodes = 3 if rng.uniform() < 0.5 else 2
    hose_d = u(3.0e-3, 6.0e-3)
    hose_len = u(0.05, 0.6)
    pneumatics = Pneumatics(
        nodes=nodes,
        cap_volume_m3=u(0.3e-6, 2.0e-6),
        join1_area_m2=u(8e-6, 30e-6),
        hose_volume_m3=math.pi / 4 * hose_d**2 * hose_len + u(0.5e-6, 3e-6),
        hose_diameter_m=hose_d,
        hose_length_m=hose_len,
        join2_area_m2=u(8e-6, 30e-6),
        valve_volume_m3=u(1.5e-6, 8e-6),
        port_area_m2=u(15e-6, 45e-6),
        valve_dead_s=u(0.3e-3, 1.5e-3),
        valve_open_s=u(1.0e-3, 4.0e-3),
        seal_area_m2=_log_uniform(rng, 0.003e-6, 0.05e-6),
        cd_slope=u(0.0, 0.35),  # Perry-type rise of a sharp orifice's Cd, up to ~+30 %
        heat_scale=u(0.5, 2.0),
        h_still_w_m2k=u(5.0, 15.0),
        t_wall_k=u(291.0, 300.0),
        low_dp_fraction=0.004,
    )
    port_r = u(1.75e-3, 2.25e-3)  # at most ~16 mm2 orifice-equivalent fully open (paper)
    overlap = u(-0.1e-3, 0.5e-3)
    full_deg = u(110.0, 160.0)  # angle at which this print's gate uncovers the port
    gate = Gate(
        port_radius_m=port_r,
        pinion_radius_m=(overlap + 2 * port_r) / math.radians(full_deg),
        overlap_m=overlap,
        cd0=u(0.60, 0.72),
        gap_m=u(0.08e-3, 0.25e-3),  # FDM clearance fits; the paper's gate leaks at 0 %
        gap_scatter=u(0.03, 0.10),
        gap_scatter_stop=u(0.10, 0.30),
        land_m=u(1.0e-3, 2.5e-3),
        side_width_m=u(1.0e-3, 4.0e-3),
        slot_cd=u(0.45, 0.60),  # a slot's entry: below the sharp edge's Cd
        dead_band_deg=u(0.8, 2.5),  # SG90: ~5-10 us of pulse width
        backlash_deg=u(0.5, 3.0),  # plastic gear train
        overshoot=u(0.2, 0.7),
        hunt_deg=u(0.5, 1.8),  # cheap servos hold to +-1-2 deg
    )
    meters = Meters(
        radius_error_m=tuple(float(e) for e in rng.uniform(-15e-6, 15e-6, len(ORIFICE_RADII_M))),
        cd_small=u(0.68, 0.80),
        cd_large=u(0.58, 0.65),
        cd_scale_m=u(0.3e-3, 1.0e-3),
    )
    lever = rng.uniform() < 0.5
    linkage = Linkage(
        ratio=round(u(0.7, 1.6), 2) if lever else 1.0,
        kappa=u(-0.12, 0.12) if lever else 0.0,
        span_m=0.05,
        x_mid_m=0.025,
        plate_kg=u(0.030, 0.120),
        plate_viscous_n_s_per_m=u(0.05, 0.5),
        plate_coulomb_n=u(0.03, 0.25),
        tilt_max=u(0.02, 0.10),  # mu x offset / bushing length: 0.2 x (0.1..0.5)
        placement_m=u(0.3e-3, 1.2e-3),
        payload_kg=NOMINAL_PAYLOAD_KG + u(-0.5e-3, 0.5e-3),
    )
    supply = Supply(
        gauge_bias_pa=u(-3e3, 3e3),
        regulator_band_pa=u(0.5e3, 2.0e3),  # small relieving regulators: +-0.2-0.8 %
        fixture_area_m2=u(12e-6, 30e-6),
        prime_s=u(1.5, 4.0),
        fill_s=u(0.2, 0.8),
        fill_heating_k=u(10.0, 30.0),
        run_spacing_s=u(15.0, 45.0),
        block_pause_s=u(60.0, 240.0),
    )
    camera = Camera(
        rate_error=u(-0.005, 0.005),
        exposure_s=u(0.2e-3, 1.0e-3),
        jitter_m=u(0.08e-3, 0.35e-3),
        blur_jitter=u(0.05, 0.3),
        drop_prob=u(0.0, 0.008),
        drop_burst=u(1.0, 3.0),
        marker_offset_m=u(-1.2e-3, 1.2e-3),
        scale_error=u(-0.015, 0.015),
        height_noise_m=u(0.2e-3, 1.0e-3),
        static_noise_m=u(0.03e-3, 0.2e-3),
        differential_noise_pa=u(0.2e3, 0.6e3),
        gauge_noise_pa=u(0.2e3, 0.8e3),
    )
    habits = Habits(
        static_deflate=bool(rng.uniform() < 0.5),
        static_reads_gauge=bool(rng.uniform() < 0.5),
        static_dwell_s=u(5.0, 20.0),
        drop_supplies_kpa=(
            tuple(25.0 * i for i in range(13))
            if rng.uniform() < 0.5
            else tuple(20.0 * i for i in range(1, 16))
        ),
        servo_approach=str(rng.choice(["home", "park", "sweep"])),
        records_supply=bool(rng.uniform() < 0.6),
        records_payload=bool(rng.uniform() < 0.6),
        records_primed=bool(rng.uniform() < 0.5),
        weighs_plate=bool(rng.uniform() < 0.5),
        weighs_cap=bool(rng.uniform() < 0.8),
    )
    return World(seed, attempt, latex, guide, pneumatics, gate, meters, linkage, supply, camera,
                 habits)  # fmt: skip


def kernel_world(world: World, extra: dict[str, float] | None = None) -> dict[str, float]:
    """Every field of the kernel's world array, by name (effects add theirs in ``extra``)."""
    tb, gd, pn, gt, lk = world.latex, world.guide, world.pneumatics, world.gate, world.linkage
    values = {
        "p_atm": P_ATM_PA,
        "r_gas": R_AIR_J_PER_KG_K,
        "gamma": GAMMA_AIR,
        "gravity": G_M_PER_S2,
        "crit_ratio": CRITICAL_PRESSURE_RATIO,
        "t_wall": pn.t_wall_k,
        "low_dp": pn.low_dp_fraction,
        "bore_area": tb.bore_area_m2,
        "rest_length": tb.rest_length_m,
        "wall_area": tb.wall_area_m2,
        "cap_volume": pn.cap_volume_m3,
        "bore_diameter": 2 * tb.bore_radius_m,
        "mu1": tb.mu1_pa,
        "alpha1": tb.alpha1,
        "mu2": tb.mu2_pa,
        "alpha2": tb.alpha2,
        "mullins_r": tb.mullins_r,
        "mullins_m": tb.mullins_m,
        "hyst_fraction": tb.hyst_fraction,
        "hyst_force": tb.hyst_force_n,
        "hyst_length": tb.hyst_length_m,
        "prony_g1": tb.prony_g1,
        "prony_tau1": tb.prony_tau1_s,
        "prony_g2": tb.prony_g2,
        "prony_tau2": tb.prony_tau2_s,
        "buckle_force": tb.buckle_force_n,
        "buckle_length": tb.buckle_length_m,
        "buckle_damping": tb.buckle_damping_n_s_per_m,
        "contact_k": tb.contact_k,
        "contact_c": tb.contact_c,
        "cap_mass": gd.cap_mass_kg,
        "guide_viscous": gd.viscous_n_s_per_m,
        "guide_coulomb": gd.coulomb_n,
        "guide_static": gd.coulomb_n * gd.static_ratio,
        "stribeck_v": gd.stribeck_m_per_s,
        "friction_eps_v": 0.5e-3,
        "n_nodes": float(pn.nodes),
        "hose_volume": pn.hose_volume_m3,
        "join1_area": pn.join1_area_m2,
        "hose_diameter": pn.hose_diameter_m,
        "hose_wall_area": pn.hose_wall_area_m2,
        "valve_volume": pn.valve_volume_m3,
        "join2_area": pn.join2_area_m2,
        "valve_diameter": 4e-3,
        "valve_wall_area": pn.valve_wall_area_m2,
        "port_area": pn.port_area_m2,
        "cd_slope": pn.cd_slope,
        "seal_area": pn.seal_area_m2,
        "valve_dead": pn.valve_dead_s,
        "valve_open": pn.valve_open_s,
        "heat_scale": pn.heat_scale,
        "h_still": pn.h_still_w_m2k,
        "slot_land": gt.land_m,
        "slot_cd": gt.slot_cd,
        "muffler_volume": 0.0,
        "muffler_area": 0.0,
        "muffler_wall_area": 0.0,
        "plate_mass": lk.plate_kg,
        "payload_mass": lk.payload_kg,
        "lever_ratio": lk.ratio,
        "lever_kappa": lk.kappa,
        "lever_x_mid": lk.x_mid_m,
        "lever_span": lk.span_m,
        "plate_viscous": lk.plate_viscous_n_s_per_m,
        "plate_coulomb": lk.plate_coulomb_n,
        "lift_f0": 0.0,
        "lift_k": 0.0,
        "lift_max": 0.0,
        "lift_cd": 0.0,
        "rtol": 2e-5,
        "h_max": 1e-3,
    }
    values.update(extra or {})
    return values
