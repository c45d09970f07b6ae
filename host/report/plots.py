"""The report's figures (matplotlib, Agg backend, PNG).

Each function draws one figure into ``directory`` and returns the file name.
Plots are in the units a researcher reads the rig in (mm, kPa, mm^2, ms), not
SI; the conversion happens here, at the edge.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from host.dataset import Dataset
from host.models.band import measured_band
from host.models.interface import ModelFit
from host.models.paper.model import PaperModel
from host.models.pressure_drop import BREAKPOINT_PA

DPI = 130
MM = 1e3
KPA = 1e-3
MM2 = 1e6


def _style() -> None:
    plt.rcParams.update(
        {
            "axes.grid": True,
            "grid.alpha": 0.3,
            "axes.spines.top": False,
            "axes.spines.right": False,
            "font.size": 9,
            "legend.fontsize": 8,
            "legend.frameon": False,
        }
    )


def _save(fig: Any, directory: Path, name: str) -> str:
    fig.savefig(directory / name, dpi=DPI, bbox_inches="tight", metadata={"Software": None})
    plt.close(fig)
    return name


def _colors(n: int) -> list[Any]:
    cmap = plt.get_cmap("viridis")
    return [cmap(0.9 * i / max(n - 1, 1)) for i in range(n)]


def static_fit(dataset: Dataset, model: PaperModel, directory: Path) -> str:
    """Static characterisation: points by trial, the pooled quadratic, residuals."""
    _style()
    s = dataset.static
    fig, (ax, axr) = plt.subplots(
        2, 1, figsize=(6.4, 5.2), sharex=True, gridspec_kw={"height_ratios": [3, 1]}
    )
    trials = sorted(set(s.trial.tolist()))
    for trial, color in zip(trials, _colors(len(trials)), strict=True):
        m = s.trial == trial
        ax.plot(
            s.pressure_pa[m] * KPA,
            s.displacement_m[m] * MM,
            "o",
            ms=4,
            color=color,
            alpha=0.75,
            label=f"trial {trial}",
        )
        resid = s.displacement_m[m] - model.static(s.pressure_pa[m])
        axr.plot(s.pressure_pa[m] * KPA, resid * MM, "o", ms=3, color=color, alpha=0.75)
    p = np.linspace(0, float(s.pressure_pa.max()), 200)
    c0, c1, c2 = model.static.coeffs
    ax.plot(
        p * KPA,
        model.static(p) * MM,
        "-",
        color="crimson",
        lw=2,
        label=f"fit [mm, kPa]: {c0 * MM:.3g} + {c1 * MM / KPA:.4g} p + {c2 * MM / KPA**2:.3g} p²"
        f"  (R² {model.static.r2 or 0:.4f})",
    )
    ax.axvline(dataset.rig.supply_pressure_pa * KPA, color="0.4", ls=":", lw=1)
    ax.text(
        dataset.rig.supply_pressure_pa * KPA,
        ax.get_ylim()[0],
        " supply",
        color="0.4",
        va="bottom",
        fontsize=8,
    )
    ax.set_ylabel("displacement [mm]")
    ax.set_title("Static characterisation: displacement vs held pressure")
    ax.legend(loc="upper left")
    axr.axhline(0, color="crimson", lw=1)
    axr.set_xlabel("pressure [kPa gauge]")
    axr.set_ylabel("residual [mm]")
    return _save(fig, directory, "static_fit.png")


def drop_fits(dataset: Dataset, model: PaperModel, directory: Path) -> str:
    """Pressure drop vs supply for each orifice meter and each SOFD angle, with fits."""
    _style()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), sharey=True)
    for ax, data, fits, label, fmt in (
        (axes[0], dataset.orifice_drop, model.orifice_drops, "orifice meters", "r = {:.3g} mm"),
        (axes[1], dataset.sofd_drop, model.sofd_drops, "SOFD", "{:g}°"),
    ):
        colors = _colors(len(fits))
        for f, color in zip(fits, colors, strict=True):
            rows = data.select(f.setting)
            shown = f.setting * MM if data.setting_unit == "m" else f.setting
            ax.plot(rows.supply_pa * KPA, rows.drop_pa * KPA, "o", ms=3, color=color, alpha=0.6)
            p_hi = np.linspace(BREAKPOINT_PA, float(rows.supply_pa.max()), 50)
            p_lo = np.linspace(0, BREAKPOINT_PA, 20)
            ax.plot(
                p_hi * KPA,
                f.line.drop_pa(p_hi) * KPA,
                "-",
                color=color,
                label=fmt.format(shown) + f"  slope {f.line.slope_high:.3f}",
            )
            ax.plot(p_lo * KPA, f.line.slope_low * p_lo * KPA, "--", color=color, lw=1)
        ax.axvline(BREAKPOINT_PA * KPA, color="0.5", ls=":", lw=1)
        ax.set_xlabel("supply pressure [kPa gauge]")
        ax.set_title(
            f"Pressure drop, {label}\n(solid: line at p ≥ 50 kPa, dashed: slope-only below)"
        )
        ax.legend(loc="upper left", ncol=1)
    axes[0].set_ylabel("pressure drop [kPa]")
    return _save(fig, directory, "drop_fits.png")


def drop_coefficients(model: PaperModel, directory: Path) -> str:
    """The drop line's slopes and intercept against orifice area, with the quadratics."""
    _style()
    am = model.area_model
    area = np.array([np.pi * f.setting**2 for f in model.orifice_drops])
    top = max(float(area.max()), float(model.sofd.area_m2.max())) * 1.05
    grid = np.linspace(0, top, 200)
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8))
    specs = (
        ("slope above 50 kPa", am.slope_high, [f.line.slope_high for f in model.orifice_drops], 1),
        ("slope below 50 kPa", am.slope_low, [f.line.slope_low for f in model.orifice_drops], 1),
        ("intercept [kPa]", am.intercept, [f.line.intercept_pa for f in model.orifice_drops], KPA),
    )
    for ax, (title, fit, values, scale) in zip(axes, specs, strict=True):
        ax.plot(area * MM2, np.array(values) * scale, "o", color="C0", label="orifice meters")
        ax.plot(
            grid * MM2,
            fit(grid) * scale,
            "-",
            color="crimson",
            label=f"quadratic (R² {fit.r2 if fit.r2 is not None else float('nan'):.4f})",
        )
        ax.set_xlabel("orifice area [mm²]")
        ax.set_title(title)
    sofd_slopes = [f.line.slope_high for f in model.sofd_drops]
    axes[0].plot(
        model.sofd.area_m2 * MM2,
        sofd_slopes,
        "s",
        mfc="none",
        color="darkorange",
        label="SOFD angles (inverted)",
    )
    for a, area_m2, slope in zip(
        model.sofd.angle_deg, model.sofd.area_m2, sofd_slopes, strict=True
    ):
        axes[0].annotate(
            f"{a:g}°",
            (area_m2 * MM2, slope),
            textcoords="offset points",
            xytext=(3, 3),
            fontsize=7,
            color="darkorange",
        )
    for ax in axes:
        ax.legend(loc="best")
    return _save(fig, directory, "drop_coefficients.png")


