"""Measurement noise: what the sensors and the tracker add to the true values.

Noise is applied only at the measurement edge, never inside the physics, so a
launch height carries no added noise at all (its scatter is physical). Each
experiment draws from its own named random stream, so switching an effect on
does not reshuffle the noise of unrelated experiments.
"""

from __future__ import annotations

import zlib

import numpy as np


def stream(seed: int, name: str) -> np.random.Generator:
    """An independent, reproducible generator per (seed, purpose)."""
    return np.random.default_rng([int(seed), zlib.crc32(name.encode("ascii"))])


def gauge(rng: np.random.Generator, true_value: np.ndarray, sd: float) -> np.ndarray:
    """A reading of a non-negative quantity: Gaussian noise, clipped at zero.

    Gauges of this kind show 0 for a slightly negative differential reading, and
    the contract forbids negative pressures.
    """
    value = np.asarray(true_value, dtype=float)
    return np.maximum(value + rng.normal(0.0, sd, value.shape), 0.0)


def track(
    rng: np.random.Generator,
    t_s: np.ndarray,
    x_m: np.ndarray,
    frame_rate_hz: float,
    duration_s: float,
    jitter_m: float,
    dropped_prob: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Video tracking of one trace: frames at a random phase, jitter, dropped frames.

    The camera's frame clock is not synchronised with the valve command, so the
    first frame falls anywhere in the first frame period after time zero.
    """
    n = int(duration_s * frame_rate_hz)
    phase = rng.uniform(0.0, 1.0)
    times = (np.arange(n) + phase) / frame_rate_hz
    x = np.interp(times, t_s, x_m) + rng.normal(0.0, jitter_m, n)
    keep = rng.uniform(0.0, 1.0, n) >= dropped_prob
    keep[:5] = True  # the tracker is initialised on the first frames by hand
    return times[keep], x[keep]
