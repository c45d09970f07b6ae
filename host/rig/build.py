"""Compile the simavr rig program on demand.

Built by whoever needs it (pytest, ``host hil --sim``) instead of a separate
make step, and cached under ``build/rig/<hash>/`` by a hash of the source and
the flags, so editing ``rig.c`` rebuilds and nothing else does. A missing
libsimavr is the common failure on a fresh machine; it becomes one clear
:class:`RigUnavailable` message naming the Debian packages, never a traceback.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SOURCE = REPO / "firmware" / "simavr" / "rig.c"
CACHE = REPO / "build" / "rig"
INCLUDE = Path("/usr/include/simavr")
CFLAGS = ("-O2", "-Wall", "-Wextra", "-std=c11", f"-I{INCLUDE}")
LIBS = ("-lsimavr", "-lsimavrparts", "-lelf", "-lpthread", "-lutil")
PACKAGES = "simavr libsimavr-dev libelf-dev"


class RigUnavailable(RuntimeError):
    """The rig cannot be built or run here (no compiler, no libsimavr, no ELF)."""


def _compiler() -> str:
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        raise RigUnavailable("no C compiler (cc/gcc) found to build the simavr rig")
    return cc


def rig_binary(source: Path = SOURCE, cache: Path = CACHE) -> Path:
    """Path of the compiled rig, building it first if this source was never built."""
    if not (INCLUDE / "sim_avr.h").is_file():
        raise RigUnavailable(
            f"libsimavr headers not found in {INCLUDE}; install: apt-get install {PACKAGES}"
        )
    cc = _compiler()
    text = source.read_bytes()
    key = hashlib.sha256(text + repr((cc, CFLAGS, LIBS)).encode()).hexdigest()[:16]
    out = cache / key / "rig"
    if out.is_file() and os.access(out, os.X_OK):
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    # Compile to a private name and rename: two test workers building at once
    # must never see (or run) a half-written binary.
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=".rig-")
    os.close(fd)
    cmd = [cc, *CFLAGS, str(source), "-o", tmp, *LIBS]
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        Path(tmp).unlink(missing_ok=True)
        detail = result.stderr.strip().splitlines()
        hint = detail[-1] if detail else f"exit {result.returncode}"
        raise RigUnavailable(
            f"building the simavr rig failed ({hint}); it needs: apt-get install {PACKAGES}"
        )
    os.chmod(tmp, 0o755)
    os.replace(tmp, out)
    return out
