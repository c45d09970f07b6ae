"""The whole import: Kinovea files -> checked trials -> ``contraction.csv``.

One file is one trial (one exhaust run filmed once). For each file: sniff the
format, read its tracks, pick the marker, convert to metres, drop empty frames,
check the frame spacing against the rig's camera, project onto the actuator
axis, find time zero, and shift time. Every file is prepared before anything is
written, so an error in the third file leaves the dataset untouched.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from host.dataset.rigfile import load_rig
from host.errors import InputError
from host.importers.kinovea import append, detect, kinematics_csv, trajectory_csv, xlsx
from host.importers.kinovea.axis import AxisError, project
from host.importers.kinovea.onset import OnsetError, time_zero
from host.importers.kinovea.timecode import check_frame_rate
from host.importers.kinovea.track import Track, select_track
from host.importers.kinovea.units import length_scale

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


@dataclass(frozen=True)
class Prepared:
    """One file turned into a trial, plus what the summary line reports."""

    trial: append.NewTrial
    format: str
    point: str
    kept: int
    dropped: int
    missing: int
    units: str
    axis: str
    zero: str
    time_zero: str
    stroke_mm: float
    notes: tuple[str, ...]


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
    ok = track.valid
    kept = int(ok.sum())
    dropped = int(ok.size - kept)
    if kept < 5:
        raise InputError(
            f"point {track.name!r} has only {kept} frames with coordinates "
            f"({dropped} empty); a trial needs at least 5",
            file=file,
            line=track.header_line,
        )
    t = track.time_s[ok]
    lines = track.lines[ok]
    back = np.flatnonzero(np.diff(t) <= 0)
    if back.size:
        i = int(back[0]) + 1
        hint = ""
        if t[i] == t[i - 1] and frame_rate_hz > 1000:
            hint = (
                f" (Kinovea's classic time code rounds to whole ms, too coarse at "
                f"{frame_rate_hz:g} Hz: choose the frames or milliseconds time format and export "
                "again)"
            )
        raise InputError(
            f"time {t[i]:.6g} s does not increase after {t[i - 1]:.6g} s; expected increasing "
            f"time stamps{hint}",
            file=file,
            line=int(lines[i]),
        )
    notes = []
    try:
        t, missing, note = check_frame_rate(
            t, frame_rate_hz, retime=opts.retime, unit_assumed=track.time_unit_assumed
        )
    except ValueError as exc:
        raise InputError(str(exc), file=file, line=int(lines[0])) from None
    if note:
        notes.append(note)
    x = track.x[ok] * scale_m
    y = None if track.y is None else track.y[ok] * scale_m
    try:
        projection = project(x, y, axis=opts.axis, zero=opts.zero)
    except AxisError as exc:
        raise InputError(str(exc), file=file, line=int(lines[-1])) from None
    d = projection.displacement_m
    try:
        zero = time_zero(
            t,
            d,
            frame_rate_hz=frame_rate_hz,
            exhaust_frame=opts.exhaust_frame,
            exhaust_time=opts.exhaust_time,
        )
    except (OnsetError, ValueError) as exc:
        raise InputError(str(exc), file=file, line=int(lines[0])) from None
    before = t < zero.time_s
    stroke = float(np.median(d[before][-5:])) if before.any() else float(d[0])
    provenance = {
        "format": kind,
        "point": track.name,
        "time_zero": zero.method,
        "time_zero_file_s": round(zero.time_s, 9),
        "zero": opts.zero,
        "units": units,
    }
    return Prepared(
        trial=append.NewTrial(
            source=file,
            sha256=digest,
            time_s=t - zero.time_s,
            displacement_m=d,
            source_lines=lines,
            provenance=provenance,
        ),
        format=FORMAT_NAMES[kind],
        point=track.name,
        kept=kept,
        dropped=dropped,
        missing=missing,
        units=units,
        axis=projection.axis,
        zero=projection.zero,
        time_zero=zero.description,
        stroke_mm=stroke * 1e3,
        notes=tuple(notes),
    )


def summary(p: Prepared, trial: int, opts: Options) -> str:
    """One line per imported file: what was read, what was assumed, what was written."""
    unit = "mm" if opts.valve == "orifice" else "deg"
    dropped = f", {p.dropped} dropped (empty cells)" if p.dropped else ", 0 dropped"
    gaps = f", {p.missing} missing from the frame grid" if p.missing else ""
    notes = "".join(f"; {n}" for n in p.notes)
    return (
        f"{p.trial.source}: trial {trial} ({opts.valve} {append.setting_text(opts.setting)} "
        f"{unit}) from {p.format} point {p.point!r}: {p.kept} frames kept{dropped}{gaps}; "
        f"{p.time_zero}; units {p.units}; axis {p.axis}; zero {p.zero}; "
        f"stroke {p.stroke_mm:.2f} mm{notes}"
    )


def import_kinovea(files: list[Path], dataset: Path, opts: Options) -> list[str]:
    """Import ``files`` into ``dataset`` (one trial each); returns the summary lines.

    Nothing is written when any file fails, or with ``opts.dry_run``.
    """
    if not dataset.is_dir():
        what = "does not exist" if not dataset.exists() else "is not a directory"
        raise InputError(f"dataset directory {what}", file=dataset)
    if opts.scale_mm_per_unit is not None and not opts.scale_mm_per_unit > 0:
        raise InputError(f"--scale-mm-per-unit must be > 0, got {opts.scale_mm_per_unit:g}")
    rig = load_rig(dataset / "rig.toml")
    append.check_setting(rig, opts.valve, opts.setting)
    prepared = [prepare(path, opts, rig.frame_rate_hz) for path in files]
    plan = append.plan(
        dataset,
        rig,
        opts.valve,
        opts.setting,
        [p.trial for p in prepared],
        trial=opts.trial,
        force=opts.force,
    )
    if not opts.dry_run:
        append.commit(plan)
    lines = [summary(p, n, opts) for p, n in zip(prepared, plan.trials, strict=True)]
    if opts.dry_run:
        lines.append(f"dry run: nothing written to {dataset}")
    return lines
