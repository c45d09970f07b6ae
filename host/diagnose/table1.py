"""Leave-one-out of the dynamic model against the paper's Table I (real measurements).

Table I holds six launch heights (mean and sd of real launches at 0..100 %
open) and nothing else, so the dynamic model's characterisation has to come
from somewhere. What is measured and what is assumed (docs/TABLE1.md):

* measured (Table I): launch height mean and sd at each opening;
* paper rig constants (measured by the paper's authors): tube geometry, 26 g
  moving mass, 250 kPa priming, 100 g payload, 1.6 deg per % open;
* assumed: everything else - the static curve, the drop-test areas and the
  contraction-fitted parameters (damping, dead volume, polytropic index,
  buckled stiffness, fold limit) - taken from a calibration of the dynamic
  model on a stand-in dataset (by default data/reference, the virtual bench's
  paper-rig session), because the paper publishes none of them as numbers.

Free parameters fitted to the Table I rows: the plate mass (no test of the
paper sees it) and a common scale of the discharge coefficients (the paper's
own model is "very sensitive to Co", and the stand-in rig's Co is not the
paper's). Each row is predicted by a fit to the other five.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from host.calibrate.document import error_percent, paper_error_percent
from host.dataset import load_dataset
from host.errors import InputError
from host.models.dynamic.characterisation import characterise
from host.models.dynamic.fitting import fit
from host.models.dynamic.model import DynamicModel

DEFAULT_TABLE = Path(__file__).resolve().parents[2] / "data" / "paper" / "table1_launch_heights.csv"
"""The project's copy of the paper's Table I (data/paper/README.md)."""
DEFAULT_STANDIN = Path(__file__).resolve().parents[2] / "data" / "reference"
PAPER_ERRORS = {"mean_abs_percent": 15.4, "max_abs_percent": 28.4}
FREE = ("plate_mass_kg", "cd_scale")


def read_table1(path: Path) -> dict[str, np.ndarray]:
    if not path.is_file():
        raise InputError("Table I file not found", file=path)
    with path.open(newline="", encoding="utf-8-sig") as fh:
        rows = list(csv.DictReader(fh))
    try:
        return {
            "percent_open": np.array([float(r["percent_open"]) for r in rows]),
            "mean_m": np.array([float(r["experimental_mean_mm"]) for r in rows]) * 1e-3,
            "sd_m": np.array([float(r["experimental_sd_mm"]) for r in rows]) * 1e-3,
            "paper_model_m": np.array([float(r["paper_model_mm"]) for r in rows]) * 1e-3,
            "paper_error_percent": np.array([float(r["paper_error_percent"]) for r in rows]),
        }
    except (KeyError, ValueError) as exc:
        raise InputError(f"unexpected Table I layout: {exc}", file=path) from exc


class Table1Model:
    """Heights at Table I's openings as a function of the two free parameters."""

    def __init__(self, model: DynamicModel, theta: np.ndarray, angles_deg: np.ndarray) -> None:
        self.model = model
        self.theta = theta.copy()
        self.angles = angles_deg
        names = model.names
        self.i_plate = names.index("plate_mass_kg")
        self.i_cd = (names.index("cd_small"), names.index("cd_large"))

    def theta_of(self, z: np.ndarray) -> np.ndarray:
        th = self.theta.copy()
        th[self.i_plate] = z[0]
        for i in self.i_cd:
            th[i] = self.theta[i] * z[1]
        return th

    def heights(self, z: np.ndarray, angles: np.ndarray | None = None) -> np.ndarray:
        a = self.angles if angles is None else angles
        return self.model.height_at(self.theta_of(z), a)

    def fit(self, keep: np.ndarray, mean: np.ndarray, sd: np.ndarray) -> np.ndarray:
        def fun(z: np.ndarray) -> np.ndarray:
            return (self.heights(z, self.angles[keep]) - mean[keep]) / sd[keep]

        cd_max = 1.0 / max(self.theta[i] for i in self.i_cd)
        z0 = np.array([self.theta[self.i_plate], 1.0])
        res = least_squares(
            fun, z0, bounds=([0.0, 0.3], [0.4, cd_max]), diff_step=1e-2, x_scale=[0.05, 0.1]
        )
        return res.x


