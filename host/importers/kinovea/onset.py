"""Time zero of a contraction: the command that switches the solenoid to exhaust.

The video rarely shows the command itself, so there are two ways to get it:

- **Given** (``--exhaust-frame N`` or ``--exhaust-time T``): the user read it
  off the video (an indicator LED, a sound, a synchronisation mark). Frame N is
  time N / frame_rate_hz on the file's time axis; T is seconds on that axis or a
  time code ``[h:][mm:]ss.xx``. This is the accurate method.
- **Detected** from motion onset: the instant the marker leaves the primed
  plateau. Steps: find the half-way point of the main fall; walk back from it
  to the plateau (frames within 10 % of the travel of the top) and take its
  level and jitter (standard deviation) from its earlier part (it must be flat:
  a fall of more than 2 % of the travel across it means tracking began after the
  exhaust, and detection is refused); the onset is the
  first frame of a sustained departure (:data:`SUSTAIN` frames in a row) below
  the plateau by more than :data:`K_SIGMA` x the jitter, refined backwards to
  the first frame more than 2 x the jitter below, then interpolated between
  that frame and the one before by extrapolating the early motion linearly.
  Motion starts a valve dead time after the command, so the detected zero is
  late by that delay; the summary line says which method was used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from host.importers.kinovea.axis import noise_sigma
from host.importers.kinovea.timecode import parse_timecode

K_SIGMA = 5.0
SUSTAIN = 3
MIN_PLATEAU = 3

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
    if n < MIN_PLATEAU + SUSTAIN:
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
    band = 0.1 * travel
    b = half
    while b > 0 and d[b - 1] < top - band:
        b -= 1
    a = b
    while a > 0 and d[a - 1] >= top - band:
        a -= 1
    run = b - a
    if run < MIN_PLATEAU:
        raise OnsetError(
            f"only {run} frames before the contraction starts; the motion onset cannot be "
            "detected (start tracking earlier, or pass --exhaust-frame N / --exhaust-time T)"
        )
    window = d[a : a + max(MIN_PLATEAU, int(0.8 * run))]
    plateau = float(np.median(window))
    noise = noise_sigma(d)
    jitter = max(float(np.std(window)), noise, 1e-6 * travel)
    tw = t[a : a + window.size]
    fall = -float(np.polyfit(tw, window, 1)[0]) * float(tw[-1] - tw[0])
    if fall > max(K_SIGMA * noise, 0.02 * travel):
        raise OnsetError(
            "the track starts while the marker is already moving (no still frames before "
            "the contraction); start tracking earlier, or pass --exhaust-frame N / "
            "--exhaust-time T"
        )
    threshold = plateau - K_SIGMA * jitter
    first = None
    for i in range(a, half + 1):
        if np.all(d[i : i + SUSTAIN] < threshold):
            first = i
            break
    if first is None:
        first = half
    j = first
    while j > a and d[j - 1] < plateau - 2.0 * jitter:
        j -= 1
    if j <= a:
        raise OnsetError(
            "the contraction starts at the first tracked frame; start tracking earlier, "
            "or pass --exhaust-frame N / --exhaust-time T"
        )
    time = float(t[j])
    if j > 0:
        k = min(n, j + 3)
        if k - j >= 2:
            slope = float(np.polyfit(t[j:k], d[j:k], 1)[0])
        else:
            slope = (d[j] - d[j - 1]) / (t[j] - t[j - 1])
        if slope < 0:
            guess = float(t[j]) - (float(d[j]) - plateau) / slope
            time = min(max(guess, float(t[j - 1])), float(t[j]))
        else:
            time = float(t[j - 1])
    return Onset(time_s=time, first_moving=j, jitter=jitter, plateau=plateau)


def time_zero(
    t: FloatArray,
    d: FloatArray,
    *,
    frame_rate_hz: float,
    exhaust_frame: int | None = None,
    exhaust_time: str | None = None,
) -> TimeZero:
    """Time zero from the user's frame or time if given, else from the detected onset.

    Raises OnsetError (or ValueError for a malformed ``exhaust_time``).
    """
    if exhaust_frame is not None or exhaust_time is not None:
        if exhaust_frame is not None:
            t0 = exhaust_frame / frame_rate_hz
            method = "--exhaust-frame"
            what = f"frame {exhaust_frame} (t = {t0:.6g} s on the file's axis)"
        else:
            t0 = parse_timecode(str(exhaust_time))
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
