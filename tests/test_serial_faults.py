"""Faults on the simavr rig: a stalled main loop, a vanished port, a reset, lost bytes.

The real firmware (built here for the ATmega328P with ``-DFW_TEST_HOOKS``, which
adds the test-only ``HANG`` command that stops the main loop) runs on the simavr
rig; the pyserial client (``host.board.Board``) talks to it over the rig's pty.
Each case checks two sides:

* the rig's pin trace: the valve (PD7) ends at EXHAUST and the gate servo at its
  minimum-flow pulse after a watchdog reset in the middle of a JUMP;
* the client: every fault ends in a :class:`~host.board.BoardError` that names the
  port and what it was waiting for, within the timeout it was given, and the client
  never writes a second ``JUMP`` (every byte it writes is recorded).

No wall-clock assertions: "within its timeout" is proven by the client raising its
own timeout/vanish/reset error instead of blocking (a pytest-level guard would
catch a hang, see ``_guard``).
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from device import elf_build, simavr_or_skip

from host.board import Board
from host.board.errors import BoardError, BoardReset, BoardTimeout, PortVanished
from host.simavr import Rig

pytestmark = [pytest.mark.avr, pytest.mark.slow]
ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def hooks_elf(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The firmware with the test hooks, for the ATmega328P (skips without the tools)."""
    simavr_or_skip()
    return elf_build(tmp_path_factory.mktemp("fw-hooks") / "fw_hooks.elf", test_hooks=True)


class Recorder:
    """Wraps the client's serial object: records writes, can drop received bytes."""

    def __init__(self, ser: object) -> None:
        self._ser = ser
        self.written = bytearray()
        self.drop_rx: bytes | None = None  # drop every occurrence of this byte

    def write(self, data: bytes) -> int:
        self.written += data
        return self._ser.write(data)

    def read(self, n: int = 1) -> bytes:
        data = self._ser.read(n)
        if self.drop_rx is not None:
            data = data.replace(self.drop_rx, b"")
        return data

    def __getattr__(self, name: str) -> object:
        return getattr(self._ser, name)

    def jumps_sent(self) -> int:
        return self.written.upper().count(b"JUMP")


@contextlib.contextmanager
def rig_and_board(elf: Path, timeout: float = 2.0) -> Iterator[tuple[Rig, Board, Recorder]]:
    with Rig(elf) as rig:
        board = Board.open(rig.port, timeout=timeout)
        rec = Recorder(board.link.ser)  # type: ignore[attr-defined]
        board.link.ser = rec  # type: ignore[attr-defined]
        try:
            yield rig, board, rec
        finally:
            board.close()


def _guard(seconds: float) -> threading.Timer:
    """Last resort: if the client ever blocked, fail loudly instead of hanging CI."""
    timer = threading.Timer(seconds, lambda: signal.raise_signal(signal.SIGINT))
    timer.daemon = True
    timer.start()
    return timer


def test_watchdog_reset_mid_jump_ends_in_the_safe_state(hooks_elf: Path) -> None:
    """HANG stops the main loop during a JUMP's priming: the watchdog resets the MCU,
    which boots into EXHAUST with the gate at minimum flow and says why."""
    guard = _guard(120)
    try:
        with rig_and_board(hooks_elf) as (rig, board, rec):
            board.require("SET prime_ms 2000")  # a long priming phase to stall in
            board.require("ANGLE 0")
            ok = board.require("JUMP 100")
            assert ok.raw.startswith("OK JUMP")
            board.wait_event(["SERVO"], timeout=5)
            before = rig.trace()
            assert before.valve and before.valve[-1][1] == 1, "valve should be on SUPPLY"
            hang_sent_us = before.now
            board.write(b"HANG\n")
            with pytest.raises(BoardReset) as info:
                board.wait_event(["DONE", "ABORTED"], timeout=10)
            assert "reset" in str(info.value) and "DONE" in str(info.value)
            lines = board.drain(0.5)
            raws = [getattr(x, "raw", "") for x in [*lines, *board.events]]
            assert any(r.endswith("RESET WATCHDOG") for r in raws), raws
            status = board.status()
            assert (status.state, status.angle_tenths, status.valve) == ("IDLE", 0, "EXHAUST")
            trace = rig.trace()
            # (The rig logs no RESET line for a watchdog reset with this simavr, so
            # the reset is located by its effect: the valve pin falls ~500 ms after
            # HANG, with no command in between; the firmware's EVT said why.)
            supply_us = next(t for t, v in reversed(before.valve) if v == 1)
            edges = trace.valve_edges_after(hang_sent_us)
            assert edges and edges[-1][1] == 0, edges  # vented
            vent_us = edges[0][0]
            stall_ms = (vent_us - hang_sent_us) / 1000
            assert 400 <= stall_ms <= 1000, stall_ms  # WDTO_500MS, simulated time
            assert (vent_us - supply_us) / 1000 <= 3000  # never past prime_timeout_ms
            width = trace.width_at(trace.now)
            assert width is not None and abs(width - 500) <= 10, width  # servo_min_us
            assert any(t >= vent_us for t, _ in trace.pwm), "gate re-commanded after reset"
            assert rec.jumps_sent() == 1
    finally:
        guard.cancel()


