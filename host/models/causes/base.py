"""What a cause is: a named physical extension of the dynamic model (a submodel).

A cause owns one or two parameters (unit, bounds, a default that means "off"; the
inherent dynamics, part of every model compared, up to three),
says which data it acts on, explains itself in one line, and states the
signature it claims as a testable claim (:class:`Signature`: the claim in words,
the residual blocks that carry it, and the placebo that breaks it; the test is
:mod:`host.diagnose.signatures`), and the magnitude in a unit that survives a
change of the cause's form (:class:`Comparable`). Its ``apply`` edits the per-run inputs of a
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
    buckled_damping_n_s_per_m: float = 0.0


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
class Permute:
    """Placebo: the cause's covariate, a :class:`RunTable` field, shuffled among runs.

    ``within="block"``: among the runs of each block (one setting of one kind:
    contraction trials at one valve and setting, or the launches at one angle),
    so every block keeps its own values and only their order within it is
    broken. ``within="kind"``: whole blocks exchange their values among the
    blocks of the same kind (contraction blocks among themselves, launch blocks
    among themselves), the k-th run of a block taking the k-th value of the
    other: what is broken is which block came when in the session.
    """

    field: str
    within: str = "block"


@dataclass(frozen=True)
class SignFlip:
    """Placebo: the cause's effect on each block's runs times a random sign.

    For a cause with no covariate (the same on every run): its claim that the
    effect is the same at every setting is what random signs per block break
    (``per="block"``); ``per="run"`` breaks the claim that every run of a kind
    shares it (a launch's pre-stretch against the contraction trials').
    """

    runs: str = "all"  # which runs get a sign: "all", "contraction", "sofd", "launch"
    per: str = "block"  # one sign per "block", or per "run"


@dataclass(frozen=True)
class Signature:
    """The residual signature a cause claims, as a claim the data can refuse.

    ``claim`` says it in words. ``evidence`` names the residual blocks
    (:data:`host.models.dynamic.residuals.BLOCKS`) that carry it, ``placebo`` how a
    placebo breaks it (:class:`Permute`, :class:`SignFlip`): the cause is accepted
    only if its gain on the evidence beats its placebos'. ``needs`` names residual
    blocks that must hold rows for the claim to be testable at all (a pre-stretch
    is told apart from the plate's weight only by the launches' tracked primed
    displacement). ``placebo=None``: stated, not tested (the inherent dynamics,
    ``none``). ``opening=True``: the claim is about how strokes vary with the opening,
    so the cause must also predict launches at an angle it was not fitted to
    (leave-one-angle-out, the fold that breaks that covariate) no worse than the
    model without it (:mod:`host.diagnose.selection`).
    """

    claim: str
    evidence: tuple[str, ...] = ()
    placebo: Permute | SignFlip | None = None
    needs: tuple[str, ...] = ()
    opening: bool = False


@dataclass(frozen=True)
class Comparable:
    """A cause's magnitude in a unit that survives a change of its form.

    A real rig's drift saturates, its droop recovers at its own rate, its valve lags
    rather than waits: the catalogue's parameter belongs to the catalogue's form.
    ``of(value, runs)`` turns the magnitude in its reported unit into what the form
    implies for this dataset's runs in ``unit`` (``meaning`` says what it measures),
    monotone in the value so an interval maps end to end.
    """

    unit: str
    meaning: str
    of: Callable[[float, RunTable], float]


def identity(value: float, runs: RunTable) -> float:
    """:attr:`Comparable.of` of a cause whose reported unit already survives the form."""
    del runs
    return float(value)


@dataclass(frozen=True)
class Cause:
    name: str
    params: tuple[Param, ...]
    acts_on: str  # "contraction" | "launch" | "both"
    explanation: str
    signature: Signature
    apply: Apply
    comparable: Comparable | None = None
    inherent: bool = False  # part of the dynamic model itself (air_spring, overshoot)
    blocked_cv: bool = False  # drifts: hold out blocks of consecutive sequence numbers
    screen_blind: str | None = None
    """Why the selection's linearised screen cannot see this cause, when it cannot: such
    a cause is fitted in every round whatever its screen score
    (:func:`host.diagnose.selection.forward_select`)."""

    @property
    def magnitude_param(self) -> Param:
        return self.params[0]
