"""The SOFD gate as printed and the SG90 that drives it: where the rack ends up,
and what that opening presents to the flow.

Servo: the SG90's controller stops driving once the error is inside its dead
band, so the motor halts on the near side of the band and coasts a little past
that point; the gear train's lash leaves the output (pinion, rack) trailing the
motor by half the lash in the direction it last moved. Both depend on the
direction of approach, so how the lab re-commands the servo (via 0 deg, via
160 deg, or straight from the last setting) shifts every opening a little, and
the drop test and the runs may see different shifts.

Gate: a straight edge moving across a round port of radius r, the plate riding
a seat clearance g above the port's face. Open area: the circular segment of
height h = r_pinion theta - overlap, plus the curtain g x chord under the edge
(what a barely open gate passes), held at its largest value once the segment
has grown past it (near full opening the bore itself is the way out, and the
curtain no longer adds). The seat leak is a slot under the plate, as wide as the
port's covered rim plus the gate's guides and g high; the rest of its law is in
physics.c.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from host.worlds.world import SERVO_MAX_DEG, SERVO_MIN_DEG, Gate


@dataclass
class Servo:
    """The servo's state through a session: where the motor and the rack are."""

    gate: Gate
    rng: np.random.Generator
    commanded_deg: float = SERVO_MIN_DEG
    direction: float = -1.0  # last direction of motion (+1 opening)
    rack_deg: float = SERVO_MIN_DEG
    gap_m: float = 0.0

    def __post_init__(self) -> None:
        self.gap_m = self.gate.gap_m

    def command(self, target_deg: float) -> bool:
        """Drive to ``target_deg``; returns whether the servo moved (re-seating the gate)."""
        if target_deg == self.commanded_deg:
            return False
        self.direction = 1.0 if target_deg > self.commanded_deg else -1.0
        g = self.gate
        coast = g.overshoot * g.dead_band_deg * self.rng.uniform()
        motor = target_deg - self.direction * (0.5 * g.dead_band_deg - coast)
        self.rack_deg = motor - self.direction * 0.5 * g.backlash_deg
        self.commanded_deg = target_deg
        at_stop = target_deg <= SERVO_MIN_DEG + 0.5
        spread = g.gap_scatter_stop if at_stop else g.gap_scatter
        self.gap_m = g.gap_m * (1.0 + spread * self.rng.uniform(-1.0, 1.0))
        return True

    def go(self, target_deg: float, habit: str) -> None:
        """Set a setting the way this lab does: via home (0), via park (160) or straight.

        Re-commanding the setting the servo already holds moves nothing."""
        if habit == "home" and target_deg != SERVO_MIN_DEG:
            self.command(SERVO_MIN_DEG)
        elif habit == "park" and target_deg != SERVO_MAX_DEG:
            self.command(SERVO_MAX_DEG)
        self.command(target_deg)


def mean_rack_deg(gate: Gate, target_deg: float, direction: float) -> float:
    """Where the rack sits on average after approaching ``target_deg`` from ``direction``."""
    coast = 0.5 * gate.overshoot * gate.dead_band_deg
    return target_deg - direction * (0.5 * gate.dead_band_deg - coast + 0.5 * gate.backlash_deg)


def approach(habit: str, target_deg: float, previous_deg: float) -> float:
    """Direction the rack last moved in when a setting is reached the lab's way."""
    if habit == "home":
        return 1.0 if target_deg > SERVO_MIN_DEG else -1.0
    if habit == "park":
        return -1.0 if target_deg < SERVO_MAX_DEG else 1.0
    return 1.0 if target_deg >= previous_deg else -1.0


@dataclass(frozen=True)
class Opening:
    """What one rack position presents to the flow (arrays broadcast)."""

    open_area_m2: np.ndarray  # uncovered circular segment + the curtain under the edge
    covered_area_m2: np.ndarray  # the port's area still under the gate
    leak_width_m: np.ndarray  # covered rim + guides: the seat leak's slot width


def _segment(r: float, h: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(area, half-angle, half-chord) of the part of a circle of radius r beyond a
    chord at depth h (0 <= h <= 2r)."""
    half = np.arccos(1.0 - h / r)
    half_chord = np.sqrt(np.maximum(2.0 * r * h - h * h, 0.0))
    return r * r * half - (r - h) * half_chord, half, half_chord


def opening(gate: Gate, rack_deg: np.ndarray | float, gap_m: np.ndarray | float) -> Opening:
    r = gate.port_radius_m
    g = np.asarray(gap_m, float)
    h = np.clip(gate.pinion_radius_m * np.radians(np.asarray(rack_deg, float)) - gate.overlap_m,
                0.0, 2.0 * r)  # fmt: skip
    seg, _, _ = _segment(r, h)
    # the curtain shrinks as the edge nears the far rim, and the seat leak with the
    # covered rim: past the depth where cd0 (segment + curtain) + slot_cd g rim stops
    # growing, h^2 - (2r - g) h - (1 - slot_cd / cd0) g r = 0, the last sliver of
    # cover changes nothing
    keep = 1.0 - gate.slot_cd / gate.cd0
    peak = 0.5 * ((2 * r - g) + np.sqrt((2 * r - g) ** 2 + 4 * keep * g * r))
    seg_c, half_c, half_chord_c = _segment(r, np.minimum(h, peak))
    return Opening(
        open_area_m2=seg_c + 2.0 * half_chord_c * g,
        covered_area_m2=math.pi * r * r - seg,
        leak_width_m=r * (2.0 * math.pi - 2.0 * half_c) + gate.side_width_m,
    )
