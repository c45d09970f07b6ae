"""``FirmwareSim``: the real firmware core on a virtual rig with a virtual clock.

Feed it lines or raw bytes, advance time, read the reply lines and the
timeline of outputs. Nothing happens between calls: ``run(ms)`` hands the
waiting bytes to the emulated UART interrupt one at a time, polling the core
after each, and polls it at least once per virtual millisecond; ``idle(ms)``
lets a stretch pass in which the board has nothing to do, without those polls
(days of bench time, to reach the clock's 24.8- and 49.7-day turns). By default all
waiting bytes arrive in the current millisecond; ``set_baud(115200)`` paces
them as a real line would (and lets the 64-byte receive ring overflow).

Each loaded library holds one firmware instance (C statics), so a second
``FirmwareSim`` on the same library gets a private copy of the file.
"""

from __future__ import annotations

import ctypes
import shutil
import tempfile
import weakref
from dataclasses import dataclass
from pathlib import Path

from host.sim.build import library_build

REALTIME_ABORT = b"\x18"
_IN_USE: set[str] = set()


class _Sample(ctypes.Structure):
    _fields_ = [
        ("ms", ctypes.c_uint32),
        ("valve", ctypes.c_uint8),
        ("led", ctypes.c_uint8),
        ("pulse_us", ctypes.c_uint16),
        ("angle", ctypes.c_uint16),
    ]


@dataclass(frozen=True)
class Sample:
    """One output change: valve True = SUPPLY; angle in degrees; pulse in us."""

    ms: int
    supply: bool
    led: bool
    pulse_us: int
    angle_deg: float


