"""The AVR firmware ELF for the rig, from the firmware's offline PlatformIO build.

The build script (``firmware/pio-offline/build.py``, owned by the firmware)
prints ``<env>: <elf path>``; the ELF's name comes from the platform's builder,
so it is read from that output rather than assumed.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from host.simavr.build import REPO, RigUnavailable

BUILD_SCRIPT = REPO / "firmware" / "pio-offline" / "build.py"


def firmware_elf(env: str = "uno") -> Path:
    """Build (incrementally) and return the ELF of PlatformIO environment ``env``."""
    if not BUILD_SCRIPT.is_file():
        raise RigUnavailable(f"no offline firmware build script at {BUILD_SCRIPT}")
    result = subprocess.run(
        [sys.executable, str(BUILD_SCRIPT), "-e", env], capture_output=True, text=True, cwd=REPO
    )
    if result.returncode != 0:
        tail = "\n".join((result.stdout + result.stderr).strip().splitlines()[-8:])
        raise RigUnavailable(f"the offline firmware build failed:\n{tail}")
    for line in reversed(result.stdout.splitlines()):
        if line.startswith(f"{env}: "):
            elf = Path(line.split(": ", 1)[1].strip())
            if elf.is_file():
                return elf
    raise RigUnavailable(f"the firmware build printed no ELF for {env}")
