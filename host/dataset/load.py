"""Load a dataset directory into typed SI objects, checking every contract rule.

The rules (docs/DATASET.md, "Bad input"): missing file or column, non-numeric
value, NaN or infinity, negative pressure (beyond the gauge's noise tolerance,
``Rig.pressure_noise_pa``) or radius, a radius larger than the
bore, time stamps that go backwards within a trial, an angle outside the servo
range, a trial with fewer than 5 frames. Each violation raises one
:class:`InputError` naming file, line and column.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from host.dataset.csvtable import Column, Table, read_table
from host.dataset.rigfile import KPA, MM, load_rig
from host.dataset.types import (
    DATASET_FILES,
    ContractionData,
    Dataset,
    DropData,
    LaunchData,
    Rig,
    StaticData,
    Trial,
)
from host.errors import InputError

MIN_FRAMES_PER_TRIAL = 5
VALVES = ("orifice", "sofd")


def dataset_sha256(directory: Path) -> tuple[str, dict[str, str]]:
    """Hash of a dataset: sha256 over each present contract file's name, size and bytes.

    Only the contract's files count (in :data:`DATASET_FILES` order), so a
    ``truth.json`` or a report next to the data does not change the identity.
    """
    total = hashlib.sha256()
    per_file: dict[str, str] = {}
    for name in DATASET_FILES:
        path = directory / name
        if not path.is_file():
            continue
        data = path.read_bytes()
        per_file[name] = hashlib.sha256(data).hexdigest()
        total.update(f"{name}\0{len(data)}\0".encode())
        total.update(data)
    return total.hexdigest(), per_file


def load_dataset(path: str | Path, *, require_launch: bool = False) -> Dataset:
    """Read and check a whole dataset directory (see module docstring)."""
    directory = Path(path)
    if not directory.exists():
        raise InputError("dataset directory does not exist", file=directory)
    if not directory.is_dir():
        raise InputError("expected a dataset directory, found a file", file=directory)
    rig = load_rig(directory / "rig.toml")
    static = _load_static(directory / "static.csv", rig)
    orifice = _load_drop(directory / "orifice_drop.csv", "radius_mm", rig)
    sofd = _load_drop(directory / "sofd_drop.csv", "angle_deg", rig)
    contraction = load_contraction(directory / "contraction.csv", rig)
    launch_path = directory / "launch.csv"
    launch = None
    if launch_path.exists() or require_launch:
        launch = _load_launch(launch_path, rig, require_launch)
    exhaust_path = directory / "exhaust_drop.csv"
    exhaust = _load_drop(exhaust_path, None, rig) if exhaust_path.exists() else None
    digest, per_file = dataset_sha256(directory)
    return Dataset(
        path=str(directory),
        rig=rig,
        static=static,
        orifice_drop=orifice,
        sofd_drop=sofd,
        contraction=contraction,
        launch=launch,
        sha256=digest,
        file_sha256=per_file,
        exhaust_drop=exhaust,
    )


def _floats(table: Table, name: str, scale: float = 1.0) -> np.ndarray:
    values = np.array([np.nan if v is None else v for v in table.columns[name]], float)
    with np.errstate(over="ignore"):
        scaled = values * scale
    # A finite cell such as 1e308 kPa overflows to infinity in SI: reject it where it is.
    for row in np.flatnonzero(np.isinf(scaled)):
        raise table.error(
            int(row), name, f"value {values[row]:g} is too large (not finite in SI units)"
        )
    return scaled


def _ints(table: Table, name: str) -> np.ndarray:
    return np.array([-1 if v is None else v for v in table.columns[name]], np.int64)


def _check_nonnegative(table: Table, name: str, what: str) -> None:
    for row, value in enumerate(table.columns[name]):
        if value is not None and value < 0:  # type: ignore[operator]
            raise table.error(row, name, f"negative {what} ({value:g}); expected a value >= 0")


def _check_gauge(table: Table, name: str, rig: Rig) -> None:
    """A gauge pressure: readings down to -``rig.pressure_noise_pa`` are noise around
    atmospheric and are kept as read; lower ones cannot be a gauge reading."""
    floor_kpa = -rig.pressure_noise_pa / KPA
    for row, value in enumerate(table.columns[name]):
        if value is not None and value < floor_kpa:  # type: ignore[operator]
            raise table.error(
                row,
                name,
                f"negative pressure ({value:g} kPa) below the gauge noise tolerance of "
                f"{floor_kpa:g} kPa (rig.toml [sensors] pressure_noise_kpa); expected a "
                "gauge reading >= 0",
            )


def _check_positive_int(table: Table, name: str) -> None:
    for row, value in enumerate(table.columns[name]):
        if value is not None and value < 1:  # type: ignore[operator]
            raise table.error(row, name, f"expected a whole number >= 1, got {value}")


def _check_angle(table: Table, name: str, rig: Rig, rows: range | None = None) -> None:
    for row in rows if rows is not None else range(len(table)):
        value = table.columns[name][row]
        if value is not None and not rig.servo_min_deg <= value <= rig.servo_max_deg:  # type: ignore[operator]
            raise table.error(
                row,
                name,
                f"angle {value:g} deg is outside the servo range "
                f"{rig.servo_min_deg:g}..{rig.servo_max_deg:g} deg (rig.toml [sofd])",
            )


def _check_radius(table: Table, name: str, rig: Rig, value: float, row: int) -> None:
    if value < 0:
        raise table.error(row, name, f"negative radius ({value:g} mm); expected a value >= 0")
    bore_mm = rig.orifice_bore_radius_m / MM
    if value > bore_mm * (1 + 1e-9):
        raise table.error(
            row,
            name,
            f"radius {value:g} mm is larger than the bore radius {bore_mm:g} mm "
            "(rig.toml [orifice_meter] bore_radius_mm)",
        )


def _load_static(path: Path, rig: Rig) -> StaticData:
    t = read_table(
        path, [Column("trial", "int"), Column("pressure_kpa"), Column("displacement_mm")]
    )
    _check_positive_int(t, "trial")
    _check_gauge(t, "pressure_kpa", rig)
    return StaticData(
        trial=_ints(t, "trial"),
        pressure_pa=_floats(t, "pressure_kpa", KPA),
        displacement_m=_floats(t, "displacement_mm", MM),
    )


def _load_drop(path: Path, setting: str | None, rig: Rig) -> DropData:
    """One drop test; ``setting`` names its setting column (None: the exhaust path's
    test, which has none)."""
    cols = [Column("trial", "int"), Column("supply_kpa"), Column("drop_kpa")]
    t = read_table(path, ([Column(setting)] if setting else []) + cols)
    _check_positive_int(t, "trial")
    _check_gauge(t, "supply_kpa", rig)
    _check_gauge(t, "drop_kpa", rig)
    if setting is None:
        values, unit = np.zeros(len(t)), "path"
    elif setting == "radius_mm":
        for row, value in enumerate(t.columns[setting]):
            _check_radius(t, setting, rig, value, row)  # type: ignore[arg-type]
        values, unit = _floats(t, setting, MM), "m"
    else:
        _check_angle(t, setting, rig)
        values, unit = _floats(t, setting), "deg"
    return DropData(
        setting=values,
        setting_unit=unit,
        trial=_ints(t, "trial"),
        supply_pa=_floats(t, "supply_kpa", KPA),
        drop_pa=_floats(t, "drop_kpa", KPA),
    )


def load_contraction(path: Path, rig: Rig) -> ContractionData:
    """Read and check one contraction.csv against ``rig`` (public: importers validate with it)."""
    t = read_table(
        path,
        [
            Column("valve", "str"),
            Column("setting"),
            Column("trial", "int"),
            Column("time_s"),
            Column("displacement_mm"),
            Column("sequence", "int", required=False),
            Column("supply_kpa", required=False),
        ],
    )
    _check_positive_int(t, "trial")
    _check_positive_int(t, "sequence")
    _check_gauge(t, "supply_kpa", rig)
    supply = _floats(t, "supply_kpa", KPA) if "supply_kpa" in t.present else None
    valves = [str(v).lower() for v in t.columns["valve"]]
    for row, valve in enumerate(valves):
        if valve not in VALVES:
            raise t.error(row, "valve", f"expected 'orifice' or 'sofd', got {valve!r}")
        value = t.columns["setting"][row]
        if valve == "orifice":
            _check_radius(t, "setting", rig, value, row)  # type: ignore[arg-type]
        else:
            _check_angle(t, "setting", rig, range(row, row + 1))
    rows_of: dict[tuple[str, float, int], list[int]] = {}
    for row in range(len(t)):
        key = (valves[row], float(t.columns["setting"][row]), int(t.columns["trial"][row]))  # type: ignore[arg-type]
        rows_of.setdefault(key, []).append(row)
    time = _floats(t, "time_s")
    disp = _floats(t, "displacement_mm", MM)
    seq = t.columns["sequence"]
    trials = []
    for (valve, setting, trial), rows in rows_of.items():
        idx = np.array(rows)
        times = time[idx]
        back = np.flatnonzero(np.diff(times) <= 0)
        if back.size:
            row = rows[back[0] + 1]
            verb = "repeats" if times[back[0] + 1] == times[back[0]] else "goes backwards from"
            raise t.error(
                row,
                "time_s",
                f"time {times[back[0] + 1]:g} s {verb} {times[back[0]]:g} s within trial "
                f"{trial} ({valve} setting {setting:g}); expected increasing time stamps",
            )
        if len(rows) < MIN_FRAMES_PER_TRIAL:
            raise t.error(
                rows[0],
                "trial",
                f"trial {trial} ({valve} setting {setting:g}) has {len(rows)} frames; "
                f"expected at least {MIN_FRAMES_PER_TRIAL}",
            )
        seqs = {seq[r] for r in rows if seq[r] is not None}
        if len(seqs) > 1:
            raise t.error(rows[0], "sequence", f"trial {trial} has more than one sequence number")
        trial_supply = None
        if supply is not None and np.isfinite(supply[idx]).any():
            trial_supply = float(np.nanmean(supply[idx]))
        trials.append(
            Trial(
                valve=valve,
                setting=setting * MM if valve == "orifice" else setting,
                trial=trial,
                time_s=times,
                displacement_m=disp[idx],
                sequence=int(next(iter(seqs))) if seqs else None,  # type: ignore[call-overload]
                first_line=t.lines[rows[0]],
                supply_pa=trial_supply,
            )
        )
    return ContractionData(tuple(trials))


def _load_launch(path: Path, rig: Rig, required: bool) -> LaunchData | None:
    """Launches; a header-only launch.csv (a session with no launches yet) reads as none."""
    t = read_table(
        path,
        [
            Column("angle_deg"),
            Column("trial", "int"),
            Column("height_mm"),
            Column("sequence", "int", required=False),
            Column("supply_kpa", required=False),
            Column("payload_g", required=False),
            Column("primed_displacement_mm", required=False),
        ],
        allow_empty=True,
    )
    if not len(t):
        if required:
            raise InputError("no launches: prediction needs at least one row", file=path.name)
        return None
    _check_positive_int(t, "trial")
    _check_positive_int(t, "sequence")
    _check_angle(t, "angle_deg", rig)
    _check_gauge(t, "supply_kpa", rig)
    _check_nonnegative(t, "payload_g", "payload mass")
    return LaunchData(
        angle_deg=_floats(t, "angle_deg"),
        trial=_ints(t, "trial"),
        height_m=_floats(t, "height_mm", MM),
        sequence=_ints(t, "sequence"),
        supply_pa=_floats(t, "supply_kpa", KPA),
        payload_kg=_floats(t, "payload_g", 1e-3),
        primed_m=_floats(t, "primed_displacement_mm", MM),
        has_sequence="sequence" in t.present,
        has_supply="supply_kpa" in t.present,
        has_payload="payload_g" in t.present,
    )
