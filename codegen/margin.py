"""The clearance margin that ``JUMP <obstacle>`` adds to reach a safe apex.

``auto`` rule: twice the launch scatter of the settings the table will use.
The table only ever commands angles from the servo minimum up to the angle of
the highest reachable apex (for each apex the smallest angle that reaches it),
so scatter measured beyond that angle (the saturated, noisier full-open launches)
never applies to a JUMP. Within that span the launch sd is interpolated linearly
in commanded angle between the measured settings (held constant beyond the
outermost ones), and the margin is 2 x its largest value there: one margin must
cover every height, because the protocol carries a single MARGIN. Without
measured launches the model's own ``height_sd_mm`` over the same span stands in.
Rounded *up* to 0.1 mm.
"""

from __future__ import annotations

import math

import numpy as np

from codegen.calibration import Calibration, servo_range_mask
from host.errors import InputError

MARGIN_MAX_MM = 1000.0


def margin_choose(cal: Calibration, requested: str, top_angle_deg: float) -> tuple[int, str]:
    """Margin in 0.1 mm and a phrase saying where it came from.

    ``top_angle_deg`` is the largest angle the built table commands.
    """
    if requested != "auto":
        try:
            value = float(requested)
        except ValueError:
            raise InputError("--margin-mm expects 'auto' or a number of mm") from None
        if not (math.isfinite(value) and 0.0 <= value <= MARGIN_MAX_MM):
            raise InputError(f"--margin-mm must be within 0..{MARGIN_MAX_MM:g}")
        return math.floor(value * 10 + 0.5), "given on the command line"
    inside = servo_range_mask(cal)
    angles = np.asarray(cal.curve_angle_deg)[inside]
    used = angles <= top_angle_deg + 1e-9
    span = np.append(angles[used], top_angle_deg)
    if cal.launch_sd_mm:
        measured = sorted(cal.launch_sd_mm)
        at = np.asarray([a for a, _ in measured])
        sds = np.asarray([sd for _, sd in measured])
        sd = float(np.max(np.interp(span, at, sds)))
        source = f"2 x measured launch sd up to {top_angle_deg:g} deg, the table's top angle"
    elif cal.curve_height_sd_mm is not None:
        curve_sd = np.asarray(cal.curve_height_sd_mm)[inside]
        sd = float(np.max(np.interp(span, angles, curve_sd)))
        source = f"2 x model height sd up to {top_angle_deg:g} deg, the table's top angle"
    else:
        raise InputError(
            "--margin-mm auto needs measured launch sd or height_curve.height_sd_mm; give a number"
        )
    return math.ceil(2 * sd * 10 - 1e-9), source
