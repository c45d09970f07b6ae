"""softening: the latex softens with use (Mullins effect) over the session."""

from host.models.causes.base import (
    Cause,
    Comparable,
    Param,
    Permute,
    RunInputs,
    RunTable,
    Signature,
)


def _apply(inp: RunInputs, v: dict[str, float]) -> None:
    inp.stiffness_scale *= 1.0 - v["softening_frac"] * inp.runs.session_frac


def loss_at_last_run_percent(value: float, runs: RunTable) -> float:
    """Stiffness loss at the session's last run (%): linear in the session fraction."""
    return float(value) * float(runs.session_frac.max(initial=0.0))


CAUSE = Cause(
    name="softening",
    params=(Param("softening_frac", "% over the session", 0.0, 0.5, 0.0, 0.02, 100.0, "-"),),
    acts_on="both",
    explanation="The latex loses stiffness with every cycle (Mullins effect), so the static "
    "curve measured first overstates the stiffness later in the session.",
    signature=Signature(
        claim="primed extensions grow with session order beyond the static curve, whatever "
        "the setting (a primed tube does not know the opening it will vent through): the "
        "softening must explain the primed extensions better than placebos in which the "
        "blocks exchange their places in the session.",
        evidence=("primed", "launch_primed"),
        placebo=Permute("session_frac", within="kind"),
        needs=("primed",),
    ),
    comparable=Comparable("%", "stiffness loss at the last run", loss_at_last_run_percent),
    apply=_apply,
    blocked_cv=True,
)
