"""supply_droop: a run that quickly follows another starts below nominal pressure.

Our formulation: the regulator's small tank refills with a first-order
recovery, so the deficit builds up geometrically over consecutive runs of a
block: the k-th run (k = 0, 1, ...) starts droop x (1 - r^k) low. The recovery
ratio r per run is a property of the tank/regulator; we take r = 0.6 (one
assumed value, documented in docs/DIAGNOSE.md) so the cause has one parameter.
When launch.csv carries the measured supply pressure, launches use it
directly and this cause only acts on the contraction runs.
"""

import numpy as np

from host.models.causes.base import (
    Cause,
    Comparable,
    Param,
    Permute,
    RunInputs,
    RunTable,
    Signature,
)

RECOVERY_RATIO = 0.6


def _apply(inp: RunInputs, v: dict[str, float]) -> None:
    deficit = v["supply_droop_pa"] * (1.0 - RECOVERY_RATIO ** inp.runs.block_pos.astype(float))
    # a measured priming pressure already carries the droop
    inp.p0_gauge_pa -= np.where(inp.runs.p0_measured, 0.0, deficit)


def droop_share(runs: RunTable) -> float:
    """Mean of ``1 - r^k`` over the dynamic runs (k the position in the block)."""
    return float(np.mean(1.0 - RECOVERY_RATIO ** runs.block_pos.astype(float)))


def mean_droop_kpa(value: float, runs: RunTable) -> float:
    """Mean droop of the priming pressure over the dynamic runs (kPa), of a droop ``value``
    (kPa) in the catalogue's form."""
    return float(value) * droop_share(runs)


CAUSE = Cause(
    name="supply_droop",
    params=(Param("supply_droop_pa", "kPa", 0.0, 100e3, 0.0, 3e3, 1e-3, "Pa"),),
    acts_on="both",
    explanation="The regulator's tank has not recovered when a run follows the previous "
    "one within seconds, so later runs of a block start below the nominal pressure.",
    signature=Signature(
        claim="primed extensions and launch heights fall with the run's index after a "
        "pause (its position in the block), in contraction trials and launches alike: "
        "the droop must explain more than placebos with the block positions shuffled "
        "within each block (same setting means, no build-up).",
        evidence=("contraction", "primed", "launch", "launch_primed"),
        placebo=Permute("block_pos", within="block"),
    ),
    comparable=Comparable(
        "kPa", "mean droop of the priming pressure over the dynamic runs", mean_droop_kpa
    ),
    apply=_apply,
    blocked_cv=True,
)
