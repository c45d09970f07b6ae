"""Refuse to fire a board whose table is not the one the host generated.

A board flashed last week with another calibration answers every command
correctly and jumps to the wrong height, so before a JUMP the client compares
the board's ``INFO?`` CRC with the generated table's (or a calibration's) and
stops, naming both CRCs, unless the operator passes ``--force``.
"""

from __future__ import annotations

from pathlib import Path

from host.board.client import Board
from host.board.errors import DatasetMismatch, TableMismatch
from host.board.generated import FIRMWARE_DIR, load_generated


def expected_crc(
    calibration: Path | None = None, firmware_dir: Path = FIRMWARE_DIR
) -> tuple[int, str]:
    """(crc, source): from a calibration.json via codegen, else the generated header."""
    if calibration is not None:
        from codegen.calibration import calibration_load
        from codegen.render import render_tables
        from host import __version__

        cal = calibration_load(calibration)
        gen = render_tables(cal, "auto", None, __version__)
        return gen.crc32, str(calibration)
    generated = load_generated(firmware_dir)
    return generated.crc, generated.source


def check_dataset(calibration: Path, dataset: Path, force: bool) -> str | None:
    """Raise :class:`DatasetMismatch` unless ``calibration`` records ``dataset``'s sha256.

    The dataset identity is :func:`host.dataset.dataset_sha256` (the contract's
    files only), the same hash ``host calibrate`` records. Returns a warning
    when ``force`` overrides a mismatch.
    """
    from host.calibrate.document import read
    from host.dataset import dataset_sha256
    from host.errors import InputError

    if not dataset.is_dir():
        raise InputError("expected a dataset directory", file=dataset)
    section = read(calibration).document.get("dataset")
    recorded = section.get("sha256") if isinstance(section, dict) else None
    if not isinstance(recorded, str):
        raise InputError("expected a string", file=calibration, column="dataset.sha256")
    actual, _ = dataset_sha256(dataset)
    if actual == recorded:
        return None
    if not force:
        raise DatasetMismatch(str(calibration), recorded, str(dataset), actual)
    return f"warning: dataset {dataset} sha256 {actual} != {recorded} in {calibration} (--force)"


def check_table(board: Board, crc: int, source: str, force: bool) -> str | None:
    """Raise :class:`TableMismatch` on a CRC mismatch unless ``force``; returns a warning."""
    info = board.info()
    if info.crc == crc:
        return None
    if not force:
        raise TableMismatch(info.crc, crc, source)
    return f"warning: board table CRC {info.crc:08x} != {crc:08x} from {source} (--force)"
