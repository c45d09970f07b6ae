"""What the report needs of calibration.json, and that it belongs to the dataset.

The report does not trust stored numbers to redraw curves: it re-runs the
calibration's model with the calibration's options on the dataset (the fit is
deterministic, so the curves are the ones calibrate saw). That only makes
sense on the same data, so the dataset's sha256 must match the calibration's.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from host.calibrate.document import read
from host.dataset import Dataset
from host.errors import InputError
from host.models.interface import CalibrateOptions

REPORT_KEYS = ("model", "co_fit", "dataset", "launch_table", "height_curve")
"""The calibration's keys the report reads."""


def read_for_report(path: str | Path) -> dict[str, Any]:
    """The calibration document (:func:`host.calibrate.document.read`), with the keys
    the report reads."""
    file = read(path)
    for key in REPORT_KEYS:
        if key not in file.document:
            raise InputError(f"missing key {key!r}", file=file.path)
    return file.document


def check_matches(doc: dict[str, Any], dataset: Dataset, path: str | Path) -> None:
    """InputError naming both hashes when the calibration was made from other data."""
    expected = doc.get("dataset", {}).get("sha256")
    if expected != dataset.sha256:
        raise InputError(
            f"calibration was made from dataset sha256 {expected}, but {dataset.path} has "
            f"sha256 {dataset.sha256}; recalibrate or pass the matching dataset",
            file=path,
        )


def options_of(doc: dict[str, Any], path: str | Path) -> CalibrateOptions:
    try:
        return CalibrateOptions(model=str(doc["model"]), co_fit=str(doc["co_fit"]))
    except InputError as exc:
        raise InputError(exc.message, file=path) from exc
