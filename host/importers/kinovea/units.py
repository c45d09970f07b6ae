"""Units named in Kinovea headers, and the scale from file units to SI.

Kinovea writes the unit in parentheses after a column title: ``X (mm)``,
``Y (cm)``, ``Time (ms)``. Its trajectory CSV has no units at all, so the user
must say what the numbers are (``--scale-mm-per-unit`` or ``--calibrated``);
we refuse to guess, because a wrong scale silently corrupts every fit
downstream.
"""

from __future__ import annotations

import re

from host.errors import InputError

# metres per unit, keyed by the lower-cased symbol Kinovea (or a user) writes.
LENGTH_M: dict[str, float] = {
    "mm": 1e-3,
    "millimeter": 1e-3,
    "millimeters": 1e-3,
    "millimetre": 1e-3,
    "millimetres": 1e-3,
    "cm": 1e-2,
    "centimeter": 1e-2,
    "centimeters": 1e-2,
    "dm": 1e-1,
    "m": 1.0,
    "meter": 1.0,
    "meters": 1.0,
    "µm": 1e-6,
    "um": 1e-6,
    "in": 25.4e-3,
    "inch": 25.4e-3,
    "inches": 25.4e-3,
    "ft": 0.3048,
    "feet": 0.3048,
    "yd": 0.9144,
    "yards": 0.9144,
}
PIXELS = frozenset({"px", "pixel", "pixels", "pix"})

# seconds per unit for time columns.
TIME_S: dict[str, float] = {
    "s": 1.0,
    "sec": 1.0,
    "second": 1.0,
    "seconds": 1.0,
    "ms": 1e-3,
    "millisecond": 1e-3,
    "milliseconds": 1e-3,
    "µs": 1e-6,
    "us": 1e-6,
}
FRAMES = frozenset({"f", "frame", "frames", "#"})

_UNIT = re.compile(r"^(?P<name>.*?)\s*\((?P<unit>[^()]*)\)\s*$")


def split_unit(title: str) -> tuple[str, str | None]:
    """``"X (mm)"`` -> ``("X", "mm")``; a title without parentheses has no unit."""
    match = _UNIT.match(title.strip())
    if not match:
        return title.strip(), None
    return match.group("name").strip(), match.group("unit").strip() or None


def length_scale(
    unit: str | None,
    *,
    scale_mm_per_unit: float | None,
    calibrated: bool,
    file: str,
    line: int | None,
) -> tuple[float, str]:
    """Metres per file unit for the coordinates, and a phrase saying where it came from.

    The header wins when it names a length unit; an option that contradicts it is
    an error rather than a silent override, since one of the two must be wrong.
    """
    if unit is not None:
        key = unit.lower()
        if key in LENGTH_M:
            if scale_mm_per_unit is not None:
                raise InputError(
                    f"the header gives the coordinates in {unit}; --scale-mm-per-unit is "
                    "only for pixel or unit-less coordinates (drop it)",
                    file=file,
                    line=line,
                )
            if calibrated and key != "mm":
                raise InputError(
                    f"the header gives the coordinates in {unit}, not mm; drop --calibrated "
                    "(the header's unit is used)",
                    file=file,
                    line=line,
                )
            return LENGTH_M[key], f"{unit} (header)"
        if key in PIXELS:
            if scale_mm_per_unit is None:
                raise InputError(
                    f"the coordinates are in pixels ('{unit}' in the header); pass "
                    "--scale-mm-per-unit S (mm per pixel), or calibrate the video in Kinovea "
                    "with a line of known length and export again",
                    file=file,
                    line=line,
                )
            how = f"px x {scale_mm_per_unit:g} mm/px (--scale-mm-per-unit)"
            return scale_mm_per_unit * 1e-3, how
        known = ", ".join(sorted({"mm", "cm", "m", "in", "ft", "yd", "px"}))
        raise InputError(
            f"unknown length unit '{unit}' in the header (known: {known}); pass "
            "--scale-mm-per-unit S to give mm per file unit",
            file=file,
            line=line,
        )
    if scale_mm_per_unit is not None:
        return scale_mm_per_unit * 1e-3, f"x {scale_mm_per_unit:g} mm/unit (--scale-mm-per-unit)"
    if calibrated:
        return 1e-3, "mm (--calibrated)"
    raise InputError(
        "the file does not say the coordinates' unit; pass --calibrated if Kinovea's "
        "calibration was in mm, or --scale-mm-per-unit S (mm per file unit, e.g. mm per pixel)",
        file=file,
        line=line,
    )
