"""Reader for Kinovea's Gnuplot text export (*Export to spreadsheet > Gnuplot / TXT*).

Both versions start ``#Kinovea Trajectory data export`` then ``#T X Y`` and write
space-separated rows ``time x y``, one block per trajectory:

- **0.9.x**: blocks separated by blank lines and not named; the time is the
  time-code text (``0:00:00:03``); coordinates in the locale's decimal mark.
- **2025.1+**: each block starts ``# <name>``; the time is a number in the
  time-code preference without a unit (as in the trajectory CSV); a tracked
  object with several points writes an x y pair per point; a point not tracked
  in a frame reads ``NaN`` (kept as a dropped frame, never zero).

The decimal mark is guessed from the coordinates (``--decimal`` overrides);
the time unit of numeric times is inferred from their spacing.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from host.errors import InputError
from host.importers.kinovea.cells import time_column, value_cell
from host.importers.kinovea.numbers import guess_decimal
from host.importers.tracking.track import Track, as_array

Block = tuple[str, int, list[tuple[int, list[str]]]]  # name, line of its start, rows


def _blocks(text: str, file: str) -> list[Block]:
    blocks: list[Block] = []
    current: Block | None = None
    named = False
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if number <= 2 or (line.startswith("#") and not line.startswith("# ")):
            continue  # the two header lines (and any other '#...' comment)
        if line.startswith("# "):
            current, named = (line[2:].strip() or f"track@{number}", number, []), True
            blocks.append(current)
        elif not line:
            if current is not None and not named:
                current = None  # 0.9: blank lines end an unnamed block
        else:
            if current is None:
                current, named = (f"track {len(blocks) + 1}", number, []), False
                blocks.append(current)
            current[2].append((number, line.split()))
    blocks = [b for b in blocks if b[2]]
    if not blocks:
        raise InputError("no trajectory rows after the '#T X Y' header", file=file, line=2)
    return blocks


def read(
    path: Path,
    text: str,
    *,
    frame_rate_hz: float,
    time_unit: str | None = None,
    decimal: str | None = None,
) -> list[Track]:
    """Every point of every block, named ``<block>`` (one point) or ``<block>/<k>``."""
    file = str(path)
    blocks = _blocks(text, file)
    if decimal is None:
        decimal = guess_decimal(
            [c for _, _, rows in blocks for _, cells in rows for c in cells[1:] if c != "NaN"],
            " ",
        )
    tracks: list[Track] = []
    for name, start, rows in blocks:
        width = len(rows[0][1])
        if width < 3 or width % 2 == 0:
            raise InputError(
                f"expected a time then x y pairs, found {width} values",
                file=file,
                line=rows[0][0],
            )
        for number, cells in rows:
            if len(cells) != width:
                raise InputError(
                    f"expected {width} values as in the block's first row, found {len(cells)}",
                    file=file,
                    line=number,
                )
        times, column = time_column(
            [(n, cells[0]) for n, cells in rows],
            title="T",
            unit=None,
            decimal=decimal,
            frame_rate_hz=frame_rate_hz,
            override=time_unit,
            file=file,
            header_line=start,
            legacy=True,
        )
        lines = np.array([n for n, _ in rows], dtype=np.int64)
        points = (width - 1) // 2
        for k in range(points):
            tracks.append(
                Track(
                    file=file,
                    name=name if points == 1 else f"{name}/{k + 1}",
                    time_s=times,
                    x=_coordinate(rows, 1 + 2 * k, "X", decimal, file),
                    y=_coordinate(rows, 2 + 2 * k, "Y", decimal, file),
                    unit=None,
                    header_line=start,
                    lines=lines,
                    time_note=column.note,
                )
            )
    return tracks


def _coordinate(
    rows: list[tuple[int, list[str]]], col: int, title: str, decimal: str, file: str
) -> np.ndarray:
    """One coordinate column; ``NaN`` is a frame where the point was not tracked."""
    return as_array(
        [
            float("nan")
            if cells[col] == "NaN"
            else value_cell(cells[col], decimal, file=file, line=n, column=title)
            for n, cells in rows
        ]
    )
