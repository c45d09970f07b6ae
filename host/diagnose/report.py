"""The readable diagnosis: report.md with PNG figures, and diagnosis.json."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from host.diagnose.breakdown import PHASES
from host.diagnose.run import Diagnosis
from host.models.interface import spans_text


def _fmt(v: Any, spec: str = ".1f") -> str:
    if v is None:
        return "-"
    try:
        return format(v, spec)
    except (TypeError, ValueError):
        return str(v)


def _span(ci: list[float] | None, fmt: Callable[[float], str]) -> str:
    """A 95 % interval as "lo .. hi", or "-" when there is none."""
    return f"{fmt(ci[0])} .. {fmt(ci[1])}" if ci else "-"


def _save_xy(fig: Any, ax: Any, xlabel: str, ylabel: str, path: Path) -> str:
    """Label, legend and grid an x-y figure, write it and close it; its file name."""
    import matplotlib.pyplot as plt

    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path.name


def _discrepancy_figure(disc: dict[str, Any], path: Path) -> str:
    """The extended model's misfit by setting and phase (and by launch angle) against
    the noise band the data's own replicates set."""
    import matplotlib.pyplot as plt

    from host.diagnose.discrepancy import BEYOND

    rows = disc["contraction"]["rows"]
    settings = sorted({(r["valve"], r["setting"], r["setting_unit"]) for r in rows})
    lau = disc["launch"]
    fig, axes = plt.subplots(1, 2 if lau else 1, figsize=(11.0 if lau else 6.4, 3.8))
    axes = np.atleast_1d(axes)
    ax = axes[0]
    width = 0.8 / len(PHASES)
    x = np.arange(len(settings))
    for k, ph in enumerate(PHASES):
        vals = np.full(len(settings), np.nan)
        for r in rows:
            if r["phase"] == ph:
                i = settings.index((r["valve"], r["setting"], r["setting_unit"]))
                vals[i] = r["misfit_over_noise"] or 0.0
        ax.bar(x + (k - 1.5) * width, vals, width, label=ph)
    ax.axhline(BEYOND, color="k", ls="--", lw=0.8, label="noise")
    ax.set_xticks(x, [f"{v} {s:g}" for v, s, _u in settings], rotation=60, fontsize=7)
    ax.set_ylabel("contraction misfit / noise")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, axis="y")
    if lau:
        ax = axes[1]
        a = [r["angle_deg"] for r in lau["rows"]]
        ax.fill_between(a, -lau["scatter_mm"], lau["scatter_mm"], color="0.85",
                        label="launch scatter (1 sd)")  # fmt: skip
        ax.plot(a, [r["mean_error_mm"] for r in lau["rows"]], "o-", label="mean error")
        ax.axhline(0, color="k", lw=0.8)
        ax.set_xlabel("servo angle (deg)")
        ax.set_ylabel("launch height error model - data (mm)")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    fig.suptitle("extended model: " + ("unexplained discrepancy" if disc["present"]
                                       else "within the noise"), fontsize=9)  # fmt: skip
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path.name


