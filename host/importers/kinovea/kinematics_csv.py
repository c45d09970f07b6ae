"""Reader for the CSV of Kinovea's kinematics dialogs (Tools > Linear kinematics, ...).

Layout: the first column is time, titled with its unit in the user's language
(``Time (ms)``, ``Temps (ms)``), then one column per selected trajectory, titled
with the trajectory's name, holding the one quantity the dialog was showing
(e.g. the horizontal or vertical position). Each column is therefore a
one-component track; the quantity's unit is not in the file, so the user gives
it (``--calibrated`` or ``--scale-mm-per-unit``). Kinovea rounds these times to
whole milliseconds; :func:`host.importers.tracking.framegrid.check_frame_rate`
puts them back on the camera's frame grid. A "normalized" time model (0..1)
cannot be turned into seconds and is refused.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from host.errors import InputError
from host.importers.kinovea.cells import time_cells, value_cell
from host.importers.kinovea.detect import Sniffed
from host.importers.kinovea.timecode import choose_time_column, time_unit_error
from host.importers.kinovea.units import split_unit
from host.importers.tracking.track import Track, as_array


def read(
    path: Path, sniffed: Sniffed, *, frame_rate_hz: float, time_unit: str | None = None
) -> list[Track]:
    """One single-component track per data column."""
    file = str(path)
    header_line, header = sniffed.rows[0]
    body = sniffed.rows[1:]
    time_title = header[0]
    _, unit = split_unit(time_title)
    raw = [(line, cells[0] if cells else "") for line, cells in body]
    if unit is None and time_unit is None:
        column = choose_time_column(
            [c for _, c in raw], unit=None, decimal=sniffed.decimal, frame_rate_hz=frame_rate_hz
        )
        if column.mode == "s":
            values = time_cells(raw, column, file=file, title=time_title)
            normalized = values.size and values.min() >= 0 and values.max() <= 1
            hint = (
                "the time is normalized (0..1); choose the Absolute or Relative time model "
                "in the kinematics dialog and export again"
                if normalized
                else "the time column has no unit; pass --time-unit ms (or s)"
            )
            raise InputError(hint, file=file, line=header_line, column=time_title)
    elif unit is not None and time_unit is None and (msg := time_unit_error(unit)):
        raise InputError(msg, file=file, line=header_line, column=time_title)
    else:
        column = choose_time_column(
            [c for _, c in raw],
            unit=unit,
            decimal=sniffed.decimal,
            frame_rate_hz=frame_rate_hz,
            override=time_unit,
        )
    times = time_cells(raw, column, file=file, title=time_title)
    lines = np.array([line for line, _ in body], dtype=np.int64)
    tracks = []
    for pos, title in enumerate(header[1:], start=1):
        if not title:
            continue
        name, value_unit = split_unit(title)
        values = as_array(
            [
                value_cell(
                    cells[pos] if pos < len(cells) else "",
                    sniffed.decimal,
                    file=file,
                    line=line,
                    column=title,
                )
                for line, cells in body
            ]
        )
        tracks.append(
            Track(
                file=file,
                name=name,
                time_s=times,
                x=values,
                y=None,
                unit=value_unit,
                header_line=header_line,
                lines=lines,
                time_note=column.describe(),
            )
        )
    return tracks
