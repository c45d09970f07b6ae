"""``Board``: a line-oriented pyserial client for the firmware's protocol.

One reply per command, events collected on the side. The client never re-sends
a command by itself: a repeated ``JUMP`` fires the rig twice, so after a timeout
the caller decides (``STATUS?`` tells what the board is doing).
"""

from __future__ import annotations

import collections
import contextlib
import time
from collections.abc import Iterable
from dataclasses import dataclass, field

import serial

from host.board.errors import BoardReset, BoardTimeout, CommandFailed, PortVanished
from host.board.lines import (
    Err,
    Evt,
    Info,
    JumpReply,
    Line,
    Ok,
    Other,
    Ready,
    Row,
    Status,
    TableDump,
    parse_info,
    parse_jump,
    parse_line,
    parse_status,
    parse_table_end,
)

BAUD = 115200
READY_TIMEOUT_S = 5.0
"""Arduino bootloader (~1 s) plus the firmware's own start-up, with slack."""
REPLY_TIMEOUT_S = 2.0
JUMP_TIMEOUT_S = 15.0
"""Priming timeout plus settle plus exhaust, generously: the whole sequence."""
SEQUENCE_END = ("DONE", "ABORTED")


@dataclass
class JumpResult:
    """What one ``JUMP`` did: the reply, what it chose, and its event timeline."""

    reply: Ok | Err
    chosen: JumpReply | None
    events: list[Evt] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return isinstance(self.reply, Ok)

    def event(self, name: str) -> Evt | None:
        """The first event called ``name`` (``PRIME``, ``SERVO``, ...), if any."""
        return next((e for e in self.events if e.name == name), None)


