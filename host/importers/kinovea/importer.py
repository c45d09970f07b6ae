"""The Kinovea side of an import: Kinovea files -> tracks in SI -> the shared trial pipeline.

One file is one trial (one exhaust run filmed once). For each file: sniff the
format, read its tracks, pick the marker and convert its coordinates to metres;
then :func:`host.importers.tracking.pipeline.prepare_trial` checks the frames,
projects onto the actuator axis and finds time zero, and
:func:`host.importers.tracking.pipeline.import_trials` appends every trial at once.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, fields
from pathlib import Path

from host.dataset.types import Rig
from host.errors import InputError
from host.importers.kinovea import (
    detect,
    gnuplot,
    json_export,
    kinematics_csv,
    msxml,
    trajectory_csv,
    xhtml,
    xlsx,
)
from host.importers.kinovea.timecode import parse_timecode
from host.importers.kinovea.units import length_scale
from host.importers.tracking.pipeline import (
    Hints,
    Prepared,
    TrialOptions,
    import_trials,
    prepare_trial,
)
from host.importers.tracking.track import Track, select_track

FORMAT_NAMES = {
    "trajectory_csv": "trajectory CSV",
    "kinematics_csv": "kinematics-dialog CSV",
    "xlsx": "XLSX trajectory blocks",
    "json": "JSON time series",
    "gnuplot": "Gnuplot text",
    "msxml": "Kinovea 0.9 Excel 2003 XML",
    "xhtml": "Kinovea 0.9 XHTML tables",
}
LEGACY_KINDS = frozenset({"msxml", "xhtml"})
PLAYBACK_HINT = (
    "set the capture frame rate in Kinovea (Video > Configure video timing) and export "
    "again, or pass --retime"
)
MERGED_HINT = (
    "; Kinovea's classic time code (2023.1 to 2025.1) rounds every time to the millisecond "
    "and keeps one frame per millisecond: choose the frames or microseconds time code in "
    "Kinovea's preferences and export again"
)
MERGED_KINEMATICS_HINT = (
    "; the kinematics dialog rounds its times to the millisecond and keeps one frame per "
    "millisecond: export the trajectory instead (File > Export to spreadsheet, CSV, XLSX or "
    "JSON) with the frames or microseconds time code"
)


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
    quantity: str | None = None
    time_unit: str | None = None
    decimal: str | None = None
    retime: bool = False
    force: bool = False
    dry_run: bool = False

    def trial_options(self) -> TrialOptions:
        """The tracker-neutral part of the options; raises InputError for a bad --exhaust-time."""
        exhaust_time_s = None
        if self.exhaust_time is not None:
            try:
                exhaust_time_s = parse_timecode(self.exhaust_time)
            except ValueError as exc:
                raise InputError(f"--exhaust-time: {exc}") from None
        shared = {f.name for f in fields(TrialOptions)} - {"exhaust_time_s"}
        return TrialOptions(
            **{name: getattr(self, name) for name in shared}, exhaust_time_s=exhaust_time_s
        )


def read_tracks(
    path: Path, data: bytes, opts: Options, frame_rate_hz: float
) -> tuple[str, list[Track]]:
    """(format kind, every track in the file)."""
    sniffed = detect.sniff(path, data, decimal=opts.decimal)
    kind = sniffed.kind
    if opts.quantity is not None and kind != "kinematics_csv":
        raise InputError(
            f"--quantity is for a kinematics-dialog CSV, and this file is a {FORMAT_NAMES[kind]} "
            "(positions already); drop --quantity",
            file=path,
        )
    fps, unit, decimal = frame_rate_hz, opts.time_unit, sniffed.decimal or None
    if kind == "xlsx":
        tracks = xlsx.read(path, frame_rate_hz=fps, time_unit=unit)
    elif kind == "trajectory_csv":
        tracks = trajectory_csv.read(path, sniffed, frame_rate_hz=fps, time_unit=unit)
    elif kind == "kinematics_csv":
        tracks = kinematics_csv.read(
            path, sniffed, frame_rate_hz=fps, time_unit=unit, quantity=opts.quantity
        )
    elif kind == "json":
        tracks = json_export.read(
            path, sniffed.text, frame_rate_hz=fps, time_unit=unit, retime=opts.retime
        )
    elif kind == "gnuplot":
        tracks = gnuplot.read(
            path, sniffed.text, frame_rate_hz=fps, time_unit=unit, decimal=decimal
        )
    elif kind == "msxml":
        tracks = msxml.read(path, sniffed.text, frame_rate_hz=fps, time_unit=unit)
    else:
        tracks = xhtml.read(path, sniffed.text, frame_rate_hz=fps, time_unit=unit, decimal=decimal)
    return kind, tracks


def hints(kind: str, frame_rate_hz: float) -> Hints:
    """How to fix each frame-grid refusal for this kind of Kinovea export."""
    repeated = ""
    if frame_rate_hz > 1000:
        resolution = "Kinovea 0.9's time codes" if kind in LEGACY_KINDS else "Kinovea's times"
        repeated = (
            f" ({resolution} are whole milliseconds, too coarse at {frame_rate_hz:g} Hz: "
            "choose the frames time code in Kinovea's preferences and export again)"
        )
    merged = MERGED_KINEMATICS_HINT if kind == "kinematics_csv" else MERGED_HINT
    return Hints(repeated_time=repeated, playback=PLAYBACK_HINT, merged=merged)


def prepare(path: Path, opts: Options, trial_options: TrialOptions, rig: Rig) -> Prepared:
    """Read and convert one file; raises InputError naming the file (and row) on any problem.

    ``trial_options`` is ``opts.trial_options()``, checked once for the whole import.
    """
    file = str(path)
    if not path.is_file():
        raise InputError("no such file" if not path.exists() else "expected a file", file=file)
    data = path.read_bytes()
    digest = hashlib.sha256(data).hexdigest()
    kind, tracks = read_tracks(path, data, opts, rig.frame_rate_hz)
    header_line = tracks[0].header_line if tracks else 1
    track = select_track(tracks, opts.point, file, header_line)
    scale_m, units = length_scale(
        track.unit,
        scale_mm_per_unit=opts.scale_mm_per_unit,
        calibrated=opts.calibrated,
        file=file,
        line=track.header_line,
    )
    return prepare_trial(
        track,
        scale_m=scale_m,
        units=units,
        sha256=digest,
        format_kind=kind,
        format_name=FORMAT_NAMES[kind],
        opts=trial_options,
        rig=rig,
        hints=hints(kind, rig.frame_rate_hz),
    )


def import_kinovea(files: list[Path], dataset: Path, opts: Options) -> list[str]:
    """Import ``files`` into ``dataset`` (one trial each); returns the summary lines.

    Nothing is written when any file fails, or with ``opts.dry_run``.
    """
    if opts.scale_mm_per_unit is not None and not opts.scale_mm_per_unit > 0:
        raise InputError(f"--scale-mm-per-unit must be > 0, got {opts.scale_mm_per_unit:g}")
    trial_options = opts.trial_options()

    def prepare_file(path: Path, rig: Rig) -> Prepared:
        return prepare(path, opts, trial_options, rig)

    return import_trials(files, dataset, trial_options, prepare_file)
