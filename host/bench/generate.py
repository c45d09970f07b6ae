"""Run a whole session and write it as a dataset plus truth.json."""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from host.bench import effects as fx
from host.bench import procedure
from host.bench.preset import PRESETS, TABLE1_MM, RigPreset, rig_toml
from host.dataset import writer
from host.errors import InputError
from host.jsonclean import clean

TRUTH_VERSION = 1


@dataclass
class Session:
    rig: RigPreset
    effects: dict[str, float]
    seed: int
    static: dict[str, np.ndarray]
    orifice_drop: dict[str, np.ndarray]
    sofd_drop: dict[str, np.ndarray]
    contraction: dict[str, np.ndarray]
    launch: dict[str, np.ndarray]
    dynamic: procedure.DynamicResult

    def nominal_heights_mm(self) -> dict[str, float]:
        runs = self.dynamic.runs
        h = self.dynamic.height_m
        return {
            f"{runs.setting[j]:g}": float(h[j] * 1e3)
            for j, kind in enumerate(runs.kind)
            if kind == "nominal"
        }


def _preset_name(preset: str | RigPreset) -> str:
    if isinstance(preset, str):
        return preset
    return next((k for k, v in PRESETS.items() if v == preset), "custom")


def _resolve(preset: str | RigPreset) -> RigPreset:
    if isinstance(preset, RigPreset):
        return preset
    if preset not in PRESETS:
        raise InputError(f"unknown preset {preset!r}; valid presets: {', '.join(PRESETS)}")
    return PRESETS[preset]


def with_supply_levels(rig: RigPreset, levels_kpa: list[float] | None) -> RigPreset:
    """The rig whose protocol runs every contraction and launch at each supply level."""
    if not levels_kpa:
        return rig
    top = max(rig.protocol.static_pressures_pa) / 1e3
    if len(set(levels_kpa)) != len(levels_kpa) or any(not 0 < k <= top for k in levels_kpa):
        raise InputError(
            f"--supply-kpa: expected distinct pressures within 0..{top:g} kPa "
            "(the static test's range, which the models' elastic law is fitted over)"
        )
    protocol = dataclasses.replace(
        rig.protocol, supply_levels_pa=tuple(sorted(k * 1e3 for k in levels_kpa))
    )
    return dataclasses.replace(rig, protocol=protocol)


def simulate_session(
    preset: str | RigPreset = "paper",
    effects: Mapping[str, float] | None = None,
    seed: int = 0,
    trials: int | None = None,
    progress: Callable[[str], None] | None = None,
    supply_kpa: list[float] | None = None,
) -> Session:
    """Run every experiment of the procedure; nothing is written.

    ``supply_kpa`` runs the contractions and launches at each of these supply
    pressures instead of the regulated one (a supply sweep, docs/BENCH.md).
    """
    rig = with_supply_levels(_resolve(preset), supply_kpa)
    eff = fx.validate(effects or {})
    if trials is not None and not 1 <= int(trials) <= 50:
        raise InputError(f"--trials {trials}: expected 1..50")
    say = progress or (lambda _msg: None)
    say("static and drop tests")
    static = procedure.static_table(rig, seed)
    orifice = procedure.orifice_drop_table(rig, seed)
    sofd = procedure.sofd_drop_table(rig, seed)
    runs = procedure.session_runs(rig, eff, seed, trials)
    say(f"integrating {len(runs)} contraction and launch runs")
    dyn = procedure.run_dynamic(rig, runs, eff)
    say("tracking and writing")
    contraction = procedure.contraction_table(rig, dyn, seed)
    launch = procedure.launch_table(rig, dyn, seed)
    return Session(rig, eff, seed, static, orifice, sofd, contraction, launch, dyn)


TRUTH_DIGITS = 10
"""truth.json's floats: significant digits (fixed formatting, so a seed gives fixed bytes)."""


