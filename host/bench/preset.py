"""The virtual rig's parameters as data: one frozen dataclass per subsystem.

A preset is the *world*: the true values the fitted models try to recover. The
numbers come from three places, and each field's comment says which:
``paper`` (a fact in ../shared/reference/paper_facts.toml), ``assumed`` (a
physically plausible value for such a rig), or ``tuned`` (a hidden value chosen
so that the bench reproduces the paper's Table I launch heights).
SI units throughout; the names carry the unit.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Tube:
    """Fibre-wrapped latex tube: geometry and hyperelastic law (Gent, constrained)."""

    outer_diameter_m: float = 12.77e-3  # paper
    wall_m: float = 1.59e-3  # paper
    rest_length_m: float = 0.070  # paper
    shear_modulus_pa: float = 198.5e3  # tuned: latex + silicone skin, effective (Table I)
    gent_jm: float = 9.0  # assumed: Gent locking parameter (strain stiffening)
    buckle_stiffness_n_per_m: float = 60.0  # assumed: folded tube past rest length
    fold_limit_m: float = -0.022  # assumed: fully folded, the end cap hits the housing
    fold_contact_n_per_m: float = 2.0e4  # assumed: stiffness of that contact
    fold_damping_n_s_per_m: float = 15.0  # assumed: folded latex stack is lossy

    @property
    def bore_radius_m(self) -> float:
        return 0.5 * self.outer_diameter_m - self.wall_m

    @property
    def bore_area_m2(self) -> float:
        return math.pi * self.bore_radius_m**2

    @property
    def wall_area_m2(self) -> float:
        r_out = 0.5 * self.outer_diameter_m
        return math.pi * (r_out**2 - self.bore_radius_m**2)


@dataclass(frozen=True)
class Guide:
    """Linear guide rods of the actuator housing (and the catapult plate)."""

    moving_mass_kg: float = 0.026  # paper: iPAM plus housing, 26 g
    viscous_n_s_per_m: float = 0.6  # assumed
    coulomb_n: float = 0.12  # assumed
    coulomb_smoothing_m_per_s: float = 0.004  # numerical: tanh width of the Coulomb law


@dataclass(frozen=True)
class Chamber:
    """The gas volume: bore plus dead volume, polytropic energy equation."""

    dead_volume_m3: float = 32.09e-6  # tuned: valve body, manifold, fittings, tubing
    polytropic_index: float = 1.25  # assumed: between isothermal and adiabatic
    seal_leak_area_m2: float = 0.03e-6  # assumed: end-cap seal leak, always present
    valve_area_m2: float = 40e-6  # assumed: 3/2 solenoid exhaust port (series)
    valve_opening_s: float = 0.003  # assumed: solenoid spool travel time
    # estimated: wall heat exchange of the gas, as the time in which a closed,
    # still chamber's gas returns to the wall's (ambient) temperature.
    # rho c_v (V / A_wall) / h with the bore's V / A_wall = r / 2 = 2.4 mm,
    # rho = 4.2 kg/m3 (350 kPa abs), c_v = 718 J/(kg K), h = 10 W/(m2 K) (still
    # gas, natural convection): 0.7 s. The polytropic index stands for the
    # exchange during a stroke; this term is what brings a primed charge back to
    # ambient while the valve holds it, so a long prime launches as a settled one.
    thermal_time_constant_s: float = 0.7


@dataclass(frozen=True)
class Supply:
    """Regulated supply and the fill path used in priming and in the drop tests."""

    pressure_pa: float = 250e3  # paper: gauge priming pressure of all Table I runs
    fill_area_m2: float = 2.5e-6  # assumed: regulator + solenoid supply path
    drop_reference_area_m2: float = 20e-6  # assumed: drop-test fixture outlet (body + meter)


@dataclass(frozen=True)
class Sofd:
    """Rack-and-pinion gate across a round exhaust port, with seat leakage."""

    servo_min_deg: float = 0.0  # paper
    servo_max_deg: float = 160.0  # paper
    deg_per_percent_open: float = 1.6  # paper: 64 deg = 40 %
    pinion_radius_m: float = 1.8363e-3  # tuned: spreads the opening over the servo range
    port_radius_m: float = 1.8476e-3  # tuned: at most ~16 mm2 orifice-equivalent (paper)
    gate_overlap_m: float = 0.4485e-3  # tuned: gate covers the port edge at 0 deg
    discharge_coefficient: float = 0.66  # assumed: sharp-edged port
    leak_area_m2: float = 2.6582e-6  # tuned: 0 % open still vents (Table I)
    servo_s_per_rad: float = 0.1 / math.radians(60.0)  # paper: SG90, 0.1 s / 60 deg


@dataclass(frozen=True)
class OrificeMeters:
    """The eight sealed orifice plates: radius 0.425 to 2.125 mm (paper)."""

    bore_radius_m: float = 2.125e-3  # paper: the radius that is 100 % open
    radii_m: tuple[float, ...] = tuple(
        round(0.425e-3 + i * (2.125e-3 - 0.425e-3) / 7, 9) for i in range(8)
    )  # paper: 8 meters, 0.425 to 2.125 mm
    discharge_small: float = 0.72  # assumed: Cd at the smallest radius
    discharge_large: float = 0.62  # assumed: Cd at the bore radius


@dataclass(frozen=True)
class Catapult:
    """Plate, linkage and payload driven by the contracting tube."""

    payload_kg: float = 0.100  # paper
    plate_kg: float = 0.060  # assumed: plate + linkage
    travel_ratio: float = 1.0  # assumed: plate travel / actuator contraction
    plate_viscous_n_s_per_m: float = 0.5  # assumed: plate guide rods


@dataclass(frozen=True)
class Scatter:
    """Trial-to-trial physical variation: the only source of launch-height scatter."""

    rack_deg: float = 1.0  # assumed: SG90 deadband, uniform, sd in deg, per run
    supply_pa: float = 0.8e3  # assumed: regulator hysteresis band, uniform, sd
    leak_area_rel: float = 0.045  # assumed: gate seat leak, gate held by the servo, uniform
    leak_area_rel_closed: float = 0.12  # assumed: rack driven onto its end stop, uniform
    prestretch_m: float = 0.65e-3  # assumed: payload placement, uniform, sd per launch
    coulomb_rel: float = 0.25  # assumed: guide friction variation, uniform, sd
    tilt_friction: float = 0.13  # assumed: friction per N of tension, largest offset
    fold_limit_m: float = 0.7e-3  # assumed: two fold patterns, +-this fold depth


@dataclass(frozen=True)
class Noise:
    """Sensor noise: added to the measured numbers, never to the physics."""

    displacement_m: float = 0.15e-3  # assumed: static displacement sensor
    differential_pa: float = 0.4e3  # assumed: differential pressure sensor
    supply_gauge_pa: float = 0.5e3  # assumed: supply pressure gauge
    marker_jitter_m: float = 0.20e-3  # assumed: Kinovea marker tracking jitter
    dropped_frame_prob: float = 0.004  # assumed: occasional lost frames
    frame_rate_hz: float = 960.0  # paper


@dataclass(frozen=True)
class Protocol:
    """What the bench measures and how often: the paper's experimental protocol (the
    name is truth.json's key; :mod:`host.bench.procedure` runs it)."""

    static_pressures_pa: tuple[float, ...] = tuple(25e3 * i for i in range(13))
    static_trials: int = 3
    drop_supplies_pa: tuple[float, ...] = tuple(25e3 * i for i in range(13))
    drop_trials: int = 3
    contraction_trials: int = 5
    contraction_fast_s: float = 0.5
    contraction_record_max_s: float = 1.6
    launch_record_s: float = 0.40
    sofd_percent: tuple[float, ...] = (0.0, 20.0, 40.0, 60.0, 80.0, 100.0)
    sofd_drop_extra_percent: tuple[float, ...] = (10.0, 30.0, 50.0, 70.0, 90.0)
    launch_trials: int = 8
    supply_levels_pa: tuple[float, ...] = ()
    """Supply pressures (gauge) to run every contraction and launch setting at, one
    level after the other (``host bench --supply-kpa``); empty: the regulated supply
    only, as the paper does."""


