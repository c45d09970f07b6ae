"""Reader for Kinovea 0.9's *Export to spreadsheet > XHTML*: the track tables as a web page.

One ``<table>`` per track (:mod:`host.importers.kinovea.tables09`). Unlike the
MS-XML export, coordinates use the locale's decimal mark (``847,00``), so the
mark is guessed per table (``--decimal`` overrides). The page is HTML, not XML
(``<br>`` is not closed), so it is read with the standard library's HTML parser;
messages name the line of the page where a row starts.
"""

from __future__ import annotations

from html.parser import HTMLParser
from pathlib import Path

from host.importers.kinovea.tables09 import Rows, tracks_from_rows
from host.importers.tracking.track import Track


class _Tables(HTMLParser):
    """Collects every table row as (line of its <tr>, cell texts)."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.rows: Rows = []
        self._cells: list[str] | None = None
        self._cell: list[str] | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag == "tr":
            self._end_row()
            self._cells = []
            self.rows.append((self.getpos()[0], self._cells))
        elif tag in ("td", "th") and self._cells is not None:
            self._end_cell()
            self._cell = []
        elif tag == "table":
            self._end_row()
            self.rows.append((self.getpos()[0], []))  # a table boundary ends a track table

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th"):
            self._end_cell()
        elif tag in ("tr", "table"):
            self._end_row()

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell.append(data)

    def _end_cell(self) -> None:
        if self._cell is not None and self._cells is not None:
            self._cells.append(" ".join("".join(self._cell).split()))
        self._cell = None

    def _end_row(self) -> None:
        self._end_cell()
        self._cells = None


def read(
    path: Path,
    text: str,
    *,
    frame_rate_hz: float,
    time_unit: str | None = None,
    decimal: str | None = None,
) -> list[Track]:
    """Every track table of a Kinovea 0.9 XHTML export."""
    parser = _Tables()
    parser.feed(text)
    parser.close()
    return tracks_from_rows(
        parser.rows,
        file=str(path),
        frame_rate_hz=frame_rate_hz,
        time_unit=time_unit,
        decimal=decimal,
    )
