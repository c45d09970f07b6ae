"""Atomic file output: a reader never sees a half-written file.

Every file the toolchain writes (calibration.json, generated firmware tables,
datasets, reports) goes through these helpers: the bytes land in a temporary file
in the same directory, are flushed to disk, then renamed over the target. A crash
or a kill at any point leaves either the old file or the new one, never a mix.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path


def _umask() -> int:
    """The process umask (reading it means setting it, so it is put straight back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _mode_for(path: Path, default: int) -> int:
    """Mode of the replaced file if there is one, else ``default`` under the umask.

    ``mkstemp``/``mkdtemp`` create 0600/0700 for privacy; an output that a plain
    ``open()`` would have made 0644 must not become unreadable to the group.
    """
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        return default & ~_umask()


def write_bytes(path: str | Path, data: bytes) -> None:
    """Replace ``path`` with ``data`` atomically (same-directory temp file + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, _mode_for(path, 0o666))
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_text(path: str | Path, text: str) -> None:
    """Replace ``path`` with UTF-8 ``text`` atomically; newlines are written as given."""
    write_bytes(path, text.encode("utf-8"))


_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


def _exchange(a: Path, b: Path) -> bool:
    """Swap two existing paths in one step (Linux ``renameat2(RENAME_EXCHANGE)``).

    Two plain renames (old away, new in) leave a moment with no ``b`` at all, and a
    SIGKILL there loses the output (tests/test_kill_write.py found it). Returns False
    where the call does not exist, so the caller can fall back.
    """
    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    renameat2.argtypes = [
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_uint,
    ]
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(b))


@contextlib.contextmanager
def directory(path: str | Path) -> Iterator[Path]:
    """Build a whole output directory, then swap it into place in one rename.

    Yields a fresh staging directory next to ``path``. On normal exit the staging
    directory replaces ``path``: an existing ``path`` is exchanged with it in one
    atomic step where the OS can (Linux), else moved aside first; the old content is
    removed after the swap. On an exception the staging directory is deleted and
    ``path`` is untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
    try:
        staging.chmod(_mode_for(path, 0o777))
        yield staging
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    if path.is_dir() and not path.is_symlink() and _exchange(staging, path):
        shutil.rmtree(staging, ignore_errors=True)  # now holds the old directory
        return
    # No atomic exchange on this system: two renames, with a short window in which
    # ``path`` is absent (its old content is then in the ``.old`` directory).
    old: Path | None = None
    if path.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".old", dir=path.parent))
        os.replace(path, old / path.name)
    os.replace(staging, path)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
