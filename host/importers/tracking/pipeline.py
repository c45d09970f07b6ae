"""From one tracked point to one checked trial, and from trials to ``contraction.csv``.

Tracker-neutral: a tracker's reader turns its file into a :class:`Track` and says
how its coordinates scale to metres; everything after that is here, written once:
drop empty frames, check the time stamps and the frame grid against the rig's
camera, project onto the actuator axis, find time zero, and append the trials
(validated, atomic, with provenance). Every file is prepared before anything is
written, so an error in the third file leaves the dataset untouched.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from host.dataset.rigfile import load_rig
from host.dataset.types import Rig
from host.errors import InputError
from host.importers.tracking import append
from host.importers.tracking.axis import AxisError, project
from host.importers.tracking.framegrid import PLAYBACK_HINT, FrameGridError, check_frame_rate
from host.importers.tracking.onset import OnsetError, time_zero
from host.importers.tracking.plausibility import ImplausibleError, check_primed, check_shape
from host.importers.tracking.track import Track


@dataclass(frozen=True)
class TrialOptions:
    """The user's choices that do not depend on the tracker (see ``host import --help``)."""

    valve: str
    setting: float
    trial: int | None = None
    zero: str = "rest"
    axis: str = "auto"
    exhaust_frame: int | None = None
    exhaust_time_s: float | None = None
    retime: bool = False
    force: bool = False
    dry_run: bool = False


@dataclass(frozen=True)
class Hints:
    """How to fix each refusal in the tracker's own words (appended to the message)."""

    repeated_time: str = ""
    playback: str = PLAYBACK_HINT
    merged: str = ""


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


def prepare_trial(
    track: Track,
    *,
    scale_m: float,
    units: str,
    sha256: str,
    format_kind: str,
    format_name: str,
    opts: TrialOptions,
    rig: Rig,
    hints: Hints = Hints(),
) -> Prepared:
    """One tracked point -> one trial; raises InputError naming the file and row.

    ``scale_m`` is metres per file unit (``units`` says where it came from, for the
    summary).
    """
    file = track.file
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
        hint = hints.repeated_time if t[i] == t[i - 1] else ""
        raise InputError(
            f"time {t[i]:.6g} s does not increase after {t[i - 1]:.6g} s; expected increasing "
            f"time stamps{hint}",
            file=file,
            line=int(lines[i]),
        )
    notes = [track.time_note] if track.time_note else []
    try:
        t, missing, note = check_frame_rate(
            t,
            rig.frame_rate_hz,
            retime=opts.retime,
            playback_hint=hints.playback,
            merged_hint=hints.merged,
        )
    except FrameGridError as exc:
        raise InputError(str(exc), file=file, line=int(lines[0])) from None
    if note:
        notes.append(note)
    raw = track.x[ok]
    x = raw * scale_m
    y = None if track.y is None else track.y[ok] * scale_m
    try:
        projection = project(x, y, axis=opts.axis, zero=opts.zero, component=track.component)
    except AxisError as exc:
        raise InputError(str(exc), file=file, line=int(lines[-1])) from None
    d = projection.displacement_m
    one_sign = track.y is None and bool(np.all(raw > 0) or np.all(raw < 0))
    try:
        check_shape(
            t,
            d,
            frame_rate_hz=rig.frame_rate_hz,
            tube_length_m=rig.tube_length_m,
            zero=opts.zero,
            one_sign=one_sign,
        )
    except ImplausibleError as exc:
        raise InputError(str(exc), file=file, line=int(lines[exc.index])) from None
    try:
        zero = time_zero(
            t,
            d,
            frame_rate_hz=rig.frame_rate_hz,
            exhaust_frame=opts.exhaust_frame,
            exhaust_time_s=opts.exhaust_time_s,
        )
    except OnsetError as exc:
        raise InputError(str(exc), file=file, line=int(lines[0])) from None
    before = t < zero.time_s
    stroke = float(np.median(d[before][-5:])) if before.any() else float(d[0])
    try:
        check_primed(t, d, stroke, zero.time_s)
    except ImplausibleError as exc:
        raise InputError(str(exc), file=file, line=int(lines[exc.index])) from None
    provenance = {
        "format": format_kind,
        "point": track.name,
        "time_zero": zero.method,
        "time_zero_file_s": round(zero.time_s, 9),
        "zero": opts.zero,
        "units": units,
    }
    return Prepared(
        trial=append.NewTrial(
            source=file,
            sha256=sha256,
            time_s=t - zero.time_s,
            displacement_m=d,
            source_lines=lines,
            provenance=provenance,
        ),
        format=format_name,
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


def summary(p: Prepared, trial: int, opts: TrialOptions) -> str:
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


def import_trials(
    files: list[Path],
    dataset: Path,
    opts: TrialOptions,
    prepare_file: Callable[[Path, Rig], Prepared],
) -> list[str]:
    """Prepare every file with ``prepare_file``, then append them all; returns the summary lines.

    Nothing is written when any file fails, or with ``opts.dry_run``.
    """
    if not dataset.is_dir():
        what = "does not exist" if not dataset.exists() else "is not a directory"
        raise InputError(f"dataset directory {what}", file=dataset)
    rig = load_rig(dataset / "rig.toml")
    append.check_setting(rig, opts.valve, opts.setting)
    prepared = [prepare_file(path, rig) for path in files]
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
