"""Kinovea's CSV cells: a coordinate in the file's locale, a time in the file's time code.

Kept apart from the readers so every CSV-shaped export parses cells one way and
names the same file, line and column when a cell is bad.
"""

from __future__ import annotations

from host.errors import InputError
from host.importers.kinovea.numbers import parse_number
from host.importers.kinovea.timecode import TimeColumn, TimeUnitError, choose_time_column
from host.importers.tracking.track import FloatArray, as_array


def value_cell(cell: str, decimal: str, *, file: str, line: int, column: str) -> float:
    """One coordinate cell: empty -> NaN (a dropped frame), else a locale number."""
    if cell.strip() == "":
        return float("nan")
    try:
        return parse_number(cell, decimal)
    except ValueError as exc:
        raise InputError(str(exc), file=file, line=line, column=column) from None


def time_cells(
    cells: list[tuple[int, str]], column: TimeColumn, *, file: str, title: str
) -> FloatArray:
    """Parse (line, cell) pairs of a time column with a :class:`TimeColumn`; empty is an error."""
    out = []
    for line, cell in cells:
        if cell.strip() == "":
            raise InputError(
                "empty time cell: every exported frame needs a time",
                file=file,
                line=line,
                column=title,
            )
        try:
            out.append(column.parse(cell))
        except ValueError as exc:
            raise InputError(str(exc), file=file, line=line, column=title) from None
    return as_array(out)


def time_column(
    raw: list[tuple[int, str]],
    *,
    title: str,
    unit: str | None,
    decimal: str,
    frame_rate_hz: float,
    override: str | None,
    file: str,
    header_line: int,
    legacy: bool = False,
) -> tuple[FloatArray, TimeColumn]:
    """Decide how a time column reads (:func:`choose_time_column`) and parse it.

    An undecidable unit is reported against the column's title in the header row;
    a bad cell against its own line.
    """
    try:
        column = choose_time_column(
            [c for _, c in raw],
            unit=unit,
            decimal=decimal,
            frame_rate_hz=frame_rate_hz,
            override=override,
            legacy=legacy,
        )
    except TimeUnitError as exc:
        raise InputError(str(exc), file=file, line=header_line, column=title) from None
    return time_cells(raw, column, file=file, title=title), column
