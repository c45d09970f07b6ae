"""Validate the parts of ``calibration.json`` that codegen relies on.

The file is read by :func:`host.calibrate.document.read` (the format's one
reader); here everything the table is made from is checked. Everything the
user can get wrong becomes an :class:`~host.errors.InputError` naming the key,
before any file is written, so a bad calibration can never produce a
half-plausible table.
"""

from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from host.calibrate.document import read
from host.errors import InputError

_STAMP_TEXT = re.compile(r"^[A-Za-z0-9_.+-]{1,24}$")
"""Strings stamped into C source must be short and need no escaping."""
_MAX_MAGNITUDE = 1e6
"""Every number codegen reads is a mm, deg, kPa or g of a bench rig; far beyond this
is a corrupt file, and would overflow the table's integer arithmetic."""


@dataclass(frozen=True)
class Calibration:
    """The calibration fields the table and its stamps are made from."""

    sha256: str
    model: str
    host_version: str
    dataset_name: str
    supply_pressure_kpa: float
    payload_mass_g: float
    servo_min_deg: float
    servo_max_deg: float
    curve_angle_deg: tuple[float, ...]
    curve_height_mm: tuple[float, ...]
    curve_height_sd_mm: tuple[float, ...] | None
    launch_sd_mm: tuple[tuple[float, float], ...]
    """(commanded angle deg, measured launch sd mm) of the rows with a measurement."""
    launch_rows: tuple[LaunchRow, ...] = ()
    """The launch_table rows with a measured mean and a prediction."""
    surface_kpa: tuple[float, ...] | None = None
    """``height_surface.supply_kpa``: the dense supply pressures (None: a 1-D calibration)."""
    surface_mm: tuple[tuple[float, ...], ...] | None = None
    """``height_surface.height_mm``: one height per curve angle at each of them."""
    launch_sd_by_supply: tuple[tuple[float, float, float], ...] = ()
    """(supply kPa, angle deg, measured sd mm) of the launch rows that name their supply."""


@dataclass(frozen=True)
class LaunchRow:
    """One launch_table row: what the calibration predicted where launches were measured."""

    angle_deg: float
    measured_mean_mm: float
    measured_sd_mm: float | None
    predicted_mm: float
    percent_open: float | None = None


def servo_range_deg(cal: Calibration) -> tuple[int, int]:
    """The servo range in whole degrees, as the firmware's servo-limit settings hold it."""
    return math.ceil(cal.servo_min_deg - 1e-9), math.floor(cal.servo_max_deg + 1e-9)


def servo_range_mask(cal: Calibration) -> Any:
    """Boolean mask of the curve samples inside :func:`servo_range_deg`."""
    import numpy as np

    lo, hi = servo_range_deg(cal)
    angles = np.asarray(cal.curve_angle_deg)
    return (angles >= lo - 1e-9) & (angles <= hi + 1e-9)


def calibration_load(path: str | Path) -> Calibration:
    """Read ``path`` and validate it; the sha256 stamp is of the file's bytes."""
    file = read(path)
    return calibration_parse(file.document, sha256=file.sha256, file=file.path)


