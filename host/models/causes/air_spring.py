"""air_spring: the trapped air is a spring (dead volume + polytropic compression).

Inherent dynamics: the quasi-static paper model assumes the chamber pressure is
set by the static curve; in reality a fast contraction compresses the air the
exhaust has not yet removed, the pressure pushes the cap back out and the tube
rebounds. The dead volume sets how much air is trapped, the polytropic index
how stiff it is.
"""

from host.models.causes.base import Cause, Param, RunInputs, Signature


def _apply(inp: RunInputs, v: dict[str, float]) -> None:
    inp.shared.dead_volume_m3 = v["dead_volume_m3"]
    inp.shared.polytropic_index = v["polytropic_index"]


CAUSE = Cause(
    name="air_spring",
    params=(
        Param("dead_volume_m3", "cm3", 0.0, 100e-6, 0.0, 25e-6, 1e6, "m3"),
        Param("polytropic_index", "-", 1.0, 1.4, 1.0, 1.2, 1.0, "-"),
    ),
    acts_on="both",
    explanation="Air the exhaust has not yet removed is compressed by the contracting "
    "tube and pushes it back: the stroke slows and rebounds (paper: over-prediction "
    "at low openings).",
    signature=Signature(
        "contraction: model too fast in the main stroke at small openings, "
        "missing rebound; launch: paper model over-predicts at low openings."
    ),
    apply=_apply,
    inherent=True,
)
