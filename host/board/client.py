"""``Board``: a line-oriented client for the firmware's protocol, over any link.

One reply per command, events collected on the side. The client never re-sends
a command by itself: a repeated ``JUMP`` fires the rig twice, so after a timeout
the caller decides (``STATUS?`` tells what the board is doing). The link is a
serial port (a board, the simavr rig) or the host-compiled firmware
(:class:`host.sim.SimLink`); every timeout is on the link's clock.
"""

from __future__ import annotations

import collections
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import serial

from host.board.errors import BoardReset, BoardTimeout, CommandFailed, PortVanished
from host.board.lines import (
    SEQUENCE_ENDS,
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
from host.board.link import Link, SerialLink

BAUD = 115200
READY_TIMEOUT_S = 5.0
"""Arduino bootloader (~1 s) plus the firmware's own start-up, with slack."""
REPLY_TIMEOUT_S = 2.0
JUMP_TIMEOUT_S = 15.0
"""Priming timeout plus settle plus exhaust, generously: the whole sequence."""
ABORT_TIMEOUT_S = 2.0
"""An abort vents within one full servo travel (0.59 s at the defaults)."""
REALTIME_ABORT = b"\x18"

OnLine = Callable[[Line], None]
"""Called with every line as it arrives (``host send`` prints them in order)."""


def ignore_line(_: Line) -> None:
    """The default :data:`OnLine`: lines are only classified and recorded."""


class SequenceInterrupted(KeyboardInterrupt):
    """Ctrl-C while a sequence ran: the client sent the realtime abort and says how it ended."""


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
    """A connected board (or rig, or host-compiled firmware): send lines, read replies
    and events. ``link`` is any :class:`~host.board.link.Link`."""

    def __init__(self, link: Link, timeout: float = REPLY_TIMEOUT_S):
        self.link = link
        self.port = link.name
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
        """Open serial ``port``; with ``reset`` pulse DTR and wait for the READY banner.

        With ``reset=False`` DTR is held low from the start so an Arduino does
        not reboot on open (most USB-serial boards reset on the DTR edge), and
        the client talks to whatever state the board is in.
        """
        try:
            link = SerialLink.open(port, baud, dtr=reset)
        except (serial.SerialException, OSError) as exc:
            raise PortVanished(port, "opening it", exc) from None
        return cls.connect(link, reset=reset, ready_timeout=ready_timeout, timeout=timeout)

    @classmethod
    def connect(
        cls,
        link: Link,
        *,
        reset: bool = True,
        ready_timeout: float = READY_TIMEOUT_S,
        timeout: float = REPLY_TIMEOUT_S,
    ) -> Board:
        """A client on ``link``: reset the board and await READY, or take it as it is."""
        board = cls(link, timeout)
        if reset:
            link.reset()
            board.wait_ready(ready_timeout)
        else:
            # A port whose open resets the board anyway (the simavr rig, many
            # USB-serial drivers) sends its banner now: take it before the first
            # command so it does not read as a reset in the middle of one.
            board.drain(0.2)
            board.forget_events()
        return board

    def close(self) -> None:
        self.link.close()

    def __enter__(self) -> Board:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- low level -----------------------------------------------------------
    def now(self) -> float:
        """Seconds on the link's clock (wall time, or the simulated firmware's)."""
        return self.link.now()

    def sleep(self, seconds: float) -> None:
        """Let ``seconds`` pass on the link's clock (a servo settling, say)."""
        self.link.sleep(seconds)

    def write(self, data: bytes) -> None:
        """Send raw bytes (garbage tests, the 0x18 realtime abort)."""
        try:
            self.link.write(data)
        except OSError as exc:
            raise PortVanished(self.port, f"writing {data[:20]!r}", exc) from None

    def _read_line(self, timeout: float, awaited: str) -> str:
        """Next complete line (``\\r`` dropped), or :class:`BoardTimeout` after ``timeout``."""
        deadline = self.link.now() + timeout
        while True:
            nl = self._buf.find(b"\n")
            if nl >= 0:
                raw = bytes(self._buf[:nl])
                del self._buf[: nl + 1]
                return raw.replace(b"\r", b"").decode("ascii", "replace")
            left = deadline - self.link.now()
            if left <= 0:
                raise BoardTimeout(awaited, timeout, self.port)
            try:
                self._buf += self.link.read(left)
            except OSError as exc:
                raise PortVanished(self.port, f"awaiting {awaited}", exc) from None

    def next_line(self, timeout: float, awaited: str, on_line: OnLine = ignore_line) -> Line:
        """Read and classify one line; EVT/READY/noise are also recorded on the side."""
        line = parse_line(self._read_line(timeout, awaited))
        if isinstance(line, Evt):
            self.events.append(line)
        elif isinstance(line, Ready):
            self.ready = line
            self.resets += 1
        elif isinstance(line, Other) and line.raw:
            self.noise.append(line.raw)
        on_line(line)
        return line

    def drain(self, quiet: float = 0.1, on_line: OnLine = ignore_line) -> list[Line]:
        """Read whatever arrives until ``quiet`` seconds pass with nothing (best effort)."""
        out: list[Line] = []
        while True:
            try:
                line = self.next_line(quiet, "quiet line", on_line)
            except BoardTimeout:
                return out
            if isinstance(line, Evt):
                self._pending.append(line)
            out.append(line)

    def wait_ready(self, timeout: float = READY_TIMEOUT_S) -> Ready:
        """Block until a READY banner; everything before it belongs to the old session."""
        deadline = self.link.now() + timeout
        while True:
            left = deadline - self.link.now()
            if left <= 0:
                raise BoardTimeout("the READY banner after reset", timeout, self.port)
            line = self.next_line(left, "the READY banner after reset")
            if isinstance(line, Ready):
                self._pending.clear()
                return line

    # --- commands ------------------------------------------------------------
    def command(
        self, line: str, timeout: float | None = None, on_line: OnLine = ignore_line
    ) -> Ok | Err:
        """Send one line, return its single ``OK``/``ERR`` reply; events go aside."""
        reply, _ = self._exchange(line, timeout, on_line)
        return reply

    def _exchange(
        self, line: str, timeout: float | None, on_line: OnLine = ignore_line
    ) -> tuple[Ok | Err, list[Row]]:
        awaited = f"the reply to {line.strip()[:40]!r}"
        self.write(line.encode("ascii", "replace") + b"\n")
        span = self.timeout if timeout is None else timeout
        deadline = self.link.now() + span
        rows: list[Row] = []
        while True:
            left = deadline - self.link.now()
            if left <= 0:
                raise BoardTimeout(awaited, span, self.port)
            got = self.next_line(left, awaited, on_line)
            if isinstance(got, Ok | Err):
                return got, rows
            if isinstance(got, Row):
                rows.append(got)
            elif isinstance(got, Evt):
                self._pending.append(got)
            elif isinstance(got, Ready):
                raise BoardReset(awaited)

    def require(
        self, line: str, timeout: float | None = None, on_line: OnLine = ignore_line
    ) -> Ok:
        """Like :meth:`command` but an ``ERR`` reply raises :class:`CommandFailed`."""
        reply = self.command(line, timeout, on_line)
        if isinstance(reply, Err):
            raise CommandFailed(line, reply.raw)
        return reply

    def forget_events(self) -> None:
        """Drop events not yet consumed by :meth:`wait_event` (before starting a sequence)."""
        self._pending.clear()

    def wait_event(
        self, names: Iterable[str], timeout: float = JUMP_TIMEOUT_S, on_line: OnLine = ignore_line
    ) -> Evt:
        """Next event whose name is in ``names`` (earlier other events are skipped)."""
        wanted = tuple(names)
        awaited = "EVT " + "/".join(wanted)
        while self._pending:
            evt = self._pending.popleft()
            if evt.name in wanted:
                return evt
        deadline = self.link.now() + timeout
        while True:
            left = deadline - self.link.now()
            if left <= 0:
                raise BoardTimeout(awaited, timeout, self.port)
            got = self.next_line(left, awaited, on_line)
            if isinstance(got, Evt) and got.name in wanted:
                return got
            if isinstance(got, Ready):
                raise BoardReset(awaited)

    def follow(
        self, command: str, timeout: float = JUMP_TIMEOUT_S, on_line: OnLine = ignore_line
    ) -> Evt:
        """Wait for the end of the sequence ``command`` (``JUMP``...) started; see
        :data:`~host.board.lines.SEQUENCE_ENDS`. Ctrl-C meanwhile sends the realtime
        abort, waits for ``ABORTED`` and raises :class:`SequenceInterrupted` saying so."""
        try:
            return self.wait_event(SEQUENCE_ENDS[command], timeout, on_line)
        except KeyboardInterrupt:
            raise self.interrupted(command) from None

    def interrupted(self, during: str) -> SequenceInterrupted:
        """After Ctrl-C: send the realtime abort, await ``ABORTED``; the error to raise.

        A sequence may be running whenever the operator gives up waiting (a JUMP
        sent, its reply not yet read), and an abort at rest is harmless, so the
        abort is sent whatever was being waited for."""
        self.forget_events()
        try:
            self.write(REALTIME_ABORT)
            end = self.wait_event(("ABORTED",), ABORT_TIMEOUT_S)
            told = f"the board answered {end.raw}"
        except (BoardTimeout, BoardReset, PortVanished) as exc:
            told = f"but {exc}"
        return SequenceInterrupted(
            f"interrupted during {during}: sent the realtime abort (0x18); {told}"
        )

    def info(self, on_line: OnLine = ignore_line) -> Info:
        return parse_info(self.require("INFO?", on_line=on_line))

    def status(self) -> Status:
        return parse_status(self.require("STATUS?"))

    def table(self, timeout: float | None = None) -> TableDump:
        """``TABLE?``: all rows and the closing count and CRC."""
        reply, rows = self._exchange("TABLE?", timeout)
        if isinstance(reply, Err):
            raise CommandFailed("TABLE?", reply.raw)
        count, crc = parse_table_end(reply)
        return TableDump(tuple(rows), count, crc)

    def jump(
        self, obstacle: str, timeout: float = JUMP_TIMEOUT_S, on_line: OnLine = ignore_line
    ) -> JumpResult:
        """Send ``JUMP <obstacle>`` once and follow its events to the sequence's end.

        The one loop every caller uses (``host jump``, the HIL checks, the software
        in the loop, the equivalence run), so "a jump has ended" has one definition:
        :data:`~host.board.lines.SEQUENCE_ENDS` ``["JUMP"]``. ``obstacle`` is the text
        sent (e.g. ``"120"`` or ``"120.5"``), so the caller controls exactly what the
        firmware parses. An ERR reply returns at once.
        """
        reply = self.command(f"JUMP {obstacle}", on_line=on_line)
        if isinstance(reply, Err):
            return JumpResult(reply, None, [])
        # The contract sends the reply before the sequence's events, so anything
        # read while awaiting the reply (boot events, a late DONE) is older.
        self._pending.clear()
        first = len(self.events)
        chosen = parse_jump(reply)
        self.follow("JUMP", timeout, on_line)
        return JumpResult(reply, chosen, list(self.events[first:]))
