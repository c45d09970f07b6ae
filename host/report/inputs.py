"""Read calibration.json for the report and check it belongs to the dataset.

The report does not trust stored numbers to redraw curves: it re-runs the
calibration's model with the calibration's options on the dataset (the fit is
deterministic, so the curves are the ones calibrate saw). That only makes
sense on the same data, so the dataset's sha256 must match the calibration's.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from host.calibrate.document import SCHEMA, SCHEMA_VERSION
from host.dataset import Dataset
from host.errors import InputError
from host.models.interface import CalibrateOptions


def read_calibration(path: str | Path) -> dict[str, Any]:
    """Parse and minimally validate a calibration document."""
    path = Path(path)
    if not path.is_file():
        raise InputError("calibration file does not exist", file=path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"not valid JSON ({exc})", file=path) from exc
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        raise InputError(f"not a calibration document (expected schema {SCHEMA!r})", file=path)
    if doc.get("schema_version") != SCHEMA_VERSION:
        raise InputError(
            f"unsupported schema_version {doc.get('schema_version')!r}; expected {SCHEMA_VERSION}",
            file=path,
        )
    for key in ("model", "co_fit", "dataset", "launch_table", "height_curve"):
        if key not in doc:
            raise InputError(f"missing key {key!r}", file=path)
    return doc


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
