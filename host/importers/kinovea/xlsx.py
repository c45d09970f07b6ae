"""Reader for Kinovea's XLSX export: trajectory blocks stacked down the first sheet.

Layout (Kinovea's "Export to spreadsheet" XLSX, trajectories part): each
trajectory or trackable object is a block of three header rows then data rows,
blocks separated by blank rows:

- row 1: the object's name in column A;
- row 2: the name of each tracked point above its X/Y column pair;
- row 3: ``Time (<unit>)`` in column A, then ``X (<unit>)``, ``Y (<unit>)`` per point;
- then one row per frame: time in A, coordinates beside it.

Other sections Kinovea may put above the blocks (key images, positions,
distances, angles, stopwatches) start with a ``Name`` column and are skipped.
The file is read with the standard library (zipfile + ElementTree); only cell
values are used, never styles or formulas.
"""

from __future__ import annotations

import math
import re
import zipfile
from pathlib import Path, PurePosixPath
from xml.etree import ElementTree as ET

import numpy as np

from host.errors import InputError
from host.importers.kinovea.detect import WHAT_TO_EXPORT, xy_column
from host.importers.kinovea.numbers import guess_decimal, parse_number
from host.importers.kinovea.timecode import TimeUnitError, choose_time_column
from host.importers.kinovea.units import split_unit
from host.importers.tracking.track import Track, as_array

_NS = {
    "m": "http://schemas.openxmlformats.org/spreadsheetml/2006/main",
    "r": "http://schemas.openxmlformats.org/officeDocument/2006/relationships",
    "rel": "http://schemas.openxmlformats.org/package/2006/relationships",
}
_REF = re.compile(r"([A-Z]+)(\d+)")

Cell = str | float
Grid = dict[int, dict[int, Cell]]


def column_letters(index: int) -> str:
    """1 -> A, 27 -> AA (for messages that name a cell)."""
    out = ""
    while index:
        index, rem = divmod(index - 1, 26)
        out = chr(65 + rem) + out
    return out


def _column_index(letters: str) -> int:
    value = 0
    for ch in letters:
        value = value * 26 + ord(ch) - 64
    return value


def _text(node: ET.Element | None) -> str:
    """All text of a shared or inline string (rich text runs are concatenated)."""
    if node is None:
        return ""
    return "".join(t.text or "" for t in node.iter(f"{{{_NS['m']}}}t"))


def read_grid(path: Path) -> tuple[str, Grid]:
    """(sheet name, {row: {column: value}}) of the workbook's first sheet."""
    file = str(path)
    try:
        with zipfile.ZipFile(path) as zf:
            names = set(zf.namelist())
            if "xl/workbook.xml" not in names:
                kind = "an OpenDocument spreadsheet" if "content.xml" in names else "a ZIP file"
                raise InputError(
                    f"expected an XLSX workbook, found {kind}; {WHAT_TO_EXPORT}", file=file
                )
            workbook = ET.fromstring(zf.read("xl/workbook.xml"))
            sheet = workbook.find("m:sheets/m:sheet", _NS)
            if sheet is None:
                raise InputError("the workbook has no sheet", file=file)
            sheet_name = sheet.get("name", "Sheet1")
            target = _sheet_target(zf, names, sheet.get(f"{{{_NS['r']}}}id"))
            shared: list[str] = []
            if "xl/sharedStrings.xml" in names:
                root = ET.fromstring(zf.read("xl/sharedStrings.xml"))
                shared = [_text(si) for si in root.findall("m:si", _NS)]
            sheet_xml = ET.fromstring(zf.read(target))
    except zipfile.BadZipFile as exc:
        raise InputError(f"not a readable XLSX file ({exc})", file=file) from None
    except ET.ParseError as exc:
        raise InputError(f"damaged XLSX file (bad XML: {exc})", file=file) from None
    except KeyError as exc:
        raise InputError(f"damaged XLSX file (missing part {exc})", file=file) from None
    return sheet_name, _cells(sheet_xml, shared, file)


def _sheet_target(zf: zipfile.ZipFile, names: set[str], rel_id: str | None) -> str:
    """The first sheet's part name, through the workbook's relationships when present."""
    if rel_id and "xl/_rels/workbook.xml.rels" in names:
        rels = ET.fromstring(zf.read("xl/_rels/workbook.xml.rels"))
        for rel in rels.findall("rel:Relationship", _NS):
            if rel.get("Id") == rel_id:
                target = rel.get("Target", "")
                if target.startswith("/"):
                    return target.lstrip("/")
                return str(PurePosixPath("xl") / target)
    return "xl/worksheets/sheet1.xml"


def _cells(sheet: ET.Element, shared: list[str], file: str) -> Grid:
    grid: Grid = {}
    row_number = 0
    for row in sheet.iter(f"{{{_NS['m']}}}row"):
        row_number = int(row.get("r", row_number + 1))
        col_number = 0
        for c in row.findall("m:c", _NS):
            ref = c.get("r")
            match = _REF.fullmatch(ref) if ref else None
            col_number = _column_index(match.group(1)) if match else col_number + 1
            kind = c.get("t", "n")
            v = c.find("m:v", _NS)
            value: Cell | None
            if kind == "s":
                try:
                    value = shared[int(v.text or "")] if v is not None else ""
                except (ValueError, IndexError):
                    raise InputError(
                        "damaged XLSX file (bad shared-string index)",
                        file=file,
                        line=row_number,
                        column=column_letters(col_number),
                    ) from None
            elif kind == "inlineStr":
                value = _text(c.find("m:is", _NS))
            elif kind in ("str", "e"):
                value = v.text or "" if v is not None else ""
            elif v is None or v.text is None:
                value = None
            elif kind == "b":
                value = v.text
            else:
                try:
                    value = float(v.text)
                except ValueError:
                    value = v.text
            if value is not None and value != "":
                grid.setdefault(row_number, {})[col_number] = value
    return grid


