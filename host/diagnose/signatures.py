"""Does the data show a cause's own signature? The placebo test every accepted cause passes.

A cause lowers a cost by being a direction in which the model can move. That
direction may match the data for the reason the cause claims (a rack drift:
heights rising with the position in the block) or for another (the model's own
height-vs-angle error, which a drift absorbs through each angle's mean). Each
cause states its signature as a testable claim
(:class:`~host.models.causes.base.Signature`: the claim, the residual blocks
that carry it, the placebo that breaks it). Here the claim meets the data:

* the cause's **effect** at the extended fit is ``e = r(theta) - r(theta, cause
  off)``, every other parameter where the extended fit put it (weighted residuals);
* its **gain** is what the best non-negative multiple of ``e`` on its evidence rows
  (``e`` zeroed elsewhere) removes from the residual ``r_n`` of the model without
  it, after a linear re-fit of the other free parameters on *every* row
  (``(e' P r_n)^2 / (e' P e)`` when that multiple is positive, else 0; ``P`` the
  projector off their Jacobian columns): the cost a linearised re-fit would save.
  The re-fit uses every row because on the evidence rows alone the other
  parameters would have a freedom the other rows deny them (twenty-odd parameters
  against two dozen launches absorbed a true rack drift's trend). One-sided because
  a cause's magnitude only goes from "off" towards "on": a placebo that reverses a
  drift is no evidence for it;
* a **placebo** is the same cause with its signature broken: its covariate
  shuffled where the claim says it matters and nothing else changed
  (:class:`~host.models.causes.base.Permute`, simulated: a drift's block positions
  shuffled within each block keeps every block's mean and loses the trend), or, for
  a cause with no covariate, its effect given random signs block by block or run by
  run (:class:`~host.models.causes.base.SignFlip`, from the per-run parts of ``e``:
  runs are simulated independently, so ``e`` splits into them exactly);
* what every placebo keeps of the effect (a drift's block means: the part the
  claim does not speak of) is estimated from :data:`SHARED_DRAWS` placebo draws of
  its own (for random signs it is exactly the rows no sign touches) and re-fitted
  with the other parameters, so the cause and its placebos
  are compared on the claim alone (without it, on a bench rack drift the shared
  part gave the placebos a median gain of 19.6 against the cause's 38.2);
* the claim holds when the cause's gain beats all of :data:`PLACEBOS` placebos'
  gains but at most one (a permutation test at :data:`ALPHA`; ``p = (1 + #placebos
  at or above) / (1 + PLACEBOS)``).

Under the null the claim denies (the cost gain comes from structure the placebo
keeps), the cause is one draw among its placebos and passes with probability
``ALPHA``; with its signature in the data it stands out. The test needs no noise
model (a permutation is its own reference, whatever the residuals' correlation in
time), no constant fitted to any dataset, and costs a few dozen simulations of the
runs the covariate touches (a simulation of every run is ~30 ms), or none for
random signs. Claims that need data the dataset lacks (a pre-stretch without
tracked launch primed displacements) are untestable, and an untestable claim is
not accepted.
"""

from __future__ import annotations

import copy
import zlib
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from host.models.causes import CATALOGUE
from host.models.causes.base import Permute, Signature, SignFlip
from host.models.dynamic.fitting import FitResult
from host.models.dynamic.model import DynamicModel
from host.models.dynamic.residuals import ResidualLayout, Selection, residual_vector
from host.models.dynamic.runs import RunTable

PLACEBOS = 39
"""Placebos per test: with 39, the cause passes at 5 % only by beating all but one.
(19 would let it pass only by beating every one; 39 makes p less jumpy for the same
level.)"""
ALPHA = 0.05
"""Level of the placebo test: the share of placebos a cause may lose to, plus one."""
SHARED_DRAWS = 20
"""Placebo draws (apart from the tested ones) that estimate what every placebo keeps
of the cause's effect."""
SEED = 19
"""Seeds the placebos' random draws (with the cause's name): fixed, so a diagnosis
is reproducible and does not depend on the number of jobs."""


