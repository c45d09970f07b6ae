"""valve_delay: the solenoid opens the exhaust some time after the command."""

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
    inp.delay_s += np.full(inp.delay_s.shape, v["valve_delay_s"])


CAUSE = Cause(
    name="valve_delay",
    params=(Param("valve_delay_s", "ms", 0.0, 0.2, 0.0, 0.002, 1e3, "s"),),
    acts_on="contraction",
    explanation="Coil inductance and spool stiction delay the solenoid: the exhaust opens "
    "after the command, the whole stroke shifts later in time.",
    signature=Signature(
        claim="the onset of every stroke is late by the same time: displacement stays "
        "primed after t = 0 at every setting of both valves, so the delay must explain "
        "more than placebos that delay some settings' strokes and advance the others' "
        "(random signs per setting); launch heights unchanged.",
        evidence=("contraction",),
        placebo=SignFlip(runs="contraction", per="block"),
    ),
    # a dead time delays the stroke's 10 % point by itself
    comparable=Comparable("ms", "mean delay to 10 % of the stroke (contraction runs)", identity),
    apply=_apply,
)
