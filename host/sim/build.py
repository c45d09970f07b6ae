"""Compile the firmware core plus the host HAL into a shared library, cached.

The cache key is a hash of every source and header, the flags and the
compiler, so a library is rebuilt only when something changed. Builds go to a
temporary name and are renamed into place, so two pytest processes building at
once both end up with a complete library.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
FIRMWARE = REPO / "firmware"
CACHE = REPO / "build" / "host-sim"
CFLAGS = (
    "-shared",
    "-fPIC",
    "-O1",
    "-g",
    "-std=c11",
    "-Wall",
    "-Wextra",
    "-Werror",
    "-Wconversion",
    "-Wno-sign-conversion",
    "-DFW_TEST_HOOKS",
)


class BuildError(RuntimeError):
    """The host compiler is missing or rejected the firmware sources."""


def _sources(table_dir: Path | None) -> tuple[list[Path], list[Path]]:
    """(C files, include dirs): the core, the host HAL, and the chosen table."""
    core = sorted(p for p in (FIRMWARE / "src").glob("*.c") if p.name != "jump_table.c")
    includes = [FIRMWARE / "include", FIRMWARE / "hal" / "host"]
    if table_dir is None:
        core.append(FIRMWARE / "src" / "jump_table.c")
    else:
        c_file, h_dir = _table_pair(Path(table_dir))
        core.append(c_file)
        includes.insert(0, h_dir)  # its jump_table.h shadows the shipped one
    return core + sorted((FIRMWARE / "hal" / "host").glob("*.c")), includes


def _table_pair(table_dir: Path) -> tuple[Path, Path]:
    """(jump_table.c, dir of jump_table.h): a flat pair, or ``host codegen -o`` output."""
    for c_dir, h_dir in ((table_dir, table_dir), (table_dir / "src", table_dir / "include")):
        if (c_dir / "jump_table.c").is_file() and (h_dir / "jump_table.h").is_file():
            return c_dir / "jump_table.c", h_dir
    raise BuildError(f"{table_dir} holds no jump_table.c/jump_table.h pair")


def _compiler() -> str:
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise BuildError("no host C compiler (cc) found")
    return cc


def library_build(table_dir: str | Path | None = None, extra_flags: tuple[str, ...] = ()) -> Path:
    """Path of the shared library for the shipped table or the one in ``table_dir``.

    ``table_dir`` holds ``jump_table.c`` and ``jump_table.h`` side by side, or is
    a ``host codegen -o`` output dir (``src/jump_table.c``, ``include/jump_table.h``).
    """
    cc = _compiler()
    sources, includes = _sources(None if table_dir is None else Path(table_dir))
    flags = [*CFLAGS, *extra_flags, *(f"-I{d}" for d in includes)]
    digest = hashlib.sha256()
    for item in [cc, *flags]:
        digest.update(item.encode() + b"\0")
    headers = [h for d in includes for h in sorted(Path(d).glob("*.h"))]
    for path in [*sources, *headers]:
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    target = CACHE / digest.hexdigest()[:20] / "libfirmware.so"
    if target.is_file():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".libfirmware.", suffix=".so", dir=target.parent)
    os.close(fd)
    try:
        result = subprocess.run(
            [cc, *flags, *map(str, sources), "-o", tmp], capture_output=True, text=True
        )
        if result.returncode != 0:
            raise BuildError(f"host build of the firmware failed:\n{result.stderr}")
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return target
