"""A protocol-faithful fake board on a pseudo-terminal, for tests without hardware.

It exists so the client and the conformance harness can be exercised before (and
independently of) the real firmware: a thread plays the firmware's side of the
contract on the master end of a pty and the client opens the slave end exactly as
it would open ``/dev/ttyACM0``. Its clock is wall time, so its EVT stamps are
honest milliseconds. It is a reference for the contract, not for the firmware's
internals; equivalence with the real lookup comes from :mod:`codegen.lookup`.
"""

from __future__ import annotations

import contextlib
import os
import select
import threading
import time
import tty
from dataclasses import dataclass, field

from codegen.lookup import JumpTable, table_crc32, table_lookup
from host.board.lines import ProtocolError, format_tenths, parse_tenths

LINE_MAX = 63
SETTINGS_DEFAULT = {
    "prime_ms": 300,
    "prime_timeout_ms": 2000,
    "settle_base_ms": 120,
    "settle_ms_per_deg": 2,
    "exhaust_ms": 250,
    "servo_min_us": 500,
    "servo_max_us": 2400,
    "servo_min_deg": 0,
    "servo_max_deg": 180,
}


@dataclass
class FakeState:
    """Sequencer state of the fake; times in fake ms since reset."""

    angle: int = 0
    valve: str = "EXHAUST"
    state: str = "IDLE"
    phase_end: int = 0
    settings: dict[str, int] = field(default_factory=lambda: dict(SETTINGS_DEFAULT))


