"""A supply tank with a pump: the air a mobile robot jumps from.

Each prime connects the tank to the vented tube until both hold one pressure;
the pump pushes free air in at a fixed rate while it runs, up to its cut-off.
Isothermal (the tank's wall holds the air at ambient between shots), ideal gas:

* draw: ``p_t V_t + p_atm V_m(0) = p (V_t + V_m(p))`` (absolute pressures),
  where ``V_m(p)`` is the tube's volume primed at gauge ``p`` (bore x extended
  length + dead volume, the extension at the static balance with the payload's
  load) and ``V_m(0)`` its vented volume; solved for ``p`` by bisection;
* refill: ``dp/dt = p_atm Q / V_t`` for a pump delivering ``Q`` m3/s of free
  air, until ``cutoff_pa``.

The pressure after a draw is the one the tube's stroke starts from: the sensor
reads it at the end of priming, while before the prime it reads the tank
(docs/BENCH.md, "Tank").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from host.bench import tube
from host.bench.preset import RigPreset
from host.constants import G_M_PER_S2, P_ATM_PA


@dataclass(frozen=True)
class Tank:
    """A small tank and pump (defaults: a 0.5 L tank, a 1 L/min pump, 300 kPa cut-off:
    jumps every 1.5-6 s drain it from 300 to about 165 kPa, docs/BENCH.md)."""

    volume_m3: float = 0.5e-3
    pump_free_air_m3_per_s: float = 1.0e-3 / 60.0
    cutoff_pa: float = 300e3


def tube_volume_m3(rig: RigPreset, gauge_pa: float, payload: bool = True) -> float:
    """The tube's air volume at its static balance when primed at ``gauge_pa``."""
    load = rig.catapult.payload_kg * G_M_PER_S2 if payload else 0.0
    force = max(gauge_pa * rig.tube.bore_area_m2 + load - rig.guide.coulomb_n, 0.0)
    x = float(tube.static_extension_m(rig.tube, np.asarray(force)))
    return rig.tube.bore_area_m2 * (rig.tube.rest_length_m + x) + rig.chamber.dead_volume_m3


def after_draw_pa(rig: RigPreset, tank: Tank, tank_pa: float) -> float:
    """Gauge pressure tank and tube settle at when a vented tube primes from the tank."""
    v_rest = tube_volume_m3(rig, 0.0)
    air = (tank_pa + P_ATM_PA) * tank.volume_m3 + P_ATM_PA * v_rest
    lo, hi = 0.0, tank_pa
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        held = (mid + P_ATM_PA) * (tank.volume_m3 + tube_volume_m3(rig, mid))
        lo, hi = (mid, hi) if held < air else (lo, mid)
    return 0.5 * (lo + hi)


def refilled_pa(tank: Tank, tank_pa: float, seconds: float) -> float:
    """Gauge pressure after the pump ran ``seconds`` (up to its cut-off)."""
    rate = P_ATM_PA * tank.pump_free_air_m3_per_s / tank.volume_m3
    return min(tank.cutoff_pa, tank_pa + rate * seconds) if tank_pa < tank.cutoff_pa else tank_pa
