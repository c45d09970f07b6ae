"""Time zero of a contraction: the command that switches the solenoid to exhaust.

The video rarely shows the command itself, so there are two ways to get it:

- **Given** (``--exhaust-frame N`` or ``--exhaust-time T``): the user read it
  off the video (an indicator LED, a sound, a synchronisation mark). Frame N is
  time N / frame_rate_hz on the file's time axis; T is seconds on that axis (the
  reader parses the user's text, in whatever notation its tracker shows). This is
  the accurate method.
- **Detected** from motion onset: the instant the marker leaves the primed
  plateau. Steps: find the half-way point of the main fall; from there walk
  back while the marker is more than :data:`K_SIGMA` x the jitter below the
  plateau (that run, unbroken up to the half-way point, is the sustained
  departure), then on while it is more than 2 x the jitter below; re-estimate
  the plateau level and jitter (median and standard deviation) from the
  :data:`PRE_WINDOW` frames just before, and repeat until the onset stops
  moving. The jitter is never below the track's frame-to-frame noise (from
  second differences). The onset time is where a line through the early motion
  (first moving frame to just past the clear departure) meets the plateau level,
  at most :data:`EXTRAPOLATE_BACK` frames before the first moving frame.
  At least :data:`MIN_PLATEAU` still, flat frames must precede it, or tracking
  began after the exhaust and detection is refused.
  Motion starts a valve dead time after the command, so the detected zero is
  late by that delay; the summary line says which method was used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from host.importers.tracking.axis import noise_sigma

K_SIGMA = 5.0
MIN_PLATEAU = 3
PRE_WINDOW = 20
EXTRAPOLATE_BACK = 3

FloatArray = NDArray[np.float64]


class OnsetError(ValueError):
    """No time zero could be found (message says why and which option to pass)."""


@dataclass(frozen=True)
class TimeZero:
    """Time zero on the file's time axis and how it was obtained."""

    time_s: float
    method: str
    description: str


@dataclass(frozen=True)
class Onset:
    """A detected motion onset: time, the first moving frame's index, and the jitter used."""

    time_s: float
    first_moving: int
    jitter: float
    plateau: float


