"""The dynamic fit's parameters as the diagnosis reports them.

One entry per parameter (value and 95 % interval in its reported unit), the
confounded pairs, the ``inherent`` section (the parameters of the inherent
dynamics, air spring and overshoot) and the ``gate_areas`` section (how far each
SOFD angle's area moved from the drop test, within its prior).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from host.models.causes import CATALOGUE, INHERENT
from host.models.dynamic.fitting import FitResult

CONFOUNDED_R = 0.95
"""|correlation| above which two parameters are reported as confounded."""


def param_entry(result: FitResult, name: str) -> dict[str, Any]:
    """One parameter: value, unit and covariance 95 % interval, in its reported unit."""
    p = next(q for q in result.model.params if q.name == name)
    v = p.reported(result.value(name))
    ci = result.ci95(name)
    return {
        "name": name,
        "value": v,
        "unit": p.unit,
        "ci95": [p.reported(ci[0]), p.reported(ci[1])] if ci else None,
    }


BOUND_TOL = 1e-3
"""Fraction of a parameter's range within which it counts as run to a bound."""


def at_bounds(result: FitResult, names: set[str]) -> list[dict[str, Any]]:
    """The parameters among ``names`` that ran to a bound other than their "off" value.

    A parameter pinned at a bound is not estimated: the fit wanted it further, so
    its value and interval say where the bound is, not what the data show (a cause
    at its upper bound is absorbing more than its own effect)."""
    out = []
    for p, v in zip(result.model.params, result.theta, strict=True):
        if p.name not in names:
            continue
        tol = BOUND_TOL * (p.upper - p.lower)
        for side, bound in (("lower", p.lower), ("upper", p.upper)):
            if abs(v - bound) <= tol and bound != p.default:
                out.append(
                    {"parameter": p.name, "bound": side, "value": p.reported(v),
                     "bound_value": p.reported(bound), "unit": p.unit}
                )  # fmt: skip
    return out


def confounded_rows(result: FitResult) -> list[dict[str, Any]]:
    """Parameter pairs correlated beyond :data:`CONFOUNDED_R`."""
    return [{"a": a, "b": b, "r": r} for a, b, r in result.confounded(CONFOUNDED_R)]


def inherent_report(base: FitResult) -> list[dict[str, Any]]:
    """The ``inherent`` section: the inherent dynamics' parameters in the base fit."""
    out = []
    for name in INHERENT:
        cause = CATALOGUE[name]
        out.append(
            {
                "name": name,
                "parameters": [param_entry(base, p.name) for p in cause.params],
                "explanation": cause.explanation,
                "signature_expected": cause.signature.claim,
            }
        )
    return out


def gate_area_report(result: FitResult) -> list[dict[str, Any]]:
    """The ``gate_areas`` section: the drop test against use, one row per SOFD angle."""
    gates = result.model.gates
    rows = []
    for a, delta, sd, par in zip(
        gates.angles_deg,
        result.model.gate_deltas(result.theta),
        gates.prior_sd,
        gates.params,
        strict=True,
    ):
        ci = result.ci95(par.name)
        rows.append(
            {
                "angle_deg": float(a),
                "name": par.name,
                "area_change_percent": 100.0 * (np.exp(delta) - 1.0),
                "ci95_percent": [100.0 * (np.exp(c) - 1.0) for c in ci] if ci else None,
                "prior_sd_percent": 100.0 * float(sd),
                "z": float(delta / sd),
            }
        )
    return rows
