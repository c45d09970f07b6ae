"""Stateful property tests of the firmware core (Hypothesis rule-based state machine).

Hypothesis drives the real firmware core (host/sim, the ctypes build of firmware/src)
with random sequences of protocol commands, time steps, byte noise, the realtime
abort byte 0x18, EEPROM corruption and resets, and after every step checks:

1. the valve is never on SUPPLY longer than ``prime_timeout_ms``;
2. EXHAUST never comes before the servo can have settled at its commanded angle
   (travel measured from the farthest place a not-yet-settled servo may be; a
   manual EXHAUST, which the operator orders, and a reset are exempt);
3. after ABORT or 0x18 the safe state is reached within one tick: the gate is
   commanded to minimum flow and the sequence is over, except for the abort's own
   settle-then-vent (the valve stays on SUPPLY only for the settle time of that
   gate travel, never opens again, and ``EVT <ms> ABORTED`` follows);
4. every well-formed hardware command during a sequence gets exactly ``ERR BUSY``;
5. the settings image in EEPROM always carries a valid CRC after SAVE, and after
   any reset the settings are exactly what was last saved (or the defaults, with
   ``EVT SETTINGS DEFAULTS``, when the image was never saved or was corrupted);

plus: exactly one reply per complete line, no lost bytes, never hung.

The checks use models written here from the protocol contract, not the firmware's
code: our own line assembly (to count replies), our own CRC check (zlib), our own
servo-travel model. Settings values are read back from the core, since they are
its input here, not the property under test.
"""

from __future__ import annotations

import ctypes
import re
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field

import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, precondition, rule

pytest.importorskip("host.sim.firmware")
from host.board.dictionary import read_dictionary
from host.sim.firmware import FirmwareSim

_STAMPS = {"JUMP_TABLE_SERVO_MIN_DEG": 0, "JUMP_TABLE_SERVO_MAX_DEG": 160}
"""The shipped table's servo-limit stamps, the defaults of the two limit settings."""
KEYS = list(read_dictionary().setting_keys)
DEFAULTS = {
    s.key: s.default if isinstance(s.default, int) else _STAMPS[s.default]
    for s in read_dictionary().settings
}
IMAGE_LEN = 2 + 2 * len(KEYS)  # version, count, values; then the CRC32 (LE)
HARDWARE = {"JUMP", "ANGLE", "PRIME", "EXHAUST", "TABLE?", "SET", "SAVE"}
LINE_MAX = 63
_NUMBER = re.compile(r"^\d+(\.\d)?$")
_UINT = re.compile(r"^\d+$")

_SIM: FirmwareSim | None = None


def shared_sim() -> FirmwareSim:
    """One library load for all examples (each example starts it from a new board)."""
    global _SIM
    if _SIM is None:
        _SIM = FirmwareSim()
    return _SIM


_RESTYPES = {
    "servo_angle": ctypes.c_uint16,
    "settings_get": ctypes.c_uint16,
    "sequencer_busy": ctypes.c_bool,
    "sequencer_state": ctypes.c_int,
}


def lib_call(sim: FirmwareSim, name: str, *args: int) -> int:
    """Read one value from the core (settings, servo angle, busy) through ctypes."""
    fn = getattr(sim._lib, name)
    fn.restype = _RESTYPES[name]
    fn.argtypes = [ctypes.c_int] * len(args)
    return int(fn(*args))


@dataclass
class LineModel:
    """The protocol's line assembly, written from the contract (counts expected replies)."""

    text: str = ""
    overflow: bool = False
    complete: list[str] = field(default_factory=list)

    def feed(self, data: bytes) -> None:
        for b in data:
            if b == 0x18:
                continue  # realtime abort: never part of a line
            if b in (0x0A, 0x0D):
                if self.overflow:
                    self.complete.append("\x00TOO_LONG")
                elif self.text.strip(" "):
                    self.complete.append(self.text.strip(" "))
                self.text, self.overflow = "", False
            elif b < 0x20 or b == 0x7F or (b == 0x20 and not self.text):
                continue
            elif len(self.text) >= LINE_MAX:
                self.overflow = True
            else:
                self.text += chr(b)

    def reset(self) -> None:
        self.text, self.overflow = "", False


