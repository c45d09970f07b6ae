"""none: no cause beyond the inherent dynamics (the null hypothesis)."""

from host.models.causes.base import Cause, RunInputs, Signature


def _apply(inp: RunInputs, v: dict[str, float]) -> None:
    return None


CAUSE = Cause(
    name="none",
    params=(),
    acts_on="both",
    explanation="The dynamic model with its inherent dynamics explains the data.",
    signature=Signature(
        "residuals at the level of the measurement scatter, no structure by setting, "
        "phase, block position or sequence."
    ),
    apply=_apply,
)
