"""exhaust_restriction: an uncharacterised restriction in series in the exhaust path."""

import numpy as np

from host.models.causes.base import Cause, Param, RunInputs


def _apply(runs: RunInputs, v: dict[str, float]) -> None:
    open_area = max(1.0 - v["restriction_frac"], 1e-3) * runs.bore_area_m2
    runs.inv_series_area2 += np.full(runs.inv_series_area2.shape, 1.0 / open_area**2)


CAUSE = Cause(
    name="exhaust_restriction",
    params=(Param("restriction_frac", "fraction of the bore area", 0.0, 0.97, 0.0, 0.3, 1.0, "-"),),
    acts_on="both",
    explanation="A muffler or fitting in the exhaust path, absent when the restrictions were "
    "characterised, throttles the stroke in series with the valve and the SOFD.",
    signature="contraction and launch: large openings slower and lower than the drop-test "
    "areas predict; small openings unchanged.",
    apply=_apply,
)
