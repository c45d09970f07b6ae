"""The serial client against the pty fake board: replies, events, errors."""

from __future__ import annotations

import os
import threading

import pytest
import serial

from host.board import Board, BoardReset, BoardTimeout, CommandFailed, PortVanished
from host.board.fake import FakeBoard
from host.board.generated import load_generated
from host.board.lines import Ok
from host.board.link import SerialLink


@pytest.fixture
def fake():
    with FakeBoard(load_generated().table) as fb:
        yield fb


@pytest.fixture
def board(fake):
    with Board.open(fake.port) as b:
        yield b


def test_ready_and_info(board: Board, fake: FakeBoard) -> None:
    assert board.ready is not None
    assert board.ready.crc == fake.crc
    info = board.info()
    assert info.crc == fake.crc
    assert info.points == len(fake.table.apex)


def test_table_dump(board: Board, fake: FakeBoard) -> None:
    dump = board.table()
    assert [r.apex_tenths for r in dump.rows] == list(fake.table.apex)
    assert dump.crc == fake.crc


def test_jump_timeline(board: Board) -> None:
    result = board.jump("120")
    assert result.ok and result.chosen is not None
    names = [e.name for e in result.events]
    assert names == ["PRIME", "SERVO", "EXHAUST", "DONE"]
    assert result.events[0].ms == result.events[1].ms


def test_error_reply_and_require(board: Board) -> None:
    reply = board.command("FROB")
    assert not isinstance(reply, Ok) and reply.code == "UNKNOWN"
    with pytest.raises(CommandFailed, match="FROB"):
        board.require("FROB")


def test_timeout_names_awaited() -> None:
    master, slave = os.openpty()
    try:
        ser = serial.serial_for_url(os.ttyname(slave), timeout=0.05)
        b = Board(SerialLink(ser), timeout=0.2)
        with pytest.raises(BoardTimeout, match="reply to 'STATUS\\?'"):
            b.command("STATUS?")
        with pytest.raises(BoardTimeout, match="READY banner"):
            b.wait_ready(0.2)
        b.close()
    finally:
        os.close(master)
        os.close(slave)


def test_port_vanishes() -> None:
    master, slave = os.openpty()
    ser = serial.serial_for_url(os.ttyname(slave), timeout=0.05)
    os.close(slave)
    b = Board(SerialLink(ser), timeout=1.0)
    threading.Timer(0.1, os.close, (master,)).start()
    with pytest.raises(PortVanished, match="vanished while awaiting"):
        b.command("STATUS?")
    b.close()


def test_reset_during_command() -> None:
    master, slave = os.openpty()
    try:
        ser = serial.serial_for_url(os.ttyname(slave), timeout=0.05)
        b = Board(SerialLink(ser), timeout=1.0)
        os.write(master, b"READY ipam-sofd 0.1.0 TABLE 00000000\r\n")
        with pytest.raises(BoardReset):
            b.command("STATUS?")
        b.close()
    finally:
        os.close(master)
        os.close(slave)
