"""calibration.json (docs/CALIBRATION.md): its one writer and its one reader.

Written by ``host calibrate``; read by ``host codegen`` (through
:mod:`codegen.calibration`, which validates the fields the table is made from),
``host report`` and the board's custody checks. Deterministic by construction:
keys sorted, no timestamps, floats rounded to 12 significant digits (far below
any measurement's resolution, and it hides last-bit noise from library
versions), NaN written as null. The same dataset and options give a
byte-identical file.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

import host
from host.errors import InputError
from host.jsonclean import clean

if TYPE_CHECKING:
    from host.dataset import Dataset
    from host.models.interface import CalibrateOptions, ModelFit

SCHEMA = "ipam-calibration"
SCHEMA_VERSION = 1
GRID_STEP_DEG = 1.0
SIGNIFICANT_DIGITS = 12


def height_grid_deg(dataset: Dataset) -> np.ndarray:
    """The servo range on a 1-degree grid (both ends included)."""
    lo, hi = dataset.rig.servo_min_deg, dataset.rig.servo_max_deg
    count = math.floor((hi - lo) / GRID_STEP_DEG + 1e-9) + 1
    return lo + GRID_STEP_DEG * np.arange(count)


def error_percent(model: float, measured: float) -> float | None:
    """(model - measured) / measured x 100: the project's error convention."""
    return (model - measured) / measured * 100.0 if measured > 0 else None


def paper_error_percent(model: float, measured: float) -> float | None:
    """(model - measured) / model x 100: the source paper's Table I convention.

    Only for reproducing Table I (docs/TABLE1.md); everywhere else errors are
    relative to the measurement (:func:`error_percent`).
    """
    return (model - measured) / model * 100.0 if model != 0 else None


SURFACE_STEP_KPA = 5.0
"""height_surface's pressure grid: fine enough for codegen to place rows between
its points and check the interpolation at every one of them."""


def supply_levels_kpa(dataset: Dataset) -> np.ndarray:
    """Mean supply reading of each level of launch.csv (docs/DATASET.md); one level, or
    none without readings, means a one-pressure dataset."""
    from host.dataset.supply import level_means

    launch = dataset.launch
    if launch is None or not launch.has_supply or not np.isfinite(launch.supply_pa).any():
        return np.zeros(0)
    return level_means(launch.supply_pa / 1e3)


def height_surface(dataset: Dataset, fit: ModelFit, grid: np.ndarray) -> dict[str, Any] | None:
    """Heights on the curve's grid at supply pressures every SURFACE_STEP_KPA across the
    dataset's supply levels; None for one level or a model without a supply input."""
    levels = supply_levels_kpa(dataset)
    if levels.size < 2 or fit.height_at_supply_m is None:
        return None
    # from the lowest level to the highest, each rounded to the grid: the readings of
    # a level set at 150 kPa scatter around it by a kPa or so
    lo = round(levels[0] / SURFACE_STEP_KPA) * SURFACE_STEP_KPA
    hi = round(levels[-1] / SURFACE_STEP_KPA) * SURFACE_STEP_KPA
    kpa = np.arange(lo, hi + SURFACE_STEP_KPA / 2, SURFACE_STEP_KPA)
    return {
        "supply_kpa": [float(k) for k in kpa],
        "height_mm": [[float(h) for h in fit.height_at_supply_m(grid, k * 1e3) * 1e3] for k in kpa],
    }


def launch_table(dataset: Dataset, fit: ModelFit) -> list[dict[str, Any]]:
    """One row per launch setting: measured mean +- sd, prediction, % error (Table I).

    ``error_percent`` is (predicted - measured) / measured x 100: relative to the
    measurement, so its sign always says over- (+) or under-prediction (-). The
    paper's Table I divides by the model instead (:func:`paper_error_percent`,
    used only where Table I is reproduced), which flips the sign when the model
    is negative and grows without bound as it nears 0. Without launch.csv the rows are the
    measured SOFD contraction angles (or, lacking those, the SOFD drop angles)
    with the measured fields null; a launch.csv without rows counts as absent.
    """
    rig = dataset.rig
    if supply_levels_kpa(dataset).size >= 2 and fit.height_at_supply_m is not None:
        return _launch_table_by_level(dataset, fit)
    rows = []
    launch = dataset.launch if dataset.launch is not None and dataset.launch.angles() else None
    if launch is not None:
        angles = launch.angles()
    else:
        angles = dataset.contraction.settings("sofd") or dataset.sofd_drop.settings()
    predicted = fit.height_m(np.array(angles, float)) if angles else np.array([])
    for angle, pred_m in zip(angles, predicted, strict=True):
        pred_mm = float(pred_m) * 1e3
        row: dict[str, Any] = {
            "angle_deg": float(angle),
            "percent_open": rig.percent_open(angle),
            "n": 0,
            "measured_mean_mm": None,
            "measured_sd_mm": None,
            "predicted_mm": pred_mm,
            "error_percent": None,
        }
        if launch is not None:
            h = launch.heights_at(angle) * 1e3
            mean = float(np.mean(h))
            row["n"] = int(h.size)
            row["measured_mean_mm"] = mean
            row["measured_sd_mm"] = float(np.std(h, ddof=1)) if h.size > 1 else None
            row["error_percent"] = error_percent(pred_mm, mean)
        rows.append(row)
    return rows


