"""The frame grid: the file's time stamps against the rig's camera frame rate.

Tracker-neutral: whatever wrote the times, a trial's frames must be one camera
frame apart (``[tracking] frame_rate_hz`` in rig.toml), or every time constant
fitted downstream is off by the same factor. Three things go wrong in practice:

- **Playback time base.** High-speed video is stored at a playback rate (e.g.
  30 fps) far below the capture rate; unless the tracker was told the capture
  rate, its times are stretched by that factor. ``retime`` rebuilds the times as
  frame index / frame rate instead.
- **Rounded time stamps.** Times rounded to whole milliseconds (or 10 ms) are
  put back on the frame grid when that rounding is finer than a frame.
- **Merged frames.** When the rounding is coarser than a frame (whole
  milliseconds above 1000 fps) and the writer kept one row per rounded time,
  frames are gone: rows sit one rounding step apart. That cannot be retimed
  (the rows are not consecutive frames), so it is refused whatever ``retime``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

SPACING_TOLERANCE = 0.1
QUANTA_S = (1e-2, 1e-3)  # roundings writers apply to time stamps, coarsest first
# A time written with 7 significant digits (a C# float's text) is exact to half a unit
# of its 7th digit, 5e-7 of itself; no relative tolerance beyond that, or unrounded
# times a minute into a video would pass for whole milliseconds.
SEVEN_DIGITS_RTOL = 5e-7


PLAYBACK_HINT = (
    "tell the tracker the camera's capture frame rate and export again, or pass --retime"
)


class FrameGridError(ValueError):
    """The time stamps do not fit the rig's camera (message says why and what to do)."""


def rounding_quantum(time_s: NDArray[np.float64]) -> float | None:
    """The rounding the time stamps were written with (10 ms or 1 ms), or None.

    Exact up to the 7 significant digits a writer keeps and no further: unrounded
    times (2025.2's seconds, a minute into a video) are not whole milliseconds,
    however close a looser relative tolerance would make them look.
    """
    for quantum in QUANTA_S:
        units = time_s / quantum
        tolerance = 1e-6 + SEVEN_DIGITS_RTOL * np.abs(units)
        if np.all(np.abs(units - np.round(units)) <= tolerance):
            return quantum
    return None


def snap_to_grid(
    time_s: NDArray[np.float64], frame_rate_hz: float, quantum_s: float
) -> NDArray[np.float64] | None:
    """Rounded time stamps -> their frames' exact times, or None if they do not fit.

    Rounding to ``quantum_s`` leaves every stamp within half a quantum of its
    frame (Kinovea rounds, in 0.9's time codes and in 2023's numbers alike). Stamps
    that do not fit that way are tried as truncated (up to a whole quantum below
    their frame, so shifted by half a quantum). Near 1000 fps, where a quantum is
    almost a frame, the two can explain the same stamps with different frames,
    hence rounding first. Frames count from the time origin, itself a frame.
    """
    position = time_s * frame_rate_hz
    half = 0.5 * quantum_s * frame_rate_hz
    slack = 1e-4 + SEVEN_DIGITS_RTOL * np.abs(position)  # the digits the writer dropped
    for shift in (0.0, half):
        frames = np.round(position + shift)
        offset = position + shift - frames
        if np.all(np.abs(offset) <= half + slack) and np.all(np.diff(frames) > 0):
            return frames / frame_rate_hz
    return None


def typical_step(time_s: NDArray[np.float64], quantum_s: float = 0.0) -> float:
    """The spacing of consecutive frames: the mean of the ordinary steps.

    Not the median: rounded stamps make single steps uneven (1 and 2 ms at 700 fps,
    or 33, 34, 33 ms), and the median step would be off by up to a whole rounding
    step. Steps longer than 1.5 x the median plus one rounding step are gaps
    (missing frames) and are left out.
    """
    steps = np.diff(time_s)
    positive = steps[steps > 0]
    if positive.size == 0:
        return 0.0
    ordinary = positive[positive <= 1.5 * float(np.median(positive)) + quantum_s]
    return float(np.mean(ordinary))


def check_frame_rate(
    time_s: NDArray[np.float64],
    frame_rate_hz: float,
    *,
    retime: bool,
    playback_hint: str = PLAYBACK_HINT,
    merged_hint: str = "",
) -> tuple[NDArray[np.float64], int, str | None]:
    """Check the file's frame spacing against the rig's camera; count missing frames.

    The typical spacing must be one rig frame (within 10 %); a whole-number ratio
    is not taken as "every k-th frame tracked", because 960 Hz stored at 30 fps is
    exactly 32. ``playback_hint`` and ``merged_hint`` say how to fix each refusal
    in the tracker's own words.

    Returns (times, missing frames inside the span, note or None).
    Raises FrameGridError with the measured and expected spacing on a mismatch.
    """
    period = 1.0 / frame_rate_hz
    if time_s.size < 2:
        return time_s, 0, None
    if not np.any(np.diff(time_s) > 0):
        return time_s, 0, None
    quantum = rounding_quantum(time_s)
    step = typical_step(time_s, quantum or 0.0)
    if quantum is not None and quantum > period * (1 + 1e-9) and abs(step / quantum - 1) < 0.01:
        raise FrameGridError(
            f"rows are {quantum * 1e3:g} ms apart (times rounded to {quantum * 1e3:g} ms) but "
            f"rig.toml frame_rate_hz = {frame_rate_hz:g} Hz means {period * 1e3:.4g} ms: the "
            f"export kept one frame per rounded time stamp and dropped the others (about "
            f"{100 * (1 - period / quantum):.0f} % of the frames), which --retime cannot put "
            f"back{merged_hint}"
        )
    note = None
    if retime:
        index = np.round((time_s - time_s[0]) / step).astype(np.int64)
        time_s = time_s[0] + index * period
        note = f"times rebuilt as frame index / {frame_rate_hz:g} Hz (--retime)"
        step = period
    if abs(step / period - 1.0) > SPACING_TOLERANCE:
        raise FrameGridError(
            f"frames are {step * 1e3:.4g} ms apart but rig.toml frame_rate_hz = "
            f"{frame_rate_hz:g} Hz means {period * 1e3:.4g} ms; {playback_hint}"
        )
    if not retime and quantum is not None and quantum < period * (1 - 1e-9):
        snapped = snap_to_grid(time_s, frame_rate_hz, quantum)
        if snapped is not None:
            time_s = snapped
            what = "ms-rounded" if quantum == 1e-3 else f"{quantum * 1e3:g}-ms-rounded"
            note = f"{what} times snapped to the {frame_rate_hz:g} Hz frame grid"
    gaps = np.round(np.diff(time_s) / period).astype(np.int64) - 1
    missing = int(np.sum(gaps[gaps > 0]))
    return time_s, missing, note
