"""Is a calibration's height curve one the firmware can be trusted to jump on?

``host codegen`` turns whatever curve it is given into a table, and a table
built from a curve that is not a launch height looks as valid as any other:
it has a CRC, points and a clearable range. Two checks stand between them:

* :func:`curve_problem` refuses a curve that cannot be a launch height where
  the table uses it (from the servo minimum to the table's top angle): a
  negative height (a model's raw formula below zero; a physical prediction is
  0 mm, "no flight"), or a height that falls as the gate opens further by more
  than the launch scatter there, so that more exhaust flow would throw clearly
  lower. A smaller dip is within what the launches resolve (the end-stop leak
  of a closed gate can make the closed gate vent a little more than a gate just
  off its stop: data/reference's curve dips 1.9 mm from 0 to 16 deg, against a
  launch sd of 5.6-6.9 mm), and the table handles it anyway: it commands the
  smallest angle that reaches each apex, never an angle inside a dip.
  ``--force`` builds the table anyway.
* :func:`launch_misfit` only warns: the calibration's own prediction misses the
  launches it was fitted to, or checked against, by more than their scatter.
  The table then follows the model, not the rig, and the margin (built from the
  scatter) does not cover the difference.
"""

from __future__ import annotations

import numpy as np

from codegen.calibration import Calibration
from codegen.table import TOLERANCE_MM


def scatter_mm(cal: Calibration, angle_deg: np.ndarray) -> np.ndarray:
    """Launch scatter (1 sd, mm) at each angle: the measured launch sd interpolated in
    angle (held beyond the outermost settings), else the model's height sd, else the
    table's tolerance."""
    angles = np.asarray(angle_deg, float)
    if cal.launch_sd_mm:
        at, sds = zip(*sorted(cal.launch_sd_mm), strict=True)
        sd = np.interp(angles, at, sds)
    elif cal.curve_height_sd_mm is not None:
        sd = np.interp(angles, cal.curve_angle_deg, cal.curve_height_sd_mm)
    else:
        sd = np.zeros(angles.shape)
    return np.maximum(sd, TOLERANCE_MM)


def curve_problem(cal: Calibration, grid_deg: np.ndarray, grid_mm: np.ndarray) -> str | None:
    """What makes the curve over the table's span non-physical, or None.

    ``grid_deg``/``grid_mm`` are the curve samples the table is built from.
    """
    heights = np.asarray(grid_mm, float)
    angles = np.asarray(grid_deg, float)
    span = f"{angles[0]:g}..{angles[-1]:g} deg"
    if np.any(heights < 0):
        i = int(np.argmin(heights))
        return (
            f"height_curve.height_mm: negative predicted height ({heights[i]:.1f} mm at "
            f"{angles[i]:g} deg) inside the range the table uses ({span}); a launch "
            "height is >= 0 (0 = no flight)"
        )
    fall = np.maximum.accumulate(heights) - heights
    excess = fall / scatter_mm(cal, angles)
    if np.any(excess > 1.0):
        i = int(np.argmax(excess))
        j = int(np.argmax(heights[: i + 1]))
        return (
            f"height_curve.height_mm: the predicted height falls from {heights[j]:.1f} mm at "
            f"{angles[j]:g} deg to {heights[i]:.1f} mm at {angles[i]:g} deg inside the range "
            f"the table uses ({span}), more than the launch scatter there "
            f"({scatter_mm(cal, angles[i : i + 1])[0]:.1f} mm); a wider gate cannot throw "
            "that much lower"
        )
    return None


def launch_misfit(cal: Calibration) -> str | None:
    """A warning when the prediction misses a measured launch mean by more than its sd.

    The worst setting is the one with the largest miss in units of its sd.
    """
    worst = None
    for row in cal.launch_rows:
        if row.measured_sd_mm is None or row.measured_sd_mm <= 0:
            continue
        miss = row.predicted_mm - row.measured_mean_mm
        ratio = abs(miss) / row.measured_sd_mm
        if ratio > 1.0 and (worst is None or ratio > worst[0]):
            worst = (ratio, row, miss)
    if worst is None:
        return None
    ratio, row, miss = worst
    opening = "" if row.percent_open is None else f" ({row.percent_open:g} % open)"
    relative = (
        f", {100.0 * miss / row.measured_mean_mm:+.1f} %" if row.measured_mean_mm > 0 else ""
    )
    return (
        f"WARNING: the calibration misses its measured launches by more than their sd; "
        f"worst at {row.angle_deg:g} deg{opening}: model {row.predicted_mm:.1f} mm, measured "
        f"{row.measured_mean_mm:.1f} +- {row.measured_sd_mm:.1f} mm ({miss:+.1f} mm{relative}, "
        f"{ratio:.1f} sd). The table follows the model: jumps there will miss by about as much."
    )
