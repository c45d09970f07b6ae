"""overshoot: past its rest length the tube folds with a small buckled stiffness.

Inherent dynamics: the wall cannot carry compression, so a fast stroke carries
the end cap past rest length, where only a soft folding stiffness stops it;
the extra travel does extra work on the plate (paper: under-prediction at high
openings). Folding ends where the folded wall fills the housing: a stiff contact
at the fold limit (5e4 N/m, fixed: far stiffer than anything else, its exact value
only sets how briefly the cap bounces). The contact's loss is a base parameter
of the dynamic model (``fold_damping_n_s_per_m``, host/models/dynamic/model.py).

The folding wall itself loses energy as it creases and its layers rub
(``buckled_damping_n_s_per_m``: a viscous loss while the tube is past rest length).
Without it a hard stroke can only bounce off its fold; with it, a stroke that folds
deep can stay folded and creep back to rest, as strokes on rigs built apart from
this project do (docs/DYNAMIC_MODEL.md, "The folding loss").
"""

from host.models.causes.base import Cause, Param, RunInputs, Signature


def _apply(inp: RunInputs, v: dict[str, float]) -> None:
    inp.shared.buckle_n_per_m = v["buckle_n_per_m"]
    inp.shared.fold_limit_m = v["fold_limit_m"]
    inp.shared.buckled_damping_n_s_per_m = v["buckled_damping_n_s_per_m"]


CAUSE = Cause(
    name="overshoot",
    params=(
        Param("buckle_n_per_m", "N/m", 0.0, 3000.0, 0.0, 100.0, 1.0, "N/m"),
        Param("fold_limit_m", "mm", -0.06, -0.002, -0.06, -0.02, 1e3, "m"),
        Param("buckled_damping_n_s_per_m", "N s/m", 0.0, 50.0, 0.0, 0.0, 1.0, "N s/m"),
    ),
    acts_on="both",
    explanation="The tube's momentum carries it past rest length where the folded wall "
    "is soft; the plate travels further and faster (paper: under-prediction at high "
    "openings).",
    signature=Signature(
        "contraction: displacement goes negative at large openings; launch: paper "
        "model under-predicts at high openings."
    ),
    apply=_apply,
    inherent=True,
)