def write_figures(diag: Diagnosis, out: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []
    doc = diag.doc
    ds = diag.dataset
    # launch heights
    if ds.launch is not None and "dynamic" in doc["gain"] and "launch" in doc["gain"]["dynamic"]:
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        rows = doc["where_wrong"]["dynamic"]["launch"]
        a = [r["angle_deg"] for r in rows]
        ax.errorbar(
            a,
            [r["measured_mm"] for r in rows],
            yerr=[r["measured_sd_mm"] or 0 for r in rows],
            fmt="ko",
            label="measured",
        )
        for key, style, label in (
            ("paper", "s--", "paper"),
            ("dynamic", "^-", "dynamic"),
            ("dynamic_with_causes", "v-", "dynamic + causes"),
        ):
            g = doc["gain"].get(key, {}).get("launch")
            if g:
                ax.plot(
                    [r["angle_deg"] for r in g["by_angle"]],
                    [r["model_mm"] for r in g["by_angle"]],
                    style,
                    label=f"{label} (held out)",
                )
        names.append(
            _save_xy(fig, ax, "servo angle (deg)", "launch height (mm)", out / "launch.png")
        )
    # residual breakdown heatmaps
    panels = [k for k in ("paper", "dynamic", "dynamic_with_causes") if k in doc["where_wrong"]]
    if panels:
        fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 5.0), sharey=True)
        axes = np.atleast_1d(axes)
        settings = sorted(
            {(r["valve"], r["setting"]) for r in doc["where_wrong"][panels[0]]["contraction"]}
        )
        vmax = 0.0
        grids = []
        for key in panels:
            grid = np.full((len(settings), len(PHASES)), np.nan)
            for r in doc["where_wrong"][key]["contraction"]:
                i = settings.index((r["valve"], r["setting"]))
                grid[i, PHASES.index(r["phase"])] = r["mean_error_mm"]
            grids.append(grid)
            vmax = max(vmax, float(np.nanmax(np.abs(grid))) if np.isfinite(grid).any() else 1.0)
        for ax, key, grid in zip(axes, panels, grids, strict=True):
            im = ax.imshow(grid, cmap="coolwarm", vmin=-vmax, vmax=vmax, aspect="auto")
            ax.set_xticks(range(len(PHASES)), PHASES, rotation=30, fontsize=8)
            ax.set_title(key.replace("_", " "), fontsize=9)
        axes[0].set_yticks(range(len(settings)), [f"{v} {s:g}" for v, s in settings], fontsize=7)
        fig.colorbar(im, ax=list(axes), label="mean error model - data (mm)")
        fig.savefig(out / "residuals.png", dpi=110)
        plt.close(fig)
        names.append("residuals.png")
    # the paper model's peak speed against the tracked strokes
    speeds = doc["where_wrong"].get("paper", {}).get("peak_speed", [])
    if speeds:
        fig, ax = plt.subplots(figsize=(5.6, 3.6))
        r_mm = [r["radius_mm"] for r in speeds]
        ax.plot(r_mm, [r["tracked_peak_m_s"] for r in speeds], "ko", label="tracked (5 frames)")
        ax.plot(r_mm, [r["model_peak_m_s"] for r in speeds], "s--", label="paper model (its Co)")
        path = out / "peak_speed.png"
        names.append(_save_xy(fig, ax, "orifice radius (mm)", "peak contraction speed (m/s)", path))
    # example contractions
    trials = [
        t for t in ds.contraction.trials if t.trial == min(x.trial for x in ds.contraction.trials)
    ]
    pick = [trials[i] for i in np.linspace(0, len(trials) - 1, min(4, len(trials))).astype(int)]
    fig, axes = plt.subplots(1, len(pick), figsize=(3.4 * len(pick), 3.2), sharey=True)
    axes = np.atleast_1d(axes)
    idx = {id(t): i for i, t in enumerate(ds.contraction.trials)}
    for ax, t in zip(axes, pick, strict=True):
        i = idx[id(t)]
        ax.plot(t.time_s * 1e3, t.displacement_m * 1e3, "k.", ms=1.5, label="measured")
        if diag.paper is not None:
            ax.plot(
                t.time_s * 1e3,
                np.asarray(diag.paper.contraction_m(t.valve, t.setting, t.time_s)) * 1e3,
                "--",
                label="paper",
            )
        ax.plot(t.time_s * 1e3, diag.base.prediction.contraction_m[i] * 1e3, "-", label="dynamic")
        ax.plot(
            t.time_s * 1e3,
            diag.selection.final.prediction.contraction_m[i] * 1e3,
            ":",
            label="dynamic + causes",
        )
        lab = f"{t.setting * 1e3:.2f} mm" if t.valve == "orifice" else f"{t.setting:g} deg"
        ax.set_title(f"{t.valve} {lab}", fontsize=9)
        ax.set_xlabel("time (ms)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("displacement (mm)")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "contractions.png", dpi=110)
    plt.close(fig)
    names.append("contractions.png")
    disc = doc.get("discrepancy")
    if disc:
        names.append(_discrepancy_figure(disc, out / "discrepancy.png"))
    # selection
    first = [r for r in doc["selection"]["rounds"] if r["round"] == 1]
    if first:
        fig, ax = plt.subplots(figsize=(6.4, 3.4))
        x = np.arange(len(first))
        ax.bar(x - 0.2, [r["delta_bic"] for r in first], 0.4, label="dBIC")
        ax.bar(
            x + 0.2,
            [-r["held_out_error_removed_percent"] for r in first],
            0.4,
            label="held-out error change (%)",
        )
        ax.axhline(0, color="k", lw=0.8)
        ax.set_xticks(x, [r["name"] for r in first], rotation=30, fontsize=8)
        ax.legend(fontsize=8)
        ax.set_title("round 1: both must be negative to accept", fontsize=9)
        fig.tight_layout()
        fig.savefig(out / "selection.png", dpi=110)
        plt.close(fig)
        names.append("selection.png")
    return names


def _comparable_lines(comp: dict[str, Any] | None) -> list[str]:
    """An accepted cause's magnitude in the unit that survives a change of its form."""
    if not comp:
        return []
    span = _span(comp["ci95"], lambda v: _fmt(v, ".3g"))
    return [
        f"Comparable magnitude ({comp['meaning']}): {_fmt(comp['value'], '.3g')} "
        f"{comp['unit']}, 95 % interval {span}.",
        "",
    ]


def _signature_cell(test: dict[str, Any] | None) -> str:
    """The ranking table's signature column: shown / not shown (p), or untestable."""
    if test is None:
        return "-"
    if not test["testable"]:
        return "untestable"
    return f"{'shown' if test['passed'] else 'not shown'} (p {_fmt(test['p'], '.3f')})"


def _refusals_section(causes: list[dict[str, Any]]) -> list[str]:
    """Why each cause not accepted was refused (diagnosis.json ``refused_because``)."""
    refused = [c for c in causes if not c["accepted"] and c["evidence"].get("refused_because")]
    if not refused:
        return []
    lines = ["Why the others were not accepted:", ""]
    for c in refused:
        why = "; ".join(r["why"] for r in c["evidence"]["refused_because"])
        lines.append(f"- `{c['name']}`: {why}")
    return [*lines, ""]


def _signature_section(causes: list[dict[str, Any]]) -> list[str]:
    """Every fitted cause's signature test: its gain on its evidence against its placebos'."""
    tested = [c for c in causes if c["evidence"].get("signature_test")]
    if not tested:
        return []
    lines = [
        "## Signature tests",
        "",
        "A cause is accepted only if the data show its own signature: its gain on the "
        "residual blocks that carry its claim must beat the gains of placebos in which "
        "that claim is broken (docs/DIAGNOSE.md, section 3). Gains in weighted SSE units.",
        "",
        "| cause | evidence | placebo | gain | placebos: median / max | p | shown |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in tested:
        t = c["evidence"]["signature_test"]
        if not t["testable"]:
            lines.append(
                f"| `{c['name']}` | {', '.join(t['evidence'])} | {t['placebo']} | - | - | - | "
                f"untestable: {t['reason_untestable']} |"
            )
            continue
        lines.append(
            f"| `{c['name']}` | {', '.join(t['evidence'])} | {t['placebo']} | "
            f"{_fmt(t['gain'], '.3g')} | {_fmt(t['placebo_gain_median'], '.3g')} / "
            f"{_fmt(t['placebo_gain_max'], '.3g')} | {_fmt(t['p'], '.3f')} | "
            f"{'yes' if t['passed'] else 'no'} |"
        )
    lines.append("")
    return lines


def _openings_section(causes: list[dict[str, Any]]) -> list[str]:
    """The causes whose claim is about the opening, against held-out openings."""
    held = [c for c in causes if c["evidence"].get("launch_error_angle_held_out_percent")]
    if not held:
        return []
    lines = [
        "## Held-out openings",
        "",
        "A cause whose claim is about the opening must predict the launches at an angle "
        "it was not fitted to (each angle held out in turn) no worse than the model "
        "without it, over the angles off the end stop: at the stop the gate's seat, "
        "re-seated at every command, sets the area (docs/DIAGNOSE.md, sections 3a and "
        "3d). Both figures are shown.",
        "",
        "| cause | launch error, angles held out: without / with | off the end stop: "
        "without / with | predicts openings |",
        "|---|---|---|---|",
    ]
    for c in held:
        e = c["evidence"]["launch_error_angle_held_out_percent"]
        off = (
            f"{_fmt(e.get('without_off_end_stop'), '.1f')} / "
            f"{_fmt(e.get('with_off_end_stop'), '.1f')} %"
        )
        lines.append(
            f"| `{c['name']}` | {_fmt(e['without'], '.1f')} / {_fmt(e['with'], '.1f')} % | "
            f"{off} | {'yes' if c['evidence']['predicts_openings'] else 'no'} |"
        )
    lines.append("")
    return lines


def summary_line(doc: dict[str, Any]) -> str:
    """The command's one-line verdict: the named causes, and an unexplained discrepancy."""
    acc = doc["accepted"]
    text = "named cause(s): " + (", ".join(acc) if acc else "none (inherent dynamics only)")
    disc = doc.get("discrepancy") or {}
    if disc.get("present"):
        text += "; unexplained discrepancy"
        kinds = [k for k in ("contraction", "launch") if disc.get(f"{k}_beyond_noise")]
        sizes = ", ".join(f"{k} misfit {disc[k]['misfit_over_noise']:.1f}x noise" for k in kinds)
        text += f" ({sizes}"
        like = (disc.get("resembles") or [None])[0]
        if like:
            text += f"; closest {like['cause']}: {like['share_removed']:.0%} of it, not named"
        text += ")"
    return text


def _discrepancy_section(disc: dict[str, Any] | None, figures: list[str]) -> list[str]:
    if not disc:
        return []
    lines = ["## Unexplained discrepancy" if disc["present"] else "## Discrepancy", ""]
    lines += [disc["statement"] + ".", ""]
    con, lau = disc["contraction"], disc["launch"]
    lines += [
        "| data | noise (from the data) | model RMSE | misfit beyond the noise | misfit / noise |",
        "|---|---|---|---|---|",
        f"| contraction | {con['noise_mm']:.2f} mm (replicate scatter; tracking jitter "
        f"{con['tracking_jitter_mm']:.2f} mm) | {con['rmse_mm']:.2f} mm | "
        f"{con['misfit_mm']:.2f} mm | {_fmt(con['misfit_over_noise'], '.2f')} |",
    ]
    if lau is not None:
        lines.append(
            f"| launch | {lau['scatter_mm']:.1f} mm (replicate scatter) | - | "
            f"{lau['misfit_mm']:.1f} mm | {_fmt(lau['misfit_over_noise'], '.2f')} |"
        )
    lines.append("")
    if disc["present"]:
        where = disc["where"]
        share = ", ".join(
            f"{ph} {x:.0%}" for ph, x in where["contraction_share_by_phase"].items() if x > 0
        )
        lines += [f"Contraction misfit by phase: {share}.", ""]
        if where["contraction_groups"]:
            lines += ["| setting | phase | mean error (mm) | misfit (mm) | misfit / noise |",
                      "|---|---|---|---|---|"]  # fmt: skip
            for g in where["contraction_groups"]:
                lines.append(
                    f"| {g['valve']} {g['setting']:g} {g['setting_unit']} | {g['phase']} | "
                    f"{g['mean_error_mm']:+.2f} | {g['misfit_mm']:.2f} | "
                    f"{_fmt(g['misfit_over_noise'], '.1f')} |"
                )
            lines.append("")
        if where["launch_angles"]:
            lines.append(
                "Launch angles beyond the noise: "
                + ", ".join(
                    f"{a['angle_deg']:g} deg ({_fmt(a['error_percent'], '+.1f')} %)"
                    for a in where["launch_angles"]
                )
                + "."
            )
            lines.append("")
        if disc["resembles"]:
            lines.append(
                "Resembles (share of the misfit on the cause's evidence its direction would "
                "remove; none is named without its signature): "
                + ", ".join(
                    f"`{r['cause']}` {r['share_removed']:.0%} (signature "
                    f"{'shown' if r['signature_passed'] else 'not shown'})"
                    for r in disc["resembles"]
                )
                + "."
            )
            lines.append("")
    if "discrepancy.png" in figures:
        lines += ["![discrepancy.png](discrepancy.png)", ""]
    return lines


def markdown(diag: Diagnosis, figures: list[str]) -> str:
    d = diag.doc
    lines = [f"# Diagnosis of `{d['dataset']['path']}`", ""]
    acc = d["accepted"]
    lines.append(
        "**Named cause(s):** "
        + (
            ", ".join(f"`{a}`" for a in acc)
            if acc
            else "none beyond the inherent dynamics (`none`)"
        )
    )
    lines.append("")
    lines += _discrepancy_section(d.get("discrepancy"), figures)
    if d.get("attribution"):
        lines += ["## The paper model's error pattern", "", d["attribution"]["statement"] + ".", ""]
    lines += [
        "## Causes, ranked",
        "",
        "| rank | cause | accepted | magnitude | 95 % interval | dBIC | held-out error removed "
        "| signature | flags |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for c in d["causes"]:
        ci_s = _span(c["ci95"], lambda v: _fmt(v, ".3g"))
        if c["evidence"].get("ci95_method") == "profile":
            ci_s += " (profile)"
        lines.append(
            f"| {c['rank']} | `{c['name']}` | {'yes' if c['accepted'] else 'no'} | "
            f"{_fmt(c['magnitude'], '.3g')} {c['unit']} | {ci_s} | "
            f"{_fmt(c['evidence']['delta_bic'])} | "
            f"{_fmt(c['evidence']['held_out_error_removed_percent'])} % | "
            f"{_signature_cell(c['evidence'].get('signature_test'))} | "
            f"{', '.join(c.get('flags', [])) or '-'} |"
        )
    lines.append("")
    lines += _refusals_section(d["causes"])
    lines += _signature_section(d["causes"])
    lines += _openings_section(d["causes"])
    for c in d["causes"]:
        if c["accepted"]:
            lines += [
                f"### `{c['name']}`",
                "",
                c["explanation"],
                "",
                f"Expected signature: {c['signature_expected']}",
                "",
                *_comparable_lines(c.get("comparable")),
                "Seen (largest error removed):",
                "",
            ]
            for s in c["evidence"]["signature_seen"]:
                lines.append(
                    f"- {s['group']}: RMSE {s['rmse_mm_before']:.2f} -> {s['rmse_mm_after']:.2f} mm"
                )
            for b in c.get("at_bound", []):
                lines += [
                    "",
                    f"Flag: `{b['parameter']}` ran to its {b['bound']} bound "
                    f"({_fmt(b['bound_value'], '.3g')} {b['unit']}): not estimated, the fit "
                    "wanted it further.",
                ]
            if c["confounded"]:
                lines.append("")
                lines.append(
                    "Confounded (|r| > 0.95): "
                    + ", ".join(f"{x['a']} ~ {x['b']} (r = {x['r']:+.3f})" for x in c["confounded"])
                )
            lines.append("")
    lines += ["## Inherent dynamics (in the dynamic model, absent from the paper model)", ""]
    for c in d["inherent"]:
        ps = ", ".join(
            f"{p['name']} = {_fmt(p['value'], '.3g')} {p['unit']}" for p in c["parameters"]
        )
        lines.append(f"- `{c['name']}`: {ps}. {c['explanation']}")
    if d.get("gate_areas"):
        lines += [
            "",
            "## SOFD areas in use against the drop test",
            "",
            "Each commanded angle's area as the runs saw it, relative to its drop-test "
            "area, with the prior the drop test's own scatter allows (docs/DYNAMIC_MODEL.md). "
            "|z| > 3 means the runs disagree with the drop test more than its scatter explains.",
            "",
            "| angle (deg) | area change % | 95 % interval | prior sd % | z |",
            "|---|---|---|---|---|",
        ]
        for g in d["gate_areas"]:
            span = _span(g["ci95_percent"], lambda v: f"{v:+.1f}")
            lines.append(
                f"| {g['angle_deg']:g} | {g['area_change_percent']:+.1f} | {span} | "
                f"{g['prior_sd_percent']:.1f} | {g['z']:+.2f} |"
            )
    lines += [
        "",
        "## Gain",
        "",
        d["gain"].get("method", ""),
        "",
        "| model | launch mean abs % (held out) | launch max abs % | contraction RMSE (mm) |",
        "|---|---|---|---|",
    ]
    for key in ("paper", "dynamic", "dynamic_with_causes"):
        g = d["gain"].get(key, {})
        la = g.get("launch", {})
        lines.append(
            f"| {key.replace('_', ' ')} | {_fmt(la.get('mean_abs_percent'))} | "
            f"{_fmt(la.get('max_abs_percent'))} | {_fmt(g.get('contraction_rmse_mm'), '.2f')} |"
        )
    lines.append("")
    if "paper" in d["where_wrong"]:
        lines += [
            "## Where the paper model is wrong, by phase",
            "",
            "| phase | frames | mean error (mm) | RMSE (mm) |",
            "|---|---|---|---|",
        ]
        for ph, v in d["where_wrong"]["paper"]["contraction_by_phase"].items():
            lines.append(
                f"| {ph} | {v['frames']} | {v['mean_error_mm']:+.2f} | {v['rmse_mm']:.2f} |"
            )
        lines.append("")
        negative = d["where_wrong"]["paper"].get("eq3_negative_deg")
        if negative:
            lines += [
                "The paper model's eq. 3 is negative (the payload never leaves the plate) at "
                + spans_text([tuple(sp) for sp in negative])
                + "; its launches there are predicted as 0 mm (no flight).",
                "",
            ]
        speeds = d["where_wrong"]["paper"].get("peak_speed", [])
        if speeds:
            lines += [
                "## Peak contraction speed: paper model against the tracked strokes",
                "",
                "The paper model's launch height is eq. 3 of its peak speed; its Co is "
                "fitted to each meter's stroke timing. Where the tracked stroke is "
                "faster than the quasi-static curve that matches its timing, the launches "
                "come out low (docs/DIAGNOSE.md, Known limits).",
                "",
                "| orifice radius (mm) | tracked peak (m/s) | paper model peak (m/s) | ratio |",
                "|---|---|---|---|",
            ]
            for r in speeds:
                lines.append(
                    f"| {r['radius_mm']:.3f} | {_fmt(r['tracked_peak_m_s'], '.3f')} | "
                    f"{_fmt(r['model_peak_m_s'], '.3f')} | {_fmt(r['tracked_over_model'], '.2f')} |"
                )
            lines.append("")
    if d["confounded"]:
        lines += ["## Confounded parameters (|r| > 0.95)", ""]
        lines += [f"- {x['a']} ~ {x['b']}: r = {x['r']:+.3f}" for x in d["confounded"]]
        lines.append("")
    for f in figures:
        if f != "discrepancy.png":  # shown in its section
            lines += [f"![{f}]({f})", ""]
    lines.append(f"Wall time {d['wall_time_s']:.0f} s. Schema: docs/DIAGNOSE.md.")
    return "\n".join(lines) + "\n"


def write(diag: Diagnosis, out: Path) -> None:
    """Write report.md, the figures and diagnosis.json into ``out`` (a staging dir)."""
    figures = write_figures(diag, out)
    (out / "report.md").write_text(markdown(diag, figures), encoding="utf-8")
    (out / "diagnosis.json").write_text(to_json(diag), encoding="utf-8")


def to_json(diag: Diagnosis) -> str:
    return json.dumps(diag.doc, indent=2, sort_keys=False, allow_nan=False) + "\n"