def test_port_vanishing_mid_jump_is_reported_not_hung(hooks_elf: Path) -> None:
    """The rig (the USB device) disappears while the client awaits DONE."""
    guard = _guard(120)
    try:
        with rig_and_board(hooks_elf) as (rig, board, rec):
            board.require("JUMP 100")
            rig.stop()
            with pytest.raises((PortVanished, BoardTimeout)) as info:
                board.wait_event(["DONE", "ABORTED"], timeout=5)
            text = str(info.value)
            assert rig.port in text and ("DONE" in text or "vanished" in text), text
            with pytest.raises(BoardError):
                board.command("STATUS?", timeout=1)
            assert rec.jumps_sent() == 1
    finally:
        guard.cancel()


def test_client_closing_mid_jump_resets_the_board_safe(hooks_elf: Path) -> None:
    """The port closes mid-sequence (client gone); the next open resets the board
    (DTR auto-reset) and it comes up vented, gate closed, no JUMP resent."""
    guard = _guard(120)
    try:
        with Rig(hooks_elf) as rig:
            first = Board.open(rig.port, timeout=2)
            rec = Recorder(first.link.ser)  # type: ignore[attr-defined]
            first.link.ser = rec  # type: ignore[attr-defined]
            first.require("JUMP 100")
            first.wait_event(["PRIME"], timeout=5)
            first.close()
            time.sleep(0.5)  # the rig notices the hang-up, pauses the CPU
            with Board.open(rig.port, timeout=2, ready_timeout=10) as second:
                status = second.status()
                assert (status.state, status.valve) == ("IDLE", "EXHAUST"), status
            trace = rig.trace()
            assert trace.valve and trace.valve[-1][1] == 0
            assert rec.jumps_sent() == 1
    finally:
        guard.cancel()


def test_lost_newline_times_out_and_is_not_resent(hooks_elf: Path) -> None:
    """A JUMP whose line end is lost never runs; the client times out naming it."""
    guard = _guard(120)
    try:
        with rig_and_board(hooks_elf, timeout=1.0) as (_, board, rec):
            board.drain(0.3)  # boot events
            board.write(b"JUMP 100")  # the "\n" was dropped on the wire
            with pytest.raises(BoardTimeout) as info:
                board.next_line(1.0, "the reply to 'JUMP 100'")
            assert "JUMP 100" in str(info.value) and "1.0 s" in str(info.value)
            # The next line completes the garbled one: one ERR, the board is idle.
            reply = board.command("STATUS?")
            assert reply.raw.startswith("ERR"), reply.raw
            assert board.status().state == "IDLE"
            assert rec.jumps_sent() == 1
    finally:
        guard.cancel()


def test_dropped_reply_bytes_are_reported(hooks_elf: Path) -> None:
    """Bytes lost on the way back (every newline): the client times out, clearly,
    and does not repeat the JUMP it already sent."""
    guard = _guard(120)
    try:
        with rig_and_board(hooks_elf, timeout=1.0) as (_, board, rec):
            rec.drop_rx = b"\n"
            with pytest.raises(BoardTimeout) as info:
                board.jump("100", timeout=3)
            assert "JUMP 100" in str(info.value) or "EVT" in str(info.value), str(info.value)
            rec.drop_rx = None
            assert rec.jumps_sent() == 1
    finally:
        guard.cancel()


def test_garbled_jump_is_an_error_not_a_jump(hooks_elf: Path) -> None:
    """A dropped byte inside the command word: ERR UNKNOWN, the valve never moves."""
    with rig_and_board(hooks_elf) as (rig, board, rec):
        reply = board.command("JMP 100")
        assert reply.raw.startswith("ERR UNKNOWN"), reply.raw
        reply = board.command("JUMP 10 0")
        assert reply.raw.startswith("ERR SYNTAX"), reply.raw
        assert not [e for e in rig.trace().valve if e[1] == 1], "the valve opened"
        assert rec.jumps_sent() == 1  # the second line, "JUMP 10 0", is the only JUMP word
