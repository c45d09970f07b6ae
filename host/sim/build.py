"""Compile the firmware core plus the host HAL into a shared library (cached by
:mod:`host.cbuild`, keyed by every source, header, flag and the compiler)."""

from __future__ import annotations

from pathlib import Path

from host.cbuild import CBuildError, build

REPO = Path(__file__).resolve().parents[2]
FIRMWARE = REPO / "firmware"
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


def _sources(table_dir: Path | None, firmware: Path) -> tuple[list[Path], list[Path]]:
    """(C files, include dirs): the core, the host HAL, and the chosen table."""
    core = sorted(p for p in (firmware / "src").glob("*.c") if p.name != "jump_table.c")
    includes = [firmware / "include", firmware / "hal" / "host"]
    if table_dir is None:
        core.append(firmware / "src" / "jump_table.c")
    else:
        c_file, h_dir = _table_pair(Path(table_dir))
        core.append(c_file)
        includes.insert(0, h_dir)  # its jump_table.h shadows the shipped one
    return core + sorted((firmware / "hal" / "host").glob("*.c")), includes


def _table_pair(table_dir: Path) -> tuple[Path, Path]:
    """(jump_table.c, dir of jump_table.h): a flat pair, or ``host codegen -o`` output."""
    for c_dir, h_dir in ((table_dir, table_dir), (table_dir / "src", table_dir / "include")):
        if (c_dir / "jump_table.c").is_file() and (h_dir / "jump_table.h").is_file():
            return c_dir / "jump_table.c", h_dir
    raise BuildError(f"{table_dir} holds no jump_table.c/jump_table.h pair")


def library_build(
    table_dir: str | Path | None = None,
    extra_flags: tuple[str, ...] = (),
    firmware: Path = FIRMWARE,
) -> Path:
    """Path of the shared library for the shipped table or the one in ``table_dir``.

    ``table_dir`` holds ``jump_table.c`` and ``jump_table.h`` side by side, or is
    a ``host codegen -o`` output dir (``src/jump_table.c``, ``include/jump_table.h``).
    ``firmware`` is the firmware source tree (another one: a test's modified copy).
    """
    sources, includes = _sources(None if table_dir is None else Path(table_dir), firmware)
    try:
        return build(
            "firmware-host",
            sources,
            "libfirmware.so",
            flags=(*CFLAGS, *extra_flags),
            includes=includes,
        )
    except CBuildError as exc:
        raise BuildError(f"host build of the firmware failed: {exc}") from None
