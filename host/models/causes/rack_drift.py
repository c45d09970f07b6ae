"""rack_drift: the blast back-drives the servo, the gate creeps open within a block."""

import numpy as np

from host.models.causes.base import (
    Cause,
    Comparable,
    Param,
    Permute,
    RunInputs,
    RunTable,
    Signature,
)


def _apply(inp: RunInputs, v: dict[str, float]) -> None:
    on = inp.runs.is_launch & (inp.runs.valve == "sofd")
    inp.angle_offset_deg += np.where(on, v["rack_drift_deg"] * inp.runs.block_pos, 0.0)


def total_drift_deg(value: float, runs: RunTable) -> float:
    """Total drift over a launch block, at its last launch: the rate x (n - 1), n the
    longest launch block's length (the catalogue's drift is linear in the position)."""
    pos = runs.block_pos[runs.is_launch & (runs.valve == "sofd")]
    return float(value) * (float(pos.max()) if pos.size else 0.0)


CAUSE = Cause(
    name="rack_drift",
    params=(Param("rack_drift_deg", "deg per launch", 0.0, 5.0, 0.0, 0.3, 1.0, "deg"),),
    acts_on="launch",
    explanation="Each exhaust blast back-drives the SG90 gear train a little, so the gate "
    "opens further with every launch of a block.",
    signature=Signature(
        claim="launch heights change with position in the launch block, most where the "
        "height is most sensitive to the opening: beyond what each angle's mean height "
        "holds, so the drift must explain more than placebos with each angle's block "
        "positions shuffled among its launches (same means, no trend).",
        evidence=("launch",),
        placebo=Permute("block_pos", within="block"),
    ),
    comparable=Comparable(
        "deg", "total drift over a launch block (at its last launch)", total_drift_deg
    ),
    apply=_apply,
    blocked_cv=True,
)