class Board:
    """A connected board (or rig, or fake): send lines, read replies and events.

    ``ser`` is any pyserial-like object (``read``, ``write``, ``in_waiting``),
    which is what makes the client testable on a pty or ``loop://``.
    """

    def __init__(self, ser: serial.SerialBase, port: str = "", timeout: float = REPLY_TIMEOUT_S):
        self.ser = ser
        self.port = port or getattr(ser, "port", "") or "?"
        self.timeout = timeout
        self.ready: Ready | None = None
        self.resets = 0
        self.events: list[Evt] = []
        """Every event seen since opening, in arrival order."""
        self.noise: list[str] = []
        """Lines that fit no known shape (boot noise): kept for the harness to report."""
        self._pending: collections.deque[Evt] = collections.deque()
        self._buf = bytearray()

    # --- opening -------------------------------------------------------------
    @classmethod
    def open(
        cls,
        port: str,
        *,
        reset: bool = True,
        baud: int = BAUD,
        ready_timeout: float = READY_TIMEOUT_S,
        timeout: float = REPLY_TIMEOUT_S,
    ) -> Board:
        """Open ``port``; with ``reset`` pulse DTR and wait for the READY banner.

        With ``reset=False`` DTR is held low from the start so an Arduino does
        not reboot on open (most USB-serial boards reset on the DTR edge), and
        the client talks to whatever state the board is in.
        """
        try:
            ser = serial.serial_for_url(port, baudrate=baud, timeout=0.05, do_not_open=True)
            ser.dtr = reset
            ser.open()
        except (serial.SerialException, OSError) as exc:
            raise PortVanished(port, "opening it", exc) from None
        board = cls(ser, port, timeout)
        if reset:
            board._pulse_dtr()
            board.wait_ready(ready_timeout)
        else:
            # A port whose open resets the board anyway (the simavr rig, many
            # USB-serial drivers) sends its banner now: take it before the first
            # command so it does not read as a reset in the middle of one.
            board.drain(0.2)
            board.forget_events()
        return board

    def _pulse_dtr(self) -> None:
        """DTR low then high: the Arduino auto-reset. A pty has no DTR; that is fine."""
        try:
            self.ser.dtr = False
            time.sleep(0.05)
            self.ser.dtr = True
        except (OSError, serial.SerialException, ValueError):
            pass

    def close(self) -> None:
        with contextlib.suppress(OSError, serial.SerialException):
            self.ser.close()

    def __enter__(self) -> Board:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- low level -----------------------------------------------------------
    def write(self, data: bytes) -> None:
        """Send raw bytes (garbage tests, the 0x18 realtime abort)."""
        try:
            self.ser.write(data)
            self.ser.flush()
        except (serial.SerialException, OSError) as exc:
            raise PortVanished(self.port, f"writing {data[:20]!r}", exc) from None

    def _read_line(self, timeout: float, awaited: str) -> str:
        """Next complete line (``\\r`` dropped), or :class:`BoardTimeout` after ``timeout``."""
        deadline = time.monotonic() + timeout
        while True:
            nl = self._buf.find(b"\n")
            if nl >= 0:
                raw = bytes(self._buf[:nl])
                del self._buf[: nl + 1]
                return raw.replace(b"\r", b"").decode("ascii", "replace")
            if time.monotonic() >= deadline:
                raise BoardTimeout(awaited, timeout, self.port)
            try:
                chunk = self.ser.read(max(1, self.ser.in_waiting))
            except (serial.SerialException, OSError, TypeError) as exc:
                raise PortVanished(self.port, f"awaiting {awaited}", exc) from None
            self._buf += chunk

    def next_line(self, timeout: float, awaited: str) -> Line:
        """Read and classify one line; EVT/READY/noise are also recorded on the side."""
        line = parse_line(self._read_line(timeout, awaited))
        if isinstance(line, Evt):
            self.events.append(line)
        elif isinstance(line, Ready):
            self.ready = line
            self.resets += 1
        elif isinstance(line, Other) and line.raw:
            self.noise.append(line.raw)
        return line

    def drain(self, quiet: float = 0.1) -> list[Line]:
        """Read whatever arrives until ``quiet`` seconds pass with nothing (best effort)."""
        out: list[Line] = []
        while True:
            try:
                line = self.next_line(quiet, "quiet line")
            except BoardTimeout:
                return out
            if isinstance(line, Evt):
                self._pending.append(line)
            out.append(line)

    def wait_ready(self, timeout: float = READY_TIMEOUT_S) -> Ready:
        """Block until a READY banner; everything before it belongs to the old session."""
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise BoardTimeout("the READY banner after reset", timeout, self.port)
            line = self.next_line(left, "the READY banner after reset")
            if isinstance(line, Ready):
                self._pending.clear()
                return line

    # --- commands ------------------------------------------------------------
    def command(self, line: str, timeout: float | None = None) -> Ok | Err:
        """Send one line, return its single ``OK``/``ERR`` reply; events go aside."""
        reply, _ = self._exchange(line, timeout)
        return reply

    def _exchange(self, line: str, timeout: float | None) -> tuple[Ok | Err, list[Row]]:
        awaited = f"the reply to {line.strip()[:40]!r}"
        self.write(line.encode("ascii", "replace") + b"\n")
        span = self.timeout if timeout is None else timeout
        deadline = time.monotonic() + span
        rows: list[Row] = []
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise BoardTimeout(awaited, span, self.port)
            got = self.next_line(left, awaited)
            if isinstance(got, Ok | Err):
                return got, rows
            if isinstance(got, Row):
                rows.append(got)
            elif isinstance(got, Evt):
                self._pending.append(got)
            elif isinstance(got, Ready):
                raise BoardReset(awaited)

    def require(self, line: str, timeout: float | None = None) -> Ok:
        """Like :meth:`command` but an ``ERR`` reply raises :class:`CommandFailed`."""
        reply = self.command(line, timeout)
        if isinstance(reply, Err):
            raise CommandFailed(line, reply.raw)
        return reply

    def forget_events(self) -> None:
        """Drop events not yet consumed by :meth:`wait_event` (before starting a sequence)."""
        self._pending.clear()

    def wait_event(self, names: Iterable[str], timeout: float = JUMP_TIMEOUT_S) -> Evt:
        """Next event whose name is in ``names`` (earlier other events are skipped)."""
        wanted = tuple(names)
        awaited = "EVT " + "/".join(wanted)
        while self._pending:
            evt = self._pending.popleft()
            if evt.name in wanted:
                return evt
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise BoardTimeout(awaited, timeout, self.port)
            got = self.next_line(left, awaited)
            if isinstance(got, Evt) and got.name in wanted:
                return got
            if isinstance(got, Ready):
                raise BoardReset(awaited)

    def info(self) -> Info:
        return parse_info(self.require("INFO?"))

    def status(self) -> Status:
        return parse_status(self.require("STATUS?"))

    def table(self, timeout: float | None = None) -> TableDump:
        """``TABLE?``: all rows and the closing count and CRC."""
        reply, rows = self._exchange("TABLE?", timeout)
        if isinstance(reply, Err):
            raise CommandFailed("TABLE?", reply.raw)
        count, crc = parse_table_end(reply)
        return TableDump(tuple(rows), count, crc)

    def jump(self, obstacle: str, timeout: float = JUMP_TIMEOUT_S) -> JumpResult:
        """Send ``JUMP <obstacle>`` once and follow its events to DONE or ABORTED.

        ``obstacle`` is the text sent (e.g. ``"120"`` or ``"120.5"``), so the caller
        controls exactly what the firmware parses. An ERR reply returns at once.
        """
        reply = self.command(f"JUMP {obstacle}")
        if isinstance(reply, Err):
            return JumpResult(reply, None, [])
        # The contract sends the reply before the sequence's events, so anything
        # read while awaiting the reply (boot events, a late DONE) is older.
        self._pending.clear()
        first = len(self.events)
        chosen = parse_jump(reply)
        self.wait_event(SEQUENCE_END, timeout)
        return JumpResult(reply, chosen, list(self.events[first:]))
