"""What every conformance check gets: the board, the expected table, the rig.

A check is a plain function ``check(ctx) -> str | None`` (an optional note for
the report). It fails by raising :class:`CheckFailed` through :func:`expect`,
and skips with :class:`Skip` (e.g. pin checks without the simavr rig). The
same checks run against a real board and the rig; only ``ctx.rig`` differs.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

from host.board import Board
from host.board.dictionary import Dictionary, read_dictionary
from host.board.generated import GeneratedTable
from host.board.lines import Err, Ok, Ready
from host.simavr import Rig, RigTrace

TIMING_TOL_MS = 1
"""EVT stamps are whole ms; a deadline met on the next tick is one ms late."""
EDGE_TOL_MS = 1.0
PULSE_TOL_US = 10.0


class CheckFailed(AssertionError):
    """A conformance check found the board out of contract."""


class Skip(Exception):
    """The check does not apply here (no rig for pin checks, no operator...)."""


def expect(condition: object, message: str) -> None:
    """Fail the running check with ``message`` unless ``condition`` holds."""
    if not condition:
        raise CheckFailed(message)


@dataclass
class HilContext:
    """State shared by the checks of one run."""

    board: Board
    generated: GeneratedTable
    rig: Rig | None = None
    settings: dict[str, int] = field(default_factory=dict)
    speed: float = 1.0
    """Firmware ms per wall ms (the rig's --speed; 1 for a real board)."""
    declared: Dictionary = field(default_factory=read_dictionary)
    """What the firmware sources declare (commands, errors, settings): the contract
    the board is checked against, so a command added there is checked too."""

    def reply(self, line: str, timeout: float | None = None) -> Ok | Err:
        return self.board.command(line, timeout)

    def ok(self, line: str, word: str | None = None) -> Ok:
        """Send ``line``; fail the check unless the reply is ``OK [word]``."""
        got = self.board.command(line)
        want = word or line.split()[0].upper()
        expect(isinstance(got, Ok), f"{line!r} -> {got.raw!r}, expected OK {want}")
        assert isinstance(got, Ok)
        expect(got.word == want, f"{line!r} -> {got.raw!r}, expected OK {want}")
        return got

    def err(self, line: str, error: str) -> Err:
        """Send ``line``; fail the check unless the reply is exactly ``ERR <error>``.

        ``error`` is the whole error, code and detail (``"SYNTAX NUMBER"``,
        ``"RANGE 34.4 124.6"``): a board that answers the right code with the wrong
        detail (another range, the wrong word echoed) is out of contract too."""
        got = self.board.command(line)
        expect(got.raw == f"ERR {error}", f"{line!r} -> {got.raw!r}, expected 'ERR {error}'")
        assert isinstance(got, Err)
        return got

    def next_reply(self, sent: bytes) -> Ok | Err:
        """The next OK/ERR after bytes already sent with ``Board.write`` (events go aside)."""
        while True:
            line = self.board.next_line(self.board.timeout, f"the reply to {sent[:30]!r}")
            if isinstance(line, Ok | Err):
                return line
            if isinstance(line, Ready):
                raise CheckFailed(f"the board reset after {sent[:30]!r}")

    def setting(self, key: str) -> int:
        """A firmware setting, read once with ``GET`` and cached for the run."""
        if key not in self.settings:
            got = self.ok(f"GET {key}", "GET")
            expect(len(got.args) == 2 and got.args[1].isdigit(), f"GET {key} -> {got.raw!r}")
            self.settings[key] = int(got.args[1])
        return self.settings[key]

    def settle_ms(self, travel_tenths: int) -> int:
        """The firmware's settle time for a servo travel (docs: settle_base + per_deg * |d|)."""
        per_deg = self.setting("settle_ms_per_deg")
        return self.setting("settle_base_ms") + (per_deg * travel_tenths + 9) // 10

    def rest_servo(self) -> int:
        """Precondition of every timing bound: the gate settled at its minimum-flow angle.

        Commands ``ANGLE <servo_min_deg>`` and lets one full travel's settle time pass
        (0..180 deg, the farthest the firmware may assume the servo is, e.g. right
        after a reset), so the next move's settle time is that of its own travel,
        whatever ran before. Returns the angle (tenths)."""
        low = self.setting("servo_min_deg") * 10
        self.ok(f"ANGLE {low // 10}", "ANGLE")
        self.board.sleep(self.settle_ms(1800) / 1000 / max(self.speed, 1e-3))
        return low

    def pulse_us(self, angle_tenths: int) -> float:
        """Expected servo pulse: servo_min_us at 0 deg to servo_max_us at 180 deg."""
        lo, hi = self.setting("servo_min_us"), self.setting("servo_max_us")
        return lo + (hi - lo) * angle_tenths / 1800.0

    def set_supply(self, kpa: float, primed_kpa: float | None = None) -> None:
        """Put the default supply-pressure sensor at ``kpa`` (and at ``primed_kpa`` once
        the valve is at SUPPLY): the simavr rig's ADC input or the host build's; a
        real board's sensor reads its own tank (Skip)."""
        from host.board.pressure import counts_at_kpa

        if self.rig is not None:
            self.rig.set_supply_kpa(kpa, primed_kpa)
            return
        sim = getattr(self.board.link, "sim", None)
        if sim is None or not hasattr(sim, "set_adc"):
            raise Skip("needs the simavr rig or the host build to set the sensor's input")
        primed = kpa if primed_kpa is None else primed_kpa
        sim.set_adc(0, counts_at_kpa(kpa), counts_at_kpa(primed))

    def need_rig(self) -> Rig:
        if self.rig is None:
            raise Skip("pin-level check: needs the simavr rig (--sim)")
        return self.rig

    def wait_trace(self, ok: Callable[[RigTrace], bool], seconds: float = 10.0) -> RigTrace:
        """Poll the rig log until ``ok(trace)`` (simulated time must catch up first)."""
        rig = self.need_rig()
        deadline = time.monotonic() + seconds
        while True:
            trace = rig.trace()
            if ok(trace) or time.monotonic() > deadline:
                return trace
            time.sleep(0.02)


Check = Callable[[HilContext], "str | None"]
