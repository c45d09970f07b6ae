"""host jump / info / send against the pty fake board: output, CRC refusal, --force."""

from __future__ import annotations

import time

import pytest

from codegen.lookup import table_make
from host.board.fake import FakeBoard
from host.board.generated import load_generated
from host.cli import main


@pytest.fixture
def fake():
    g = load_generated()
    with FakeBoard(g.table, margin_tenths=g.margin_tenths) as fb:
        yield fb


@pytest.fixture
def stale():
    """A board flashed with another table (one angle differs)."""
    g = load_generated()
    angles = [a + (1 if i == 2 else 0) for i, a in enumerate(g.table.angle)]
    with FakeBoard(table_make(list(g.table.apex), angles), margin_tenths=g.margin_tenths) as fb:
        yield fb


def test_jump_prints_timeline(fake: FakeBoard, capsys) -> None:
    assert main(["jump", "120", "--port", fake.port]) == 0
    out = capsys.readouterr().out
    assert "OK JUMP 120.0 TARGET" in out
    for name in ("PRIME", "SERVO", "EXHAUST", "DONE"):
        assert name in out


def test_jump_refuses_table_mismatch(stale: FakeBoard, capsys) -> None:
    assert main(["jump", "120", "--port", stale.port]) == 1
    err = capsys.readouterr().err
    assert "table CRC" in err and "--force" in err
    time.sleep(0.1)  # a pty has no DTR: let the fake see the close before the reopen resets it
    assert main(["jump", "120", "--port", stale.port, "--force"]) == 0
    assert "warning" in capsys.readouterr().out


def test_jump_range_error_exits_1(fake: FakeBoard, capsys) -> None:
    assert main(["jump", "500", "--port", fake.port]) == 1
    assert "ERR RANGE" in capsys.readouterr().out


def test_jump_bad_obstacle_is_input_error(fake: FakeBoard, capsys) -> None:
    assert main(["jump", "12.34", "--port", fake.port]) == 2


def test_info(fake: FakeBoard, stale: FakeBoard, capsys) -> None:
    assert main(["info", "--port", fake.port]) == 0
    assert "generated table matches" in capsys.readouterr().out
    assert main(["info", "--port", stale.port]) == 1
    assert "DIFFERS" in capsys.readouterr().out


def test_send(fake: FakeBoard, capsys) -> None:
    assert main(["send", "--port", fake.port, "STATUS?", "ANGLE 10"]) == 0
    out = capsys.readouterr().out
    assert "OK STATUS IDLE" in out and "OK ANGLE 10.0" in out
    time.sleep(0.1)
    assert main(["send", "--port", fake.port, "FROB"]) == 1


def test_send_jump_checks_crc(stale: FakeBoard, capsys) -> None:
    assert main(["send", "--port", stale.port, "JUMP 100"]) == 1
    assert "table CRC" in capsys.readouterr().err


def test_port_missing(capsys) -> None:
    assert main(["info", "--port", "/dev/does-not-exist-ipam"]) == 1
    assert "vanished while opening" in capsys.readouterr().err
