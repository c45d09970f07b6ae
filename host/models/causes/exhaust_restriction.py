"""exhaust_restriction: an uncharacterised restriction in series in the exhaust path.

Series restrictions add as ``1 / A^2``, so the cause is fitted as the restriction's
``(A_bore / A_open)^2 - 1``: the flow responds almost linearly to it. It is reported
as the fraction of the bore area blocked, ``1 - A_open / A_bore`` (the bench's unit).
Fitted as the fraction itself, the effect would be flat up to ~0.5 and steep near 1
(``d/df (1 - f)^-2`` grows 40x from 0.3 to 0.87), and an optimiser started low
would not move towards a large restriction (docs/DIAGNOSE.md, section 2).
"""

import math

import numpy as np

from host.models.causes.base import (
    Cause,
    Comparable,
    Param,
    RunInputs,
    RunTable,
    Signature,
    SignFlip,
)

MAX_FRACTION = 0.95
"""The most the fit allows to be blocked (the bench's hard limit is 0.97, its realistic
range ends at 0.9)."""


def fraction_blocked(inv2_excess: float) -> float:
    """``1 - A_open / A_bore`` from the fitted ``(A_bore / A_open)^2 - 1``."""
    return 1.0 - 1.0 / math.sqrt(1.0 + max(float(inv2_excess), 0.0))


def inv2_excess(fraction: float) -> float:
    """Inverse of :func:`fraction_blocked`."""
    return 1.0 / (1.0 - fraction) ** 2 - 1.0


def _apply(inp: RunInputs, v: dict[str, float]) -> None:
    k = 1.0 + max(v["restriction_inv2_excess"], 0.0)
    inp.inv_series_area2 += np.full(inp.inv_series_area2.shape, k / inp.bore_area_m2**2)


def open_fraction(value: float, runs: RunTable) -> float:
    """The open-area fraction of the restriction, ``A_open / A_bore``, of a reported
    blocked fraction (falls as the blocked fraction rises)."""
    del runs
    return 1.0 - float(value)


CAUSE = Cause(
    name="exhaust_restriction",
    params=(
        Param(
            "restriction_inv2_excess",
            "fraction of the bore area",
            0.0,
            inv2_excess(MAX_FRACTION),
            0.0,
            inv2_excess(0.3),
            unit_si="(A_bore / A_open)^2 - 1",
            report=fraction_blocked,
        ),
    ),
    acts_on="both",
    explanation="A restriction in series in the exhaust path that the drop tests did not "
    "include throttles the stroke in series with the valve and the SOFD: a muffler or "
    "fitting added since they were made, or the rig's own plumbing (the tube's end "
    "fitting, the hose, the 3/2 valve's exhaust port) where it is narrow against the "
    "largest openings tested.",
    signature=Signature(
        claim="strokes disagree with the drop test, most at large openings of every valve "
        "(orifice meters and SOFD alike): slower and lower than the drop-test areas "
        "predict, small openings unchanged; the restriction must explain more than "
        "placebos that restrict some settings and open the others (random signs per "
        "setting).",
        evidence=("contraction", "launch"),
        placebo=SignFlip(runs="all", per="block"),
        opening=True,
    ),
    comparable=Comparable(
        "open-area fraction",
        "the restriction's open area / the bore's area (1 = no restriction)",
        open_fraction,
    ),
    apply=_apply,
    screen_blind="the base model's discharge coefficient, linear in the meter radius, "
    "absorbs a series restriction by falling at the large radii; from that optimum "
    "any added restriction only slows the strokes more unless the coefficient climbs "
    "back at the same time, a curved trade that no linearised re-fit follows, so the "
    "screen scores a real muffler at or below zero at every magnitude it tries "
    "(docs/DIAGNOSE.md, section 3, item 1)",
)
