"""payload_prestretch: placing the payload leaves the primed tube over-extended."""

import numpy as np

from host.models.causes.base import (
    Cause,
    Comparable,
    Param,
    RunInputs,
    Signature,
    SignFlip,
    identity,
)


def _apply(inp: RunInputs, v: dict[str, float]) -> None:
    inp.x0_offset_m += np.where(inp.runs.is_launch, v["prestretch_m"], 0.0)


CAUSE = Cause(
    name="payload_prestretch",
    params=(Param("prestretch_m", "mm", 0.0, 0.015, 0.0, 0.001, 1e3, "m"),),
    acts_on="launch",
    explanation="Pressing the payload onto the plate pushes the end cap beyond its static "
    "extension, so the primed tube stores extra elastic energy.",
    signature=Signature(
        claim="the launches' primed extension exceeds the contraction trials' (same "
        "pressure, same static curve) by the pre-stretch, launch after launch: the "
        "tracked launch primed displacements must show it, better than placebos that "
        "stretch some launches and shorten the others (random signs per launch); "
        "without tracked launch primed displacements a pre-stretch cannot be told from "
        "a heavier plate or any other error of the heights.",
        evidence=("primed", "launch_primed"),
        placebo=SignFlip(runs="launch", per="run"),
        needs=("launch_primed",),
    ),
    comparable=Comparable("mm", "mean pre-stretch of the launches", identity),
    apply=_apply,
)
