"""Kinovea's time column: which unit its numbers are in, and its text time codes.

Kinovea writes time in the format of its time-code preference. The numeric
exports (trajectory CSV, XLSX, JSON, 2025 Gnuplot text) convert every time to a
number: seconds rounded to whole milliseconds for the classic time code, frame
numbers, unrounded milliseconds or microseconds, hundredths of minutes
(0.6 s) or ten-thousandths of hours (0.36 s), or the video's raw timestamps.
The XLSX and JSON name that unit; the CSV and the Gnuplot text do not, so the
unit is inferred from the spacing of the numbers against the rig's camera
(``[tracking] frame_rate_hz``), and refused when two readings fit. Kinovea 0.9
writes its time codes as text: ``0:00:05:60`` (h:mm:ss then hundredths, or
thousandths at 100 fps and more), optionally followed by ``(frame)``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from host.importers.kinovea.numbers import parse_number
from host.importers.kinovea.units import FRAMES, TIMESTAMPS, seconds_per
from host.importers.tracking.framegrid import typical_step

SECONDS_PER: dict[str, float] = {
    "s": 1.0,
    "ms": 1e-3,
    "us": 1e-6,
    "min/100": 0.6,
    "hour/10000": 0.36,
}
_MODE_OF = {factor: mode for mode, factor in SECONDS_PER.items()}
SPACING_TOLERANCE = 0.1  # a frame's spacing may be off by 10 % (rounded time stamps)

_SIGN = r"(?P<sign>[-+\u2212]?)\s*"
_CODE = re.compile(
    _SIGN + r"(?:(?:(?P<h>\d+):)?(?P<m>\d{1,2}):)?(?P<s>\d+(?:[.,]\d*)?|[.,]\d+)"
    r"(?:\s*\(\d+\))?"
)
# Kinovea 0.9's classic time code: h:mm:ss:cc (hundredths) or h:mm:ss:ccc (thousandths).
_CODE_09 = re.compile(_SIGN + r"(?P<h>\d+):(?P<m>\d{2}):(?P<s>\d{2}):(?P<f>\d{2,3})(?:\s*\(\d+\))?")
# Kinovea's hundredths of minutes / ten-thousandths of hours shown as text: N:dd.
_CODE_FRACTION = re.compile(_SIGN + r"(?P<n>\d+):(?P<f>\d{2})")
_INTEGER = re.compile(r"[+-]?\d+")


class TimeUnitError(ValueError):
    """The time column's unit cannot be decided (message says which option to pass)."""


def parse_timecode(text: str) -> float:
    """A time code as Kinovea shows or writes it -> seconds.

    ``[-][h:][mm:]ss[.xx]`` (either decimal mark; Kinovea shows a time before its
    origin as ``- 0.04``), Kinovea 0.9's ``h:mm:ss:cc`` / ``h:mm:ss:ccc``, each
    optionally followed by the frame number in parentheses (the "time and
    frames" code). Minutes and seconds after a larger field must be below 60
    (``1:75`` is a typo, not 2:15). Raises ValueError with the expected form.
    """
    s = text.strip()
    match = _CODE_09.fullmatch(s)
    if match:
        hours, minutes, seconds = int(match["h"]), int(match["m"]), int(match["s"])
        if minutes >= 60 or seconds >= 60:
            raise ValueError(f"minutes and seconds must be below 60 in time code {text!r}")
        value = hours * 3600.0 + minutes * 60.0 + seconds + int(match["f"]) / 10 ** len(match["f"])
        return -value if match["sign"] in ("-", "\u2212") and value else value
    match = _CODE.fullmatch(s)
    if not match:
        raise ValueError(f"expected a time code [h:][mm:]ss.xx, got {text!r}")
    hours = int(match.group("h") or 0)
    minutes = int(match.group("m") or 0)
    seconds = float(match.group("s").replace(",", "."))
    if match.group("h") is not None and minutes >= 60:
        raise ValueError(f"minutes must be below 60 in time code {text!r}")
    if match.group("m") is not None and seconds >= 60:
        raise ValueError(f"seconds must be below 60 in time code {text!r}")
    value = hours * 3600.0 + minutes * 60.0 + seconds
    return -value if match.group("sign") in ("-", "\u2212") and value else value


