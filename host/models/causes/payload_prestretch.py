"""payload_prestretch: placing the payload leaves the primed tube over-extended."""

import numpy as np

from host.models.causes.base import Cause, Param, RunInputs


def _apply(inp: RunInputs, v: dict[str, float]) -> None:
    inp.x0_offset_m += np.where(inp.runs.is_launch, v["prestretch_m"], 0.0)


CAUSE = Cause(
    name="payload_prestretch",
    params=(Param("prestretch_m", "mm", 0.0, 0.015, 0.0, 0.001, 1e3, "m"),),
    acts_on="launch",
    explanation="Pressing the payload onto the plate pushes the end cap beyond its static "
    "extension, so the primed tube stores extra elastic energy.",
    signature="launch: every height higher than the static curve allows, most at large "
    "openings; contraction runs unaffected.",
    apply=_apply,
)