def _is_time_header(cell: Cell | None) -> bool:
    return isinstance(cell, str) and split_unit(cell)[0].casefold() in ("time", "temps", "zeit")


def read(path: Path, *, frame_rate_hz: float, time_unit: str | None = None) -> list[Track]:
    """Every X/Y point of every trajectory block, named ``<object>/<point>``."""
    file = str(path)
    _, grid = read_grid(path)
    tracks: list[Track] = []
    for header_row in sorted(grid):
        row = grid[header_row]
        if not _is_time_header(row.get(1)):
            continue
        pairs = [(c, xy_column(v)) for c, v in sorted(row.items()) if c > 1 and isinstance(v, str)]
        pairs = [(c, p) for c, p in pairs if p is not None]
        if not pairs:
            continue
        tracks.extend(_block(file, grid, header_row, pairs, frame_rate_hz, time_unit))
    if not tracks:
        raise InputError(
            "no trajectory block found (expected a 'Time (unit)' header row with X/Y columns "
            "below an object name and point names)",
            file=file,
        )
    return tracks


def _block(
    file: str,
    grid: Grid,
    header_row: int,
    pairs: list[tuple[int, tuple[str, str, str | None]]],
    frame_rate_hz: float,
    time_unit: str | None,
) -> list[Track]:
    row = grid[header_row]
    object_name = str(grid.get(header_row - 2, {}).get(1, "")).strip() or f"block@{header_row}"
    point_row = grid.get(header_row - 1, {})
    time_title = str(row[1])
    _, unit = split_unit(time_title)
    data_rows = []
    r = header_row + 1
    while r in grid:  # a block ends at the first empty row
        if 1 not in grid[r]:
            raise InputError(
                "empty time cell: every exported frame needs a time",
                file=file,
                line=r,
                column=f"A{r} {time_title}",
            )
        data_rows.append(r)
        r += 1
    if not data_rows:
        raise InputError(
            f"trajectory block {object_name!r} has no data rows", file=file, line=header_row
        )
    strings = [_as_text(grid[r][1]) for r in data_rows]
    text_cells = [grid[r][1] for r in data_rows if isinstance(grid[r][1], str)]
    decimal = guess_decimal([str(c) for c in text_cells], ";") if text_cells else "."
    strings = [
        s.replace(".", decimal) if not isinstance(grid[r][1], str) else s
        for r, s in zip(data_rows, strings, strict=True)
    ]
    try:
        column = choose_time_column(
            strings, unit=unit, decimal=decimal, frame_rate_hz=frame_rate_hz, override=time_unit
        )
    except TimeUnitError as exc:
        raise InputError(str(exc), file=file, line=header_row, column=time_title) from None
    times = []
    for r, cell in zip(data_rows, strings, strict=True):
        try:
            times.append(column.parse(cell))
        except ValueError as exc:
            raise InputError(str(exc), file=file, line=r, column=f"A{r} {time_title}") from None

    by_point: dict[str, dict[str, tuple[int, str | None]]] = {}
    last_point = ""
    for col, (name, axis, axis_unit) in pairs:
        point = str(point_row.get(col, "")).strip() or name or last_point
        if axis == "X":
            point = str(point_row.get(col, "")).strip() or name or column_letters(col)
            last_point = point
        elif not str(point_row.get(col, "")).strip():
            point = last_point  # the point name is merged over its X and Y cells
        by_point.setdefault(point, {})[axis] = (col, axis_unit)

    tracks = []
    for point, axes in by_point.items():
        units = {u for _, u in axes.values()}
        if len(units) > 1:
            raise InputError(
                f"X and Y of {point!r} have different units", file=file, line=header_row
            )
        coords = {}
        for axis, (col, _) in axes.items():
            values = []
            for r in data_rows:
                cell = grid[r].get(col)
                values.append(_number(cell, file, r, col, str(row[col])))
            coords[axis] = as_array(values)
        x = coords.get("X", coords.get("Y"))
        y = coords.get("Y") if "X" in coords else None
        name = f"{object_name}/{point}" if point else object_name
        tracks.append(
            Track(
                file=file,
                name=name,
                time_s=as_array(times),
                x=x,  # type: ignore[arg-type]
                y=y,
                unit=units.pop(),
                header_line=header_row,
                lines=np.array(data_rows, dtype=np.int64),
                time_note=column.note,
            )
        )
    return tracks


def _as_text(cell: Cell) -> str:
    """A cell as the text a CSV would hold: whole numbers without a fraction."""
    if isinstance(cell, str):
        return cell
    return str(int(cell)) if cell.is_integer() else repr(cell)


def _number(cell: Cell | None, file: str, row: int, col: int, title: str) -> float:
    """A coordinate cell: missing or NaN -> NaN (dropped frame); text is parsed leniently."""
    if cell is None:
        return math.nan
    if isinstance(cell, float):
        return cell if math.isfinite(cell) else math.nan
    text = cell.strip()
    if text == "" or text.casefold() == "nan":
        return math.nan
    for decimal in (".", ","):
        try:
            return parse_number(text, decimal)
        except ValueError:
            continue
    raise InputError(
        f"expected a number, got {cell!r}",
        file=file,
        line=row,
        column=f"{column_letters(col)}{row} {title}",
    )
