"""rack_drift: the blast back-drives the servo, the gate creeps open within a block."""

import numpy as np

from host.models.causes.base import Cause, Param, RunInputs


def _apply(inp: RunInputs, v: dict[str, float]) -> None:
    on = inp.runs.is_launch & (inp.runs.valve == "sofd")
    inp.angle_offset_deg += np.where(on, v["rack_drift_deg"] * inp.runs.block_pos, 0.0)


CAUSE = Cause(
    name="rack_drift",
    params=(Param("rack_drift_deg", "deg per launch", 0.0, 5.0, 0.0, 0.3, 1.0, "deg"),),
    acts_on="launch",
    explanation="Each exhaust blast back-drives the SG90 gear train a little, so the gate "
    "opens further with every launch of a block.",
    signature="launch: heights rise with position in the block, most where height is "
    "most sensitive to the opening.",
    apply=_apply,
    blocked_cv=True,
)
