"""The supply-pressure sensor's transfer function: the firmware's integer
conversion in Python, bit for bit (``pressure_from_counts`` in
``firmware/src/pressure.c``), and its inverse for a simulated sensor.

A ratiometric gauge sensor gives ``zero_mv`` at 0 kPa and ``full_mv`` at
``full_kpa`` (mV at a 5.000 V supply, settings ``pressure_*``); a 10-bit ADC
referenced to the same supply reads ``counts = 1024 x mV / 5000``.
"""

from __future__ import annotations

from dataclasses import dataclass

ADC_COUNTS = 1024
ADC_MV = 5000


@dataclass(frozen=True)
class SensorSettings:
    """The ``pressure_*`` settings (defaults: the 0.5-4.5 V, 0-700 kPa part)."""

    zero_mv: int = 500
    full_mv: int = 4500
    full_kpa: int = 700
    samples: int = 16
    pin: int = 0


def kpa_tenths_from_counts(total: int, n: int, s: SensorSettings) -> int:
    """Gauge pressure (0.1 kPa) for ``total`` = the sum of ``n`` conversions."""
    denominator = n * ADC_COUNTS
    mean_dmv = (total * ADC_MV * 10 + denominator // 2) // denominator
    zero_dmv = s.zero_mv * 10
    if mean_dmv <= zero_dmv or s.full_mv <= s.zero_mv:
        return 0
    span = s.full_mv - s.zero_mv
    return min(0xFFFF, ((mean_dmv - zero_dmv) * s.full_kpa + span // 2) // span)


def mv_at_kpa(kpa: float, s: SensorSettings = SensorSettings()) -> int:
    """The sensor's output (mV at a 5.000 V supply, nearest mV) at ``kpa`` gauge."""
    return round(s.zero_mv + (s.full_mv - s.zero_mv) * max(kpa, 0.0) / s.full_kpa)


def counts_at_kpa(kpa: float, s: SensorSettings = SensorSettings()) -> int:
    """What the ADC reads (nearest count, 0..1023) from a sensor at ``kpa`` gauge."""
    mv = s.zero_mv + (s.full_mv - s.zero_mv) * max(kpa, 0.0) / s.full_kpa
    return max(0, min(ADC_COUNTS - 1, round(mv * ADC_COUNTS / ADC_MV)))
