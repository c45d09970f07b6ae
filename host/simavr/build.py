"""Compile the simavr rig program on demand (cached by :mod:`host.cbuild`).

Built by whoever needs it (pytest, ``host hil --sim``) instead of a separate
make step. A missing libsimavr is the common failure on a fresh machine; it
becomes one clear :class:`RigUnavailable` message naming the Debian packages,
never a traceback.
"""

from __future__ import annotations

from pathlib import Path

from host.cbuild import CBuildError, build

REPO = Path(__file__).resolve().parents[2]
SOURCE = REPO / "firmware" / "simavr" / "rig.c"
INCLUDE = Path("/usr/include/simavr")
CFLAGS = ("-O2", "-Wall", "-Wextra", "-std=c11", f"-I{INCLUDE}")
LIBS = ("-lsimavr", "-lsimavrparts", "-lelf", "-lpthread", "-lutil")
PACKAGES = "simavr libsimavr-dev libelf-dev"


class RigUnavailable(RuntimeError):
    """The rig cannot be built or run here (no compiler, no libsimavr, no ELF)."""


def rig_binary(source: Path = SOURCE) -> Path:
    """Path of the compiled rig, building it first if this source was never built."""
    if not (INCLUDE / "sim_avr.h").is_file():
        raise RigUnavailable(
            f"libsimavr headers not found in {INCLUDE}; install: apt-get install {PACKAGES}"
        )
    try:
        return build("simavr-rig", [source], "rig", flags=CFLAGS, libs=LIBS)
    except CBuildError as exc:
        detail = exc.stderr.strip().splitlines() or [str(exc)]
        raise RigUnavailable(
            f"building the simavr rig failed ({detail[-1]}); it needs: apt-get install {PACKAGES}"
        ) from None