class FirmwareSim:
    """One simulated board running the firmware core: a new board (erased EEPROM,
    clock at 0) that has just powered on.

    ``table_dir`` selects a generated ``jump_table.c``/``.h`` pair other than
    the shipped one; ``library`` a prebuilt library (see
    :func:`host.sim.build.library_build`).
    """

    def __init__(self, table_dir: str | Path | None = None, library: str | Path | None = None):
        path = Path(library) if library is not None else library_build(table_dir)
        self._copy: Path | None = None
        if str(path) in _IN_USE:
            self._copy = Path(tempfile.mkdtemp(prefix="fwsim.")) / path.name
            shutil.copyfile(path, self._copy)
            path = self._copy
        _IN_USE.add(str(path))
        weakref.finalize(self, _release, str(path), self._copy)
        self._lib = ctypes.CDLL(str(path))
        self._declare()
        self._tx = bytearray()
        """Bytes the firmware sent, not yet consumed by ``read_lines``/``read_bytes``."""
        self.timeline: list[Sample] = []
        """Every output change since construction (never consumed)."""
        self._lib.sim_init()
        self._drain()

    def _declare(self) -> None:
        lib = self._lib
        u8p = ctypes.POINTER(ctypes.c_uint8)
        lib.sim_reset.argtypes = [ctypes.c_bool]
        lib.sim_rx_push.argtypes = [ctypes.c_char_p, ctypes.c_uint32]
        lib.sim_rx_push.restype = ctypes.c_uint32
        lib.sim_run.argtypes = [ctypes.c_uint32]
        lib.sim_idle.argtypes = [ctypes.c_uint32]
        lib.sim_idle.restype = ctypes.c_bool
        lib.sim_run_until_output.argtypes = [ctypes.c_uint32]
        lib.sim_run_until_output.restype = ctypes.c_uint32
        lib.sim_set_baud.argtypes = [ctypes.c_uint32]
        lib.sim_tx_take.argtypes = [u8p, ctypes.c_uint32]
        lib.sim_tx_take.restype = ctypes.c_uint32
        lib.sim_timeline_take.argtypes = [ctypes.POINTER(_Sample), ctypes.c_uint32]
        lib.sim_timeline_take.restype = ctypes.c_uint32
        lib.sim_lost.restype = ctypes.c_uint32
        lib.sim_millis.restype = ctypes.c_uint32
        lib.sim_hung.restype = ctypes.c_bool
        lib.sim_eeprom_peek.argtypes = [ctypes.c_uint16]
        lib.sim_eeprom_peek.restype = ctypes.c_uint8
        lib.sim_eeprom_poke.argtypes = [ctypes.c_uint16, ctypes.c_uint8]
        lib.sim_eeprom_size.restype = ctypes.c_uint16
        lib.table_lookup.argtypes = [ctypes.c_uint16]
        lib.table_lookup.restype = ctypes.c_uint16
        lib.sim_set_adc.argtypes = [ctypes.c_uint8, ctypes.c_uint16, ctypes.c_uint16]
        lib.sim_lookup_at.argtypes = [ctypes.c_uint16, ctypes.c_uint16]
        lib.sim_lookup_at.restype = ctypes.c_int32
        lib.sim_margin_at.argtypes = [ctypes.c_uint16]
        lib.sim_margin_at.restype = ctypes.c_int32

    # -- stimulus --------------------------------------------------------------
    def reset(self, watchdog: bool = False) -> None:
        """Reset the MCU (power-on, or as the watchdog does); EEPROM survives."""
        self._lib.sim_reset(watchdog)
        self._drain()

    def write(self, data: bytes) -> None:
        """Bytes sent to the board; ``run`` delivers them in order, 0x18 = realtime abort."""
        accepted = self._lib.sim_rx_push(data, len(data))
        if accepted != len(data):
            raise OverflowError("simulated wire full: run() before writing more")

    def write_some(self, data: bytes) -> int:
        """Put as much of ``data`` on the wire as fits; returns how many bytes did."""
        return int(self._lib.sim_rx_push(data, len(data)))

    def set_baud(self, baud: int) -> None:
        """Deliver received bytes at ``baud`` (8N1) instead of all within one ms (0)."""
        self._lib.sim_set_baud(baud)

    def realtime_abort(self) -> None:
        """Send the single-byte realtime abort (0x18)."""
        self.write(REALTIME_ABORT)

    def send(self, line: str) -> None:
        """One command line (newline added)."""
        self.write(line.encode("ascii") + b"\n")

    def run(self, ms: int) -> None:
        """Advance virtual time by ``ms`` milliseconds."""
        self._lib.sim_run(ms)
        self._drain()

    def idle(self, ms: int) -> None:
        """Let ``ms`` milliseconds pass with the board idle, without polling each one
        (weeks of bench time in microseconds). Only for stretches where nothing is
        running: the firmware would have found nothing to do in them."""
        if not self._lib.sim_idle(ms):
            raise RuntimeError("idle() with bytes still on their way to the board")

    def run_until_output(self, limit_ms: int) -> int:
        """Advance virtual time until the firmware has sent something, at most ``limit_ms``.

        Returns the milliseconds run (0 when output was already waiting)."""
        if self._tx:
            return 0
        ran = int(self._lib.sim_run_until_output(limit_ms))
        self._drain()
        return ran

    def command(self, line: str, ms: int = 2) -> list[str]:
        """Send a line, run ``ms``, return the lines that came back."""
        self.send(line)
        self.run(ms)
        return self.read_lines()

    def run_until(self, prefix: str, limit_ms: int = 5000) -> list[str]:
        """Run 1 ms at a time until a line starting with ``prefix`` arrives.

        Returns (and consumes) every line up to and including it; raises
        TimeoutError after ``limit_ms``.
        """
        lines: list[str] = []
        for _ in range(limit_ms):
            self.run(1)
            lines += self.read_lines()
            if any(line.startswith(prefix) for line in lines):
                return lines
        raise TimeoutError(f"no line starting with {prefix!r} within {limit_ms} ms: {lines}")

    # -- observation -----------------------------------------------------------
    def read_lines(self) -> list[str]:
        """Complete lines received since the last call (a partial line stays)."""
        *complete, rest = self._tx.split(b"\n")
        self._tx = bytearray(rest)
        return [line.decode("ascii", errors="replace") for line in complete]

    def read_bytes(self) -> bytes:
        """Every byte received since the last call, as sent (the link's view)."""
        out, self._tx = bytes(self._tx), bytearray()
        return out

    @property
    def millis(self) -> int:
        """The firmware's millisecond clock."""
        return int(self._lib.sim_millis())

    @property
    def hung(self) -> bool:
        """True after the test-only HANG command stopped the main loop."""
        return bool(self._lib.sim_hung())

    @property
    def lost(self) -> int:
        """Bytes or samples dropped because a simulator queue was full."""
        return int(self._lib.sim_lost())

    def set_adc(self, channel: int, counts: int, supply_counts: int | None = None) -> None:
        """What ADC ``channel`` reads (10-bit counts): ``counts`` while the valve is at
        EXHAUST, ``supply_counts`` (default the same) while it is at SUPPLY."""
        self._lib.sim_set_adc(channel, counts, counts if supply_counts is None else supply_counts)

    def eeprom_read(self, addr: int) -> int:
        """One byte of the simulated EEPROM."""
        return int(self._lib.sim_eeprom_peek(addr))

    @property
    def eeprom_size(self) -> int:
        """Bytes of simulated EEPROM."""
        return int(self._lib.sim_eeprom_size())

    def eeprom_write(self, addr: int, value: int) -> None:
        """Change the simulated EEPROM directly (e.g. to corrupt the settings)."""
        self._lib.sim_eeprom_poke(addr, value)

    def table_lookup(self, target_tenths: int) -> int:
        """The firmware's own ``table_lookup()``: angle (0.1 deg) for an apex (0.1 mm)."""
        return int(self._lib.table_lookup(target_tenths))

    def lookup_at(self, kpa_tenths: int, target_tenths: int) -> int | None:
        """The firmware's 2-D lookup: angle (0.1 deg) for an apex at a supply pressure
        (0.1 kPa); None below the lowest row. A 1-D table ignores the pressure."""
        angle = int(self._lib.sim_lookup_at(kpa_tenths, target_tenths))
        return None if angle < 0 else angle

    def margin_at(self, kpa_tenths: int) -> int | None:
        """The firmware's margin (0.1 mm) at a supply pressure; None below the lowest row."""
        margin = int(self._lib.sim_margin_at(kpa_tenths))
        return None if margin < 0 else margin

    def _drain(self) -> None:
        buf = (ctypes.c_uint8 * 4096)()
        while n := self._lib.sim_tx_take(buf, len(buf)):
            self._tx += bytes(buf[:n])
        samples = (_Sample * 1024)()
        while n := self._lib.sim_timeline_take(samples, len(samples)):
            self.timeline.extend(
                Sample(s.ms, bool(s.valve), bool(s.led), s.pulse_us, s.angle / 10.0)
                for s in samples[:n]
            )


def _release(path: str, copy: Path | None) -> None:
    _IN_USE.discard(path)
    if copy is not None:
        shutil.rmtree(copy.parent, ignore_errors=True)