def leave_one_out(
    table: dict[str, np.ndarray], standin: Path, progress: Callable[[str], None]
) -> dict[str, Any]:
    ds = load_dataset(standin)
    progress(f"table1: calibrating the dynamic model on the stand-in dataset {standin}")
    base = fit(DynamicModel(characterise(ds)))
    dpp = ds.rig.deg_per_percent_open or 1.6
    angles = ds.rig.servo_min_deg + table["percent_open"] * dpp
    t1 = Table1Model(base.model, base.theta, angles)
    mean, sd = table["mean_m"], np.maximum(table["sd_m"], 1e-4)
    rows = []
    for i in range(angles.size):
        keep = np.arange(angles.size) != i
        z = t1.fit(keep, mean, sd)
        pred = float(t1.heights(z, angles[i : i + 1])[0])
        rows.append(
            {
                "percent_open": float(table["percent_open"][i]),
                "angle_deg": float(angles[i]),
                "measured_mm": float(mean[i] * 1e3),
                "measured_sd_mm": float(sd[i] * 1e3),
                "predicted_mm": pred * 1e3,
                "error_percent": error_percent(pred, float(mean[i])),
                "error_percent_paper_definition": paper_error_percent(pred, float(mean[i])),
                "paper_model_mm": float(table["paper_model_m"][i] * 1e3),
                "paper_error_percent": error_percent(
                    float(table["paper_model_m"][i]), float(mean[i])
                ),
                "paper_error_percent_paper_definition": float(table["paper_error_percent"][i]),
                "fitted": {"plate_mass_g": float(z[0] * 1e3), "cd_scale": float(z[1])},
            }
        )
        progress(
            f"table1: {rows[-1]['percent_open']:g} % open held out: "
            f"{rows[-1]['predicted_mm']:.1f} mm vs {rows[-1]['measured_mm']:.1f} mm"
        )
    z_all = t1.fit(np.ones(angles.size, bool), mean, sd)
    err = np.array([abs(r["error_percent"]) for r in rows])
    err_p = np.array([abs(r["error_percent_paper_definition"]) for r in rows])
    paper_meas = np.array([abs(r["paper_error_percent"]) for r in rows])
    return {
        "rows": rows,
        "dynamic_loo": {"mean_abs_percent": float(err.mean()), "max_abs_percent": float(err.max())},
        "dynamic_loo_paper_definition": {
            "mean_abs_percent": float(err_p.mean()),
            "max_abs_percent": float(err_p.max()),
        },
        "paper_vs_measured": {
            "mean_abs_percent": float(paper_meas.mean()),
            "max_abs_percent": float(paper_meas.max()),
        },
        "error_definitions": "error_percent = (model - measured) / measured; the paper's "
        "Table I divides by the model instead ((model - measured) / model), which gives its "
        "15.4 % / 28.4 %",
        "paper": PAPER_ERRORS,
        "fit_all_rows": {"plate_mass_g": float(z_all[0] * 1e3), "cd_scale": float(z_all[1])},
        "free_parameters": list(FREE),
        "standin_dataset": str(standin),
        "measured": ["Table I launch height mean and sd at 0, 20, 40, 60, 80, 100 % open"],
        "paper_constants": [
            "tube 12.77 x 1.59 x 70 mm",
            "moving mass 26 g",
            "priming 250 kPa",
            "payload 100 g",
            "1.6 deg per % open",
        ],
        "assumed": [
            "static curve, orifice and SOFD drop tests, and the contraction-fitted "
            "parameters (moving mass, damping, Coulomb friction, valve opening time, "
            "dead volume, polytropic index, buckled stiffness, fold limit, primed offset, "
            "SOFD gate-area corrections) from the stand-in dataset's dynamic calibration"
        ],
    }


def table1(
    table: Path | None = None,
    standin: Path | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """``host diagnose --table1``: the leave-one-out on the Table I CSV ``table``
    (default: the project's copy), characterised on ``standin`` (default data/reference)."""
    say = progress or (lambda _m: None)
    return leave_one_out(read_table1(table or DEFAULT_TABLE), standin or DEFAULT_STANDIN, say)


def to_json(result: dict[str, Any]) -> str:
    """The result as the JSON document ``-o`` writes and ``--json`` prints."""
    return json.dumps(result, indent=2) + "\n"


def format_text(result: dict[str, Any]) -> str:
    """The result as the table ``host diagnose --table1`` prints."""
    lines = ["% open  measured mm    LOO dynamic mm  error %   paper mm  error %"]
    for r in result["rows"]:
        lines.append(
            f"{r['percent_open']:6g}  {r['measured_mm']:6.1f} +- {r['measured_sd_mm']:4.1f}"
            f"  {r['predicted_mm']:10.1f}  {r['error_percent']:+7.1f}  "
            f"{r['paper_model_mm']:8.1f}  {r['paper_error_percent']:+7.1f}"
        )
    d = result["dynamic_loo"]
    dp = result["dynamic_loo_paper_definition"]
    pm = result["paper_vs_measured"]
    lines.append(
        f"dynamic (leave-one-out): mean |%| {d['mean_abs_percent']:.1f}, max "
        f"{d['max_abs_percent']:.1f} (vs measured); {dp['mean_abs_percent']:.1f} / "
        f"{dp['max_abs_percent']:.1f} in the paper's definition (vs model)"
    )
    lines.append(
        f"paper model: 15.4 / 28.4 in its own definition; {pm['mean_abs_percent']:.1f} / "
        f"{pm['max_abs_percent']:.1f} vs measured"
    )
    return "\n".join(lines) + "\n"
