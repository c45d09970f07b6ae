"""Refuse to fire a board whose table is not the one the host means.

A board flashed last week with another calibration answers every command
correctly and jumps to the wrong height, so before a JUMP the client compares
what the board reports with what the host holds, and stops, naming both,
unless the operator passes ``--force``:

* the generated files (``firmware/`` or ``--firmware-dir``): the board's
  ``INFO?`` table CRC must be the CRC stamped in ``jump_table.h``;
* a calibration (``--calibration``): the board's ``ID?`` must carry that file's
  sha256 prefix, which codegen stamps into every table it generates from it,
  whatever the codegen options (``--points``, ``--margin-mm``) were. The table
  itself is proven by the board: it checks the table against its own stamped
  CRC at boot and refuses JUMP otherwise (``ERR TABLE CRC``).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

from host.board.client import Board, OnLine, ignore_line
from host.board.errors import CalibrationMismatch, DatasetMismatch, TableMismatch
from host.board.generated import FIRMWARE_DIR, load_generated
from host.board.lines import parse_id
from host.errors import InputError


@dataclass(frozen=True)
class Expected:
    """What the board must report: a table CRC, or a calibration stamp."""

    source: str
    crc: int | None = None
    cal_sha: str | None = None

    def describe(self) -> str:
        if self.cal_sha is not None:
            return f"calibration sha256 {self.cal_sha}... ({self.source})"
        return f"table CRC {self.crc:08x} ({self.source})"


def expected_table(calibration: Path | None = None, firmware_dir: Path = FIRMWARE_DIR) -> Expected:
    """The stamp a calibration file gives its tables, else the generated header's CRC."""
    if calibration is not None:
        from codegen.render import SHA_PREFIX

        try:
            digest = hashlib.sha256(calibration.read_bytes()).hexdigest()
        except OSError as exc:
            raise InputError(f"cannot read calibration: {exc.strerror}", file=calibration) from None
        return Expected(str(calibration), cal_sha=digest[:SHA_PREFIX])
    generated = load_generated(firmware_dir)
    return Expected(generated.source, crc=generated.crc)


def compare_table(
    board: Board, expected: Expected, on_line: OnLine = ignore_line
) -> TableMismatch | CalibrationMismatch | None:
    """None when the board runs the expected table, else the mismatch (not raised).
    ``on_line`` sees every line read meanwhile (``host send`` prints the events)."""
    if expected.cal_sha is not None:
        got = parse_id(board.require("ID?", on_line=on_line)).cal_sha
        if got == expected.cal_sha:
            return None
        return CalibrationMismatch(got, expected.cal_sha, expected.source)
    crc = board.info(on_line).crc
    if crc == expected.crc:
        return None
    return TableMismatch(crc, expected.crc or 0, expected.source)


def check_table(
    board: Board, expected: Expected, force: bool, on_line: OnLine = ignore_line
) -> str | None:
    """Raise the mismatch, which names both sides, unless ``force``; then it is a warning."""
    mismatch = compare_table(board, expected, on_line)
    if mismatch is None:
        return None
    if not force:
        raise mismatch
    return f"warning: {mismatch.summary} (--force)"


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