def well_formed_hardware(line: str) -> bool:
    """A hardware command the firmware can only answer with ERR BUSY during a sequence."""
    words = [w for w in line.split(" ") if w]  # the firmware splits on blanks only
    if not words:
        return False
    cmd = words[0].upper()
    if cmd not in HARDWARE:
        return False
    if cmd in ("JUMP", "ANGLE"):
        return len(words) == 2 and bool(_NUMBER.match(words[1]))
    if cmd == "SET":
        return len(words) == 3 and words[1].lower() in KEYS and bool(_UINT.match(words[2]))
    return len(words) == 1


COMMANDS = st.one_of(
    st.builds(lambda v: f"JUMP {v / 10:.1f}", st.integers(0, 2000)),
    st.builds(lambda v: f"jump {v}", st.integers(20, 140)),
    st.builds(lambda v: f"ANGLE {v / 10:.1f}", st.integers(0, 1800)),
    st.sampled_from(["PRIME", "EXHAUST", "ABORT", "STATUS?", "INFO?", "TABLE?", "ID?", "SAVE"]),
    st.builds(lambda k: f"GET {k}", st.sampled_from([*KEYS, "nothing"])),
    st.builds(
        lambda k, v: f"SET {k} {v}",
        st.sampled_from(KEYS),
        st.one_of(st.integers(0, 25000), st.sampled_from([10, 100, 400, 2600, 20000])),
    ),
)
NOISE = st.binary(min_size=1, max_size=80)


