"""``fit(dataset, options, progress) -> ModelFit``: the calibrate plug-in of the paper model.

It fits :class:`~host.models.paper.model.PaperModel` and writes calibration.json's
``parameters`` and ``statistics`` blocks. Values are SI (the unit is named beside
each); every parameter carries the statistics of the fit it came from: ``r2``,
``rmse``, ``n`` and the coefficient's ``stderr`` (None where the fit has no
residual degrees of freedom). Keys are flat, dotted names so one parameter is
one JSON object.
"""

from __future__ import annotations

from typing import Any

from host.dataset import Dataset
from host.models.interface import CalibrateOptions, ModelFit, Progress
from host.models.paper.model import PaperModel, build
from host.models.polyfit import PolyFit

MODEL_ID = "paper"


def _poly(prefix: str, fit: PolyFit, units: list[str], rmse_unit: str) -> dict[str, Any]:
    out = {}
    for k, c in enumerate(fit.coeffs):
        out[f"{prefix}.c{k}"] = {
            "value": c,
            "unit": units[k] if k < len(units) else f"{units[-1]}^{k}",
            "stderr": None if fit.stderr is None else fit.stderr[k],
            "r2": fit.r2,
            "rmse": fit.rmse,
            "rmse_unit": rmse_unit,
            "n": fit.n,
            "degree": fit.degree,
        }
    return out


def _high_line_entry(value: float, unit: str, stderr: float | None, high: PolyFit) -> dict:
    """A coefficient of a drop line's high-pressure fit, with that fit's statistics."""
    return {
        "value": value,
        "unit": unit,
        "stderr": stderr,
        "r2": high.r2,
        "rmse": high.rmse,
        "rmse_unit": "Pa",
        "n": high.n,
    }


def _mm(radius_m: float) -> str:
    return f"{radius_m * 1e3:.6g}mm"


def parameters(model: PaperModel) -> dict[str, Any]:
    """Every fitted parameter of the paper model (see module docstring)."""
    p: dict[str, Any] = {}
    p.update(_poly("static", model.static, ["m", "m/Pa", "m/Pa^2"], "m"))
    for name, fit in (
        ("slope_high", model.area_model.slope_high),
        ("intercept", model.area_model.intercept),
        ("slope_low", model.area_model.slope_low),
    ):
        unit = "Pa" if name == "intercept" else "1"
        p.update(
            _poly(
                f"drop_vs_area.{name}",
                fit,
                [unit, f"{unit}/m^2", f"{unit}/m^4"],
                unit,
            )
        )
    for label, drops in (("orifice", model.orifice_drops), ("sofd", model.sofd_drops)):
        for f in drops:
            key = f"{label}[{_mm(f.setting)}]" if label == "orifice" else f"sofd[{f.setting:g}deg]"
            hs = f.high.stderr
            p[f"{key}.drop.slope_high"] = _high_line_entry(
                f.line.slope_high, "1", None if hs is None else hs[1], f.high
            )
            p[f"{key}.drop.intercept"] = _high_line_entry(
                f.line.intercept_pa, "Pa", None if hs is None else hs[0], f.high
            )
            low = f.low
            p[f"{key}.drop.slope_low"] = {
                "value": f.line.slope_low,
                "unit": "1",
                "stderr": None if low is None or low.stderr is None else low.stderr[1],
                "r2": None if low is None else low.r2,
                "rmse": None if low is None else low.rmse,
                "rmse_unit": "Pa",
                "n": 0 if low is None else low.n,
                "fallback": None if low is not None else "no points below 50 kPa: slope_high",
            }
    for r in model.radii_m:
        r = float(r)
        s = model.co_paper[r]
        q = model.co_lsq[r]
        p[f"orifice[{_mm(r)}].co_paper"] = {
            "value": s.co,
            "unit": "1",
            "score": s.score,
            "n": s.n_points,
            "pass1_best": s.pass1_best,
            "pass2_interval": list(s.second_interval),
            "rmse": s.rmse_m,
            "rmse_unit": "m",
        }
        p[f"orifice[{_mm(r)}].co_lsq"] = {
            "value": q.co,
            "unit": "1",
            "stderr": q.stderr,
            "n": q.n_points,
            "rmse": q.rmse_m,
            "rmse_unit": "m",
        }
    p.update(_poly("co_vs_radius.paper", model.co_fit_paper, ["1", "1/m"], "1"))
    p.update(_poly("co_vs_radius.lsq", model.co_fit_lsq, ["1", "1/m"], "1"))
    for a, area in zip(model.sofd.angle_deg, model.sofd.area_m2, strict=True):
        key = f"sofd[{float(a):g}deg]"
        p[f"{key}.effective_area"] = {"value": float(area), "unit": "m^2"}
        p[f"{key}.co"] = {"value": float(model.sofd_co(float(a))), "unit": "1"}
    return p


def statistics(model: PaperModel) -> dict[str, Any]:
    """Whole-fit figures: what drove the predictions and how well each stage fits."""
    return {
        "co_fit_used": model.co_fit,
        "co_vs_radius_degree": model.co_fit_paper.degree,
        "co_sd": model.co_sd(),
        "stroke_m": model.stroke_m(),
        "static": {"r2": model.static.r2, "rmse_m": model.static.rmse, "n": model.static.n},
        "orifice_radii_m": [float(r) for r in model.radii_m],
        "band_points": {_mm(float(r)): int(b.time_s.size) for r, b in model.bands.items()},
        "band_trials": {_mm(float(r)): int(b.n_trials) for r, b in model.bands.items()},
    }


def fit(dataset: Dataset, options: CalibrateOptions, progress: Progress) -> ModelFit:
    """The registry entry of ``--model paper`` (see :mod:`host.models.interface`)."""
    model = build(dataset, options.co_fit, progress)
    return ModelFit(
        model=MODEL_ID,
        parameters=parameters(model),
        statistics=statistics(model),
        height_m=model.height_m,
        contraction_m=model.contraction_m,
        height_sd_m=model.height_sd_m,
        details={"paper_model": model},
        height_raw_m=model.height_eq3_m,
    )
