"""Reader for Kinovea 0.9's *Export to spreadsheet > Microsoft Excel (MS-XML)*.

An Excel 2003 XML workbook (``urn:schemas-microsoft-com:office:spreadsheet``):
one worksheet whose rows hold Kinovea 0.9's track tables
(:mod:`host.importers.kinovea.tables09`). Coordinates are written with a point
as decimal mark whatever the locale (Kinovea's "invariant" values); times are
text in the time-code preference. Rows may skip ahead (``ss:Index``), as Excel
itself writes when a file is re-saved; row numbers in messages follow that.
"""

from __future__ import annotations

from pathlib import Path
from xml.etree import ElementTree as ET

from host.errors import InputError
from host.importers.kinovea.detect import SPREADSHEET_ML
from host.importers.kinovea.tables09 import Rows, tracks_from_rows
from host.importers.tracking.track import Track

_SS = f"{{{SPREADSHEET_ML}}}"


def rows_of(text: str, file: str) -> Rows:
    """(sheet row number, cell texts) of the workbook's first worksheet."""
    try:
        root = ET.fromstring(text.encode("utf-8"))
    except ET.ParseError as exc:
        raise InputError(f"damaged Excel 2003 XML (bad XML: {exc})", file=file) from None
    sheet = root.find(f"{_SS}Worksheet")
    table = sheet.find(f"{_SS}Table") if sheet is not None else None
    if table is None:
        raise InputError("the Excel 2003 XML workbook has no worksheet table", file=file)
    rows: Rows = []
    number = 0
    for row in table.findall(f"{_SS}Row"):
        number = int(row.get(f"{_SS}Index", number + 1))
        cells: list[str] = []
        for cell in row.findall(f"{_SS}Cell"):
            index = int(cell.get(f"{_SS}Index", len(cells) + 1))
            cells.extend([""] * (index - 1 - len(cells)))
            data = cell.find(f"{_SS}Data")
            cells.append("".join(data.itertext()).strip() if data is not None else "")
        rows.append((number, cells))
    return rows


def read(
    path: Path, text: str, *, frame_rate_hz: float, time_unit: str | None = None
) -> list[Track]:
    """Every track table of a Kinovea 0.9 MS-XML export."""
    file = str(path)
    return tracks_from_rows(
        rows_of(text, file),
        file=file,
        frame_rate_hz=frame_rate_hz,
        time_unit=time_unit,
        decimal=".",
    )
