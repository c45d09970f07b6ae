"""The catalogue of candidate causes, one small module per physical cause.

``CATALOGUE`` maps name -> :class:`~host.models.causes.base.Cause`. ``air_spring``
and ``overshoot`` are the inherent dynamics (always part of the dynamic model);
the others are extensions that ``host diagnose`` tries one at a time.
"""

from host.models.causes import (
    air_spring,
    blast_leak,
    exhaust_restriction,
    none,
    overshoot,
    payload_prestretch,
    rack_drift,
    softening,
    supply_droop,
    valve_delay,
)
from host.models.causes.base import Cause, Param, RunInputs

CATALOGUE: dict[str, Cause] = {
    m.CAUSE.name: m.CAUSE
    for m in (
        air_spring,
        overshoot,
        rack_drift,
        supply_droop,
        valve_delay,
        softening,
        payload_prestretch,
        exhaust_restriction,
        blast_leak,
        none,
    )
}
INHERENT = tuple(n for n, c in CATALOGUE.items() if c.inherent)
EXTENSIONS = tuple(n for n, c in CATALOGUE.items() if not c.inherent and n != "none")

__all__ = ["CATALOGUE", "EXTENSIONS", "INHERENT", "Cause", "Param", "RunInputs"]