def co_radius(model: PaperModel, directory: Path) -> str:
    """Co per orifice meter (both searches), the Co(radius) fits, and the search scores."""
    _style()
    r = model.radii_m
    fig, (ax, axs) = plt.subplots(1, 2, figsize=(11, 4.2))
    grid = np.linspace(float(r.min()), float(r.max()), 200)
    ax.plot(
        r * MM,
        [model.co_paper[x].co for x in r],
        "o",
        color="C0",
        ms=6,
        label="paper search (band count)",
    )
    ax.plot(r * MM, [model.co_lsq[x].co for x in r], "x", color="C3", ms=7, label="least squares")
    deg = model.co_fit_paper.degree
    ax.plot(
        grid * MM,
        model.co_fit_paper(grid),
        "-",
        color="C0",
        label=f"degree-{deg} fit, paper"
        + (" (drives predictions)" if model.co_fit == "paper" else ""),
    )
    ax.plot(
        grid * MM,
        model.co_fit_lsq(grid),
        "--",
        color="C3",
        label=f"degree-{model.co_fit_lsq.degree} fit, lsq"
        + (" (drives predictions)" if model.co_fit == "lsq" else ""),
    )
    radius_sofd = model.sofd.radius_at(model.sofd.angle_deg)
    ax.plot(
        radius_sofd * MM,
        model.sofd_co(model.sofd.angle_deg),
        "s",
        mfc="none",
        color="darkorange",
        label="SOFD angles (effective radius)",
    )
    ax.set_xlabel("orifice radius [mm]")
    ax.set_ylabel("discharge coefficient Co")
    ax.set_title("Discharge coefficient vs radius")
    ax.legend(loc="best")
    for x, color in zip(r, _colors(len(r)), strict=True):
        s = model.co_paper[x]
        axs.plot(
            s.pass1_co,
            s.pass1_score / max(s.n_points, 1) * 100,
            "-",
            color=color,
            lw=1,
            label=f"r = {x * MM:.3g} mm",
        )
        axs.axvline(s.co, color=color, ls=":", lw=0.8)
    axs.set_xscale("log")
    axs.set_xlim(1e-3, 1)
    axs.set_xlabel("Co (first pass, 1000 values)")
    axs.set_ylabel("model points inside the band [%]")
    axs.set_title("Paper search score (dotted: chosen Co)")
    axs.legend(loc="best")
    return _save(fig, directory, "co_radius.png")


