"""Reader for Kinovea's JSON export (2023.1+, *Export to spreadsheet > JSON*).

The best-described file Kinovea writes::

    {"metadata": {"producer", "fullPath", "originalFilename", "imageSize",
                  "captureFramerate", "videoFramerate"},
     "data": {"keyframes", "positions", "distances", "angles", "times",
              "timeseries": [{"name", "timeUnit", "dataUnit",
                              "time": [t, ...],
                              "data": {"<point>": [[x, y], ...], ...}}]}}

Each time series is a trajectory or a tracked object, each of its points a
track named ``<series>/<point>`` as in the trajectory CSV. ``timeUnit`` and
``dataUnit`` are Kinovea's symbols (``s``, ``ms``, ``μs``, ``F``, ...; ``mm``,
``px``, ...). ``captureFramerate`` is what *Video > Configure video timing*
was set to, so it is checked against rig.toml before any time is trusted.
A point not tracked in a frame is ``NaN`` (Kinovea writes the literal).
Messages name the line of the offending number in the file.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from host.errors import InputError
from host.importers.kinovea.timecode import TimeColumn, TimeUnitError, choose_time_column
from host.importers.tracking.track import Track, as_array

_TIME_ARRAY = re.compile(r'"time"\s*:\s*\[')
_VALUE = re.compile(
    r'"(?:[^"\\]|\\.)*"|-?Infinity|NaN|true|false|null|-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?'
)
FRAME_RATE_TOLERANCE = 0.01


def _time_lines(text: str) -> list[list[int]]:
    """Line number of every value of every ``"time": [...]`` array, in file order."""
    out = []
    for match in _TIME_ARRAY.finditer(text):
        end = text.index("]", match.end())
        line = text.count("\n", 0, match.end()) + 1
        numbers = []
        pos = match.end()
        for number in _VALUE.finditer(text, match.end(), end):
            line += text.count("\n", pos, number.start())
            pos = number.start()
            numbers.append(line)
        out.append(numbers)
    return out


def _number(value: Any, what: str, file: str, line: int | None) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"expected a number for {what}, got {value!r}", file=file, line=line)
    return float(value)


def check_capture_rate(doc: dict[str, Any], frame_rate_hz: float, file: str) -> float:
    """The file's capture frame rate, refused when it is not rig.toml's camera."""
    metadata = doc.get("metadata")
    if not isinstance(metadata, dict) or "captureFramerate" not in metadata:
        raise InputError("expected 'metadata' with 'captureFramerate'", file=file, line=1)
    capture = _number(metadata["captureFramerate"], "metadata.captureFramerate", file, 1)
    if not abs(capture / frame_rate_hz - 1.0) <= FRAME_RATE_TOLERANCE:
        video = metadata.get("videoFramerate")
        unset = (
            " (the same as videoFramerate: the capture frame rate was never set)"
            if isinstance(video, int | float) and abs(video - capture) < 1e-6 * capture
            else ""
        )
        raise InputError(
            f"metadata.captureFramerate = {capture:g} fps{unset} but rig.toml "
            f"frame_rate_hz = {frame_rate_hz:g} Hz; set the capture frame rate in Kinovea "
            "(Video > Configure video timing) and export again, or pass --retime to rebuild "
            "the times from rig.toml",
            file=file,
            line=1,
        )
    return capture


def read(
    path: Path,
    text: str,
    *,
    frame_rate_hz: float,
    time_unit: str | None = None,
    retime: bool = False,
) -> list[Track]:
    """Every point of every time series."""
    file = str(path)
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"not valid JSON ({exc.msg})", file=file, line=exc.lineno) from None
    if not isinstance(doc, dict):
        raise InputError("expected a Kinovea JSON export (an object)", file=file, line=1)
    if not retime:
        check_capture_rate(doc, frame_rate_hz, file)
    data = doc.get("data")
    series = data.get("timeseries") if isinstance(data, dict) else None
    if not isinstance(series, list):
        raise InputError("expected 'data' with a 'timeseries' list", file=file, line=1)
    if not series:
        raise InputError("the export has no trajectories (data.timeseries is empty)", file=file)
    all_lines = _time_lines(text)
    tracks: list[Track] = []
    for k, s in enumerate(series):
        tracks.extend(
            _series(
                s, k, all_lines[k] if k < len(all_lines) else [], file, frame_rate_hz, time_unit
            )
        )
    return tracks


def _series(
    s: Any, k: int, lines: list[int], file: str, frame_rate_hz: float, time_unit: str | None
) -> list[Track]:
    where = f"timeseries[{k}]"
    if not isinstance(s, dict) or not isinstance(s.get("time"), list):
        raise InputError(f"expected {where} with a 'time' list", file=file)
    name = str(s.get("name", where))
    raw_times = s["time"]
    if len(lines) != len(raw_times):
        lines = []
    header = lines[0] - 1 if lines else 1
    row_lines = np.array(lines or range(1, len(raw_times) + 1), dtype=np.int64)
    unit = s.get("timeUnit")
    texts = [
        str(v) if isinstance(v, int) and not isinstance(v, bool) else repr(v) for v in raw_times
    ]
    try:
        column = choose_time_column(
            texts,
            unit=str(unit) if unit is not None else None,
            decimal=".",
            frame_rate_hz=frame_rate_hz,
            override=time_unit,
        )
    except TimeUnitError as exc:
        raise InputError(str(exc), file=file, line=header, column=f"{where}.timeUnit") from None
    times = as_array(
        [
            _time(v, column, file, int(row_lines[i]) if lines else None, f"{where}.time[{i}]")
            for i, v in enumerate(raw_times)
        ]
    )
    points = s.get("data")
    if not isinstance(points, dict) or not points:
        raise InputError(f"expected {where}.data with the tracked points", file=file, line=header)
    tracks = []
    for point, values in points.items():
        if not isinstance(values, list) or len(values) != len(raw_times):
            raise InputError(
                f"{where}.data[{point!r}] must hold one [x, y] per time ({len(raw_times)})",
                file=file,
                line=header,
            )
        xy = np.full((len(values), 2), np.nan)
        for i, pair in enumerate(values):
            line = int(row_lines[i]) if lines else None
            if not isinstance(pair, list) or len(pair) != 2:
                raise InputError(
                    f"expected [x, y] for {where}.data[{point!r}][{i}], got {pair!r}",
                    file=file,
                    line=line,
                )
            for j, v in enumerate(pair):
                value = _number(v, f"{where}.data[{point!r}][{i}]", file, line)
                xy[i, j] = value if math.isfinite(value) else math.nan
        tracks.append(
            Track(
                file=file,
                name=f"{name}/{point}",
                time_s=times,
                x=xy[:, 0].copy(),
                y=xy[:, 1].copy(),
                unit=str(s["dataUnit"]) if s.get("dataUnit") is not None else None,
                header_line=header,
                lines=row_lines,
                time_note=None,
            )
        )
    return tracks


def _time(value: Any, column: TimeColumn, file: str, line: int | None, what: str) -> float:
    number = _number(value, what, file, line)
    if not math.isfinite(number):
        raise InputError(f"expected a finite time for {what}", file=file, line=line)
    if column.mode == "frames":
        return number / column.frame_rate_hz
    if column.mode == "timecode":
        raise InputError(f"expected a number for {what}", file=file, line=line)
    return column.parse(repr(number))
