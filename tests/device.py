"""Boards for tests without hardware: the real firmware, built for the host, on a link,
so the client, the CLI and the HIL suite are tested against the firmware itself."""

from __future__ import annotations

from pathlib import Path

from host.board import Board

ROOT = Path(__file__).resolve().parents[1]
OTHER_CALIBRATION = ROOT / "tests" / "data" / "paper_shaped_calibration.json"
"""A calibration other than the shipped one: its table differs in every row."""


def sim_board(table_dir: Path | None = None) -> Board:
    """A new board (erased EEPROM) running the firmware core with the shipped table,
    or the one ``host codegen -o table_dir`` wrote; reset and READY already read."""
    from host.sim import FirmwareSim, SimLink

    return Board.connect(SimLink(FirmwareSim(table_dir=table_dir)))


def other_table(
    out: Path, calibration: Path = OTHER_CALIBRATION, points: int | None = None
) -> Path:
    """``host codegen calibration -o out [--points N]``: a table other than the shipped one."""
    from codegen.calibration import calibration_load
    from codegen.render import render_tables
    from host.atomic import write_text

    gen = render_tables(calibration_load(calibration), "auto", points, "0.1.0")
    for rel, text in gen.files.items():
        write_text(out / rel, text)
    return out


def simavr_or_skip() -> None:
    """Skip the calling test unless avr-gcc and the simavr rig are here."""
    import shutil

    import pytest

    from host.simavr import RigUnavailable, rig_binary

    if shutil.which("avr-gcc") is None:
        pytest.skip("avr-gcc not installed (apt-get install gcc-avr avr-libc)")
    try:
        rig_binary()
    except RigUnavailable as exc:
        pytest.skip(str(exc))


def shipped_elf() -> Path:
    """The production AVR ELF (offline PlatformIO build), or skip without the tools."""
    import pytest

    from host.simavr import RigUnavailable
    from host.simavr.firmware import firmware_elf

    simavr_or_skip()
    try:
        return firmware_elf()
    except RigUnavailable as exc:
        pytest.skip(str(exc))


def elf_build(out: Path, table_dir: Path | None = None, test_hooks: bool = False) -> Path:
    """An AVR ELF built straight with avr-gcc: around the table of a ``host codegen -o``
    dir, and with the test-only commands (``HANG``) if asked. Call simavr_or_skip first."""
    import subprocess

    firmware = ROOT / "firmware"
    sources = sorted((firmware / "src").glob("*.c"))
    includes = [firmware / "include", firmware / "hal" / "avr"]
    if table_dir is not None:
        sources = [p for p in sources if p.name != "jump_table.c"]
        sources.append(table_dir / "src" / "jump_table.c")
        includes.insert(0, table_dir / "include")  # its jump_table.h shadows the shipped one
    sources += sorted((firmware / "hal" / "avr").glob("*.c"))
    flags = ["-mmcu=atmega328p", "-DF_CPU=16000000UL", "-Os", "-std=gnu11"]
    flags += ["-DFW_TEST_HOOKS"] if test_hooks else []
    subprocess.run(
        ["avr-gcc", *flags, *(f"-I{d}" for d in includes), *map(str, sources), "-o", str(out)],
        check=True,
        capture_output=True,
    )
    return out
