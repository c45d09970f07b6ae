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
