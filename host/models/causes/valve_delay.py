"""valve_delay: the solenoid opens the exhaust some time after the command."""

import numpy as np

from host.models.causes.base import Cause, Param, RunInputs


def _apply(inp: RunInputs, v: dict[str, float]) -> None:
    inp.delay_s += np.full(inp.delay_s.shape, v["valve_delay_s"])


CAUSE = Cause(
    name="valve_delay",
    params=(Param("valve_delay_s", "ms", 0.0, 0.2, 0.0, 0.002, 1e3, "s"),),
    acts_on="contraction",
    explanation="Coil inductance and spool stiction delay the solenoid: the exhaust opens "
    "after the command, the whole stroke shifts later in time.",
    signature="contraction: displacement stays primed after t = 0, the stroke is shifted "
    "in time at every setting; launch heights unchanged.",
    apply=_apply,
)