def truth(session: Session) -> dict:
    """Every parameter, effect magnitude and hidden per-run value."""
    runs = session.dynamic.runs
    real = [j for j, k in enumerate(runs.kind) if k != "nominal"]
    h = session.dynamic.height_m
    per_run = {
        "kind": [runs.kind[j] for j in real],
        "setting": [runs.setting[j] for j in real],
        "trial": [runs.trial[j] for j in real],
        "sequence": [runs.sequence[j] for j in real],
        "angle_true_deg": [runs.angle_true_deg[j] for j in real],
        "device_area_mm2": [runs.device_area_m2[j] * 1e6 for j in real],
        "supply_kpa": [runs.supply_pa[j] * 1e-3 for j in real],
        "coulomb_n": [runs.coulomb_n[j] for j in real],
        "prestretch_mm": [runs.prestretch_m[j] * 1e3 for j in real],
        "tilt_friction": [runs.tilt_friction[j] for j in real],
        "fold_limit_mm": [runs.fold_limit_m[j] * 1e3 for j in real],
        "stiffness_scale": [float(session.dynamic.stiffness_scale[j]) for j in real],
        "primed_extension_mm": [float(session.dynamic.x0_m[j]) * 1e3 for j in real],
        "height_mm": [float(h[j]) * 1e3 if runs.kind[j] == "launch" else None for j in real],
    }
    return clean(
        {
            "truth_version": TRUTH_VERSION,
            "preset": session.rig.as_dict(),
            "effects": session.effects,
            "effect_units": {k: e.unit for k, e in fx.EFFECTS.items()},
            "seed": session.seed,
            "nominal_heights_mm": session.nominal_heights_mm(),
            "runs": per_run,
        },
        TRUTH_DIGITS,
    )


def readme(session: Session, preset_name: str) -> str:
    """README.md written into every bench dataset: it says plainly what is real."""
    eff = {k: v for k, v in session.effects.items() if v != 0.0}
    cmd = f"python -m host bench OUT --preset {preset_name} --seed {session.seed}"
    levels = session.rig.protocol.supply_levels_pa
    if levels:
        cmd += " --supply-kpa " + ",".join(f"{p / 1e3:g}" for p in levels)
    cmd += "".join(f" --effect {k}={v:g}" for k, v in eff.items())
    n_launch = len(session.launch["height_mm"])
    supply_text = (
        "each of " + ", ".join(f"{p / 1e3:g}" for p in levels) + " kPa (with the gauge reading)"
        if levels
        else "250 kPa"
    )
    lines = [
        "# Bench dataset (synthesized by the virtual bench)",
        "",
        "**None of this data was measured.** These files come from the virtual bench",
        "(`host bench`), a physics model of the paper's rig; there is no physical rig.",
        "",
        "Regenerate, byte for byte (OUT = this directory):",
        "",
        f"    {cmd}",
        "",
        "## Measured (real), and used here",
        "",
        "Only what is in `../shared/reference/`:",
        "",
        "- **Table I of the paper**: launch-height mean and sd at 0, 20, 40, 60, 80 and",
        "  100 % open. The bench's hidden parameters were tuned until its launches",
        "  reproduce it. `launch.csv` is *not* Table I: it holds synthetic launches.",
        "- **Rig constants** (`paper_facts.toml`): tube 12.77 mm OD, 1.59 mm wall, 70 mm",
        "  long; 26 g moving mass; 250 kPa priming; orifice meters 0.425 to 2.125 mm;",
        "  servo 0 to 160 deg at 1.6 deg per % open; SOFD effective area",
        "  (orifice-equivalent) about 8.5 mm2 at 64 deg and at most about 16 mm2;",
        "  960 fps tracking; 100 g payload. `rig.toml` carries these, and one",
        "  number the paper does not give: `plate_mass_g`, the bench's assumed plate",
        "  and linkage (60 g), written as a weighed value would be.",
        "",
        "## Synthesized (everything in the CSV files)",
        "",
        "| file | what the bench simulated |",
        "|---|---|",
        "| `static.csv` | displacement at held pressures 0 to 300 kPa, 3 trials, sensor noise |",
        "| `orifice_drop.csv` | steady pressure drop across the 8 orifice meters, 0 to 300 kPa |",
        "| `sofd_drop.csv` | the same through the SOFD at 0, 10, ..., 100 % open |",
        f"| `contraction.csv` | tracked strokes from {supply_text} at 960 fps (jitter, dropped "
        "frames), each orifice meter and each of the six SOFD settings |",
        f"| `launch.csv` | {n_launch} launches over the six SOFD settings, in session order "
        "(`sequence`), with the supply reading, the payload mass and the primed "
        "displacement tracked before each exhaust |",
        "| `truth.json` | every hidden parameter, each run's drawn scatter and the "
        "scatter-free heights; for tests only, the tools never read it |",
        "",
        "Hidden effects switched on: "
        + (", ".join(f"`{k}` = {v:g}" for k, v in eff.items()) if eff else "none")
        + ". Physics, noise, scatter and effects: `docs/BENCH.md`.",
        "",
        "## Launch heights against Table I",
        "",
        "| % open | paper mean / sd (mm) | this dataset mean / sd (mm) |",
        "|---|---|---|",
    ]
    la = session.launch
    per_deg = session.rig.sofd.deg_per_percent_open
    for percent, (mean, sd) in TABLE1_MM.items():
        h = la["height_mm"][np.isclose(la["angle_deg"], percent * per_deg)]
        ours = f"{h.mean():.1f} / {h.std(ddof=1):.1f}" if h.size >= 2 else "-"
        lines.append(f"| {percent:g} | {mean:.1f} / {sd:.1f} | {ours} |")
    lines.append("")
    return "\n".join(lines)


