"""Links: what carries bytes between :class:`~host.board.Board` and a firmware.

The client speaks the protocol over any :class:`Link`. Two kinds exist: a serial
port (:class:`SerialLink`: a real board, or the simavr rig's pty) and the
firmware core compiled for the host (:class:`host.sim.SimLink`), which runs on
its own virtual clock. Every timeout the client keeps is measured on the link's
clock, so a 2 s reply timeout means 2 s of firmware time on either, and the same
client code, HIL checks and jump loop run unchanged against all three devices.
"""

from __future__ import annotations

import contextlib
import time
from typing import Protocol

import serial


class Link(Protocol):
    """Bytes to and from one firmware, and that firmware's clock."""

    name: str
    """What the link is connected to, for messages (a port path, ``host-compiled firmware``)."""

    def write(self, data: bytes) -> None:
        """Send bytes (all of them; OSError when the link is gone)."""

    def read(self, timeout: float) -> bytes:
        """Received bytes, waiting at most ``timeout`` s for the first; may return b"" early."""

    def now(self) -> float:
        """Seconds on the link's clock (monotonic)."""

    def sleep(self, seconds: float) -> None:
        """Let ``seconds`` pass on the link's clock."""

    def reset(self) -> None:
        """Reset the firmware as a DTR pulse does (a port without DTR ignores it)."""

    def close(self) -> None:
        """Release the link; the firmware keeps running where it can."""


class SerialLink:
    """A pyserial port: wall-clock time, DTR as the reset line."""

    POLL_S = 0.05
    """Longest a single read blocks, so the caller's deadline is kept to within this."""

    def __init__(self, ser: serial.SerialBase, name: str = "") -> None:
        self.ser = ser
        self.name = name or getattr(ser, "port", "") or "?"

    @classmethod
    def open(cls, port: str, baud: int, dtr: bool) -> SerialLink:
        """Open ``port`` with DTR already at ``dtr`` (low: an Arduino does not reboot)."""
        ser = serial.serial_for_url(port, baudrate=baud, timeout=cls.POLL_S, do_not_open=True)
        ser.dtr = dtr
        ser.open()
        return cls(ser, port)

    def write(self, data: bytes) -> None:
        try:
            self.ser.write(data)
            self.ser.flush()
        except (serial.SerialException, TypeError) as exc:  # TypeError: fd already closed
            raise OSError(str(exc)) from exc

    def read(self, timeout: float) -> bytes:
        try:
            return self.ser.read(max(1, self.ser.in_waiting))
        except (serial.SerialException, TypeError) as exc:
            raise OSError(str(exc)) from exc

    def now(self) -> float:
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        time.sleep(max(0.0, seconds))

    def reset(self) -> None:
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
