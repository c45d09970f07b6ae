"""The clearance margin that ``JUMP <obstacle>`` adds to reach a safe apex.

``auto`` rule: twice the launch scatter. With measured launches it is 2 x the
largest measured launch sd (one margin must cover every height, and the
protocol carries a single MARGIN); without any, 2 x the largest model
uncertainty (``height_sd_mm``) over the servo range. Rounded *up* to 0.1 mm.
"""

from __future__ import annotations

import math

import numpy as np

from codegen.calibration import Calibration
from host.errors import InputError

MARGIN_MAX_MM = 1000.0


def margin_choose(cal: Calibration, requested: str) -> tuple[int, str]:
    """Margin in 0.1 mm and a phrase saying where it came from."""
    if requested != "auto":
        try:
            value = float(requested)
        except ValueError:
            raise InputError("--margin-mm expects 'auto' or a number of mm") from None
        if not (math.isfinite(value) and 0.0 <= value <= MARGIN_MAX_MM):
            raise InputError(f"--margin-mm must be within 0..{MARGIN_MAX_MM:g}")
        return math.floor(value * 10 + 0.5), "given on the command line"
    if cal.launch_sd_mm:
        sd, source = max(cal.launch_sd_mm), "2 x largest measured launch sd"
    elif cal.curve_height_sd_mm is not None:
        angles = np.asarray(cal.curve_angle_deg)
        inside = (angles >= cal.servo_min_deg - 1e-9) & (angles <= cal.servo_max_deg + 1e-9)
        sd = float(np.max(np.asarray(cal.curve_height_sd_mm)[inside]))
        source = "2 x largest model height sd"
    else:
        raise InputError(
            "--margin-mm auto needs measured launch sd or height_curve.height_sd_mm; give a number"
        )
    return math.ceil(2 * sd * 10 - 1e-9), source
