"""blast_leak: the blast lifts the gate off its seat, leaking more than in the drop test."""

import numpy as np

from host.models.causes.base import Cause, Param, RunInputs

PER_100KPA = 1e-5  # (m2 per Pa) per (m2 per 100 kPa)


def _apply(inp: RunInputs, v: dict[str, float]) -> None:
    on = inp.runs.valve == "sofd"
    inp.leak_m2_per_pa += np.where(on, v["blast_leak_m2_per_pa"], 0.0)


CAUSE = Cause(
    name="blast_leak",
    params=(
        Param(
            "blast_leak_m2_per_pa",
            "mm2 per 100 kPa",
            0.0,
            10e-6 * PER_100KPA,
            0.0,
            0.2e-6 * PER_100KPA,
            1e6 / PER_100KPA,
            "m2/Pa",
        ),
    ),
    acts_on="both",
    explanation="The exhaust blast lifts the SOFD gate off its seat, adding leak area that "
    "grows with chamber pressure; the slow steady drop test does not lift it.",
    signature="SOFD contraction and launch: small openings faster and higher than the "
    "drop-test areas predict; orifice runs unchanged.",
    apply=_apply,
)
