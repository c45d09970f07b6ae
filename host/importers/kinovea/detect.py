"""Sniff which Kinovea export a file is, and its CSV dialect.

Kinovea writes several kinds of file and the user should not have to say which:

- ``xlsx`` (2023.1+): a ZIP container, trajectory blocks stacked one below the other;
- ``json`` (2023.1+): metadata (capture frame rate) and time series with units;
- ``gnuplot``: ``#Kinovea Trajectory data export`` text (0.9.x and 2025.1+);
- ``msxml`` (0.9.x): the Excel 2003 XML spreadsheet, one table per track;
- ``xhtml`` (0.9.x): the same tables as a web page;
- ``trajectory_csv`` (2023.1+): the raw trajectory CSV, a ``Time`` column then
  ``<object>/<point>/X`` and ``/Y`` columns (also any CSV with ``X``/``Y``
  columns, optionally with units, e.g. ``X (mm)``);
- ``kinematics_csv`` (0.9.x and later): the kinematics dialogs' CSV, a time
  column titled with its unit (``Time (ms)``) then one column per trajectory
  holding one quantity.

The list separator and the decimal mark follow the user's locale (``,`` and
``.`` in English, ``;`` and ``,`` in most of Europe); both are sniffed here so
readers parse cells one way for the whole file.
"""

from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass
from pathlib import Path

from host.errors import InputError
from host.importers.kinovea.numbers import DECIMALS, guess_decimal

KINDS = ("trajectory_csv", "kinematics_csv", "xlsx", "json", "gnuplot", "msxml", "xhtml")
GNUPLOT_MAGIC = "#Kinovea Trajectory data export"
SPREADSHEET_ML = "urn:schemas-microsoft-com:office:spreadsheet"
WHAT_TO_EXPORT = (
    "export from Kinovea 2023.1 or later as CSV, XLSX or JSON (File > Export to "
    "spreadsheet), or from Kinovea 0.9 as Microsoft Excel (MS-XML), XHTML or Gnuplot text"
)
_XY = re.compile(r"^(?:(?P<name>.*)/)?(?P<axis>[XYxy])(?:\s*\((?P<unit>[^()]*)\))?$")


@dataclass(frozen=True)
class Sniffed:
    """What a file is. ``rows`` are (line number, cells) for CSV kinds; ``text`` the
    decoded text of the other text formats."""

    kind: str
    delimiter: str
    decimal: str
    rows: list[tuple[int, list[str]]]
    text: str = ""


def xy_column(title: str) -> tuple[str, str, str | None] | None:
    """``"obj/pt/X"`` -> ``("obj/pt", "X", None)``; ``"Y (mm)"`` -> ``("", "Y", "mm")``."""
    match = _XY.match(title.strip())
    if not match:
        return None
    return (match.group("name") or "").strip(), match.group("axis").upper(), match.group("unit")


def decode(data: bytes, file: str) -> str:
    """Bytes -> text. Kinovea writes UTF-8; a CSV re-saved on Windows may be UTF-16 or cp1252."""
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        return data.decode("utf-16")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        pass
    try:
        return data.decode("cp1252")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        message = "not a text file Kinovea could have written"
        raise InputError(message, file=file, line=line) from None


def _delimiter(header: str) -> str:
    """The list separator, counted outside quotes in the header (which holds no numbers)."""
    counts = {";": 0, "\t": 0, ",": 0}
    quoted = False
    for ch in header:
        if ch == '"':
            quoted = not quoted
        elif not quoted and ch in counts:
            counts[ch] += 1
    for sep in ("\t", ";"):
        if counts[sep]:
            return sep
    return ","


def sniff(path: Path, data: bytes, *, decimal: str | None = None) -> Sniffed:
    """Classify ``data`` (the bytes of ``path``); raises InputError for files we cannot read."""
    file = str(path)
    if decimal is not None and decimal not in DECIMALS:
        raise InputError(f"--decimal must be '.' or ',', got {decimal!r}")
    if data.startswith(b"PK\x03\x04"):
        if b"opendocument" in data[:200] or (b"content.xml" in data and b"xl/" not in data):
            raise InputError(
                f"an OpenDocument spreadsheet (.ods) is not read; {WHAT_TO_EXPORT}", file=file
            )
        return Sniffed("xlsx", "", ".", [])
    if data.startswith(b"\xd0\xcf\x11\xe0"):
        raise InputError(
            f"legacy binary .xls is not something Kinovea writes (was the export re-saved by "
            f"a spreadsheet?); {WHAT_TO_EXPORT}",
            file=file,
        )
    text = decode(data, file)
    head = text.lstrip()[:4000]
    if head.startswith("<"):
        if SPREADSHEET_ML in head:
            return Sniffed("msxml", "", ".", [], text)
        if re.search(r"<(?:html|table|!doctype html)", head, re.IGNORECASE):
            return Sniffed("xhtml", "", decimal or "", [], text)
        what = "a Kinovea annotation file (.kva)" if "KinoveaVideoAnalysis" in head else "XML"
        raise InputError(f"{what} is not an export this reads; {WHAT_TO_EXPORT}", file=file, line=1)
    if head.startswith("{"):
        return Sniffed("json", "", ".", [], text)
    if head.startswith(GNUPLOT_MAGIC):
        return Sniffed("gnuplot", " ", decimal or "", [], text)
    lines = text.splitlines()
    first = next((i for i, raw in enumerate(lines) if raw.strip()), None)
    if first is None:
        raise InputError("empty file: expected a header row", file=file, line=1)
    delimiter = _delimiter(lines[first])
    rows: list[tuple[int, list[str]]] = []
    reader = csv.reader(io.StringIO(text, newline=""), delimiter=delimiter, quotechar='"')
    line = 1
    try:
        for cells in reader:
            if any(c.strip() for c in cells):
                rows.append((line, [c.strip() for c in cells]))
            line = reader.line_num + 1
    except csv.Error as exc:
        raise InputError(f"malformed CSV ({exc})", file=file, line=reader.line_num) from None
    header = rows[0][1]
    if len(rows) < 2:
        raise InputError("no data rows after the header", file=file, line=rows[0][0])
    if decimal is None:
        decimal = guess_decimal((c for _, cells in rows[1:] for c in cells), delimiter)
    if any(xy_column(title) for title in header[1:]):
        kind = "trajectory_csv"
    elif len(header) >= 2:
        kind = "kinematics_csv"
    else:
        raise InputError(
            f"expected a time column and tracked-point columns, found {header!r} "
            f"(list separator {delimiter!r})",
            file=file,
            line=rows[0][0],
        )
    return Sniffed(kind, delimiter, decimal, rows)