def calibration_parse(doc: Any, *, sha256: str, file: str | Path | None = None) -> Calibration:
    """Validate a calibration document :func:`~host.calibrate.document.read` accepted.

    ``sha256`` is the file's digest.
    """

    def fail(key: str, message: str) -> InputError:
        return InputError(message, file=file, column=key)

    def get(obj: Any, key: str, where: str) -> Any:
        if not isinstance(obj, dict) or key not in obj:
            raise fail(f"{where}{key}", "missing key")
        return obj[key]

    def number(value: Any, key: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise fail(key, f"expected a number, got {type(value).__name__}")
        if isinstance(value, int) and abs(value) > _MAX_MAGNITUDE:
            raise fail(key, f"expected a number within +-{_MAX_MAGNITUDE:g}")
        if not math.isfinite(value):
            raise fail(key, "expected a finite number")
        if abs(value) > _MAX_MAGNITUDE:
            raise fail(key, f"expected a number within +-{_MAX_MAGNITUDE:g}")
        return float(value)

    def stamp(value: Any, key: str) -> float:
        """A rig figure stamped in 0.1 units into a uint16."""
        value = number(value, key)
        if not 0.0 <= value <= 6553.0:
            raise fail(key, "expected 0..6553")
        return value

    def text(value: Any, key: str) -> str:
        if not isinstance(value, str) or not _STAMP_TEXT.match(value):
            raise fail(key, "expected a short word of letters, digits and _.+-")
        return value

    def numbers(value: Any, key: str) -> tuple[float, ...]:
        if not isinstance(value, list):
            raise fail(key, f"expected a list of numbers, got {type(value).__name__}")
        return tuple(number(v, f"{key}[{i}]") for i, v in enumerate(value))

    rig = get(doc, "rig", "")
    curve = get(doc, "height_curve", "")
    dataset = get(doc, "dataset", "")
    angles = numbers(get(curve, "angle_deg", "height_curve."), "height_curve.angle_deg")
    heights = numbers(get(curve, "height_mm", "height_curve."), "height_curve.height_mm")
    sds = None
    if isinstance(curve, dict) and curve.get("height_sd_mm") is not None:
        sds = numbers(curve["height_sd_mm"], "height_curve.height_sd_mm")
        if len(sds) != len(angles) or any(s < 0 for s in sds):
            raise fail("height_curve.height_sd_mm", "expected one sd >= 0 per curve angle")
    _check_grid(angles, heights, fail)
    servo_min = number(get(rig, "servo_min_deg", "rig."), "rig.servo_min_deg")
    servo_max = number(get(rig, "servo_max_deg", "rig."), "rig.servo_max_deg")
    if not 0.0 <= servo_min < servo_max <= 180.0:
        raise fail("rig.servo_max_deg", "expected 0 <= servo_min_deg < servo_max_deg <= 180")
    if angles[0] > servo_min + 1e-9 or angles[-1] < servo_max - 1e-9:
        raise fail("height_curve.angle_deg", "the curve must cover the servo range")
    rows = get(doc, "launch_table", "")
    if not isinstance(rows, list):
        raise fail("launch_table", "expected a list of rows")
    launch_sd = []
    launch_rows = []
    by_supply = []
    for i, row in enumerate(rows):
        where = f"launch_table[{i}]."
        sd = get(row, "measured_sd_mm", where)
        sd_value = None
        if sd is not None:
            sd_value = number(sd, f"{where}measured_sd_mm")
            if sd_value < 0:
                raise fail(f"{where}measured_sd_mm", "expected sd >= 0")
        if sd is not None or row.get("measured_mean_mm") is not None:
            angle = number(get(row, "angle_deg", where), f"{where}angle_deg")
            if sd_value is not None:
                launch_sd.append((angle, sd_value))
                if row.get("supply_kpa") is not None:
                    supply = number(row["supply_kpa"], f"{where}supply_kpa")
                    by_supply.append((supply, angle, sd_value))
            mean, pred = row.get("measured_mean_mm"), row.get("predicted_mm")
            if mean is not None and pred is not None:
                opening = row.get("percent_open")
                launch_rows.append(
                    LaunchRow(
                        angle,
                        number(mean, f"{where}measured_mean_mm"),
                        sd_value,
                        number(pred, f"{where}predicted_mm"),
                        None if opening is None else number(opening, f"{where}percent_open"),
                    )
                )
    surface_kpa, surface_mm = _surface(doc.get("height_surface"), len(angles), numbers, fail)
    return Calibration(
        surface_kpa=surface_kpa,
        surface_mm=surface_mm,
        launch_sd_by_supply=tuple(by_supply),
        sha256=sha256,
        model=text(get(doc, "model", ""), "model"),
        host_version=text(get(doc, "host_version", ""), "host_version"),
        dataset_name=str(get(dataset, "name", "dataset.")),
        supply_pressure_kpa=stamp(
            get(rig, "supply_pressure_kpa", "rig."), "rig.supply_pressure_kpa"
        ),
        payload_mass_g=stamp(get(rig, "payload_mass_g", "rig."), "rig.payload_mass_g"),
        servo_min_deg=servo_min,
        servo_max_deg=servo_max,
        curve_angle_deg=angles,
        curve_height_mm=heights,
        curve_height_sd_mm=sds,
        launch_sd_mm=tuple(launch_sd),
        launch_rows=tuple(launch_rows),
    )


def _surface(
    surface: Any, n_angles: int, numbers: Any, fail: Any
) -> tuple[tuple[float, ...] | None, tuple[tuple[float, ...], ...] | None]:
    """``height_surface`` (optional): increasing supply pressures, one curve each."""
    if surface is None:
        return None, None
    key = "height_surface"
    if not isinstance(surface, dict):
        raise fail(key, "expected an object with supply_kpa and height_mm")
    kpa = numbers(surface.get("supply_kpa"), f"{key}.supply_kpa")
    if len(kpa) < 2 or any(not 0 < a < b <= 6553.0 for a, b in itertools.pairwise(kpa)):
        raise fail(f"{key}.supply_kpa", "expected >= 2 increasing pressures within 0..6553")
    rows = surface.get("height_mm")
    if not isinstance(rows, list) or len(rows) != len(kpa):
        raise fail(f"{key}.height_mm", "expected one list of heights per supply pressure")
    heights = tuple(numbers(r, f"{key}.height_mm[{i}]") for i, r in enumerate(rows))
    if any(len(h) != n_angles for h in heights):
        raise fail(f"{key}.height_mm", "expected one height per height_curve angle")
    return kpa, heights


def _check_grid(angles: tuple[float, ...], heights: tuple[float, ...], fail: Any) -> None:
    """The curve must be sampled on a uniform, increasing angle grid."""
    key = "height_curve.angle_deg"
    if len(angles) < 2 or len(angles) != len(heights):
        raise fail(key, "expected >= 2 angles and one height per angle")
    step = (angles[-1] - angles[0]) / (len(angles) - 1)
    if step <= 0:
        raise fail(key, "angles must increase")
    for i, angle in enumerate(angles):
        if abs(angle - (angles[0] + i * step)) > 1e-6 * max(1.0, abs(step)):
            raise fail(f"{key}[{i}]", "angles are not on a uniform grid")
