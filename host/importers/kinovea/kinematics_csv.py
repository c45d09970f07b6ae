"""Reader for the CSV of Kinovea's kinematics dialogs (Tools > Linear kinematics, ...).

Layout: the first column is time, titled with its unit in the user's language
(``Time (ms)``, ``Время (мс)``, ``时间(毫秒)``), then one column per selected
trajectory, titled with the trajectory's name, holding the one quantity the
dialog was showing. The file never says which quantity that was, and the
dialog opens on linear speed (Kinovea 0.9.5 to today), so a speed, distance,
acceleration or angle export looks exactly like a position export. The user
must therefore name it (``--quantity horizontal-position|vertical-position``);
nothing else is a displacement. The quantity's unit is not in the file either
(``--calibrated`` or ``--scale-mm-per-unit``). Kinovea rounds these times to
whole milliseconds; :func:`host.importers.tracking.framegrid.check_frame_rate`
puts them back on the camera's frame grid. A "normalized" time model (0..1)
cannot be turned into seconds and is refused.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from host.errors import InputError
from host.importers.kinovea.cells import time_column, value_cell
from host.importers.kinovea.choices import QUANTITIES
from host.importers.kinovea.detect import Sniffed
from host.importers.kinovea.numbers import parse_number
from host.importers.kinovea.units import split_unit, time_title_unit
from host.importers.tracking.track import Track, as_array

QUANTITY_MESSAGE = (
    "a kinematics-dialog CSV does not say which quantity it holds, and the dialog "
    "exports whatever it shows (linear speed unless changed), so a speed, distance, "
    "acceleration or angle export reads like a position; if you exported the Horizontal "
    "or Vertical position, pass --quantity horizontal-position or --quantity "
    "vertical-position, otherwise choose one of those in the dialog and export again"
)


def read(
    path: Path,
    sniffed: Sniffed,
    *,
    frame_rate_hz: float,
    time_unit: str | None = None,
    quantity: str | None = None,
) -> list[Track]:
    """One single-component track per data column."""
    file = str(path)
    header_line, header = sniffed.rows[0]
    if quantity is None:
        raise InputError(QUANTITY_MESSAGE, file=file, line=header_line)
    if quantity not in QUANTITIES:
        raise InputError(f"--quantity must be one of {', '.join(QUANTITIES)}, got {quantity!r}")
    body = sniffed.rows[1:]
    time_title = header[0]
    unit = time_title_unit(time_title)
    raw = [(line, cells[0] if cells else "") for line, cells in body]
    if unit is None and time_unit is None and _normalized(raw, sniffed.decimal):
        raise InputError(
            "the time is normalized (0..1); choose the Absolute or Relative time model "
            "in the kinematics dialog and export again",
            file=file,
            line=header_line,
            column=time_title,
        )
    times, column = time_column(
        raw,
        title=time_title,
        unit=unit,
        decimal=sniffed.decimal,
        frame_rate_hz=frame_rate_hz,
        override=time_unit,
        file=file,
        header_line=header_line,
    )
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
                time_note=column.note,
                component=f"{QUANTITIES[quantity]} (--quantity)",
            )
        )
    return tracks


def _normalized(raw: list[tuple[int, str]], decimal: str) -> bool:
    """A time column running from 0 to 1 (the dialog's Normalized time model)."""
    try:
        values = [parse_number(c, decimal) for _, c in raw if c.strip()]
    except ValueError:
        return False
    return bool(values) and min(values) >= 0 and max(values) <= 1 and max(values) > 0