@dataclass
class SignatureTest:
    """One cause's signature test on one fit."""

    name: str
    claim: str
    evidence: tuple[str, ...]
    placebo: str
    testable: bool
    reason: str | None = None  # why the claim cannot be tested on this dataset
    gain: float = 0.0  # the cause's gain on the evidence rows (weighted SSE units)
    placebo_gains: np.ndarray = field(default_factory=lambda: np.zeros(0))
    total_gain: float = 0.0  # its gain on every row, for the share its evidence carries
    residual_ss: float = 0.0  # the evidence rows' residual without the cause, re-fitted

    @property
    def p(self) -> float | None:
        """Permutation p-value: (1 + placebos at or above the cause's gain) / (1 + K)."""
        if not self.testable or self.placebo_gains.size == 0:
            return None
        above = int(np.count_nonzero(self.placebo_gains >= self.gain))
        return (1.0 + above) / (1.0 + self.placebo_gains.size)

    @property
    def passed(self) -> bool:
        p = self.p
        return p is not None and self.gain > 0 and p <= ALPHA + 1e-12

    def to_json(self) -> dict[str, Any]:
        g = self.placebo_gains
        return {
            "claim": self.claim,
            "evidence": list(self.evidence),
            "placebo": self.placebo,
            "testable": self.testable,
            "reason_untestable": self.reason,
            "gain": self.gain,
            "share_of_evidence_misfit": (
                self.gain / self.residual_ss if self.residual_ss > 0 else None
            ),
            "placebo_gain_median": float(np.median(g)) if g.size else None,
            "placebo_gain_max": float(np.max(g)) if g.size else None,
            "placebos": int(g.size),
            "p": self.p,
            "alpha": ALPHA,
            "passed": self.passed,
        }


def describe(placebo: Permute | SignFlip) -> str:
    """The placebo in words (diagnosis.json, the report)."""
    if isinstance(placebo, Permute):
        where = "within each block" if placebo.within == "block" else "whole blocks exchanged"
        return f"{placebo.field} shuffled {where}"
    return f"random signs per {placebo.per} ({placebo.runs} runs)"


def block_ids(runs: RunTable) -> np.ndarray:
    """Block of every run: one id per (kind, valve, setting)."""
    keys = list(
        zip(runs.is_launch.tolist(), runs.valve.tolist(), runs.setting.tolist(), strict=True)
    )
    index: dict[tuple, int] = {}
    return np.array([index.setdefault(k, len(index)) for k in keys], int)


def evidence_rows(layout: ResidualLayout, blocks: tuple[str, ...]) -> np.ndarray:
    """Mask of the residual rows in the named blocks."""
    rows = np.zeros(layout.size, bool)
    for b in blocks:
        rows[getattr(layout, b)] = True
    return rows


