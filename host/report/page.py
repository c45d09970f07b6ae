"""report.md: the figures with captions, the Table I comparison and key numbers."""

from __future__ import annotations

from typing import Any

import numpy as np

from host.calibrate.table import markdown_table, no_flight_note
from host.dataset import Dataset
from host.models.band import setting_band
from host.models.interface import ModelFit
from host.models.paper.model import PaperModel


def _figure(name: str | None, caption: str) -> str:
    if name is None:
        return ""
    alt = name.rsplit(".", 1)[0].replace("_", " ")
    return f"![{alt}]({name})\n\n*{caption}*\n\n"


def _no_flight_paragraph(doc: dict[str, Any]) -> str:
    """Where the model's height formula went below zero, shown as 0 mm (no flight)."""
    note = no_flight_note(doc)
    if note is None:
        return ""
    text = note.removeprefix("note: ")
    return text[:1].upper() + text[1:] + ".\n\n"


def render(
    dataset: Dataset,
    doc: dict[str, Any],
    model: PaperModel,
    figures: dict[str, str | None],
    calibration_name: str,
    fit: ModelFit,
) -> str:
    """The whole Markdown page."""
    rig = dataset.rig
    stats = doc.get("statistics", {})
    out = [
        f"# Calibration report: {rig.name}\n\n",
        f"- dataset: `{dataset.path}` (sha256 `{dataset.sha256[:16]}...`)\n",
        f"- calibration: `{calibration_name}`; model **{doc['model']}**, "
        f"Co fit **{doc['co_fit']}**, host {doc.get('host_version', '?')}\n",
        f"- supply {rig.supply_pressure_pa / 1e3:g} kPa, payload "
        f"{rig.payload_mass_kg * 1e3:g} g, linkage ratio {rig.plate_travel_per_stroke:g}, "
        f"bore area {rig.bore_area_m2 * 1e6:.2f} mm²\n\n",
        "## Launch height: measured vs model (paper's Table I layout)\n\n",
        "Error % = (model - measured) / measured x 100 (negative: the model is low).\n\n",
        markdown_table(doc["launch_table"]),
        "\n",
        _no_flight_paragraph(doc),
        _figure(
            figures.get("launch_height"),
            "Launch height vs servo angle: measured mean ± sd (blue), each launch (grey), "
            "model with its ± 1 sd band from the Co uncertainty (red). Cf. the paper's Fig. 14.",
        ),
        "## Contraction: measured vs model\n\n",
        _figure(
            figures.get("contraction_orifice"),
            "Orifice meters: measured band (mean ± sd across trials on a common frame grid), "
            "individual trials (grey) and the model with each meter's fitted Co. Cf. Fig. 13.",
        ),
        _figure(
            figures.get("contraction_sofd"),
            "SOFD angles: the model uses the effective area from the pressure-drop slope and "
            "Co from the Co(radius) fit (no contraction data of the SOFD enters the fit).",
        ),
        _residual_table(dataset, fit),
        "## Model fits (paper model, section III)\n\n",
        _figure(
            figures.get("static_fit"),
            "Static characterisation with the pooled quadratic and its residuals.",
        ),
        _figure(
            figures.get("drop_fits"),
            "Pressure drop vs supply pressure: linear fit at p ≥ 50 kPa, slope-only below.",
        ),
        _figure(
            figures.get("drop_coefficients"),
            "Drop-line coefficients vs orifice area with their quadratic fits; SOFD angles are "
            "placed at the area whose slope matches theirs (the effective area).",
        ),
        _figure(
            figures.get("co_radius"),
            "Left: Co per orifice meter from the paper's band-count search and from least "
            "squares, with the Co(radius) fits. Right: first-pass score of the paper search.",
        ),
        "## Key numbers\n\n",
        "| orifice radius mm | Co (paper search) | band score | Co (lsq) | lsq rmse mm |\n",
        "|---:|---:|---:|---:|---:|\n",
    ]
    for r in model.radii_m:
        s, q = model.co_paper[float(r)], model.co_lsq[float(r)]
        out.append(
            f"| {r * 1e3:.3g} | {s.co:.4f} | {s.score}/{s.n_points} | {q.co:.4f} | "
            f"{q.rmse_m * 1e3:.3f} |\n"
        )
    out.append("\n| SOFD angle deg | effective area mm² | effective radius mm | Co |\n")
    out.append("|---:|---:|---:|---:|\n")
    for a, area in zip(model.sofd.angle_deg, model.sofd.area_m2, strict=True):
        out.append(
            f"| {a:g} | {area * 1e6:.3f} | {(area / 3.141592653589793) ** 0.5 * 1e3:.3f} | "
            f"{float(model.sofd_co(float(a))):.4f} |\n"
        )
    c0, c1, c2 = model.static.coeffs
    out.append(
        f"\nStatic fit: displacement [mm] = {c0 * 1e3:.4g} + {c1 * 1e6:.5g} p + "
        f"{c2 * 1e9:.4g} p² (p in kPa), R² {model.static.r2 or 0:.5f}, "
        f"rmse {model.static.rmse * 1e3:.3g} mm, n {model.static.n}. "
        f"Co(radius) degree {model.co_fit_paper.degree}; "
        f"Co sd used for the height band {stats.get('co_sd', float('nan')):.4g}.\n"
    )
    return "".join(out)


def _residual_table(dataset: Dataset, fit: ModelFit) -> str:
    """How far the model's contraction is from each setting's measured band."""
    rows = [
        "| valve | setting | trials | rmse to mean mm | max abs error mm | inside band % |\n",
        "|---|---:|---:|---:|---:|---:|\n",
    ]
    for valve in ("orifice", "sofd"):
        for setting in dataset.contraction.settings(valve):
            band = setting_band(dataset, valve, setting)
            model = fit.contraction_m(valve, setting, band.time_s)
            err = model - band.mean_m
            inside = np.mean((model >= band.lower_m) & (model <= band.upper_m)) * 100
            shown = f"{setting * 1e3:.3g} mm" if valve == "orifice" else f"{setting:g} deg"
            rows.append(
                f"| {valve} | {shown} | {band.n_trials} | {np.sqrt(np.mean(err**2)) * 1e3:.2f} | "
                f"{np.max(np.abs(err)) * 1e3:.2f} | {inside:.0f} |\n"
            )
    return (
        "Model vs measured band on the common frame grid (t >= 0 to the end of the "
        "shortest trial):\n\n" + "".join(rows) + "\n"
    )
