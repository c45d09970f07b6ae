"""What a cause is: a named physical extension of the dynamic model (a submodel).

A cause owns one or two parameters (unit, bounds, a default that means "off"),
says which data it acts on, explains itself in one line, and states the
residual signature it explains. Its ``apply`` edits the per-run inputs of a
simulation (opening, priming pressure, delay, stiffness, series area, leak)
or the inputs every run shares (:class:`SharedInputs`), all typed fields the
model reads. The dynamic model composes the active causes in catalogue
order, so adding an effect is adding a module here, not editing the model.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from host.models.dynamic.runs import RunTable


@dataclass(frozen=True)
class Param:
    """One fitted parameter. ``scale`` converts the SI value to the reported unit.

    ``report``, when given, replaces the scale: a monotone increasing map from the
    fitted value to the reported one, for a parameter fitted in coordinates where
    its effect is close to linear but reported in the unit people measure it in
    (``exhaust_restriction``).
    """

    name: str
    unit: str
    lower: float
    upper: float
    default: float
    start: float
    scale: float = 1.0  # reported value = SI value x scale
    unit_si: str = ""
    report: Callable[[float], float] | None = None

    def reported(self, value: float) -> float:
        """The fitted value in the reported unit."""
        return float(self.report(value)) if self.report else value * self.scale

    def reported_sd(self, value: float, sd: float) -> float:
        """An sd in the reported unit (through the local slope when ``report`` is set)."""
        if not self.report:
            return sd * self.scale
        lo, hi = max(self.lower, value - sd), min(self.upper, value + sd)
        if hi <= lo:
            return 0.0
        return sd * (self.reported(hi) - self.reported(lo)) / (hi - lo)


@dataclass(slots=True)
class SharedInputs:
    """Inputs of one simulation that every run shares, as a cause may set them (SI).

    The defaults are the model without the inherent dynamics: no trapped air
    (an isothermal, empty chamber), no stiffness past rest length, no fold contact.
    Slotted, like :class:`RunInputs`: a misspelt field is an error, not a value
    the model never reads.
    """

    dead_volume_m3: float = 0.0
    polytropic_index: float = 1.0
    buckle_n_per_m: float = 0.0
    fold_limit_m: float = -1.0


@dataclass(slots=True)
class RunInputs:
    """Per-run inputs a cause may edit (arrays over ``runs``; SI), and the shared ones.

    ``runs`` says what each run is (read it, do not edit it); the arrays start
    at "no cause" (no offset, no delay, nominal stiffness, no series
    restriction, no leak) and the priming pressure at the run's own.
    """

    runs: RunTable
    bore_area_m2: float
    angle_offset_deg: np.ndarray
    p0_gauge_pa: np.ndarray
    delay_s: np.ndarray
    stiffness_scale: np.ndarray
    x0_offset_m: np.ndarray
    inv_series_area2: np.ndarray  # sum of 1/A^2 of series restrictions (1/m^4)
    leak_m2_per_pa: np.ndarray
    shared: SharedInputs = field(default_factory=SharedInputs)

    @staticmethod
    def of(runs: RunTable, bore_area_m2: float) -> RunInputs:
        n = runs.size
        return RunInputs(
            runs=runs,
            bore_area_m2=bore_area_m2,
            angle_offset_deg=np.zeros(n),
            p0_gauge_pa=runs.p0_gauge_pa.astype(float).copy(),
            delay_s=np.zeros(n),
            stiffness_scale=np.ones(n),
            x0_offset_m=np.zeros(n),
            inv_series_area2=np.zeros(n),
            leak_m2_per_pa=np.zeros(n),
        )


Apply = Callable[[RunInputs, dict[str, float]], None]


@dataclass(frozen=True)
class Cause:
    name: str
    params: tuple[Param, ...]
    acts_on: str  # "contraction" | "launch" | "both"
    explanation: str
    signature: str
    apply: Apply
    inherent: bool = False  # part of the dynamic model itself (air_spring, overshoot)
    blocked_cv: bool = False  # drifts: hold out blocks of consecutive sequence numbers

    @property
    def magnitude_param(self) -> Param:
        return self.params[0]
