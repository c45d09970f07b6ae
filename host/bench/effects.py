"""The catalogue of hidden effects: each breaks one assumption of the fitted models.

Every effect is off (magnitude 0) unless asked for. Each has a unit, a realistic
range (what a real rig of this kind plausibly shows) and a hard limit (what the
bench accepts), and a signature: where in the data it shows. The physics of each
lives in :mod:`host.bench.procedure` / :mod:`host.bench.dynamics`; this module is
the documentation and the validation.

Effects that the characterisation itself captures (a leak that shows equally in
the SOFD drop test and in use, say) are not discrepancies and are not here.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from host.errors import InputError


@dataclass(frozen=True)
class Effect:
    name: str
    unit: str
    realistic: tuple[float, float]
    limit: tuple[float, float]
    physics: str
    signature: str


EFFECTS: dict[str, Effect] = {
    e.name: e
    for e in (
        Effect(
            "rack_drift",
            "deg per launch",
            (0.0, 1.5),
            (0.0, 5.0),
            "The exhaust blast back-drives the SG90's gear train a little after each "
            "launch, so within a block of launches at one commanded angle the gate "
            "creeps open; re-commanding a new angle resets it.",
            "launch.csv: heights trend upward with position in each block (strongest "
            "at 20-40 % open where height is most sensitive to the opening); trials "
            "within a block are correlated, not independent.",
        ),
        Effect(
            "supply_droop",
            "kPa",
            (0.0, 15.0),
            (0.0, 100.0),
            "The regulator and its small tank recover slowly: a run that follows the "
            "previous one within seconds starts below the nominal priming pressure. "
            "The k-th run of a block (k = 0, 1, ...) starts magnitude x (1 - 0.6^k) "
            "low; the first run of a block follows a long pause and is at nominal.",
            "contraction.csv: the primed extension (first frames) falls with trial "
            "number within each setting; launch.csv: heights and supply_kpa fall "
            "with position in the block.",
        ),
        Effect(
            "valve_delay",
            "ms",
            (0.0, 25.0),
            (0.0, 200.0),
            "The solenoid switches late (coil inductance, spool stiction): the "
            "exhaust opens this long after the command at time zero.",
            "contraction.csv: displacement stays at its primed value for the delay, "
            "the whole stroke shifts later in time; launch heights unchanged.",
        ),
        Effect(
            "softening",
            "% over the session",
            (0.0, 15.0),
            (0.0, 50.0),
            "The latex softens with use (Mullins effect): the tube's stiffness falls "
            "linearly with the run's sequence number, by this percentage at the last "
            "run. The static curve is measured at the start, at full stiffness.",
            "contraction.csv: primed extension grows with sequence beyond the static "
            "curve's prediction; launch heights drift with sequence.",
        ),
        Effect(
            "payload_prestretch",
            "mm",
            (0.0, 5.0),
            (0.0, 15.0),
            "In launches only, placing the payload presses the unsupported end cap "
            "and leaves the primed tube this much beyond its static extension, so it "
            "stores more elastic energy.",
            "launch.csv: all heights higher than a model built on the static curve "
            "predicts, most at large openings; contraction runs unaffected.",
        ),
        Effect(
            "exhaust_restriction",
            "fraction of the bore area",
            (0.0, 0.9),
            (0.0, 0.97),
            "A restriction in the rig's exhaust path (muffler, fitting) that was not "
            "there when the orifice meters and the SOFD were characterised. The "
            "magnitude is the fraction of the bore area it blocks: its open area is "
            "(1 - magnitude) x bore area, in series with the valve and the SOFD.",
            "contraction.csv and launch.csv: strokes at large openings slower and "
            "heights lower than the drop-test areas predict; small openings hardly "
            "change. Drop tests unaffected.",
        ),
        Effect(
            "blast_leak",
            "mm2 per 100 kPa",
            (0.0, 1.5),
            (0.0, 10.0),
            "The exhaust blast lifts the gate off its seat: during a stroke the SOFD "
            "leaks this much extra area per 100 kPa of chamber gauge pressure. The "
            "steady drop test, at lower flow, does not lift it.",
            "SOFD contraction runs and launches: faster strokes and higher heights at "
            "small openings than the drop-test areas predict; orifice runs and drop "
            "tests unaffected.",
        ),
    )
}


def validate(effects: Mapping[str, float]) -> dict[str, float]:
    """Check names and magnitudes; return a full dict (every effect, 0 if absent)."""
    out = {name: 0.0 for name in EFFECTS}
    for name, value in effects.items():
        if name not in EFFECTS:
            valid = ", ".join(EFFECTS)
            raise InputError(f"unknown effect {name!r}; valid effects: {valid}")
        lo, hi = EFFECTS[name].limit
        value = float(value)
        if not (math.isfinite(value) and lo <= value <= hi):
            raise InputError(
                f"effect {name!r}: magnitude {value!r} outside {lo:g}..{hi:g} "
                f"({EFFECTS[name].unit})"
            )
        out[name] = value
    return out


def parse(specs: Iterable[str]) -> dict[str, float]:
    """Parse ``NAME=MAGNITUDE`` strings from the command line."""
    parsed: dict[str, float] = {}
    for spec in specs:
        name, sep, text = spec.partition("=")
        name = name.strip()
        if not sep:
            raise InputError(f"--effect {spec!r}: expected NAME=MAGNITUDE")
        if name not in EFFECTS:
            valid = ", ".join(EFFECTS)
            raise InputError(f"unknown effect {name!r}; valid effects: {valid}")
        try:
            value = float(text)
        except ValueError:
            lo, hi = EFFECTS[name].limit
            raise InputError(
                f"effect {name!r}: magnitude {text!r} is not a number "
                f"(expected {lo:g}..{hi:g} {EFFECTS[name].unit})"
            ) from None
        parsed[name] = value
    return validate(parsed)
