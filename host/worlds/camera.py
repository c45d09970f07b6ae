"""The high-speed camera and the tracker, as they distort a stroke.

The camera's clock runs a fraction of a percent off its nominal rate, and the
tracker stamps frame k at (k + 1/2) / nominal rate after the frame in which the
valve's LED lights (the lab's convention for time zero), so a stroke is
stretched in time and each trial's time zero is off by up to half a frame. Each
frame integrates the marker over its exposure (motion blur: a lag of half the
exposure and a smoothed trace), and the centroid's noise grows with the smear.
Frames are lost in short bursts. The pixel scale is calibrated once, with a
relative error, and the tracked point sits a constant distance from the end
cap's true position.
"""

from __future__ import annotations

import math

import numpy as np

from host.worlds.world import NOMINAL_FRAME_RATE_HZ, Camera


def hermite(t_s: np.ndarray, x_m: np.ndarray, v_m_s: np.ndarray, at_s: np.ndarray) -> np.ndarray:
    """Cubic Hermite interpolation of a trace known with its slope at the steps.

    Past the last step the trace holds its last value (the integrator stops once
    a run has settled)."""
    at = np.clip(at_s, t_s[0], t_s[-1])
    k = np.clip(np.searchsorted(t_s, at, side="right") - 1, 0, t_s.size - 2)
    h = t_s[k + 1] - t_s[k]
    s = (at - t_s[k]) / h
    h00 = (1 + 2 * s) * (1 - s) ** 2
    h10 = s * (1 - s) ** 2
    h01 = s * s * (3 - 2 * s)
    h11 = s * s * (s - 1)
    return h00 * x_m[k] + h10 * h * v_m_s[k] + h01 * x_m[k + 1] + h11 * h * v_m_s[k + 1]


BLUR_POINTS = 5
"""Points over the exposure that the blurred marker position averages."""


def film(
    cam: Camera,
    rng: np.random.Generator,
    trace: dict[str, np.ndarray],
    duration_s: float,
) -> tuple[np.ndarray, np.ndarray]:
    """(time stamps, tracked displacement) of one stroke, in s and m."""
    rate = NOMINAL_FRAME_RATE_HZ * (1.0 + cam.rate_error)
    n = int(duration_s * NOMINAL_FRAME_RATE_HZ)
    phase = rng.uniform()  # the LED lights somewhere within a frame
    start = (np.arange(n) + phase) / rate
    offsets = np.linspace(0.0, cam.exposure_s, BLUR_POINTS)
    t, x, v = trace["t_s"], trace["x_m"], trace["v_m_s"]
    grid = start[:, None] + offsets[None, :]
    seen = hermite(t, x, v, grid.ravel()).reshape(grid.shape).mean(axis=1)
    speed = np.abs(np.interp(start + 0.5 * cam.exposure_s, t, v))
    sd = np.sqrt(cam.jitter_m**2 + (cam.blur_jitter * speed * cam.exposure_s) ** 2)
    measured = (1.0 + cam.scale_error) * seen + cam.marker_offset_m + rng.normal(0.0, 1.0, n) * sd
    stamps = (np.arange(n) + 0.5) / NOMINAL_FRAME_RATE_HZ
    keep = _kept_frames(cam, rng, n)
    return stamps[keep], measured[keep]


def _kept_frames(cam: Camera, rng: np.random.Generator, n: int) -> np.ndarray:
    """Frames that survive: a frame starts a burst of lost frames with probability
    drop_prob; burst lengths are geometric with mean drop_burst. The first frames,
    on which the operator initialises the tracker, are kept."""
    keep = np.ones(n, bool)
    starts = np.flatnonzero(rng.uniform(size=n) < cam.drop_prob)
    lengths = rng.geometric(1.0 / cam.drop_burst, starts.size)
    for s, length in zip(starts, lengths, strict=True):
        keep[s : s + length] = False
    keep[:5] = True
    return keep


def primed_reading(cam: Camera, rng: np.random.Generator, x0_m: np.ndarray, frames: int = 10):
    """The primed displacement read off the frames before the exhaust (cap at rest)."""
    sd = cam.jitter_m / math.sqrt(frames)
    return (1.0 + cam.scale_error) * x0_m + cam.marker_offset_m + rng.normal(0.0, sd, x0_m.shape)


def height_reading(cam: Camera, rng: np.random.Generator, height_m: np.ndarray) -> np.ndarray:
    """A launch height read off the video: the apex minus the plate's final position."""
    h = (1.0 + cam.scale_error) * height_m + rng.normal(0.0, cam.height_noise_m, height_m.shape)
    return np.maximum(h, 0.0)