@dataclass(frozen=True)
class RigPreset:
    """One complete world."""

    name: str = "paper-rig"
    tube: Tube = field(default_factory=Tube)
    guide: Guide = field(default_factory=Guide)
    chamber: Chamber = field(default_factory=Chamber)
    supply: Supply = field(default_factory=Supply)
    sofd: Sofd = field(default_factory=Sofd)
    orifice: OrificeMeters = field(default_factory=OrificeMeters)
    catapult: Catapult = field(default_factory=Catapult)
    scatter: Scatter = field(default_factory=Scatter)
    noise: Noise = field(default_factory=Noise)
    protocol: Protocol = field(default_factory=Protocol)

    def as_dict(self) -> dict:
        """Every parameter, for truth.json (a protocol without supply levels lists none,
        so a one-pressure session's truth.json is what it always was)."""
        out = dataclasses.asdict(self)
        if not self.protocol.supply_levels_pa:
            del out["protocol"]["supply_levels_pa"]
        return out


PRESETS: dict[str, RigPreset] = {"paper": RigPreset()}

TABLE1_MM: dict[float, tuple[float, float]] = {
    0.0: (50.395, 7.790),
    20.0: (68.145, 4.252),
    40.0: (114.150, 3.978),
    60.0: (130.702, 6.312),
    80.0: (138.415, 9.727),
    100.0: (138.452, 8.169),
}
"""Paper, Table I: % open -> (experimental mean, sd) of the launch height, mm.
The only real launch measurements (../shared/reference/table1_launch_heights.csv);
the paper preset's hidden parameters are tuned to them. Used in the README the
bench writes next to its data."""


def get_preset(name: str) -> RigPreset:
    """The named preset; KeyError lists nothing, the CLI does that."""
    return PRESETS[name]


def rig_toml(preset: RigPreset) -> dict:
    """The rig.toml content: what the rig's builder knows (nominal, not hidden)."""
    t = preset.tube
    return {
        "name": preset.name,
        "actuator": {
            "tube_outer_diameter_mm": round(t.outer_diameter_m * 1e3, 6),
            "tube_wall_mm": round(t.wall_m * 1e3, 6),
            "tube_length_mm": round(t.rest_length_m * 1e3, 6),
            "moving_mass_g": round(preset.guide.moving_mass_kg * 1e3, 6),
        },
        "supply": {"pressure_kpa": round(preset.supply.pressure_pa * 1e-3, 6)},
        "orifice_meter": {"bore_radius_mm": round(preset.orifice.bore_radius_m * 1e3, 6)},
        "sofd": {
            "servo_min_deg": float(preset.sofd.servo_min_deg),
            "servo_max_deg": float(preset.sofd.servo_max_deg),
            "deg_per_percent_open": float(preset.sofd.deg_per_percent_open),
        },
        "catapult": {
            "payload_mass_g": round(preset.catapult.payload_kg * 1e3, 6),
            "plate_travel_per_stroke": float(preset.catapult.travel_ratio),
            "plate_mass_g": round(preset.catapult.plate_kg * 1e3, 1),  # weighed
        },
        "tracking": {"frame_rate_hz": float(preset.noise.frame_rate_hz)},
    }
