"""Typed, SI-unit views of a bench dataset. Nothing downstream of the loader parses CSV.

Units: lengths in m, pressures in Pa (gauge unless the name says ``abs``), masses
in kg, times in s. Servo angles stay in degrees (``_deg``): that is the unit the
servo is commanded in, and it never enters a physical equation directly.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

DATASET_FILES = (
    "rig.toml",
    "static.csv",
    "orifice_drop.csv",
    "sofd_drop.csv",
    "contraction.csv",
    "launch.csv",
    "exhaust_drop.csv",
)
"""Every file of the contract, in the order the dataset hash reads them (an absent
optional file is skipped, so a dataset without ``exhaust_drop.csv`` hashes as before)."""


@dataclass(frozen=True)
class Rig:
    """The rig's constants from ``rig.toml`` (SI)."""

    name: str
    tube_outer_diameter_m: float
    tube_wall_m: float
    tube_length_m: float
    moving_mass_kg: float | None
    supply_pressure_pa: float
    orifice_bore_radius_m: float
    servo_min_deg: float
    servo_max_deg: float
    deg_per_percent_open: float | None
    payload_mass_kg: float
    plate_travel_per_stroke: float
    frame_rate_hz: float
    extra: dict[str, Any] = field(default_factory=dict)
    plate_mass_kg: float | None = None
    """Weighed mass of the catapult plate and linkage (optional extension, None when
    absent). When given, the dynamic model holds it and fits the plate's friction
    instead of an effective plate mass (docs/DYNAMIC_MODEL.md)."""
    pressure_noise_pa: float = 2e3
    """How far below zero a gauge pressure may read and still be accepted as a
    reading (rig.toml ``[sensors] pressure_noise_kpa``, default 2 kPa): a gauge at
    atmospheric reads a little negative from noise. The loader keeps such readings
    as they are; anything lower cannot be a gauge reading and is an error."""

    @property
    def bore_radius_m(self) -> float:
        """Inner radius of the tube: outer radius minus one wall."""
        return self.tube_outer_diameter_m / 2.0 - self.tube_wall_m

    @property
    def bore_area_m2(self) -> float:
        """Cross-section of the tube's bore, the piston area of the actuator."""
        return float(np.pi * self.bore_radius_m**2)

    def percent_open(self, angle_deg: float) -> float | None:
        """% open for a servo angle, when the rig says how many degrees make 1 %."""
        if self.deg_per_percent_open is None:
            return None
        return (angle_deg - self.servo_min_deg) / self.deg_per_percent_open


@dataclass(frozen=True)
class StaticData:
    """Held pressure against displacement (static characterisation), rows in file order.

    A lab may sweep each trial up to its highest pressure and back down; the rows
    of a trial are read in the order they were held (docs/DATASET.md).
    """

    trial: IntArray
    pressure_pa: FloatArray
    displacement_m: FloatArray

    def inflating(self) -> np.ndarray:
        """Mask of the readings on each trial's rising sweep: its rows up to and
        including the first row at its highest pressure. A test whose every trial
        starts at its top (stepped down only) has one branch, and all its rows count.

        Latex is hysteretic: deflating, the tube stays longer than it was at the
        same pressure on the way up. Every primed state of a run is reached by
        inflating, so the elastic law that predicts it is the rising branch.
        """
        keep = np.zeros(self.trial.size, bool)
        for t in np.unique(self.trial):
            rows = np.flatnonzero(self.trial == t)
            peak = int(np.argmax(self.pressure_pa[rows]))  # the first maximum
            keep[rows[: peak + 1]] = True
        if keep.sum() == np.unique(self.trial).size:  # every trial peaks at its first row
            keep[:] = True
        return keep

    def looped_trials(self) -> int:
        """How many trials sweep back down after their highest pressure."""
        rising = self.inflating()
        return len({int(t) for t in self.trial[~rising]})


@dataclass(frozen=True)
class DropData:
    """Pressure drop across a restriction against supply pressure.

    ``setting`` is the orifice radius in m (orifice_drop.csv) or the servo angle
    in degrees (sofd_drop.csv); ``setting_unit`` says which. The exhaust path's test
    (exhaust_drop.csv) has one setting, 0 (``setting_unit`` ``"path"``).
    """

    setting: FloatArray
    setting_unit: str
    trial: IntArray
    supply_pa: FloatArray
    drop_pa: FloatArray

    def settings(self) -> list[float]:
        """The distinct settings, ascending."""
        return sorted({float(s) for s in self.setting})

    def select(self, setting: float) -> DropData:
        """Rows of one setting."""
        m = self.setting == setting
        return DropData(
            self.setting[m], self.setting_unit, self.trial[m], self.supply_pa[m], self.drop_pa[m]
        )


@dataclass(frozen=True)
class Trial:
    """One tracked contraction: a single exhaust run filmed frame by frame.

    ``setting`` is the orifice radius in m for ``valve == "orifice"``, or the servo
    angle in degrees for ``valve == "sofd"``. Time zero is the exhaust command.
    """

    valve: str
    setting: float
    trial: int
    time_s: FloatArray
    displacement_m: FloatArray
    sequence: int | None
    first_line: int
    supply_pa: float | None = None
    """The supply reading before this stroke (Pa gauge; contraction.csv's optional
    ``supply_kpa``, an extension), or None: the rig's nominal supply."""

    @property
    def key(self) -> tuple[str, float, int]:
        return (self.valve, self.setting, self.trial)


@dataclass(frozen=True)
class ContractionData:
    """All tracked contractions, grouped into trials in file order."""

    trials: tuple[Trial, ...]

    def settings(self, valve: str) -> list[float]:
        """Distinct settings of one valve kind, ascending."""
        return sorted({t.setting for t in self.trials if t.valve == valve})

    def select(self, valve: str, setting: float) -> list[Trial]:
        return [t for t in self.trials if t.valve == valve and t.setting == setting]


@dataclass(frozen=True)
class LaunchData:
    """Catapult launches. Optional columns are NaN (floats) or -1 (sequence) when absent."""

    angle_deg: FloatArray
    trial: IntArray
    height_m: FloatArray
    sequence: IntArray
    supply_pa: FloatArray
    payload_kg: FloatArray
    primed_m: FloatArray
    """Tracked displacement from rest just before the exhaust (extension positive);
    NaN where not measured. Observes a launch's primed extension, which the heights
    alone cannot separate from the plate's mass (docs/DATASET.md); the dynamic
    model fits it as a residual block where it was tracked."""
    has_sequence: bool
    has_supply: bool
    has_payload: bool

    @property
    def has_primed(self) -> bool:
        return bool(np.isfinite(self.primed_m).any())

    def angles(self) -> list[float]:
        """Distinct commanded angles, ascending."""
        return sorted({float(a) for a in self.angle_deg})

    def heights_at(self, angle_deg: float) -> FloatArray:
        return self.height_m[self.angle_deg == angle_deg]


@dataclass(frozen=True)
class Dataset:
    """One rig's measurements, as the contract defines a dataset directory."""

    path: str
    rig: Rig
    static: StaticData
    orifice_drop: DropData
    sofd_drop: DropData
    contraction: ContractionData
    launch: LaunchData | None
    sha256: str
    file_sha256: dict[str, str]
    exhaust_drop: DropData | None = None
    """The exhaust path's drop test, the gate taken off (exhaust_drop.csv, optional)."""
