"""softening: the latex softens with use (Mullins effect) over the session."""

from host.models.causes.base import Cause, Param, RunInputs


def _apply(inp: RunInputs, v: dict[str, float]) -> None:
    inp.stiffness_scale *= 1.0 - v["softening_frac"] * inp.runs.session_frac


CAUSE = Cause(
    name="softening",
    params=(Param("softening_frac", "% over the session", 0.0, 0.5, 0.0, 0.02, 100.0, "-"),),
    acts_on="both",
    explanation="The latex loses stiffness with every cycle (Mullins effect), so the static "
    "curve measured first overstates the stiffness later in the session.",
    signature="contraction: primed extension grows with sequence number beyond the static "
    "curve; launch heights drift with sequence.",
    apply=_apply,
    blocked_cv=True,
)
