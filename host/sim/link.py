"""The host-compiled firmware behind the same link as a serial port.

``Board(SimLink(FirmwareSim()))`` talks to the real firmware core exactly as
``Board.open("/dev/ttyACM0")`` talks to a flashed board: the same client, the
same jump loop, the same conformance checks. Time is the firmware's virtual
clock: a read runs the firmware until it has sent something (or the timeout
has passed in firmware time), so a whole JUMP takes milliseconds of wall time
and every event stamp is reproducible.
"""

from __future__ import annotations

import math

from host.sim.firmware import FirmwareSim


class SimLink:
    """A :class:`~host.board.link.Link` to a :class:`FirmwareSim` (a new board by default)."""

    name = "host-compiled firmware"

    def __init__(self, sim: FirmwareSim | None = None) -> None:
        self.sim = sim if sim is not None else FirmwareSim()

    def write(self, data: bytes) -> None:
        # The simulated wire holds 4095 bytes; a longer burst is handed over as the
        # firmware takes it, which is what a UART at full speed does too.
        view = memoryview(data)
        while view:
            taken = self.sim.write_some(bytes(view))
            view = view[taken:]
            if view:
                self.sim.run(1)

    def read(self, timeout: float) -> bytes:
        self.sim.run_until_output(max(1, math.ceil(timeout * 1000)))
        return self.sim.read_bytes()

    def now(self) -> float:
        return self.sim.millis / 1000.0

    def sleep(self, seconds: float) -> None:
        self.sim.run(max(0, round(seconds * 1000)))

    def reset(self) -> None:
        # What the old session sent is gone, as a serial port flushes its input on
        # open: otherwise its banner would be taken for this reset's.
        self.sim.read_bytes()
        self.sim.reset()

    def close(self) -> None:
        """Nothing to release: the simulated board stays as it is."""
