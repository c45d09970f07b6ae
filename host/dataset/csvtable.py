"""A lenient-in-form, strict-in-content CSV reader for dataset files.

Lenient about what is harmless: column order, extra columns, blank lines, CRLF or
CR line ends, a UTF-8 byte-order mark, blanks around cells, header case.
Strict about what is wrong: every problem raises one :class:`InputError` that
names the file, the line and the column and what was expected.
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass
from pathlib import Path

from host.errors import InputError

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_NONFINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)


@dataclass(frozen=True)
class Column:
    """What one column must hold.

    ``kind`` is ``"float"``, ``"int"`` (a whole number, ``3`` or ``3.0``) or ``"str"``.
    An optional column may be absent or have empty cells (read as ``None``).
    """

    name: str
    kind: str = "float"
    required: bool = True


@dataclass(frozen=True)
class Table:
    """Parsed cells by column name, with each row's physical line number."""

    file: str
    columns: dict[str, list[object]]
    lines: list[int]
    present: frozenset[str]

    def __len__(self) -> int:
        return len(self.lines)

    def error(self, row: int, column: str | None, message: str) -> InputError:
        """An InputError pointing at data row ``row`` (0-based) of this table."""
        return InputError(message, file=self.file, line=self.lines[row], column=column)


def read_text(path: Path) -> str:
    """Read a dataset file as text, with the contract's errors for missing or binary files."""
    if not path.exists():
        raise InputError("missing file (the dataset contract requires it)", file=path)
    if path.is_dir():
        raise InputError("expected a file, found a directory", file=path)
    data = path.read_bytes()
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise InputError(
            f"not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})",
            file=path,
            line=line,
        ) from None


def parse_number(text: str, kind: str) -> float | int:
    """Parse one numeric cell; raises ValueError with the expectation on failure."""
    if _NONFINITE.fullmatch(text):
        raise ValueError(
            f"expected a finite number, got {text!r} (NaN and infinity are not allowed)"
        )
    if not _NUMBER.fullmatch(text):
        noun = "a whole number" if kind == "int" else "a number"
        raise ValueError(f"expected {noun}, got {text!r}")
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"expected a finite number, got {text!r}")
    if kind == "int":
        if value != int(value):
            raise ValueError(f"expected a whole number, got {text!r}")
        if abs(value) >= 2.0**53:
            # Beyond this, floats no longer hold every whole number and int64 arrays overflow.
            raise ValueError(f"expected a whole number below 2**53, got {text!r}")
        return int(value)
    return value


def read_table(
    path: Path, columns: list[Column], *, label: str | None = None, allow_empty: bool = False
) -> Table:
    """Read ``path`` and return the cells of ``columns``, checked for type.

    ``label`` is the name used in messages (defaults to the file name);
    ``allow_empty`` accepts a header with no data rows (an empty table). Cells are
    parsed a whole column at a time (a contraction file has ~10^5 cells); only a
    column that fails the fast path is re-read cell by cell to name the first bad
    one, and the error reported is always the first one in file order.
    """
    name = label or path.name
    text = read_text(path)
    rows = csv.reader(io.StringIO(text, newline=""))
    header: list[str] | None = None
    header_line = 0
    index: dict[str, int] = {}
    body: list[list[str]] = []
    lines: list[int] = []
    first_error: tuple[int, InputError] | None = None
    unterminated_last = 0 if text.endswith(("\n", "\r")) else _last_line(text)
    row_start = 1
    quoted = '"' in text  # only a quote can make a cell span lines
    try:
        for row in rows:
            start, row_start = row_start, rows.line_num + 1
            cells = [c.strip() for c in row]
            if quoted and first_error is None:
                _check_quotes(cells, header, name, start, rows.line_num)
            if not any(cells):
                continue
            if header is None:
                header, header_line = [c.lower() for c in cells], rows.line_num
                index = _index_header(header, columns, name, header_line)
                continue
            line = rows.line_num
            if first_error is None:
                problem = _row_shape_problem(cells, len(header), line == unterminated_last)
                if problem:
                    first_error = (len(body), InputError(problem, file=name, line=line))
            body.append(cells)
            lines.append(line)
    except csv.Error as exc:
        raise InputError(f"malformed CSV ({exc})", file=name, line=rows.line_num) from None
    if header is None:
        raise InputError("empty file: expected a header row", file=name, line=1)
    if not lines and not allow_empty:
        raise InputError("no data rows after the header", file=name, line=header_line)
    out: dict[str, list[object]] = {}
    for col in columns:
        pos = index.get(col.name)
        if pos is None:
            out[col.name] = [None] * len(body)
            continue
        cells = [r[pos] if pos < len(r) else "" for r in body]
        parsed = _parse_column_fast(cells, col)
        if parsed is None:
            bad, error = _first_bad_cell(cells, col, name, lines)
            if first_error is None or bad < first_error[0]:
                first_error = (bad, error)
            continue
        out[col.name] = parsed
    if first_error is not None:
        raise first_error[1]
    return Table(name, out, lines, frozenset(index))