def _tables(session: Session) -> dict[str, list[writer.Column]]:
    s, o, d, c, la = (
        session.static,
        session.orifice_drop,
        session.sofd_drop,
        session.contraction,
        session.launch,
    )
    valve_names = np.where(c["valve"] == 0, "orifice", "sofd")
    return {
        "static.csv": [
            ("trial", s["trial"], "%d"),
            ("pressure_kpa", s["pressure_kpa"], "%.1f"),
            ("displacement_mm", s["displacement_mm"], "%.3f"),
        ],
        "orifice_drop.csv": [
            ("radius_mm", o["radius_mm"], "%.4f"),
            ("trial", o["trial"], "%d"),
            ("supply_kpa", o["supply_kpa"], "%.2f"),
            ("drop_kpa", o["drop_kpa"], "%.2f"),
        ],
        "sofd_drop.csv": [
            ("angle_deg", d["angle_deg"], "%.1f"),
            ("trial", d["trial"], "%d"),
            ("supply_kpa", d["supply_kpa"], "%.2f"),
            ("drop_kpa", d["drop_kpa"], "%.2f"),
        ],
        "contraction.csv": [
            ("valve", valve_names, "%s"),
            ("setting", c["setting"], "%.4f"),
            ("trial", c["trial"], "%d"),
            ("time_s", c["time_s"], "%.6f"),
            ("displacement_mm", c["displacement_mm"], "%.3f"),
            ("sequence", c["sequence"], "%d"),
            *([("supply_kpa", c["supply_kpa"], "%.2f")] if "supply_kpa" in c else []),
        ],
        "launch.csv": [
            ("angle_deg", la["angle_deg"], "%.1f"),
            ("trial", la["trial"], "%d"),
            ("height_mm", la["height_mm"], "%.2f"),
            ("sequence", la["sequence"], "%d"),
            ("supply_kpa", la["supply_kpa"], "%.2f"),
            ("payload_g", la["payload_g"], "%.1f"),
            ("primed_displacement_mm", la["primed_displacement_mm"], "%.3f"),
        ],
    }


def generate(
    out_dir: str | Path,
    preset: str | RigPreset = "paper",
    effects: Mapping[str, float] | None = None,
    seed: int = 0,
    trials: int | None = None,
    progress: bool = False,
    supply_kpa: list[float] | None = None,
) -> Session:
    """Simulate a session and write ``out_dir`` (dataset + truth.json) atomically."""
    start = time.perf_counter()

    def say(msg: str) -> None:
        if progress:
            print(f"host bench: {msg} ({time.perf_counter() - start:.1f} s)", file=sys.stderr)

    session = simulate_session(preset, effects, seed, trials, say, supply_kpa)
    text = json.dumps(truth(session), sort_keys=True, indent=1) + "\n"
    writer.write_dataset(
        out_dir,
        rig=rig_toml(session.rig),
        tables=_tables(session),
        extra_files={"truth.json": text, "README.md": readme(session, _preset_name(preset))},
    )
    say(f"wrote {out_dir}")
    return session
