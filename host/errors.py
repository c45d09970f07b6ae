"""One error type for bad input, so every command reports it the same way.

The contract (docs/DATASET.md, "Bad input") asks for exit status 2 and a single
message that names the file, the line and the column and what was expected.
Anything the user can get wrong raises :class:`InputError`; the CLI turns it into
one line on stderr and exit status 2, with no traceback.
"""

from __future__ import annotations

from pathlib import Path


class InputError(Exception):
    """Input the user supplied is wrong; carries where it is wrong.

    ``file`` is the offending file (or None for a command-line value), ``line`` the
    1-based line number, ``column`` the column name (for CSV) or key (for TOML).
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | Path | None = None,
        line: int | None = None,
        column: str | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.file = None if file is None else str(file)
        self.line = line
        self.column = column

    def __str__(self) -> str:
        where = ""
        if self.file is not None:
            where = self.file
            if self.line is not None:
                where += f":{self.line}"
        if self.column is not None:
            where += f"{': ' if where else ''}column '{self.column}'"
        return f"{where}: {self.message}" if where else self.message