def _launch_table_by_level(dataset: Dataset, fit: ModelFit) -> list[dict[str, Any]]:
    """launch_table of a dataset over several supply levels: one row per level and
    angle, with the level's mean reading (``supply_kpa``) and the prediction there."""
    from host.dataset.supply import level_index

    launch = dataset.launch
    assert launch is not None and fit.height_at_supply_m is not None
    level = level_index(launch.supply_pa / 1e3)
    rows = []
    for k in range(level.max() + 1):
        here = level == k
        kpa = float(np.mean(launch.supply_pa[here]) / 1e3)
        angles = sorted({float(a) for a in launch.angle_deg[here]})
        predicted = fit.height_at_supply_m(np.array(angles, float), kpa * 1e3) * 1e3
        for angle, pred_mm in zip(angles, predicted, strict=True):
            h = launch.height_m[here & (launch.angle_deg == angle)] * 1e3
            mean = float(np.mean(h))
            rows.append(
                {
                    "angle_deg": angle,
                    "supply_kpa": kpa,
                    "percent_open": dataset.rig.percent_open(angle),
                    "n": int(h.size),
                    "measured_mean_mm": mean,
                    "measured_sd_mm": float(np.std(h, ddof=1)) if h.size > 1 else None,
                    "predicted_mm": float(pred_mm),
                    "error_percent": error_percent(float(pred_mm), mean),
                }
            )
    return rows


def build_document(dataset: Dataset, options: CalibrateOptions, fit: ModelFit) -> dict[str, Any]:
    """The whole calibration document as plain JSON data."""
    rig = dataset.rig
    grid = height_grid_deg(dataset)
    height = fit.height_m(grid) * 1e3
    sd = fit.height_sd_m(grid) * 1e3 if fit.height_sd_m is not None else None
    raw = fit.height_raw_m(grid) * 1e3 if fit.height_raw_m is not None else None
    if raw is not None and not np.any(raw < 0):
        raw = None  # the formula never went below zero: it is height_mm itself
    surface = height_surface(dataset, fit, grid)
    extension = {} if surface is None else {"height_surface": surface}
    return {
        **extension,
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "model": fit.model,
        "co_fit": options.co_fit,
        "host_version": host.__version__,
        "dataset": {
            "name": rig.name,
            "sha256": dataset.sha256,
            "files": dict(dataset.file_sha256),
        },
        "rig": {
            "supply_pressure_kpa": rig.supply_pressure_pa / 1e3,
            "payload_mass_g": rig.payload_mass_kg * 1e3,
            "servo_min_deg": rig.servo_min_deg,
            "servo_max_deg": rig.servo_max_deg,
            "deg_per_percent_open": rig.deg_per_percent_open,
            "plate_travel_per_stroke": rig.plate_travel_per_stroke,
            "bore_area_mm2": rig.bore_area_m2 * 1e6,
        },
        "parameters": fit.parameters,
        "statistics": fit.statistics,
        "launch_table": launch_table(dataset, fit),
        "height_curve": {
            "angle_deg": [float(a) for a in grid],
            "height_mm": [float(h) for h in height],
            "height_sd_mm": None if sd is None else [float(s) for s in sd],
            "height_raw_mm": None if raw is None else [float(r) for r in raw],
        },
    }


def dumps(document: dict[str, Any]) -> str:
    """Serialise deterministically: sorted keys, 2-space indent, trailing newline."""
    plain = clean(document, SIGNIFICANT_DIGITS)
    return json.dumps(plain, sort_keys=True, indent=2, allow_nan=False) + "\n"


def write(path: str | Path, document: dict[str, Any]) -> None:
    """Write ``document`` to ``path`` atomically, serialised by :func:`dumps`."""
    from host.atomic import write_text

    write_text(Path(path), dumps(document))


@dataclass(frozen=True)
class CalibrationFile:
    """A calibration.json as read: the decoded document and the sha256 of its bytes."""

    path: Path
    document: dict[str, Any]
    sha256: str


def read(path: str | Path) -> CalibrationFile:
    """Read and decode ``path``; InputError unless it is a calibration of this schema.

    Only the schema and its version are checked here; each reader checks the
    fields it uses (``codegen.calibration.calibration_parse`` all of the table's).
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read calibration: {exc.strerror}", file=path) from None
    try:
        doc = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"not valid JSON: {exc}", file=path) from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        raise InputError(f"not valid JSON: {exc}", file=path) from None
    except RecursionError:
        raise InputError("not valid JSON: nested too deeply", file=path) from None
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        raise InputError(
            f"not a calibration document (expected schema {SCHEMA!r})", file=path, column="schema"
        )
    if doc.get("schema_version") != SCHEMA_VERSION:
        raise InputError(
            f"unsupported schema_version {doc.get('schema_version')!r}; expected {SCHEMA_VERSION}",
            file=path,
            column="schema_version",
        )
    return CalibrationFile(path, doc, hashlib.sha256(raw).hexdigest())
