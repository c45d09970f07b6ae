"""The serial client against the real firmware (host build, over SimLink) and
against a bare pty for the faults: replies, events, errors."""

from __future__ import annotations

import os
import threading

import pytest
import serial
from device import sim_board

from host.board import Board, BoardReset, BoardTimeout, CommandFailed, PortVanished
from host.board.generated import load_generated
from host.board.lines import Ok
from host.board.link import SerialLink


@pytest.fixture
def board():
    with sim_board() as b:
        yield b


def test_ready_and_info(board: Board) -> None:
    g = load_generated()
    assert board.ready is not None
    assert board.ready.crc == g.crc
    info = board.info()
    assert info.crc == g.crc
    assert info.points == len(g.table.apex)
    assert (info.min_tenths, info.max_tenths) == (g.min_obstacle_tenths, g.max_obstacle_tenths)


def test_table_dump(board: Board) -> None:
    g = load_generated()
    dump = board.table()
    assert [r.apex_tenths for r in dump.rows] == list(g.table.apex)
    assert [r.angle_tenths for r in dump.rows] == list(g.table.angle)
    assert dump.crc == g.crc


def test_jump_timeline(board: Board) -> None:
    result = board.jump("120")
    assert result.ok and result.chosen is not None
    names = [e.name for e in result.events]
    assert names == ["PRIME", "SERVO", "EXHAUST", "DONE"]
    prime, servo, exhaust, done = result.events
    assert prime.ms == servo.ms
    assert exhaust.ms - prime.ms == 1000  # prime_ms, the firmware's default
    assert done.ms - exhaust.ms == 500  # exhaust_ms


def test_timeouts_are_on_the_firmwares_clock(board: Board) -> None:
    """A JUMP lasts 1.5 s of firmware time; a 1 s sequence timeout fires in virtual time."""
    reply = board.command("JUMP 100")
    assert isinstance(reply, Ok)
    start = board.now()
    with pytest.raises(BoardTimeout, match=r"1\.0 s"):
        board.follow("JUMP", timeout=1.0)
    assert board.now() - start == pytest.approx(1.0, abs=0.002)
    board.follow("JUMP")


def test_error_reply_and_require(board: Board) -> None:
    reply = board.command("FROB")
    assert not isinstance(reply, Ok) and reply.raw == "ERR UNKNOWN FROB"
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