class FirmwareMachine(RuleBasedStateMachine):
    """Commands, time, noise, aborts, corruption and resets; invariants after each step."""

    @initialize()
    def boot(self) -> None:
        self.sim = shared_sim()
        self.sim._lib.sim_init()  # a new board: erased EEPROM, clock 0
        self.sim.read_bytes()  # what the previous example's board sent
        self.sim.timeline.clear()
        self.sim._drain()
        self.lines = LineModel()
        self.pending: list[str] = []  # complete lines sent, not yet answered
        self.seen = 0  # timeline samples already checked
        self.busy = False  # a JUMP or an abort runs (from the output stream)
        self.manual = False  # a manual prime runs
        self.supply = False
        self.supply_since = 0
        self.gate = Gate(self._settle)  # where the gate physically may be (safety checks)
        self.known = Gate(self._settle)  # what the firmware can know of it (deadlines)
        self.exempt_until = -1  # ms of a manual EXHAUST reply: that vent is ordered
        self.abort_vent_by: int | None = None
        self.saved: dict[str, int] | None = None  # what the last SAVE wrote
        self.expect_defaults = True
        self._after_boot(first=True)

    # ---- stimulus ------------------------------------------------------------------

    def _send(self, data: bytes, ms: int = 1) -> None:
        self.lines.feed(data)
        self.pending += self.lines.complete
        self.lines.complete = []
        self.sim.write(data)
        self._run(ms)

    def _run(self, ms: int) -> None:
        for _ in range(ms // 50):
            self.sim.run(50)
            self._check_outputs()
        if ms % 50:
            self.sim.run(ms % 50)
            self._check_outputs()

    @rule(line=COMMANDS)
    def command(self, line: str) -> None:
        self._send(line.encode() + b"\n")

    @rule(ms=st.sampled_from([1, 3, 20, 100, 400, 1000, 3000]))
    def wait(self, ms: int) -> None:
        self._run(ms)

    @rule(data=NOISE)
    def noise(self, data: bytes) -> None:
        self._send(data)

    @rule(line=COMMANDS, split=st.integers(0, 20))
    def split_line(self, line: str, split: int) -> None:
        """A command whose bytes arrive in two bursts, with a realtime abort between."""
        data = line.encode() + b"\r\n"
        self._send(data[:split])
        self._abort_checked(b"\x18")
        self._send(data[split:])

    @rule()
    def realtime_abort(self) -> None:
        self._abort_checked(b"\x18")

    @rule()
    def abort_line(self) -> None:
        self._abort_checked(b"\nABORT\n")  # the newline ends any noise left on the line

    @rule(watchdog=st.booleans())
    def reset(self, watchdog: bool) -> None:
        self._run(1)
        assert not self.pending, f"lines never answered before reset: {self.pending}"
        self.sim.reset(watchdog)
        self.lines.reset()
        self._after_boot(watchdog)

    @precondition(lambda self: self.saved is not None)
    @rule(addr=st.integers(0, IMAGE_LEN + 3), value=st.integers(0, 255))
    def corrupt_eeprom(self, addr: int, value: int) -> None:
        self.sim.eeprom_write(addr, value)
        image = bytes(self.sim.eeprom_read(i) for i in range(IMAGE_LEN + 4))
        if not image_valid(image):
            self.expect_defaults = True
            self.saved = None

    # ---- the abort invariant ---------------------------------------------------------

    def _abort_checked(self, data: bytes) -> None:
        # The vent deadline is what the firmware can know: after a reset it cannot
        # know where the gate stopped, so it must wait out a travel from either end.
        known = self.known
        lo, hi = known.span_at(self.sim.millis)
        travel = max(abs(self._min_angle() - lo), abs(self._min_angle() - hi))
        if self._min_angle() == known.angle:
            vent_by = max(known.settled_at, self.sim.millis + self._settle(0))
        else:
            vent_by = self.sim.millis + self._settle(travel)
        self._send(data)
        assert lib_call(self.sim, "servo_angle") == self._min_angle(), "gate not closed at once"
        busy = lib_call(self.sim, "sequencer_busy")
        assert not busy or lib_call(self.sim, "sequencer_state") == 2, "sequence went on"
        if busy:
            self.abort_vent_by = vent_by
        else:
            assert not self.supply, "abort over, valve still on SUPPLY"

    # ---- checks on the output stream -------------------------------------------------

    def _settle(self, travel_tenths: int) -> int:
        per = lib_call(self.sim, "settings_get", 3)
        return lib_call(self.sim, "settings_get", 2) + (per * travel_tenths + 9) // 10

    def _min_angle(self) -> int:
        return lib_call(self.sim, "settings_get", 7) * 10

    def _servo_to(self, ms: int, angle: int) -> None:
        for gate in (self.gate, self.known):
            gate.move(ms, angle)

    def _check_outputs(self) -> None:
        assert self.sim.lost == 0 and not self.sim.hung
        for line in self.sim.read_lines():
            self._stream(line)
        timeout = lib_call(self.sim, "settings_get", 1)
        for s in self.sim.timeline[self.seen :]:
            angle = round(s.angle_deg * 10)
            if angle != self.gate.angle:
                self._servo_to(s.ms, angle)
            if s.supply and not self.supply:
                assert self.abort_vent_by is None, "valve opened again during an abort"
                self.supply, self.supply_since = True, s.ms
            elif not s.supply and self.supply:
                self.supply = False
                assert s.ms - self.supply_since <= timeout, "SUPPLY longer than the timeout"
                if s.ms != self.exempt_until:
                    assert s.ms >= self.gate.settled_at, (
                        f"EXHAUST at {s.ms} ms before the servo settled at "
                        f"{self.gate.settled_at} ms"
                    )
        self.seen = len(self.sim.timeline)
        now = self.sim.millis - 1
        if self.supply:
            assert now - self.supply_since <= timeout, "still on SUPPLY after the timeout"
        if self.abort_vent_by is not None and self.supply:
            assert now <= self.abort_vent_by, "abort did not vent within the settle time"

    def _stream(self, line: str) -> None:
        if line.startswith(("OK ", "ERR ")):
            assert self.pending, f"a reply without a line: {line}"
            sent = self.pending.pop(0)
            if self.busy and well_formed_hardware(sent):
                assert line == "ERR BUSY", f"{sent!r} during a sequence got {line!r}"
            if self.manual:  # a manual prime: no stroke, no settings change on top of it
                assert not line.startswith(("OK JUMP", "OK SET", "OK SAVE")), (sent, line)
            if line.startswith("OK JUMP"):
                self.busy = True
            elif line == "OK PRIME" and not self.manual:
                self.manual = True
            elif line == "OK EXHAUST" and self.manual:
                self.exempt_until = self.sim.millis - 1
            elif line == "OK SAVE":
                self._check_image()
                self.saved = {k: lib_call(self.sim, "settings_get", i) for i, k in enumerate(KEYS)}
                self.expect_defaults = False
            return
        match = re.match(r"EVT (\d+) (\w+)", line)
        if not match:
            return
        name = match.group(2)
        if name in ("DONE", "ABORTED"):
            self.busy = self.manual = False
            self.abort_vent_by = None
        elif name == "TIMEOUT":
            self.busy = False  # a JUMP's last line of defence, or a manual prime's abort
            self.manual = False
            self.busy = bool(lib_call(self.sim, "sequencer_busy"))
        elif name == "EXHAUST" and self.manual:
            self.manual = False

    @invariant()
    def replies_complete(self) -> None:
        """Every complete line sent so far has had its one reply (the sim is synchronous)."""
        if hasattr(self, "pending"):
            assert not self.pending, f"unanswered lines: {self.pending}"

    # ---- settings: the CRC survives SET/SAVE and resets ------------------------------

    def _check_image(self) -> None:
        image = bytes(self.sim.eeprom_read(i) for i in range(IMAGE_LEN + 4))
        assert image_valid(image), "SAVE wrote an image whose CRC does not check"

    def _after_boot(self, watchdog: bool = False, first: bool = False) -> None:
        self.pending = []
        self.busy = self.manual = self.supply = False
        self.abort_vent_by = None
        lines = self.sim.read_lines()
        assert lines and lines[0].startswith("READY "), lines
        assert any(re.match(r"EVT \d+ RESET WATCHDOG", x) for x in lines) == watchdog, lines
        defaults = any(re.match(r"EVT \d+ SETTINGS DEFAULTS", x) for x in lines)
        assert defaults == self.expect_defaults, (lines, self.expect_defaults)
        want = self.saved if self.saved is not None else DEFAULTS
        got = {k: lib_call(self.sim, "settings_get", i) for i, k in enumerate(KEYS)}
        assert got == want, (got, want)
        self.seen = len(self.sim.timeline)
        self.supply = False
        # A reset does not move the gate: it is wherever the last commands left it,
        # possibly outside the limits the reset loaded (limits SET, not saved); at
        # the first power-on anywhere in 0..180 deg. Then the firmware commands the
        # minimum-flow angle.
        now, angle = self.sim.millis, lib_call(self.sim, "servo_angle")
        physical = FULL_RANGE if first else self.gate.span_at(now)
        self.gate = Gate.at_boot(now, angle, physical, self._settle)
        self.known = Gate.at_boot(now, angle, FULL_RANGE, self._settle)
        for line in lines[1:]:
            self._stream(line)


FULL_RANGE = (0, 1800)
"""The servo's mechanical range in 0.1 deg (the widest the limit settings allow)."""


@dataclass
class Gate:
    """Where the SOFD gate may be: a move cut short leaves it anywhere between the
    angles commanded since it last settled (docs/SAFETY.md, the servo model). When
    the last move ends follows from the settle settings in force when it is asked,
    so a settle time SET while the gate moves applies to that move."""

    settle: Callable[[int], int]
    angle: int = 0
    span: tuple[int, int] = (0, 0)
    moved_at: int = 0
    travel: int = 0

    @property
    def settled_at(self) -> int:
        return self.moved_at + self.settle(self.travel)

    def span_at(self, ms: int) -> tuple[int, int]:
        if ms >= self.settled_at:
            return (self.angle, self.angle)
        return (min(self.span[0], self.angle), max(self.span[1], self.angle))

    def move(self, ms: int, angle: int) -> None:
        lo, hi = self.span_at(ms)
        self.span = (lo, hi)
        self.moved_at, self.travel = ms, max(abs(angle - lo), abs(angle - hi))
        self.angle = angle

    @classmethod
    def at_boot(
        cls, ms: int, angle: int, was: tuple[int, int], settle: Callable[[int], int]
    ) -> Gate:
        """The firmware commands ``angle`` at boot; the gate is somewhere in ``was``."""
        lo, hi = min(was[0], angle), max(was[1], angle)
        return cls(settle, angle, (lo, hi), ms, max(angle - lo, hi - angle))


def image_valid(image: bytes) -> bool:
    """Our own check of the settings image: version 1, key count, CRC32 (zlib) LE."""
    body, crc = image[:IMAGE_LEN], int.from_bytes(image[IMAGE_LEN : IMAGE_LEN + 4], "little")
    return body[0] == 1 and body[1] == len(KEYS) and zlib.crc32(body) == crc


FirmwareMachine.TestCase.settings = settings(
    max_examples=150,
    stateful_step_count=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
TestFirmwareProperties = FirmwareMachine.TestCase


@pytest.mark.slow
def test_firmware_properties_long() -> None:
    """The same machine, more and longer runs (CI's slow job)."""
    from hypothesis.stateful import run_state_machine_as_test

    run_state_machine_as_test(
        FirmwareMachine,
        settings=settings(
            max_examples=600,
            stateful_step_count=80,
            deadline=None,
            suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
        ),
    )
