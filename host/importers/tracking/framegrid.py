"""The frame grid: the file's time stamps against the rig's camera frame rate.

Tracker-neutral: whatever wrote the times, a trial's frames must be one camera
frame apart (``[tracking] frame_rate_hz`` in rig.toml), or every time constant
fitted downstream is off by the same factor.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def check_frame_rate(
    time_s: NDArray[np.float64],
    frame_rate_hz: float,
    *,
    retime: bool,
    unit_assumed: bool = False,
) -> tuple[NDArray[np.float64], int, str | None]:
    """Check the file's frame spacing against the rig's camera; count missing frames.

    High-speed video is usually stored at a playback rate (e.g. 30 fps) far below
    the capture rate; unless Kinovea's capture frame rate was set, its times are
    stretched by that factor and every time constant would be wrong. So the median
    spacing must be one rig frame (within 10 %); a whole-number ratio is not taken
    as "every k-th frame tracked", because 960 Hz stored at 30 fps is exactly 32.
    ``retime`` instead rebuilds the times as frame index / frame rate.

    Times rounded to whole milliseconds (the kinematics dialog) are snapped back
    onto the frame grid when the rounding is below half a frame.

    With ``unit_assumed`` (a unit-less time column read as seconds), a spacing of
    one frame in milliseconds or microseconds (Kinovea's "milliseconds" and
    "microseconds" time codes) rescales the column instead of failing.

    Returns (times, missing frames inside the span, note or None).
    Raises ValueError with the measured and expected spacing on a mismatch.
    """
    period = 1.0 / frame_rate_hz
    if time_s.size < 2:
        return time_s, 0, None
    steps = np.diff(time_s)
    positive = steps[steps > 0]
    if positive.size == 0:
        return time_s, 0, None
    median = float(np.median(positive))
    note = None
    if retime:
        # The mean of the ordinary steps, not the median: rounded time stamps make
        # single steps uneven (33, 34, 33 ms) and a median step would drift.
        spacing = float(np.mean(positive[positive < 1.5 * median]))
        index = np.round((time_s - time_s[0]) / spacing).astype(np.int64)
        time_s = time_s[0] + index * period
        note = f"times rebuilt as frame index / {frame_rate_hz:g} Hz (--retime)"
        median = period
    ratio = median / period
    if unit_assumed and not retime:
        for factor, name in ((1e-3, "ms"), (1e-6, "us")):
            if abs(ratio * factor - 1.0) <= 0.1:
                time_s, median, ratio = time_s * factor, median * factor, ratio * factor
                note = f"unit-less time column read as {name} (its spacing is one frame in {name})"
                break
    if abs(ratio - 1.0) > 0.1:
        raise ValueError(
            f"frames are {median * 1e3:.4g} ms apart but rig.toml frame_rate_hz = "
            f"{frame_rate_hz:g} Hz means {period * 1e3:.4g} ms; set the capture frame rate "
            "in Kinovea (Video > Configure video timing) and export again, or pass --retime"
        )
    whole_ms = np.allclose(time_s * 1e3, np.round(time_s * 1e3), atol=1e-6)
    if not retime and whole_ms and period > 1e-3 * (1 + 1e-9):
        frames = np.round(time_s * frame_rate_hz)
        if np.all(np.diff(frames) > 0):
            time_s = frames / frame_rate_hz
            snapped = f"ms-rounded times snapped to the {frame_rate_hz:g} Hz frame grid"
            note = snapped if note is None else f"{note}; {snapped}"
    gaps = np.round(np.diff(time_s) / period).astype(np.int64) - 1
    missing = int(np.sum(gaps[gaps > 0]))
    return time_s, missing, note
