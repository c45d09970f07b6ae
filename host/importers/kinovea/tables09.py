"""Kinovea 0.9's track tables, shared by its Excel 2003 XML and XHTML exports.

Kinovea 0.9.x *File > Export to spreadsheet* converts the annotations to a
table per track, the same in both formats (only the cell syntax differs):

- a title row ``Track``;
- ``Label :`` (``Label:`` in XHTML) and the track's name;
- ``Coords (x,y:<unit>; t:time)`` (``Coordinates (x,y: <unit>; t: time)``);
- the column titles ``x``, ``y``, ``t``;
- one row per tracked frame: x, y, and the time as text in the time-code
  preference (``0:00:05:60``, a frame number, milliseconds, ...).

Key images, stopwatches and measured lines come first in tables of their own
and are skipped. Rows reach this module as (row number, cell texts).
"""

from __future__ import annotations

import re

import numpy as np

from host.errors import InputError
from host.importers.kinovea.cells import time_column, value_cell
from host.importers.kinovea.numbers import guess_decimal
from host.importers.tracking.track import Track, as_array

_COORDS = re.compile(r"\(\s*x\s*,\s*y\s*:\s*(?P<unit>[^;]*?)\s*;\s*t\s*:\s*time\s*\)", re.I)

Rows = list[tuple[int, list[str]]]


def tracks_from_rows(
    rows: Rows,
    *,
    file: str,
    frame_rate_hz: float,
    time_unit: str | None,
    decimal: str | None,
) -> list[Track]:
    """Every track table in ``rows``. ``decimal`` None: guessed from each table's cells."""
    tracks: list[Track] = []
    names: dict[str, int] = {}
    for i, (_, cells) in enumerate(rows):
        match = next((m for c in cells if (m := _COORDS.search(c))), None)
        if match is None:
            continue
        label = _label(rows, i)
        names[label] = names.get(label, 0) + 1
        name = label if names[label] == 1 else f"{label} ({names[label]})"
        tracks.append(
            _table(rows, i, name, match["unit"] or None, file, frame_rate_hz, time_unit, decimal)
        )
    if not tracks:
        raise InputError(
            "no track table found (expected a 'Coords (x,y:unit; t:time)' row above x, y, t "
            "columns, as Kinovea 0.9 writes)",
            file=file,
        )
    return tracks


def _label(rows: Rows, i: int) -> str:
    """The track's name from the ``Label :`` row just above its coordinates title."""
    if i > 0:
        cells = [c for c in rows[i - 1][1] if c.strip()]
        if len(cells) >= 2 and cells[0].strip().rstrip(":").strip().casefold() == "label":
            return cells[1].strip()
    return f"track@{rows[i][0]}"


def _table(
    rows: Rows,
    i: int,
    name: str,
    unit: str | None,
    file: str,
    frame_rate_hz: float,
    time_unit: str | None,
    decimal: str | None,
) -> Track:
    title_row, _ = rows[i]
    if i + 1 >= len(rows) or [c.strip().casefold() for c in rows[i + 1][1][:3]] != ["x", "y", "t"]:
        raise InputError(
            "expected the column titles x, y, t below the coordinates title",
            file=file,
            line=rows[i + 1][0] if i + 1 < len(rows) else title_row,
        )
    data: Rows = []
    for row_number, cells in rows[i + 2 :]:
        filled = [c for c in cells if c.strip()]
        if len(filled) < 3:
            break  # an empty row or the next table's title ends this table
        data.append((row_number, cells))
    if not data:
        raise InputError(f"track {name!r} has no data rows", file=file, line=title_row)
    if decimal is None:
        decimal = guess_decimal([c for _, cells in data for c in cells[:2]], ";")
    times, column = time_column(
        [(r, cells[2]) for r, cells in data],
        title="t",
        unit=None,
        decimal=decimal,
        frame_rate_hz=frame_rate_hz,
        override=time_unit,
        file=file,
        header_line=rows[i + 1][0],
        legacy=True,
    )
    x = as_array([value_cell(c[0], decimal, file=file, line=r, column="x") for r, c in data])
    y = as_array([value_cell(c[1], decimal, file=file, line=r, column="y") for r, c in data])
    return Track(
        file=file,
        name=name,
        time_s=times,
        x=x,
        y=y,
        unit=unit,
        header_line=title_row,
        lines=np.array([r for r, _ in data], dtype=np.int64),
        time_note=column.note,
    )