class FakeBoard:
    """Runs the fake firmware in a thread; ``port`` is the slave pty path to open."""

    def __init__(
        self,
        table: JumpTable,
        margin_tenths: int = 60,
        name: str = "ipam-sofd",
        cal_sha: str = "000000000000",
        model: str = "paper",
    ):
        self.table = table
        self.margin = margin_tenths
        self.name = name
        self.cal_sha = cal_sha
        self.model = model
        self.crc = table_crc32(table)
        self._master, slave = os.openpty()
        tty.setraw(slave)
        self.port = os.ttyname(slave)
        os.close(slave)
        self._t0 = time.monotonic()
        self.s = FakeState()
        self._line = bytearray()
        self._overlong = False
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._opened = False
        self._aborting = False
        self._manual_since: int | None = None

    # --- lifecycle -------------------------------------------------------------
    def start(self) -> FakeBoard:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(2)
        with contextlib.suppress(OSError):
            os.close(self._master)

    def __enter__(self) -> FakeBoard:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _ms(self) -> int:
        return int((time.monotonic() - self._t0) * 1000) & 0xFFFFFFFF

    def _send(self, text: str) -> None:
        with contextlib.suppress(OSError):
            os.write(self._master, (text + "\r\n").encode())

    def reset(self) -> None:
        """What a DTR reset does: clock to zero, safe state, banner."""
        self._t0 = time.monotonic()
        self.s = FakeState()
        self._aborting = False
        self._manual_since = None
        self._line.clear()
        self._overlong = False
        self._send(f"READY {self.name} 0.1.0 TABLE {self.crc:08x}")
        self._send(f"EVT {self._ms()} SETTINGS DEFAULTS")

    def _run(self) -> None:
        while not self._stop.is_set():
            # POLLHUP on the master while no one holds the slave open: like the rig,
            # reset when a client opens it so the banner is never lost.
            p = select.poll()
            p.register(self._master, select.POLLIN)
            ev = p.poll(5)
            hup = any(e & select.POLLHUP for _, e in ev)
            if not hup and not self._opened:
                self._opened = True
                self.reset()
            elif hup:
                self._opened = False
                time.sleep(0.005)
                continue
            if any(e & select.POLLIN for _, e in ev):
                try:
                    data = os.read(self._master, 4096)
                except OSError:
                    data = b""
                for b in data:
                    self._byte(b)
            self._tick()

    # --- bytes and lines ---------------------------------------------------------
    def _byte(self, b: int) -> None:
        if b == 0x18:
            self._abort()
            return
        if b in (0x0A, 0x0D) and not self._line and not self._overlong:
            return
        if b in (0x0A, 0x0D):
            if self._overlong:
                self._send("ERR TOO_LONG")
            elif self._line.strip():
                self._command(self._line.decode("ascii", "replace").strip())
            self._line.clear()
            self._overlong = False
            return
        if b < 0x20 or b > 0x7E:
            return
        if len(self._line) >= LINE_MAX:
            self._overlong = True
        else:
            self._line.append(b)

    def _command(self, line: str) -> None:
        words = line.upper().split()
        cmd, args = words[0], words[1:]
        busy = self.s.state != "IDLE"
        handler = {
            "JUMP": self._jump,
            "ANGLE": self._angle,
            "PRIME": self._prime,
            "EXHAUST": self._exhaust,
            "ABORT": lambda a: self._abort(reply=True),
            "STATUS?": self._status,
            "INFO?": self._info,
            "TABLE?": self._table,
            "ID?": lambda a: self._send(f"OK ID MODEL {self.model} CAL {self.cal_sha} HOST 0.1.0"),
            "SET": self._set,
            "GET": self._get,
            "SAVE": lambda a: self._send("OK SAVE"),
        }.get(cmd)
        if handler is None:
            self._send(f"ERR UNKNOWN {cmd}")
        elif busy and cmd in ("JUMP", "ANGLE", "PRIME", "EXHAUST", "SET", "SAVE"):
            self._send("ERR BUSY")
        else:
            handler(args)

    # --- commands --------------------------------------------------------------------
    @staticmethod
    def _tenths(text: str) -> int | None:
        try:
            return parse_tenths(text)
        except ProtocolError:
            return None

    def _limits(self) -> tuple[int, int]:
        return max(0, self.table.apex[0] - self.margin), self.table.apex[-1] - self.margin

    def _jump(self, args: list[str]) -> None:
        mm = self._tenths(args[0]) if len(args) == 1 else None
        if mm is None:
            self._send("ERR SYNTAX JUMP <obstacle_mm>")
            return
        lo, hi = self._limits()
        if not lo <= mm <= hi:
            self._send(f"ERR RANGE {format_tenths(lo)} {format_tenths(hi)}")
            return
        target = mm + self.margin
        angle = table_lookup(self.table, target)
        self._send(
            f"OK JUMP {format_tenths(mm)} TARGET {format_tenths(target)} ANGLE "
            f"{format_tenths(angle)}"
        )
        st = self.s.settings
        delta = abs(angle - self.s.angle)
        settle = self._settle(delta)
        now = self._ms()
        self.s.angle, self.s.valve, self.s.state = angle, "SUPPLY", "PRIMING"
        self.s.phase_end = now + max(st["prime_ms"], settle)
        self._send(f"EVT {now} PRIME")
        self._send(f"EVT {now} SERVO {format_tenths(angle)}")

    def _settle(self, travel_tenths: int) -> int:
        st = self.s.settings
        return st["settle_base_ms"] + (st["settle_ms_per_deg"] * travel_tenths + 9) // 10

    def _tick(self) -> None:
        manual = self._manual_since
        if manual is not None and self.s.valve == "SUPPLY" and self.s.state == "IDLE":
            st = self.s.settings
            travel = (st["servo_max_deg"] - st["servo_min_deg"]) * 10
            vent_at = manual + st["prime_timeout_ms"] - self._settle(travel)
            if self._ms() >= vent_at:
                self._manual_since = None
                self._send(f"EVT {vent_at} TIMEOUT")
                self._abort()
            return
        if self.s.state == "IDLE" or self._ms() < self.s.phase_end:
            return
        now = self.s.phase_end
        if self._aborting:
            self.s.valve, self.s.state, self._aborting = "EXHAUST", "IDLE", False
            self._send(f"EVT {now} ABORTED")
        elif self.s.state in ("PRIMING", "SETTLING"):
            self.s.valve, self.s.state = "EXHAUST", "EXHAUSTING"
            self.s.phase_end = now + self.s.settings["exhaust_ms"]
            self._send(f"EVT {now} EXHAUST")
        elif self.s.state == "EXHAUSTING":
            self.s.state = "IDLE"
            self._send(f"EVT {now} DONE")

    def _abort(self, reply: bool = False) -> None:
        if reply:
            self._send("OK ABORT")
        st = self.s.settings
        now = self._ms()
        delta = abs(self.s.angle - st["servo_min_deg"] * 10)
        self.s.angle = st["servo_min_deg"] * 10
        self._aborting = True
        # gate to min flow at once; SUPPLY only for that travel's settle, then vent
        settle = self._settle(delta) if self.s.valve == "SUPPLY" else 0
        self.s.state, self.s.phase_end = "SETTLING", now + settle

    def _angle(self, args: list[str]) -> None:
        deg = self._tenths(args[0]) if len(args) == 1 else None
        if deg is None:
            self._send("ERR SYNTAX ANGLE <deg>")
            return
        lo, hi = self.s.settings["servo_min_deg"], self.s.settings["servo_max_deg"]
        if not lo * 10 <= deg <= hi * 10:
            self._send(f"ERR RANGE {lo}.0 {hi}.0")
            return
        self.s.angle = deg
        self._send(f"OK ANGLE {format_tenths(deg)}")

    def _prime(self, args: list[str]) -> None:
        self._send("OK PRIME")
        if self.s.valve != "SUPPLY":
            self.s.valve = "SUPPLY"
            self._manual_since = self._ms()
            self._send(f"EVT {self._manual_since} PRIME")

    def _exhaust(self, args: list[str]) -> None:
        self._send("OK EXHAUST")
        if self.s.valve == "SUPPLY":
            self.s.valve = "EXHAUST"
            self._manual_since = None
            self._send(f"EVT {self._ms()} EXHAUST")

    def _status(self, args: list[str]) -> None:
        self._send(
            f"OK STATUS {self.s.state} ANGLE {format_tenths(self.s.angle)} VALVE {self.s.valve}"
        )

    def _info(self, args: list[str]) -> None:
        lo, hi = self._limits()
        self._send(
            f"OK INFO {self.name} 0.1.0 TABLE {self.crc:08x} POINTS {len(self.table.apex)} "
            f"MIN {format_tenths(lo)} MAX {format_tenths(hi)} MARGIN {format_tenths(self.margin)} "
            "SUPPLY 250.0 PAYLOAD 100.0"
        )

    def _table(self, args: list[str]) -> None:
        for i, (a, g) in enumerate(zip(self.table.apex, self.table.angle, strict=True)):
            self._send(f"ROW {i} {format_tenths(a)} {format_tenths(g)}")
        self._send(f"OK TABLE {len(self.table.apex)} {self.crc:08x}")

    def _set(self, args: list[str]) -> None:
        if len(args) != 2 or not args[1].isdigit():
            self._send("ERR SYNTAX SET <key> <value>")
        elif args[0].lower() not in self.s.settings:
            self._send(f"ERR UNKNOWN {args[0]}")
        else:
            self.s.settings[args[0].lower()] = int(args[1])
            self._send(f"OK SET {args[0].lower()} {args[1]}")

    def _get(self, args: list[str]) -> None:
        if len(args) != 1:
            self._send("ERR SYNTAX GET <key>")
        elif args[0].lower() not in self.s.settings:
            self._send(f"ERR UNKNOWN {args[0]}")
        else:
            self._send(f"OK GET {args[0].lower()} {self.s.settings[args[0].lower()]}")
