"""What the firmware declares, read from its own lists: commands, errors, settings.

The firmware states each fact once, as an X-macro list in its headers
(``command_list.h``, ``status.h``, ``settings.h``); the C preprocessor derives the
dispatch table, the error texts and the settings table from them, and this module
derives the host's view from the same text (as Klipper's host learns the
command set from the MCU's dictionary). So a command added to the list is known
to the host, the HIL suite and the fuzzer's dictionary with no second edit.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from host.board.generated import FIRMWARE_DIR
from host.errors import InputError

_STR = r'"((?:[^"\\]|\\.)*)"'
_COMMAND_ROW = re.compile(rf"X\(\s*{_STR}\s*,\s*(\d+)\s*,\s*(\w+)\s*,\s*{_STR}\s*\)")
_STATUS_ROW = re.compile(rf"X\(\s*(\w+)\s*,\s*{_STR}\s*\)")
_SETTING_ROW = re.compile(
    rf"X\(\s*(\w+)\s*,\s*{_STR}\s*,\s*(\w+)\s*,\s*(\d+)u?\s*,\s*(\d+)u?\s*\)"
)


@dataclass(frozen=True)
class Command:
    """One row of ``COMMAND_LIST``: the word, its word count, handler and usage."""

    name: str
    words: int
    handler: str
    usage: str
    test_only: bool = False

    @property
    def reply_word(self) -> str:
        """The word of its ``OK`` reply: the name without its ``?`` (``STATUS?`` -> ``STATUS``)."""
        return self.name.rstrip("?")

    @property
    def synopsis(self) -> str:
        return f"{self.name} {self.usage}".strip()


@dataclass(frozen=True)
class Setting:
    """One row of ``SETTING_LIST``; ``default`` is an integer or the stamp it comes from."""

    key: str
    default: int | str
    lo: int
    hi: int


@dataclass(frozen=True)
class Dictionary:
    """Everything the firmware sources under one dir declare."""

    commands: tuple[Command, ...]
    errors: tuple[str, ...]
    """The texts after ``ERR`` (``SYNTAX NUMBER``, ``RANGE``...), in the list's order."""
    settings: tuple[Setting, ...]

    def command(self, name: str) -> Command:
        """The command ``name`` (case-insensitive, as the firmware matches it)."""
        for c in self.commands:
            if c.name.upper() == name.upper():
                return c
        raise KeyError(name)

    @property
    def setting_keys(self) -> tuple[str, ...]:
        return tuple(s.key for s in self.settings)


def _macro(path: Path, name: str) -> str:
    """The body of ``#define name(X) ...`` with its line continuations joined."""
    try:
        text = path.read_text()
    except OSError as exc:
        raise InputError(f"cannot read the firmware's list: {exc.strerror}", file=path) from None
    m = re.search(rf"#define\s+{name}\(X\)((?:[^\n]*\\\n)*[^\n]*)", text)
    if m is None:
        raise InputError(f"no #define {name}(X)", file=path)
    return m.group(1).replace("\\\n", " ")


def _rows(path: Path, name: str, row: re.Pattern[str]) -> list[tuple[str, ...]]:
    body = _macro(path, name)
    rows = row.findall(body)
    if len(rows) != body.count("X("):
        raise InputError(f"{name}: a row does not have the documented shape", file=path)
    return rows


def _number_or_name(token: str) -> int | str:
    """``1000u`` -> 1000; a macro name (a table stamp) stays a name."""
    return int(token.rstrip("uU")) if token[0].isdigit() else token


@cache
def read_dictionary(firmware_dir: Path = FIRMWARE_DIR) -> Dictionary:
    """Parse ``include/command_list.h``, ``status.h`` and ``settings.h`` under ``firmware_dir``."""
    include = Path(firmware_dir) / "include"
    commands = []
    for macro, test_only in (("COMMAND_LIST", False), ("COMMAND_LIST_TEST", True)):
        for name, words, handler, usage in _rows(include / "command_list.h", macro, _COMMAND_ROW):
            commands.append(Command(name, int(words), handler, usage, test_only))
    errors = tuple(text for _, text in _rows(include / "status.h", "STATUS_ERRORS", _STATUS_ROW))
    settings = tuple(
        Setting(key, _number_or_name(default), int(lo), int(hi))
        for _, key, default, lo, hi in _rows(include / "settings.h", "SETTING_LIST", _SETTING_ROW)
    )
    return Dictionary(tuple(commands), errors, settings)
