"""blast_leak: the blast lifts the gate off its seat, leaking more than in the drop test."""

import numpy as np

from host.models.causes.base import (
    Cause,
    Comparable,
    Param,
    RunInputs,
    Signature,
    SignFlip,
    identity,
)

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
    signature=Signature(
        claim="strokes disagree with the drop test at small SOFD openings only: faster "
        "and higher than the drop-test areas predict there, the orifice meters "
        "unchanged; the leak must explain the SOFD runs better than placebos that leak "
        "at some SOFD settings and seal the others (random signs per setting).",
        evidence=("contraction", "launch"),
        placebo=SignFlip(runs="sofd", per="block"),
        opening=True,
    ),
    comparable=Comparable(
        "mm2 per 100 kPa",
        "extra leak area over a stroke per 100 kPa of its mean gauge pressure, SOFD runs "
        "at 0-40 % open",
        identity,
    ),
    apply=_apply,
)