def parse_frame(text: str, frame_rate_hz: float) -> float:
    """A frame number at the rig's frame rate -> seconds on the file's time axis."""
    s = text.strip()
    if not _INTEGER.fullmatch(s):
        raise ValueError(f"expected a whole frame number, got {text!r}")
    return int(s) / frame_rate_hz


def _parse_fraction_code(cell: str, decimal: str) -> float:
    """``"2:05"`` (Kinovea's N:dd text for min/100 and hour/10000) -> 2.05 units."""
    match = _CODE_FRACTION.fullmatch(cell.strip())
    if not match:
        return parse_number(cell, decimal)
    value = int(match["n"]) + int(match["f"]) / 100
    return -value if match["sign"] in ("-", "\u2212") else value


@dataclass(frozen=True)
class TimeColumn:
    """How one file's time cells are read: ``mode`` is one of :data:`.choices.TIME_UNITS`.

    ``note`` says how the unit was decided when the file did not name it (for the
    summary line); None when the header or ``--time-unit`` said so.
    """

    mode: str
    decimal: str
    frame_rate_hz: float
    note: str | None = None

    def parse(self, cell: str) -> float:
        """One cell -> seconds. Raises ValueError naming what was expected."""
        if self.mode == "timecode":
            return parse_timecode(cell)
        if self.mode == "frames":
            return parse_frame(cell, self.frame_rate_hz)
        if self.mode in ("min/100", "hour/10000"):
            return _parse_fraction_code(cell, self.decimal) * SECONDS_PER[self.mode]
        return parse_number(cell, self.decimal) * SECONDS_PER[self.mode]


def time_unit_error(unit: str) -> str | None:
    """A message when a header time unit is one we cannot read, else None."""
    key = unit.casefold()
    if key in FRAMES or seconds_per(unit) is not None:
        return None
    if key in TIMESTAMPS:
        return TIMESTAMPS_MESSAGE
    return (
        f"unknown time unit '{unit}' in the header (known: s, ms, μs, F, min/100, "
        "hour/10000); pass --time-unit s|ms|us|frames|timecode|min/100|hour/10000"
    )


TIMESTAMPS_MESSAGE = (
    "the time column holds Kinovea's Timestamps time code (ticks of the video's internal "
    "clock, not a time); choose the frames or microseconds time code in Kinovea's "
    "preferences and export again"
)


def _header_column(unit: str, decimal: str, frame_rate_hz: float) -> TimeColumn:
    if unit.casefold() in FRAMES:
        return TimeColumn("frames", decimal, frame_rate_hz)
    msg = time_unit_error(unit)
    if msg:
        raise TimeUnitError(msg)
    factor = seconds_per(unit)
    return TimeColumn(_MODE_OF[factor], decimal, frame_rate_hz)  # type: ignore[index]


def _resolution(cell: str, decimal: str) -> float:
    """The step of the cell's last written digit: 0.001 for ``0.104``, 10 for ``1.13254E+07``."""
    mantissa, _, exponent = cell.strip().upper().partition("E")
    _, _, fraction = mantissa.partition(decimal)
    return 10.0 ** (int(exponent or 0) - len(fraction))


def _fits(t_s: np.ndarray, quantum_s: float, period_s: float) -> bool:
    """Do these times look like one camera frame per row?

    The typical step must be one frame (within 10 %), and the rows cannot be
    closer than one frame on average (frames can be missing, never extra), up to
    the resolution the file's numbers were written with.
    """
    step = typical_step(t_s, quantum_s)
    if step <= 0 or abs(step / period_s - 1.0) > SPACING_TOLERANCE:
        return False
    span = float(t_s[-1] - t_s[0])
    # Each end may be off by its resolution and by the 7th significant digit.
    slack = 2 * quantum_s + 1e-6 * float(np.max(np.abs(t_s)))
    return span + slack >= (t_s.size - 1) * period_s


def _whole_ms(ms: np.ndarray) -> bool:
    """All values whole milliseconds, up to the 7 significant digits Kinovea writes."""
    return bool(np.all(np.abs(ms - np.round(ms)) <= 0.02 + 1e-6 * np.abs(ms)))


