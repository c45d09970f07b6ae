"""Compile host C code on first use and cache the result: one helper, one cache root.

Four parts of the toolchain are C compiled on the user's machine: the firmware
core with its host HAL (:mod:`host.sim`), the simavr rig (:mod:`host.simavr`),
the dynamic model's integrator kernel (:mod:`host.models.dynamic.integrate`)
and the foreign worlds' physics (:mod:`host.worlds.kernel`).
Each asks :func:`build` for a program or shared library; the result is kept under
:func:`cache_root` in a folder named after a hash of everything that decides the
output (the compiler, the flags, every source and every header of the listed
include dirs), so an edit rebuilds and nothing else does. A build goes to a
private temporary name and is renamed into place, so two processes building the
same thing at once (pytest workers, CI) both end with a complete file.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path

CACHE_ENV = "IPAM_CACHE_DIR"
"""Set to put the cache somewhere else (default: ``$XDG_CACHE_HOME/ipam-host``)."""


class CBuildError(RuntimeError):
    """No C compiler, or the compiler rejected the sources (``stderr`` holds its words)."""

    def __init__(self, message: str, stderr: str = "") -> None:
        super().__init__(message)
        self.stderr = stderr


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".probe-{os.getpid()}"
        probe.write_text("")
        probe.unlink()
        return True
    except OSError:
        return False


def cache_root() -> Path:
    """Where every compiled artefact lives: ``$IPAM_CACHE_DIR``, else the per-user cache.

    The per-user cache (not the repository's ``build/``) because the dynamic
    model's kernel is compiled from an installed package too; a read-only home
    falls back to the temp folder.
    """
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    path = Path(base) / "ipam-host"
    if _writable(path):
        return path
    return Path(tempfile.gettempdir()) / f"ipam-host-{os.getuid()}"


def compiler() -> str:
    """The host C compiler: ``$CC``, else ``cc``, else ``gcc``."""
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise CBuildError("no host C compiler found (install gcc, or set CC)")
    return cc


def build(
    name: str,
    sources: Sequence[Path],
    output: str,
    *,
    flags: Sequence[str] = (),
    libs: Sequence[str] = (),
    includes: Sequence[Path] = (),
) -> Path:
    """Path of ``output`` built from ``sources``, compiling it first if this input never was.

    ``name`` names the cache folder (``<cache_root>/<name>/<hash>/<output>``);
    ``includes`` are project include dirs: passed as ``-I`` and hashed with their
    headers (system headers go in ``flags`` and are not hashed); ``libs`` come
    after the sources on the command line, where the linker wants them.
    """
    cc = compiler()
    args = [*flags, *(f"-I{d}" for d in includes)]
    digest = hashlib.sha256()
    for item in [cc, *args, "--", *libs]:
        digest.update(item.encode() + b"\0")
    headers = [h for d in includes for h in sorted(Path(d).glob("*.h"))]
    for path in [*sources, *headers]:
        digest.update(Path(path).name.encode() + b"\0" + Path(path).read_bytes())
    target = cache_root() / name / digest.hexdigest()[:20] / output
    if target.is_file():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{output}.", dir=target.parent)
    os.close(fd)
    try:
        command = [cc, *args, *map(str, sources), "-o", tmp, *libs]
        result = subprocess.run(command, capture_output=True, text=True)
        if result.returncode != 0:
            raise CBuildError(f"compiling {name} failed:\n{result.stderr.strip()}", result.stderr)
        os.chmod(tmp, 0o755)
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return target
