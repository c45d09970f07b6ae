"""The Kinovea side of an import: Kinovea files -> tracks in SI -> the shared trial pipeline.

One file is one trial (one exhaust run filmed once). For each file: sniff the
format, read its tracks, pick the marker and convert its coordinates to metres;
then :func:`host.importers.tracking.pipeline.prepare_trial` checks the frames,
projects onto the actuator axis and finds time zero, and
:func:`host.importers.tracking.pipeline.import_trials` appends every trial at once.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

from host.dataset.types import Rig
from host.errors import InputError
from host.importers.kinovea import detect, kinematics_csv, trajectory_csv, xlsx
from host.importers.kinovea.timecode import parse_timecode
from host.importers.kinovea.units import length_scale
from host.importers.tracking.pipeline import Prepared, TrialOptions, import_trials, prepare_trial
from host.importers.tracking.track import Track, select_track

FORMAT_NAMES = {
    "trajectory_csv": "trajectory CSV",
    "kinematics_csv": "kinematics-dialog CSV",
    "xlsx": "XLSX trajectory blocks",
}


@dataclass(frozen=True)
class Options:
    """Everything the user chose on the command line (see ``host import kinovea --help``)."""

    valve: str
    setting: float
    trial: int | None = None
    point: str | None = None
    scale_mm_per_unit: float | None = None
    calibrated: bool = False
    zero: str = "rest"
    axis: str = "auto"
    exhaust_frame: int | None = None
    exhaust_time: str | None = None
    time_unit: str | None = None
    decimal: str | None = None
    retime: bool = False
    force: bool = False
    dry_run: bool = False

    def trial_options(self) -> TrialOptions:
        """The tracker-neutral part of the options."""
        return TrialOptions(
            valve=self.valve,
            setting=self.setting,
            trial=self.trial,
            zero=self.zero,
            axis=self.axis,
            exhaust_frame=self.exhaust_frame,
            exhaust_time=self.exhaust_time,
            retime=self.retime,
            force=self.force,
            dry_run=self.dry_run,
        )


def read_tracks(
    path: Path, data: bytes, opts: Options, frame_rate_hz: float
) -> tuple[str, list[Track]]:
    """(format kind, every track in the file)."""
    sniffed = detect.sniff(path, data, decimal=opts.decimal)
    if sniffed.kind == "xlsx":
        tracks = xlsx.read(path, frame_rate_hz=frame_rate_hz, time_unit=opts.time_unit)
    elif sniffed.kind == "trajectory_csv":
        tracks = trajectory_csv.read(
            path, sniffed, frame_rate_hz=frame_rate_hz, time_unit=opts.time_unit
        )
    else:
        tracks = kinematics_csv.read(
            path, sniffed, frame_rate_hz=frame_rate_hz, time_unit=opts.time_unit
        )
    return sniffed.kind, tracks


def prepare(path: Path, opts: Options, frame_rate_hz: float) -> Prepared:
    """Read and convert one file; raises InputError naming the file (and row) on any problem."""
    file = str(path)
    if not path.is_file():
        raise InputError("no such file" if not path.exists() else "expected a file", file=file)
    data = path.read_bytes()
    digest = hashlib.sha256(data).hexdigest()
    kind, tracks = read_tracks(path, data, opts, frame_rate_hz)
    header_line = tracks[0].header_line if tracks else 1
    track = select_track(tracks, opts.point, file, header_line)
    scale_m, units = length_scale(
        track.unit,
        scale_mm_per_unit=opts.scale_mm_per_unit,
        calibrated=opts.calibrated,
        file=file,
        line=track.header_line,
    )
    hint = ""
    if frame_rate_hz > 1000:
        hint = (
            f" (Kinovea's classic time code rounds to whole ms, too coarse at "
            f"{frame_rate_hz:g} Hz: choose the frames or milliseconds time format and export "
            "again)"
        )
    return prepare_trial(
        track,
        scale_m=scale_m,
        units=units,
        sha256=digest,
        format_kind=kind,
        format_name=FORMAT_NAMES[kind],
        opts=opts.trial_options(),
        frame_rate_hz=frame_rate_hz,
        parse_time=parse_timecode,
        repeated_time_hint=hint,
    )


def import_kinovea(files: list[Path], dataset: Path, opts: Options) -> list[str]:
    """Import ``files`` into ``dataset`` (one trial each); returns the summary lines.

    Nothing is written when any file fails, or with ``opts.dry_run``.
    """
    if opts.scale_mm_per_unit is not None and not opts.scale_mm_per_unit > 0:
        raise InputError(f"--scale-mm-per-unit must be > 0, got {opts.scale_mm_per_unit:g}")

    def prepare_file(path: Path, rig: Rig) -> Prepared:
        return prepare(path, opts, rig.frame_rate_hz)

    return import_trials(files, dataset, opts.trial_options(), prepare_file)
