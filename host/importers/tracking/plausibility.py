"""Is this a primed-then-contracting marker position at all?

Tracker-neutral. A file can parse cleanly and still hold something else: a
speed or an angle exported by mistake, pixels read as millimetres, a tracker
that slipped onto another feature. Every contraction run has the same shape (the
tube sits primed and still, is exhausted, falls once to rest and settles), so
each departure from that shape is refused with its own message rather than fitted.

Thresholds are physical bounds with wide margins, not tuned to any recording:
an iPAM's free end never moves faster than :data:`MAX_SPEED_M_S` (the source
paper's strokes take tens of milliseconds), and a fibre-wrapped latex tube
never extends by more than :data:`MAX_EXTENSION_PER_LENGTH` times its rest
length (the paper's tube: about 0.6 at 250 kPa).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from host.importers.tracking.axis import noise_sigma

EDGE_FRAMES = 5  # frames that must be still at each end
STILL_JITTER = 6.0  # x frame-to-frame noise
STILL_FRACTION = 0.05  # of the travel
MAX_SPEED_M_S = 10.0
MIN_JUMP_M = 10e-3
MAX_EXTENSION_PER_LENGTH = 2.0
HIGH, LOW = 0.7, 0.3  # fractions of the travel that make a swing
MIN_PRIMED_FRACTION = 0.25  # of the travel, the level just before time zero

FloatArray = NDArray[np.float64]


class ImplausibleError(ValueError):
    """The track cannot be a contraction run; ``index`` is the frame to name in the message."""

    def __init__(self, message: str, index: int) -> None:
        super().__init__(message)
        self.index = index


def _band(d: FloatArray) -> float:
    return max(STILL_JITTER * noise_sigma(d), STILL_FRACTION * float(np.ptp(d)), 1e-9)


def _smooth(d: FloatArray) -> FloatArray:
    """A 5-frame running median: single-frame noise cannot make a swing."""
    padded = np.pad(d, 2, mode="edge")
    return np.median(np.lib.stride_tricks.sliding_window_view(padded, 5), axis=1)


def check_shape(
    t: FloatArray,
    d: FloatArray,
    *,
    frame_rate_hz: float,
    tube_length_m: float,
    zero: str,
    one_sign: bool,
) -> None:
    """Refuse a displacement ``d`` [m] at times ``t`` [s] that no contraction run makes.

    ``zero`` is the zeroing used (``first``: tracking began at rest, so the run
    rises before it falls). ``one_sign``: the file's raw values never change sign
    (named in the oscillation message, as speeds and angles do that).
    Raises ImplausibleError.
    """
    period = 1.0 / frame_rate_hz
    frames = np.maximum(np.round(np.diff(t) / period), 1.0)
    steps = np.abs(np.diff(d)) / frames
    limit = max(MIN_JUMP_M, MAX_SPEED_M_S * period)
    if steps.size and float(steps.max()) > limit:
        i = int(np.argmax(steps)) + 1
        raise ImplausibleError(
            f"the marker jumps {steps[i - 1] * 1e3:.3g} mm in one frame at t = {t[i]:.6g} s "
            f"(more than {limit * 1e3:.3g} mm, {MAX_SPEED_M_S:g} m/s at {frame_rate_hz:g} Hz): "
            "the tracker slipped onto another feature (correct the track and export again) "
            "or the file does not hold a position",
            i,
        )
    band = _band(d)
    edge = min(EDGE_FRAMES, d.size)
    start = float(np.ptp(d[:edge]))
    if start > band:
        raise ImplausibleError(
            f"the track does not start still: its first {edge} frames move "
            f"{start * 1e3:.3g} mm (more than {band * 1e3:.3g} mm); a contraction run starts "
            "with the tube primed and still, so start tracking a few tens of frames before "
            "the exhaust, or the file does not hold a position",
            edge - 1,
        )
    end = float(np.ptp(d[-edge:]))
    if zero == "first" and end > band:
        raise ImplausibleError(
            f"the marker has not settled by the last frame: the last {edge} frames move "
            f"{end * 1e3:.3g} mm (more than {band * 1e3:.3g} mm); track until the tube is at rest",
            d.size - 1,
        )
    smooth = _smooth(d)
    lo, hi = float(smooth.min()), float(smooth.max())
    travel = hi - lo
    falls, state = 0, None
    for i, v in enumerate(smooth):
        if v >= lo + HIGH * travel:
            state = "high"
        elif v <= lo + LOW * travel:
            if state == "high":
                falls += 1
                if falls == 2:
                    sign = ", its values all of one sign," if one_sign else ""
                    raise ImplausibleError(
                        f"the values rise and fall again (a second swing across the "
                        f"{100 * HIGH:.0f} % and {100 * LOW:.0f} % levels at t = {t[i]:.6g} s"
                        f"{sign}); a contraction falls once from the primed plateau to rest, "
                        "so this is no marker position: a kinematics export of speed, "
                        "acceleration or an angle looks like this",
                        i,
                    )
            state = "low"
    if travel > MAX_EXTENSION_PER_LENGTH * tube_length_m:
        raise ImplausibleError(
            f"the marker travels {travel * 1e3:.4g} mm, more than {MAX_EXTENSION_PER_LENGTH:g} "
            f"times the tube's rest length (rig.toml tube_length_mm = {tube_length_m * 1e3:g}), "
            "which no iPAM extends: check the units (--calibrated, --scale-mm-per-unit) and "
            "that the file holds the marker's position",
            int(np.argmax(np.abs(d))),
        )


def check_primed(t: FloatArray, d: FloatArray, stroke_m: float, time_zero_s: float) -> None:
    """The marker must sit extended just before time zero (the primed plateau)."""
    travel = float(np.ptp(d))
    if stroke_m < MIN_PRIMED_FRACTION * travel:
        before = np.flatnonzero(t < time_zero_s)
        index = int(before[-1]) if before.size else 0
        raise ImplausibleError(
            f"the marker is not extended before time zero: it sits {stroke_m * 1e3:.3g} mm "
            f"above rest there, against a travel of {travel * 1e3:.3g} mm; the primed tube "
            "must be the highest still level (is the exhaust frame or time right, and does "
            "the file hold a position?)",
            index,
        )
