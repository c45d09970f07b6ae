"""The one shape every tracker's reader returns: a tracked point over time.

Readers differ in layout (one wide CSV, one column per series, stacked
spreadsheet blocks) but all end here, so axis projection, zeroing and onset
detection are written once. Coordinates stay in the file's units; the unit is
carried so the conversion to SI happens in one place, the reader's unit step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from host.errors import InputError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Track:
    """One tracked point.

    ``time_s`` is on the file's own time axis (seconds, any origin). ``x``/``y``
    are in the file's units, NaN where the export had an empty cell; ``y`` is
    None for a one-component series (the kinematics dialog exports one
    coordinate per trajectory). ``lines`` holds the source line (CSV) or sheet
    row (XLSX) of every frame, so later errors can name the row.
    ``time_note`` says how the time column's unit was decided when the file did
    not name it (reported on the summary line), None when it did. ``component``
    names the one coordinate of a one-component series (e.g. "horizontal
    position"), for the summary.
    """

    file: str
    name: str
    time_s: FloatArray
    x: FloatArray
    y: FloatArray | None
    unit: str | None
    header_line: int
    lines: NDArray[np.int64]
    time_note: str | None = None
    component: str | None = None

    @property
    def valid(self) -> NDArray[np.bool_]:
        """Frames with every coordinate present (empty cells are dropped, never zero)."""
        ok = np.isfinite(self.x)
        if self.y is not None:
            ok &= np.isfinite(self.y)
        return ok


def select_track(tracks: list[Track], point: str | None, file: str, line: int) -> Track:
    """Pick the track named by ``--point`` (full name, object or point part), or the only one.

    Several tracks without ``--point`` is an error listing the names: importing
    the wrong marker would give a plausible but false contraction.
    """
    if not tracks:
        raise InputError("no tracked points found in the file", file=file, line=line)
    names = ", ".join(repr(t.name) for t in tracks)
    if point is None:
        if len(tracks) == 1:
            return tracks[0]
        raise InputError(
            f"the file has {len(tracks)} tracked points ({names}); choose one with --point NAME",
            file=file,
            line=line,
        )
    wanted = point.strip().casefold()
    exact = [t for t in tracks if t.name.casefold() == wanted]
    if len(exact) == 1:
        return exact[0]
    partial = [t for t in tracks if wanted in (p.casefold() for p in t.name.split("/"))]
    if len(partial) == 1:
        return partial[0]
    what = "matches several tracked points" if partial or exact else "matches no tracked point"
    raise InputError(f"--point {point!r} {what}; the file has {names}", file=file, line=line)


def as_array(values: list[float]) -> FloatArray:
    return np.asarray(values, dtype=np.float64)
