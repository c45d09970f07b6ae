"""Hidden effects of the foreign worlds: the catalogue's names, other physics.

Each effect has the name of a cause in the diagnosis's catalogue, so a diagnosis
can be scored, but its own form, as a real rack, tank, valve or tube would make
it (docs/BENCH.md, "Foreign worlds"). Because the form differs, the magnitude is
given, and reported in truth.json, in a unit that survives the change of form
(``unit`` below). ``catalogue`` says how the catalogue's own magnitude maps onto
that unit: comparable = offset + scale x catalogue magnitude, so a diagnosis's
interval in the catalogue's unit can be compared with the truth.

The form-specific parameters are drawn per world (:func:`draw_form`) from the
effect's own random stream; the session applies them (host/worlds/session.py).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from host.errors import InputError


@dataclass(frozen=True)
class ForeignEffect:
    name: str
    unit: str  # the comparable unit: --effect NAME=MAG and truth.json's magnitude
    meaning: str  # what the magnitude measures, in that unit
    realistic: tuple[float, float]  # what a real rig of this kind plausibly shows
    limit: tuple[float, float]  # what the worlds accept
    catalogue_unit: str
    form: str  # the world's physics of it

    @property
    def described(self) -> str:
        return f"{self.unit}: {self.meaning}"


EFFECTS: dict[str, ForeignEffect] = {
    e.name: e
    for e in (
        ForeignEffect(
            "rack_drift",
            "deg",
            "total drift over a launch block (at its last launch)",
            (1.5, 6.0),
            (0.0, 15.0),
            "deg per launch",
            "each exhaust blast back-drives the SG90's gear train and takes up lash "
            "and dead band: after k blasts at one command the rack has crept open by "
            "D (1 - exp(-k / k_s)); re-commanding resets it. Every SOFD blast counts "
            "(contractions too).",
        ),
        ForeignEffect(
            "supply_droop",
            "kPa",
            "mean droop of the priming pressure over the dynamic runs",
            (2.0, 10.0),
            (0.0, 60.0),
            "kPa",
            "a small supply tank, refilled towards the line pressure with its own "
            "time constant, loses each run's gas; once it falls below the set point "
            "plus the regulator's dropout margin the regulator can no longer hold "
            "the set point. The droop follows the session's real clock (runs within "
            "a block close together, pauses between blocks).",
        ),
        ForeignEffect(
            "valve_delay",
            "ms",
            "mean delay to 10 % of the stroke (contraction runs), against the same "
            "world without the effect",
            (5.0, 25.0),
            (0.0, 150.0),
            "ms",
            "a slow coil and a sticky spool: the coil's current rises first-order "
            "(time constant tau), the spool moves once it reaches a threshold share "
            "of its final value (which stiction varies run to run), then creeps open "
            "over a slow ramp instead of snapping over: a lag, not a dead time.",
        ),
        ForeignEffect(
            "softening",
            "%",
            "stiffness loss at the last run",
            (4.0, 15.0),
            (0.0, 50.0),
            "% over the session",
            "Mullins-like damage: the loss grows with the strain energy the tube has "
            "been through, D = D_inf (1 - exp(-E / E_c)), E the cumulative primed "
            "strain energy in units of one contraction's; it saturates instead of "
            "growing linearly with the run number. The static test comes first.",
        ),
        ForeignEffect(
            "payload_prestretch",
            "mm",
            "mean pre-stretch of the launches",
            (1.0, 5.0),
            (0.0, 15.0),
            "mm",
            "placing the payload presses the end cap beyond its primed equilibrium, "
            "by a different amount each placement (gamma-distributed about the mean).",
        ),
        ForeignEffect(
            "exhaust_restriction",
            "open-area fraction",
            "the muffler outlet's effective area / the bore area "
            "(rig.toml's tube); 1 is no restriction",
            (0.04, 0.15),
            (0.02, 1.0),
            "fraction of the bore area (blocked)",
            "a muffler on the rig's exhaust, with its own volume between the gate and "
            "its outlet element: a gas node that fills during the blast. Not there "
            "when the meters and the gate were characterised.",
        ),
        ForeignEffect(
            "blast_leak",
            "mm2 per 100 kPa",
            "the gate's extra leak area during a stroke (its mean over "
            "the stroke) per 100 kPa of the stroke's mean gauge pressure at the gate, "
            "averaged over the SOFD runs at 0-40 % open, where a leak matters",
            (0.3, 1.5),
            (0.0, 10.0),
            "mm2 per 100 kPa",
            "the pressure under the gate's covered part lifts it off its seat against "
            "a preload and the lid's own stiffness, up to a stop: a curtain leak "
            "along the covered rim that grows with pressure above a threshold and "
            "is largest at small openings. The drop test's fixture clamps the lid.",
        ),
    )
}


def validate(effects: Mapping[str, float]) -> dict[str, float]:
    """Check names and magnitudes (comparable units); return the active ones."""
    out: dict[str, float] = {}
    for name, value in effects.items():
        if name not in EFFECTS:
            raise InputError(f"unknown effect {name!r}; valid effects: {', '.join(EFFECTS)}")
        lo, hi = EFFECTS[name].limit
        value = float(value)
        if not (math.isfinite(value) and lo <= value <= hi):
            raise InputError(
                f"effect {name!r}: magnitude {value!r} outside {lo:g}..{hi:g} "
                f"({EFFECTS[name].described})"
            )
        if name == "exhaust_restriction" and value >= 1.0:
            continue  # fully open: no restriction
        if value > 0 or name == "exhaust_restriction":
            out[name] = value
    return out


def parse(specs: Iterable[str]) -> dict[str, float]:
    """``NAME=MAGNITUDE`` strings from the command line, validated."""
    parsed: dict[str, float] = {}
    for spec in specs:
        name, sep, text = spec.partition("=")
        name = name.strip()
        if not sep:
            raise InputError(f"--effect {spec!r}: expected NAME=MAGNITUDE")
        try:
            parsed[name] = float(text)
        except ValueError:
            raise InputError(f"effect {name!r}: magnitude {text!r} is not a number") from None
    return validate(parsed)


def draw_form(name: str, rng: np.random.Generator) -> dict[str, float]:
    """The form-specific parameters of one effect in one world (before calibration)."""
    u = rng.uniform
    if name == "rack_drift":
        return {"take_up_blasts": u(0.7, 3.0)}
    if name == "supply_droop":
        return {
            "recovery_s": u(20.0, 120.0),
            "dropout_margin_pa": u(3e3, 15e3),
            "line_headroom_pa": u(0.0, 10e3),
        }
    if name == "valve_delay":
        return {"threshold": u(0.4, 0.8), "threshold_spread": u(0.03, 0.10),
                "ramp_share": u(0.5, 1.5)}  # fmt: skip
    if name == "softening":
        return {"energy_scale_runs": u(10.0, 60.0)}
    if name == "payload_prestretch":
        return {"gamma_shape": u(2.0, 8.0)}
    if name == "exhaust_restriction":
        return {"muffler_volume_m3": u(3e-6, 15e-6)}
    if name == "blast_leak":
        return {
            "threshold_pa": u(10e3, 60e3),
            "lift_stop_m": u(0.3e-3, 0.8e-3),
            "curtain_cd": u(0.55, 0.7),
        }
    raise KeyError(name)


def catalogue_map(name: str, *, launch_trials: int, droop_share: float) -> dict[str, float]:
    """comparable = offset + scale x (the catalogue's magnitude), from the catalogue's
    documented forms: rack drift is per launch (so a block's total is (n - 1) x it),
    supply droop is ``D (1 - 0.6^k)`` at block position k (its mean over the runs
    is ``droop_share`` x D), the restriction is the blocked fraction."""
    if name == "rack_drift":
        return {"scale": float(launch_trials - 1), "offset": 0.0}
    if name == "supply_droop":
        return {"scale": droop_share, "offset": 0.0}
    if name == "exhaust_restriction":
        return {"scale": -1.0, "offset": 1.0}
    return {"scale": 1.0, "offset": 0.0}


def to_comparable(mapping: Mapping[str, float], catalogue_value: float) -> float:
    return float(mapping["offset"] + mapping["scale"] * catalogue_value)
