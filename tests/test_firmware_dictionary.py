"""Commands, errors and settings are declared once, in the firmware's X-macro lists,
and everything else is derived: the firmware's dispatch table and its length, the
host's command list, the HIL suite's arity check, the fuzzer's dictionary, and the
tables of docs/PROTOCOL.md (checked here against the lists)."""

from __future__ import annotations

import re
import shutil
import sys
from pathlib import Path

import pytest

from host.board.dictionary import read_dictionary
from host.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
PROTOCOL_DOC = (ROOT / "docs" / "PROTOCOL.md").read_text()


def _doc_table(heading: str) -> list[list[str]]:
    """The rows of the first table after ``heading`` in docs/PROTOCOL.md, cells stripped."""
    section = PROTOCOL_DOC.split(heading, 1)[1]
    rows = []
    for line in section.splitlines()[1:]:
        if line.startswith("#"):
            break
        if line.startswith("|") and not line.startswith("|---"):
            rows.append([c.strip().strip("`") for c in line.strip("|").split("|")])
    return rows[1:]  # without the header


def test_the_lists_read_as_the_firmware_declares_them() -> None:
    d = read_dictionary()
    names = [c.name for c in d.commands if not c.test_only]
    assert names[:2] == ["JUMP", "ANGLE"] and "TABLE?" in names and len(names) == 13
    assert names[-1] == "PRESSURE?"
    assert d.command("status?").reply_word == "STATUS"
    assert d.command("SET").synopsis == "SET <key> <value>"
    assert [c.name for c in d.commands if c.test_only] == ["HANG"]
    assert d.errors[:2] == ("SYNTAX NUMBER", "SYNTAX ARGS")
    prime = d.settings[0]
    assert (prime.key, prime.default, prime.lo, prime.hi) == ("prime_ms", 1000, 10, 10000)
    servo_max = next(s for s in d.settings if s.key == "servo_max_deg")
    assert servo_max.default == "JUMP_TABLE_SERVO_MAX_DEG"
    full = next(s for s in d.settings if s.key == "pressure_full_kpa")
    assert (full.default, full.lo, full.hi) == (700, 1, 2000)


def test_docs_protocol_tables_document_every_declared_entry() -> None:
    d = read_dictionary()
    documented = {row[0].split()[0] for row in _doc_table("## Commands")}
    assert documented == {c.name for c in d.commands if not c.test_only}
    errors = {re.sub(r"^ERR ", "", row[0]) for row in _doc_table("## Errors")}
    for text in d.errors:
        assert any(e == text or e.startswith(text + " <") for e in errors), text
    settings = {row[0]: row for row in _doc_table("## Settings")}
    assert set(settings) == set(d.setting_keys)
    for s in d.settings:
        row = settings[s.key]
        assert row[2] == f"{s.lo}..{s.hi}", s.key
        assert row[1] == (str(s.default) if isinstance(s.default, int) else "table stamp")


def test_a_malformed_row_is_one_clear_error(tmp_path: Path) -> None:
    fw = tmp_path / "fw"
    shutil.copytree(ROOT / "firmware" / "include", fw / "include")
    path = fw / "include" / "command_list.h"
    path.write_text(path.read_text().replace('X("SAVE", 1, save, "")', 'X("SAVE", one, save)'))
    with pytest.raises(InputError, match="COMMAND_LIST: a row does not have the documented shape"):
        read_dictionary(fw)


PING = """/* A command that exists only in this test. */
#include "command_handlers.h"
#include "hal_flash.h"
#include "reply.h"

status_t command_ping(char **argv)
{
    (void)argv;
    reply_str(FSTR("PONG"));
    return STATUS_OK;
}
"""


@pytest.fixture(scope="module")
def with_ping(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of the firmware with one row added to COMMAND_LIST and a handler file."""
    fw = tmp_path_factory.mktemp("fw") / "firmware"
    for part in ("include", "src", "hal/host", "fuzz"):
        shutil.copytree(ROOT / "firmware" / part, fw / part)
    path = fw / "include" / "command_list.h"
    text = path.read_text()
    row = '    X("SAVE", 1, save, "")'
    assert row in text
    path.write_text(text.replace(row, row.rstrip() + ' \\\n    X("PING?", 1, ping, "")'))
    (fw / "src" / "commands_ping.c").write_text(PING)
    return fw


def test_one_row_and_a_handler_make_a_command_everyone_sees(with_ping: Path) -> None:
    """No count, table row, prototype, host parser or fuzz token to add by hand."""
    from host.board import Board
    from host.board.generated import load_generated
    from host.hil.checks_protocol import check_arity
    from host.hil.context import HilContext
    from host.sim import BuildError, FirmwareSim, SimLink, library_build

    try:
        library = library_build(firmware=with_ping)
    except BuildError as exc:
        pytest.skip(f"no host C build: {exc}")
    declared = read_dictionary(with_ping)
    assert declared.command("PING?").reply_word == "PING"  # the host side
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import fuzz_firmware

    assert '"PING?"' in fuzz_firmware.fuzz_dictionary(with_ping).splitlines()  # the fuzzer
    with Board.connect(SimLink(FirmwareSim(library=library))) as board:  # the firmware
        assert board.command("ping?").raw == "OK PING PONG"
        assert board.command("PING? now").raw == "ERR SYNTAX ARGS"
        note = check_arity(HilContext(board, load_generated(), declared=declared))
    assert note.startswith("14 commands") and "PING?" in note  # the HIL suite


def test_the_abort_figure_in_docs_firmware_follows_from_the_defaults() -> None:
    """"no supply" up to one full servo travel later: settle_base_ms + settle_ms_per_deg
    x (servo_max_deg - servo_min_deg), with the limits the shipped table stamps."""
    from host.board.generated import load_generated

    d = {s.key: s.default for s in read_dictionary().settings}
    g = load_generated()
    travel = g.servo_max_deg - g.servo_min_deg
    ms = int(d["settle_base_ms"]) + int(d["settle_ms_per_deg"]) * travel
    doc = " ".join((ROOT / "docs" / "FIRMWARE.md").read_text().split())
    assert f"(at the defaults: {ms} ms)" in doc
