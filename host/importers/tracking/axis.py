"""Marker positions -> displacement along the actuator axis, rest length as zero.

The camera sees the marker move in 2-D; the contract wants one number per
frame, the actuator's extension from its unpressurised rest length, positive
when extended. Three choices make that number:

- **Axis.** By default the principal direction of the marker's motion (the
  first singular vector of the centred positions): a straight actuator moves
  its free end along one line, and PCA finds it whatever the camera's roll.
  ``--axis x|y|-x|-y`` forces an image axis and its sign instead.
- **Sign.** Contraction runs start primed (pressurised, so extended) and end
  at rest, so the start must read larger than the end; the automatic axis is
  flipped until it does. With ``--zero first`` (tracking began at rest) the
  largest excursion from the first frame must be positive instead.
- **Zero.** ``--zero rest`` (default): the rest position is the median of the
  trailing frames that stay within a noise band of the final position, i.e.
  the last settled frames once the tube is unpressurised; at least
  :data:`MIN_SETTLED` frames must qualify. ``--zero first``: the first frame
  is the reference; valid only when tracking starts with the tube at rest
  (before it is pressurised), otherwise the whole run is offset by the stroke.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

AXES = ("auto", "x", "y", "-x", "-y")
ZEROS = ("rest", "first")
MIN_SETTLED = 5
EDGE_FRAMES = 5

FloatArray = NDArray[np.float64]


class AxisError(ValueError):
    """The track cannot be turned into a displacement (message says why and what to do)."""


@dataclass(frozen=True)
class Projection:
    """Displacement per frame [m] and how it was obtained (for the summary line)."""

    displacement_m: FloatArray
    axis: str
    zero: str
    rest_frames: int
    off_axis_rms_m: float


def noise_sigma(values: FloatArray) -> float:
    """Frame-to-frame jitter from second differences (robust to the smooth motion itself).

    A smooth contraction has tiny second differences, while white tracking noise
    of standard deviation s gives second differences of standard deviation
    s*sqrt(6); the median absolute deviation ignores the few frames of fast motion.
    """
    if values.size < 4:
        return 0.0
    d2 = np.diff(values, 2)
    mad = float(np.median(np.abs(d2 - np.median(d2))))
    return 1.4826 * mad / np.sqrt(6.0)


def project(
    x_m: FloatArray,
    y_m: FloatArray | None,
    *,
    axis: str = "auto",
    zero: str = "rest",
    component: str | None = None,
) -> Projection:
    """Displacement along the actuator axis for valid frames (see module docstring).

    ``x_m``/``y_m`` hold only the frames that will be kept, already in metres;
    ``y_m`` is None for a one-component series, whose name ``component`` gives.
    """
    if axis not in AXES:
        raise AxisError(f"--axis must be one of {', '.join(AXES[1:])}")
    if zero not in ZEROS:
        raise AxisError(f"--zero must be one of {', '.join(ZEROS)}")
    if y_m is None:
        if axis in ("y", "-y"):
            raise AxisError(
                "the file has one coordinate per trajectory; --axis y does not apply "
                "(use --axis x or -x to fix the sign, or leave it automatic)"
            )
        p = -x_m if axis == "-x" else x_m.copy()
        if axis == "auto" and _start_below_end(p, zero):
            p = -p
        off = np.zeros_like(p)
        name = (component or "the file's single component") + (
            "" if axis == "auto" else f" ({axis}, --axis)"
        )
    else:
        xy = np.column_stack([x_m, y_m])
        if axis == "auto":
            _, _, vt = np.linalg.svd(xy - xy.mean(axis=0), full_matrices=False)
            unit_vec = vt[0]
            if _start_below_end(xy @ unit_vec, zero):
                unit_vec = -unit_vec
            angle = np.degrees(np.arctan2(unit_vec[1], unit_vec[0]))
            name = f"principal motion ({angle:.1f} deg from +x toward extension)"
        else:
            directions = {"x": (1.0, 0.0), "y": (0.0, 1.0), "-x": (-1.0, 0.0), "-y": (0.0, -1.0)}
            unit_vec = np.asarray(directions[axis])
            name = f"{axis} (--axis)"
        p = xy @ unit_vec
        q = xy @ np.array([-unit_vec[1], unit_vec[0]])
        off = q - np.median(q)

    if zero == "rest":
        ref, settled = rest_position(p)
        how = f"rest (median of the later half of the last {settled} settled frames)"
    else:
        ref, settled = float(p[0]), 0
        how = "first frame (tracking assumed to start at rest)"
    displacement = p - ref
    return Projection(
        displacement_m=displacement,
        axis=name,
        zero=how,
        rest_frames=settled,
        off_axis_rms_m=float(np.sqrt(np.mean(off**2))) if off.size else 0.0,
    )


def _start_below_end(p: FloatArray, zero: str) -> bool:
    """True when the automatic sign must flip so that extension reads positive.

    ``rest``: the run starts primed (extended), so the start must exceed the end.
    ``first``: the run starts at rest, so the largest excursion must be positive.
    """
    if zero == "first":
        excursion = p - p[0]
        return bool(abs(excursion.min()) > abs(excursion.max()))
    edge = min(EDGE_FRAMES, p.size)
    return bool(np.median(p[:edge]) < np.median(p[-edge:]))


def rest_position(p: FloatArray) -> tuple[float, int]:
    """Median of the trailing frames within a noise band of the final position.

    The band is the larger of 4 x the frame jitter and 2 % of the total travel,
    so slow creep of a settled tube still counts as rest while the tail of the
    contraction (or a still ringing overshoot) does not. Raises AxisError when
    fewer than :data:`MIN_SETTLED` trailing frames qualify.
    """
    if p.size < MIN_SETTLED:
        raise AxisError(f"only {p.size} frames; at least {MIN_SETTLED} are needed")
    travel = float(np.ptp(p))
    band = max(4.0 * noise_sigma(p), 0.02 * travel, 1e-12)
    final = float(np.median(p[-MIN_SETTLED:]))
    inside = np.abs(p - final) <= band
    count = 0
    for ok in inside[::-1]:
        if not ok:
            break
        count += 1
    if count < MIN_SETTLED:
        raise AxisError(
            f"the marker has not settled by the last frame (only {count} trailing frames "
            f"within {band * 1e3:.3g} mm of the final position, {MIN_SETTLED} needed); "
            "track until the tube is at rest, or pass --zero first if tracking started at rest"
        )
    # The later half of the settled run is the better estimate: the contraction's
    # tail still creeps in the earlier frames.
    return float(np.median(p[-max(MIN_SETTLED, count // 2) :])), count