def infer_unit(cells: list[str], decimal: str, frame_rate_hz: float) -> TimeColumn:
    """The unit of a unit-less numeric time column, from its spacing (see module docstring).

    Raises TimeUnitError when two readings fit and disagree, or the numbers are
    Kinovea's raw timestamps. Falls back to seconds (whole numbers: milliseconds)
    when nothing fits, so the frame-rate check reports the spacing.
    """
    try:
        values = np.array([parse_number(c, decimal) for c in cells], dtype=np.float64)
    except ValueError:
        return TimeColumn("s", decimal, frame_rate_hz)  # the bad cell is reported when parsed
    integers = all(_INTEGER.fullmatch(c.strip()) for c in cells)
    if values.size < 2:
        return TimeColumn("ms" if integers else "s", decimal, frame_rate_hz)
    period = 1.0 / frame_rate_hz
    quantum = max(_resolution(c, decimal) for c in cells)
    readings: list[tuple[str, np.ndarray]] = []
    for mode, factor in SECONDS_PER.items():
        t = values * factor
        resolution = quantum * factor
        if mode in ("min/100", "hour/10000"):
            # Kinovea rounds to whole milliseconds before dividing by 600 or 360 ms.
            if not _whole_ms(values * factor * 1e3):
                continue
            resolution = max(resolution, 1e-3)
        if _fits(t, resolution, period):
            readings.append((mode, t))
    if integers and _fits(values * period, 0.0, period):
        readings.append(("frames", values * period))
    if not readings:
        steps = np.diff(values)
        if integers and steps.size >= 2 and float(np.min(steps)) >= 2 and _timestamp_like(steps):
            raise TimeUnitError(TIMESTAMPS_MESSAGE)
        return TimeColumn("ms" if integers else "s", decimal, frame_rate_hz)
    first_mode, first_t = readings[0]
    for mode, t in readings[1:]:
        if float(np.max(np.abs(t - first_t))) > 0.25 * period:
            raise TimeUnitError(
                f"the time column names no unit and its numbers fit two readings at "
                f"{frame_rate_hz:g} Hz: as {_name(first_mode, frame_rate_hz)} the run lasts "
                f"{first_t[-1] - first_t[0]:.4g} s, as {_name(mode, frame_rate_hz)} "
                f"{t[-1] - t[0]:.4g} s; pass --time-unit {first_mode} or --time-unit {mode}"
            )
    note = None
    if first_mode != "s":
        note = f"unit-less time column read as {_name(first_mode, frame_rate_hz)} " + (
            "(its spacing is one frame in that unit)"
        )
    return TimeColumn(first_mode, decimal, frame_rate_hz, note)


def _timestamp_like(steps: np.ndarray) -> bool:
    """Whole-number steps that are all multiples of the smallest (one clock tick per frame)."""
    smallest = float(np.min(steps))
    ratio = steps / smallest
    return bool(np.all(np.abs(ratio - np.round(ratio)) < 1e-9))


def _name(mode: str, frame_rate_hz: float) -> str:
    return f"frame numbers at {frame_rate_hz:g} Hz (rig.toml)" if mode == "frames" else mode


def choose_time_column(
    cells: list[str],
    *,
    unit: str | None,
    decimal: str,
    frame_rate_hz: float,
    override: str | None = None,
    legacy: bool = False,
) -> TimeColumn:
    """Decide how to read a time column from its header unit and its cells.

    Order: the user's ``--time-unit``; a colon in any cell means time codes; the
    header's unit; otherwise the unit the numbers' spacing implies
    (:func:`infer_unit`). ``legacy`` (Kinovea 0.9's text exports): ``N:dd`` codes
    are hundredths of minutes or ten-thousandths of hours, which only
    ``--time-unit`` can tell apart. Raises TimeUnitError.
    """
    if override is not None:
        return TimeColumn(override, decimal, frame_rate_hz)
    nonblank = [c.strip() for c in cells if c.strip()]
    if any(":" in c for c in nonblank):
        if legacy and all(_CODE_FRACTION.fullmatch(c) for c in nonblank):
            raise TimeUnitError(
                "the time codes N:dd are Kinovea's hundredths of minutes or ten-thousandths "
                "of hours, and the file does not say which; pass --time-unit min/100 or "
                "--time-unit hour/10000"
            )
        return TimeColumn("timecode", decimal, frame_rate_hz)
    if unit is not None:
        return _header_column(unit, decimal, frame_rate_hz)
    return infer_unit(nonblank, decimal, frame_rate_hz)
