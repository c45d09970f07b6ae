"""The firmware core compiled for the host, driven from Python (tests, simulate, HIL).

``build`` compiles ``firmware/src`` + ``firmware/hal/host`` into a cached shared
library; ``firmware.FirmwareSim`` wraps its C API (``firmware/hal/host/sim.h``).
"""

from host.sim.build import BuildError, library_build
from host.sim.firmware import FirmwareSim, Sample

__all__ = ["BuildError", "FirmwareSim", "Sample", "library_build"]