def contraction(dataset: Dataset, fit: ModelFit, valve: str, directory: Path) -> str | None:
    """Measured band (mean +- sd) and trials vs the model's contraction, one panel each."""
    settings = dataset.contraction.settings(valve)
    if not settings:
        return None
    _style()
    n = len(settings)
    cols = min(4, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(
        rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False, sharey=True
    )
    rig = dataset.rig
    for i, setting in enumerate(settings):
        ax = axes[i // cols][i % cols]
        trials = dataset.contraction.select(valve, setting)
        for t in trials:
            ax.plot(t.time_s * MM, t.displacement_m * MM, "-", color="0.6", lw=0.6, alpha=0.7)
        band = measured_band(trials, rig.frame_rate_hz)
        ax.fill_between(
            band.time_s * MM,
            band.lower_m * MM,
            band.upper_m * MM,
            color="C0",
            alpha=0.3,
            lw=0,
            label="measured mean ± sd",
        )
        ax.plot(band.time_s * MM, band.mean_m * MM, "-", color="C0", lw=1.2)
        t0 = min(float(t.time_s[0]) for t in trials)
        t1 = max(float(t.time_s[-1]) for t in trials)
        grid = np.linspace(t0, t1, 400)
        ax.plot(
            grid * MM,
            fit.contraction_m(valve, setting, grid) * MM,
            "-",
            color="crimson",
            lw=1.5,
            label="model",
        )
        if valve == "orifice":
            pct = setting / rig.orifice_bore_radius_m * 100
            title = f"orifice r = {setting * MM:.3g} mm ({pct:.0f} % open)"
        else:
            pct = rig.percent_open(setting)
            title = f"SOFD {setting:g}°" + ("" if pct is None else f" ({pct:.0f} % open)")
        ax.set_title(title, fontsize=9)
        if i % cols == 0:
            ax.set_ylabel("displacement [mm]")
        if i // cols == rows - 1:
            ax.set_xlabel("time [ms]")
        if i == 0:
            ax.legend(loc="upper right")
    for j in range(n, rows * cols):
        axes[j // cols][j % cols].axis("off")
    kind = "orifice meters" if valve == "orifice" else "SOFD"
    fig.suptitle(f"Contraction, {kind}: measured vs model (grey: individual trials)", y=1.0)
    fig.tight_layout()
    return _save(fig, directory, f"contraction_{valve}.png")


def heights(dataset: Dataset, doc: dict[str, Any], directory: Path) -> str:
    """Measured launch height (mean +- sd, each launch) vs the model's height curve."""
    _style()
    fig, ax = plt.subplots(figsize=(7.2, 4.4))
    curve = doc["height_curve"]
    a = np.array(curve["angle_deg"], float)
    h = np.array(curve["height_mm"], float)
    ax.plot(
        a,
        h,
        "-",
        color="crimson",
        lw=2,
        label=f"model ({doc['model']}"
        + (f", Co fit {doc['co_fit']})" if doc["model"] == "paper" else ")"),
    )
    if curve.get("height_raw_mm") is not None:
        formula = "eq. 3" if doc["model"] == "paper" else "height formula"
        ax.plot(
            a,
            np.array(curve["height_raw_mm"], float),
            ":",
            color="crimson",
            lw=1.2,
            label=f"{formula} as computed (< 0: no flight, shown as 0)",
        )
        ax.axhline(0.0, color="0.3", lw=0.6)
    if curve.get("height_sd_mm") is not None:
        sd = np.array(curve["height_sd_mm"], float)
        ax.fill_between(
            a,
            h - sd,
            h + sd,
            color="crimson",
            alpha=0.15,
            lw=0,
            label="model ± 1 sd (Co uncertainty)",
        )
    if dataset.launch is not None:
        ax.plot(
            dataset.launch.angle_deg,
            dataset.launch.height_m * MM,
            ".",
            color="0.55",
            ms=4,
            label="each launch",
        )
        rows = [r for r in doc["launch_table"] if r["measured_mean_mm"] is not None]
        ax.errorbar(
            [r["angle_deg"] for r in rows],
            [r["measured_mean_mm"] for r in rows],
            yerr=[r["measured_sd_mm"] or 0.0 for r in rows],
            fmt="o",
            color="C0",
            capsize=4,
            ms=6,
            label="measured mean ± sd",
        )
        for r in rows:
            if r["error_percent"] is not None:
                ax.annotate(
                    f"{r['error_percent']:+.0f} %",
                    (r["angle_deg"], r["predicted_mm"]),
                    textcoords="offset points",
                    xytext=(4, -12),
                    fontsize=7,
                    color="crimson",
                )
    ax.set_xlabel("servo angle [deg]")
    ax.set_ylabel("launch height [mm]")
    ax.set_title("Launch height vs servo angle (labels: model error vs measured)")
    rig = dataset.rig
    if rig.deg_per_percent_open:
        sec = ax.secondary_xaxis(
            "top",
            functions=(
                lambda d: (d - rig.servo_min_deg) / rig.deg_per_percent_open,
                lambda p: rig.servo_min_deg + p * rig.deg_per_percent_open,
            ),
        )
        sec.set_xlabel("% open")
    ax.legend(loc="best")
    return _save(fig, directory, "launch_height.png")