def _check_quotes(
    cells: list[str], header: list[str] | None, name: str, start: int, end: int
) -> None:
    """A cell spanning lines is an unbalanced quote: name where it opened.

    No contract field may hold a line break, so a quoted cell that runs on past
    its line means its closing quote is missing. The csv module would then read
    the rest of the file as that one cell and report its *end*; the useful place
    is the line where the quote opened.
    """
    for i, cell in enumerate(cells):
        if "\n" in cell or "\r" in cell:
            column = header[i] if header is not None and i < len(header) else None
            raise InputError(
                f"unbalanced quote: a quoted cell opens here and runs on to line {end}",
                file=name,
                line=start,
                column=column,
            )


def _row_shape_problem(cells: list[str], width: int, last_unterminated: bool) -> str | None:
    """Why a row's cell count is wrong, or None.

    A short final row with no line end is a file cut mid-write (a lost write, a
    full disk): reject it even when only optional cells are gone. Short rows
    elsewhere are lenient form (absent optional cells).
    """
    if len(cells) < width and last_unterminated:
        return (
            f"truncated row: expected {width} cells as in the header, "
            f"found {len(cells)} and no line end (file cut short?)"
        )
    if len(cells) > width and any(cells[width:]):
        return f"expected {width} cells as in the header, found {len(cells)}"
    return None


def _parse_column_fast(cells: list[str], col: Column) -> list[object] | None:
    """Parse a whole column when every cell is plainly valid; None sends it to the slow path."""
    if col.kind == "str":
        if col.required and "" in cells:
            return None
        return [c or None for c in cells]
    filled = [c for c in cells if c]
    if len(filled) != len(cells) and col.required:
        return None
    try:
        values = list(map(float, filled))
    except ValueError:
        return None
    if "_" in "".join(filled) or not all(map(math.isfinite, values)):
        return None  # float() accepts digit underscores and nan/inf: let the slow path refuse them
    if col.kind == "int":
        if not all(v.is_integer() and abs(v) < 2.0**53 for v in values):
            return None
        values = [int(v) for v in values]  # type: ignore[misc]
    if len(filled) == len(cells):
        return values  # type: ignore[return-value]
    it = iter(values)
    return [next(it) if c else None for c in cells]


def _first_bad_cell(
    cells: list[str], col: Column, name: str, lines: list[int]
) -> tuple[int, InputError]:
    """Index and error of the first cell of a column that does not parse."""
    for row, cell in enumerate(cells):
        try:
            _parse_cell(cell, col, name, lines[row])
        except InputError as exc:
            return row, exc
    raise AssertionError("fast path rejected a column the slow path accepts")  # pragma: no cover


def _last_line(text: str) -> int:
    """Physical number of the last line, counting CR, LF and CRLF as one end each."""
    return len(text.replace("\r\n", "\n").replace("\r", "\n").split("\n"))


def _index_header(header: list[str], columns: list[Column], name: str, line: int) -> dict[str, int]:
    seen: dict[str, int] = {}
    for pos, cell in enumerate(header):
        if cell and cell in seen:
            raise InputError(
                "column appears twice in the header", file=name, line=line, column=cell
            )
        seen[cell] = pos
    index = {}
    for col in columns:
        if col.name in seen:
            index[col.name] = seen[col.name]
        elif col.required:
            raise InputError(
                f"missing column (header has: {', '.join(h for h in header if h)})",
                file=name,
                line=line,
                column=col.name,
            )
    return index


def _parse_cell(cell: str, col: Column, name: str, line: int) -> object:
    if cell == "":
        if col.required:
            raise InputError(
                "empty cell: a value is required", file=name, line=line, column=col.name
            )
        return None
    if col.kind == "str":
        return cell
    try:
        return parse_number(cell, col.kind)
    except ValueError as exc:
        raise InputError(str(exc), file=name, line=line, column=col.name) from None
