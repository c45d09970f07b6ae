"""Units named in Kinovea's exports, and the scale from file units to SI.

Kinovea writes a unit in parentheses after a column title: ``X (mm)``,
``Time (ms)``, ``Coords (x,y:cm; t:time)``. The length symbols are Kinovea's
own fixed abbreviations (mm, cm, m, in, ft, yd, px, and ``%`` or the user's
custom abbreviation for a relative calibration); the time symbols follow the
time-code preference (s, ms, ``μs`` with the Greek mu, F for frames,
``min/100``, ``hour/10000``, ``ts`` for raw timestamps). The kinematics dialogs
title their time axis in the UI language (``Время (мс)``, ``时间(毫秒)``,
``الزمن بالملي ثانية``), so the millisecond spellings of Kinovea's translations
are known here too. The trajectory CSV has no units at all, so the user must say
what its coordinates are (``--scale-mm-per-unit`` or ``--calibrated``): a wrong
scale would silently corrupt every fit downstream.
"""

from __future__ import annotations

import re

from host.errors import InputError

# metres per unit, keyed by the case-folded symbol Kinovea (or a user) writes. The
# Chinese names are Kinovea's zh-CHS LengthUnit_* strings (尺 is its word for feet).
LENGTH_M: dict[str, float] = {
    "mm": 1e-3,
    "millimeter": 1e-3,
    "millimeters": 1e-3,
    "millimetre": 1e-3,
    "millimetres": 1e-3,
    "毫米": 1e-3,
    "cm": 1e-2,
    "centimeter": 1e-2,
    "centimeters": 1e-2,
    "厘米": 1e-2,
    "dm": 1e-1,
    "m": 1.0,
    "meter": 1.0,
    "meters": 1.0,
    "米": 1.0,
    "µm": 1e-6,
    "μm": 1e-6,
    "um": 1e-6,
    "in": 25.4e-3,
    "inch": 25.4e-3,
    "inches": 25.4e-3,
    "英寸": 25.4e-3,
    "ft": 0.3048,
    "feet": 0.3048,
    "尺": 0.3048,
    "yd": 0.9144,
    "yards": 0.9144,
    "码": 0.9144,
}
PIXELS = frozenset({"px", "pixel", "pixels", "pix", "像素"})

# seconds per unit for time columns. "min/100" and "hour/10000" are Kinovea's
# HundredthOfMinutes and TenThousandthOfHours time codes (0.6 s and 0.36 s).
TIME_S: dict[str, float] = {
    "s": 1.0,
    "sec": 1.0,
    "second": 1.0,
    "seconds": 1.0,
    "ms": 1e-3,
    "msec": 1e-3,
    "millisecond": 1e-3,
    "milliseconds": 1e-3,
    "мс": 1e-3,  # ru, bg, mk, uk, sr-Cyrl
    "мсек": 1e-3,
    "毫秒": 1e-3,  # zh
    "ミリ秒": 1e-3,  # ja
    "천분의일초": 1e-3,  # ko: "thousandth of a second"
    "밀리초": 1e-3,
    "میلی ثانیه": 1e-3,  # fa
    "ملي ثانية": 1e-3,  # ar
    "µs": 1e-6,  # micro sign U+00B5
    "μs": 1e-6,  # Greek mu U+03BC, as Kinovea writes it
    "us": 1e-6,
    "min/100": 0.6,
    "hour/10000": 0.36,
}
FRAMES = frozenset({"f", "frame", "frames", "#"})
TIMESTAMPS = frozenset({"ts"})

# Time-axis titles of the kinematics dialogs that carry their unit without
# parentheses (Kinovea's ar translation): title -> seconds per unit.
TIME_TITLES: dict[str, float] = {"الزمن بالملي ثانية": 1e-3}

_UNIT = re.compile(r"^(?P<name>.*?)\s*[(（](?P<unit>[^()（）]*)[)）]\s*$")


def split_unit(title: str) -> tuple[str, str | None]:
    """``"X (mm)"`` -> ``("X", "mm")``, ``"时间(毫秒)"`` -> ``("时间", "毫秒")``; else no unit."""
    match = _UNIT.match(title.strip())
    if not match:
        return title.strip(), None
    return match.group("name").strip(), match.group("unit").strip() or None


def time_title_unit(title: str) -> str | None:
    """The time unit a column title names: in parentheses, or a whole known title."""
    _, unit = split_unit(title)
    if unit is not None:
        return unit
    key = " ".join(title.split()).casefold()
    return next((t for t in TIME_TITLES if t.casefold() == key), None)


def seconds_per(unit: str) -> float | None:
    """Seconds per time unit (None for frames, timestamps and unknown units)."""
    key = " ".join(unit.split()).casefold()
    if key in TIME_TITLES:
        return TIME_TITLES[key]
    return TIME_S.get(key)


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
    A unit that is no length (``%`` of a relative calibration, a custom
    abbreviation) takes ``--scale-mm-per-unit``, as pixels do.
    """
    if unit is not None:
        key = unit.casefold()
        if key in LENGTH_M:
            if scale_mm_per_unit is not None:
                raise InputError(
                    f"the header gives the coordinates in {unit}; --scale-mm-per-unit is "
                    "only for pixel or unit-less coordinates (drop it)",
                    file=file,
                    line=line,
                )
            if calibrated and key not in ("mm", "毫米", "millimeter", "millimeters"):
                raise InputError(
                    f"the header gives the coordinates in {unit}, not mm; drop --calibrated "
                    "(the header's unit is used)",
                    file=file,
                    line=line,
                )
            return LENGTH_M[key], f"{unit} (header)"
        if scale_mm_per_unit is not None:
            per = "mm/px" if key in PIXELS else f"mm per '{unit}'"
            what = "px" if key in PIXELS else f"'{unit}'"
            return scale_mm_per_unit * 1e-3, f"{what} x {scale_mm_per_unit:g} {per} " + (
                "(--scale-mm-per-unit)"
            )
        if key in PIXELS:
            raise InputError(
                f"the coordinates are in pixels ('{unit}' in the header); pass "
                "--scale-mm-per-unit S (mm per pixel), or calibrate the video in Kinovea "
                "with a line of known length and export again",
                file=file,
                line=line,
            )
        known = ", ".join(sorted({"mm", "cm", "m", "in", "ft", "yd", "px"}))
        raise InputError(
            f"the header gives the coordinates in '{unit}', which is no length unit "
            f"(known: {known}); '%' or a custom abbreviation means a relative calibration: "
            f"pass --scale-mm-per-unit S (mm per '{unit}'), or calibrate in mm and export again",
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