def detect_onset(t: FloatArray, d: FloatArray) -> Onset:
    """Motion onset of the contraction in displacement ``d`` (extension positive) at times ``t``."""
    n = d.size
    if n < 2 * MIN_PLATEAU:
        raise OnsetError(f"only {n} frames; too few to detect the motion onset")
    smooth = np.array([np.median(d[max(0, i - 2) : i + 3]) for i in range(n)])
    i_top = int(np.argmax(smooth))
    top = float(smooth[i_top])
    low = float(np.median(d[-min(5, n) :]))
    travel = top - low
    if travel <= 0:
        raise OnsetError("the marker does not contract (no fall after the highest position)")
    below_half = np.flatnonzero(d[i_top:] < (top + low) / 2.0)
    if below_half.size == 0:
        raise OnsetError("no contraction found (the marker never falls half-way to rest)")
    half = i_top + int(below_half[0])
    # The plateau run: frames within 10 % of the travel of the top, back from the fall.
    # Found on the median-filtered track so noise at the band's edge cannot cut it short.
    band = 0.1 * travel
    high = np.flatnonzero(smooth[:half] >= top - band)
    b = int(high[-1]) + 1 if high.size else 0
    a = b
    while a > 0 and smooth[a - 1] >= top - band:
        a -= 1
    noise = max(noise_sigma(d), 1e-6 * travel)
    level, jitter = float(np.median(d[a:b])) if b > a else top, noise
    j = half
    for _ in range(8):
        # Walk back from the half-way point while the marker is clearly below the
        # plateau: that run is the sustained departure; then re-estimate the plateau
        # from the frames just before it and repeat until the onset stops moving.
        j_clear = _walk_back(d, half, a, level - K_SIGMA * jitter)
        j_new = _walk_back(d, j_clear, a, level - 2.0 * jitter)
        pre = d[max(a, j_new - PRE_WINDOW) : j_new]
        if pre.size < MIN_PLATEAU:
            j = j_new
            break
        level = float(np.median(pre))
        jitter = max(float(np.std(pre)), noise)
        if j_new == j:
            break
        j = j_new
    if j - a < MIN_PLATEAU:
        raise OnsetError(
            f"only {max(j - a, 0)} still frames before the contraction; the motion onset "
            "cannot be detected (start tracking earlier, or pass --exhaust-frame N / "
            "--exhaust-time T)"
        )
    pre_t = t[max(a, j - PRE_WINDOW) : j]
    pre = d[max(a, j - PRE_WINDOW) : j]
    fall = -float(np.polyfit(pre_t, pre, 1)[0]) * float(pre_t[-1] - pre_t[0])
    if fall > max(K_SIGMA * noise, 0.02 * travel):
        raise OnsetError(
            "the track starts while the marker is already moving (no still frames before "
            "the contraction); start tracking earlier, or pass --exhaust-frame N / "
            "--exhaust-time T"
        )
    # Extrapolate the early motion (first moving frame to a little past the clear
    # departure) back to the plateau level: sub-frame for sharp starts, and it
    # recovers the frames a slow, noisy start spends hidden in the jitter.
    k = min(half, max(j_clear + 3, j + 3))
    time = float(t[j - 1])
    if k - j >= 2:
        slope, intercept = np.polyfit(t[j:k], d[j:k], 1)
        if slope < 0:
            guess = (level - float(intercept)) / float(slope)
            earliest = float(t[max(a, j - EXTRAPOLATE_BACK)])
            time = min(max(guess, earliest), float(t[j]))
    return Onset(time_s=time, first_moving=j, jitter=jitter, plateau=level)


def _walk_back(d: FloatArray, start: int, stop: int, threshold: float) -> int:
    """Earliest index of the run of frames below ``threshold`` that ends at ``start``."""
    j = start
    while j > stop and d[j - 1] < threshold:
        j -= 1
    return j


def time_zero(
    t: FloatArray,
    d: FloatArray,
    *,
    frame_rate_hz: float,
    exhaust_frame: int | None = None,
    exhaust_time_s: float | None = None,
) -> TimeZero:
    """Time zero from the user's frame or time if given, else from the detected onset.

    ``exhaust_time_s`` is the user's ``--exhaust-time`` already in seconds on the
    file's time axis. Raises OnsetError.
    """
    if exhaust_frame is not None or exhaust_time_s is not None:
        if exhaust_frame is not None:
            t0 = exhaust_frame / frame_rate_hz
            method = "--exhaust-frame"
            what = f"frame {exhaust_frame} (t = {t0:.6g} s on the file's axis)"
        else:
            t0 = float(exhaust_time_s)  # type: ignore[arg-type]
            method = "--exhaust-time"
            what = f"t = {t0:.6g} s on the file's axis"
        if not (t[0] - 1.0 <= t0 <= t[-1]):
            raise OnsetError(
                f"{method} gives {t0:.6g} s, outside the tracked span "
                f"{t[0]:.6g}..{t[-1]:.6g} s of the file's time axis"
            )
        try:
            onset = detect_onset(t, d)
            extra = f"; motion onset {1e3 * (onset.time_s - t0):+.2f} ms after it"
        except OnsetError:
            extra = ""
        return TimeZero(t0, method, f"time zero given by {method}: {what}{extra}")
    onset = detect_onset(t, d)
    frame = onset.time_s * frame_rate_hz
    return TimeZero(
        onset.time_s,
        "detected",
        f"time zero detected from motion onset at t = {onset.time_s:.6g} s on the file's axis "
        f"(frame {frame:.1f}; jitter {onset.jitter * 1e3:.3g} mm)",
    )
