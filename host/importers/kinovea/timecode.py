"""Kinovea's time column: seconds, milliseconds, frame numbers or text time codes.

Kinovea writes time in the format chosen under its time-code preference. The
numeric exports use seconds or milliseconds (named in the header when there is
one); the spreadsheet converters may write text time codes ``[h:][mm:]ss.xx``
or plain frame numbers. Frame numbers only become seconds through the rig's
camera frame rate (``[tracking] frame_rate_hz`` in rig.toml), which is why the
frame rate is passed in rather than guessed.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from host.importers.kinovea.numbers import parse_number
from host.importers.kinovea.units import FRAMES, TIME_S

TIME_UNITS = ("s", "ms", "us", "frames", "timecode")
_CANONICAL = {1.0: "s", 1e-3: "ms", 1e-6: "us"}

_CODE = re.compile(
    r"(?P<sign>[+-]?)(?:(?:(?P<h>\d+):)?(?P<m>\d{1,2}):)?(?P<s>\d+(?:[.,]\d*)?|[.,]\d+)"
)
_INTEGER = re.compile(r"[+-]?\d+")


def parse_timecode(text: str) -> float:
    """``[-][h:][mm:]ss[.xx]`` -> seconds. Either ``.`` or ``,`` may mark the fraction.

    Minutes and seconds after a larger field must be below 60 (``1:75`` is a typo,
    not 2:15). Raises ValueError with the expected form otherwise.
    """
    s = text.strip().replace("\u2212", "-")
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
    return -value if match.group("sign") == "-" and value else value


def parse_frame(text: str, frame_rate_hz: float) -> float:
    """A frame number at the rig's frame rate -> seconds on the file's time axis."""
    s = text.strip()
    if not _INTEGER.fullmatch(s):
        raise ValueError(f"expected a whole frame number, got {text!r}")
    return int(s) / frame_rate_hz


@dataclass(frozen=True)
class TimeColumn:
    """How one file's time cells are read: ``mode`` is one of :data:`TIME_UNITS`."""

    mode: str
    decimal: str
    frame_rate_hz: float

    def parse(self, cell: str) -> float:
        """One cell -> seconds. Raises ValueError naming what was expected."""
        if self.mode == "timecode":
            return parse_timecode(cell)
        if self.mode == "frames":
            return parse_frame(cell, self.frame_rate_hz)
        return parse_number(cell, self.decimal) * TIME_S[self.mode]

    def describe(self) -> str:
        return {
            "s": "s",
            "ms": "ms",
            "us": "us",
            "frames": f"frame numbers at {self.frame_rate_hz:g} Hz (rig.toml)",
            "timecode": "time codes",
        }[self.mode]


def choose_time_column(
    cells: list[str],
    *,
    unit: str | None,
    decimal: str,
    frame_rate_hz: float,
    override: str | None = None,
) -> TimeColumn:
    """Decide how to read a time column from its header unit and its cells.

    Order: the user's ``--time-unit``; a colon in any cell means time codes; the
    header's unit; whole numbers only means frame numbers (Kinovea's "frames"
    time code: a 960 Hz recording timed in seconds never has all-integer times);
    otherwise seconds.
    """
    if override is not None:
        return TimeColumn(override, decimal, frame_rate_hz)
    nonblank = [c.strip() for c in cells if c.strip()]
    if any(":" in c for c in nonblank):
        return TimeColumn("timecode", decimal, frame_rate_hz)
    if unit is not None:
        key = unit.lower()
        if key in FRAMES:
            return TimeColumn("frames", decimal, frame_rate_hz)
        if key in TIME_S:
            return TimeColumn(_CANONICAL[TIME_S[key]], decimal, frame_rate_hz)
    if len(nonblank) >= 2 and all(_INTEGER.fullmatch(c) for c in nonblank):
        return TimeColumn("frames", decimal, frame_rate_hz)
    return TimeColumn("s", decimal, frame_rate_hz)


def time_unit_error(unit: str) -> str | None:
    """A message when a header time unit is one we cannot read, else None."""
    key = unit.lower()
    if key in TIME_S or key in FRAMES:
        return None
    return (
        f"unknown time unit '{unit}' in the header (known: s, ms, frames); "
        "pass --time-unit s|ms|frames|timecode"
    )
