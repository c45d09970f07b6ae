"""The firmware core compiled for the host, driven from Python (tests, simulate, HIL).

``build`` compiles ``firmware/src`` + ``firmware/hal/host`` into a cached shared
library; ``firmware.FirmwareSim`` wraps its C API (``firmware/hal/host/sim.h``);
``link.SimLink`` puts it behind the same link as a serial port, for
:class:`host.board.Board`.
"""

from host.sim.build import BuildError, library_build
from host.sim.firmware import FirmwareSim, Sample
from host.sim.link import SimLink

__all__ = ["BuildError", "FirmwareSim", "Sample", "SimLink", "library_build"]