def _projector(jac: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the span of ``jac``'s columns (as the screen's projector)."""
    norm = np.sqrt(np.sum(jac**2, axis=0))
    j = jac[:, norm > 0] / norm[norm > 0]
    if j.shape[1] == 0:
        return np.zeros((jac.shape[0], 0))
    u, s, _ = np.linalg.svd(j, full_matrices=False)
    return u[:, s > 1e-10 * s.max()]


def _gain(col: np.ndarray, resid: np.ndarray, basis: np.ndarray, one_sided: bool = False) -> float:
    """Cost a linear re-fit saves by adding ``col`` (others' span projected out).

    ``one_sided``: the multiple of ``col`` may not be negative (a cause's magnitude
    only goes from "off" towards "on"; a drift fitted on may not be re-fitted as a
    drift the other way, and a placebo that reverses the order is no evidence)."""
    pc = col - basis @ (basis.T @ col)
    den = float(pc @ pc)
    # what is left of a direction the others span is rounding, not a direction
    if den <= 1e-10 * float(col @ col) or den <= 1e-300:
        return 0.0
    along = float(pc @ resid)
    if one_sided and along >= 0.0:  # the best multiple would be <= 0
        return 0.0
    return along**2 / den


def _untestable(name: str, sig: Signature, reason: str) -> SignatureTest:
    placebo = describe(sig.placebo) if sig.placebo is not None else "none"
    return SignatureTest(name, sig.claim, sig.evidence, placebo, False, reason)


def _permuted_runs(runs: RunTable, placebo: Permute, rng: np.random.Generator) -> RunTable:
    """The runs with the placebo's covariate shuffled (:class:`Permute`)."""
    values = getattr(runs, placebo.field).copy()
    blocks = block_ids(runs)
    if placebo.within == "block":
        for b in np.unique(blocks):
            idx = np.flatnonzero(blocks == b)
            values[idx] = values[rng.permutation(idx)]
    else:  # whole blocks exchange their values among the blocks of one kind
        original = getattr(runs, placebo.field)
        for kind in (False, True):
            ids = np.unique(blocks[runs.is_launch == kind])
            if ids.size < 2:
                continue
            members = [np.flatnonzero(blocks == b) for b in ids]  # in run order
            for dst, src in zip(
                members, (members[i] for i in rng.permutation(ids.size)), strict=True
            ):
                take = np.minimum(np.arange(dst.size), src.size - 1)
                values[dst] = original[src[take]]
    return replace(runs, **{placebo.field: values})


def _sign_units(runs: RunTable, placebo: SignFlip) -> np.ndarray:
    """Per run, the unit that gets one random sign (-1: the run keeps its effect)."""
    take = {
        "all": np.ones(runs.size, bool),
        "contraction": ~runs.is_launch,
        "launch": runs.is_launch.copy(),
        "sofd": runs.valve == "sofd",
    }[placebo.runs]
    unit = block_ids(runs) if placebo.per == "block" else np.arange(runs.size)
    return np.where(take, unit, -1)


def signature_test(extended: FitResult, name: str) -> SignatureTest:
    """Test cause ``name``'s signature on its extended fit (module docstring).

    The model the cause extends is the extended one less the cause: its
    parameters' Jacobian columns are the extended fit's less the cause's.
    """
    cause = CATALOGUE[name]
    sig = cause.signature
    if sig.placebo is None:
        return _untestable(name, sig, "the cause states no testable claim")
    model = extended.model
    layout = extended.layout
    for block in sig.needs:
        if layout.count(block) == 0:
            return _untestable(name, sig, f"the dataset has no {block.replace('_', ' ')} rows")
    if isinstance(sig.placebo, Permute):
        values = getattr(model.runs, sig.placebo.field)
        if np.ptp(values) == 0:
            return _untestable(name, sig, f"{sig.placebo.field} is the same for every run")
    assert extended.jac_fit is not None and extended.residual_fit is not None
    w = extended.fit_weights
    every = Selection.all(model)
    cause_params = {p.name for p in cause.params}
    is_cause = np.array([n in cause_params for n in model.names])
    theta_off = extended.theta.copy()
    for i, p in enumerate(model.params):
        if p.name in cause_params:
            theta_off[i] = p.default
    r_on = extended.residual_fit
    r_off = residual_vector(model, model.predict(theta_off), w, every)
    effect = r_on - r_off
    rows = evidence_rows(layout, sig.evidence)
    lo, hi = model.bounds()
    tol = 1e-6 * (hi - lo)
    free = ~((extended.theta - lo <= tol) | (hi - extended.theta <= tol))
    # the others re-fit on every row: on the evidence rows alone they would have a
    # freedom the other rows deny them (and absorb a true drift's trend)
    basis = _projector(extended.jac_fit[:, free & ~is_cause])
    rng = np.random.default_rng([SEED, zlib.crc32(name.encode())])
    if isinstance(sig.placebo, Permute):

        def draw() -> np.ndarray:
            return _placebo_effect(model, extended, sig.placebo, rng, r_off, every)
    else:
        unit = _sign_units(model.runs, sig.placebo)
        row_unit = np.where(layout.run >= 0, unit[np.maximum(layout.run, 0)], -1)
        units = np.unique(unit[unit >= 0])
        if units.size < 2:
            return _untestable(name, sig, "fewer than two blocks to give signs to")
        on = row_unit >= 0
        at = np.searchsorted(units, row_unit[on])

        def draw() -> np.ndarray:
            per_row = np.ones(layout.size)
            per_row[on] = rng.choice((-1.0, 1.0), size=units.size)[at]
            return effect * per_row

    # What every placebo keeps of the effect (a drift's block means, the rows no sign
    # touches) is estimated from draws of its own and re-fitted like the others: the
    # cause and its placebos are then compared on what the claim says, not on a part
    # they share.
    if isinstance(sig.placebo, Permute):
        shared = np.mean([draw() * rows for _ in range(SHARED_DRAWS)], axis=0)
    else:  # random signs keep, in expectation, exactly the rows no sign touches
        shared = np.where(on, 0.0, effect) * rows
    basis = _projector(np.column_stack([basis, shared])) if np.any(shared) else basis
    resid = r_off - basis @ (basis.T @ r_off)
    gain = _gain(effect * rows, resid, basis, one_sided=True)
    gains = np.array([_gain(draw() * rows, resid, basis, True) for _ in range(PLACEBOS)])
    total = _gain(effect, resid, basis, one_sided=True)
    return SignatureTest(
        name,
        sig.claim,
        sig.evidence,
        describe(sig.placebo),
        True,
        gain=gain,
        placebo_gains=gains,
        total_gain=total,
        residual_ss=float(resid @ resid),
    )


def _placebo_effect(
    model: DynamicModel,
    extended: FitResult,
    placebo: Permute,
    rng: np.random.Generator,
    r_off: np.ndarray,
    every: Selection,
) -> np.ndarray:
    """The cause's effect with its covariate shuffled, simulated at the extended fit.

    Only runs whose covariate moved are simulated again; the others are the extended
    fit's own prediction (runs are integrated independently, so this is the full
    prediction bit for bit)."""
    shuffled = _permuted_runs(model.runs, placebo, rng)
    moved = getattr(shuffled, placebo.field) != getattr(model.runs, placebo.field)
    if not moved.any():
        return extended.residual_fit - r_off
    twin = copy.copy(model)
    twin.runs = shuffled
    pred = twin.predict(extended.theta, only=moved, base=extended.prediction)
    return residual_vector(twin, pred, extended.fit_weights, every) - r_off
