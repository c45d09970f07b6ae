"""Reader for Kinovea's trajectory CSV: ``Time`` then ``<object>/<point>/X``, ``/Y`` columns.

Kinovea (2023.1 and later, *Export to spreadsheet > CSV*) builds one table for
all trajectories, indexed by the union of their time stamps, so a point that was
not tracked at some time has empty cells there. Those frames are kept as NaN
here and dropped (and counted) later; they are never read as zero. Cells are
quoted and use the locale's separators (sniffed by
:mod:`host.importers.kinovea.detect`). The ``Time`` title names no unit: the
unit follows Kinovea's time-code preference and is inferred from the spacing
(:func:`host.importers.kinovea.timecode.infer_unit`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from host.errors import InputError
from host.importers.kinovea.cells import time_column, value_cell
from host.importers.kinovea.detect import Sniffed, xy_column
from host.importers.kinovea.units import time_title_unit
from host.importers.tracking.track import Track, as_array


def read(
    path: Path, sniffed: Sniffed, *, frame_rate_hz: float, time_unit: str | None = None
) -> list[Track]:
    """All tracked points of a trajectory CSV, in header order."""
    file = str(path)
    header_line, header = sniffed.rows[0]
    body = sniffed.rows[1:]
    time_title = header[0]
    for line, cells in body:
        if len(cells) > len(header) and any(cells[len(header) :]):
            raise InputError(
                f"expected {len(header)} cells as in the header, found {len(cells)}",
                file=file,
                line=line,
            )
    times, column = time_column(
        [(line, cells[0] if cells else "") for line, cells in body],
        title=time_title,
        unit=time_title_unit(time_title),
        decimal=sniffed.decimal,
        frame_rate_hz=frame_rate_hz,
        override=time_unit,
        file=file,
        header_line=header_line,
    )
    lines = np.array([line for line, _ in body], dtype=np.int64)

    groups: dict[str, dict[str, tuple[int, str | None]]] = {}
    for pos, title in enumerate(header[1:], start=1):
        parsed = xy_column(title)
        if parsed is None:
            continue
        name, axis, axis_unit = parsed
        group = groups.setdefault(name or "track", {})
        if axis in group:
            raise InputError(
                "column appears twice in the header", file=file, line=header_line, column=title
            )
        group[axis] = (pos, axis_unit)

    tracks = []
    for name, group in groups.items():
        units = {u for _, u in group.values()}
        if len(units) > 1:
            raise InputError(
                f"X and Y of {name!r} have different units ({', '.join(map(str, units))})",
                file=file,
                line=header_line,
            )
        coords = {}
        for axis, (pos, _) in group.items():
            title = header[pos]
            coords[axis] = as_array(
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
        x = coords.get("X", coords.get("Y"))
        y = coords.get("Y") if "X" in coords else None
        tracks.append(
            Track(
                file=file,
                name=name,
                time_s=times,
                x=x,  # type: ignore[arg-type]
                y=y,
                unit=units.pop(),
                header_line=header_line,
                lines=lines,
                time_note=column.note,
            )
        )
    return tracks
