"""Can any bench world consistent with the paper's facts show the paper's error pattern?

Usage: python benchmarks/paper_pattern_worlds.py [--worlds all|NAME,...] [--seed 0]

On the real rig (Table I) the paper model over-predicts at 0-20 % open and
under-predicts at 40-100 %. On the bench's reference data it under-predicts
everywhere. This script asks whether that is a choice of the bench preset or
forced by the paper's published facts. Each *world* changes one assumed or
tuned parameter of the paper preset (plate mass, the gas's polytropic index,
the tube's modulus, the solenoid's exhaust port, the guide friction). For each
world the gas (dead) volume is then re-fitted by bisection so that the bench's
scatter-free launch at 64 deg, where the SOFD passes the paper's 8.51 mm2
(40 % open, a published figure), flies Table I's 114.2 mm. With that volume the
script prints

* the bench's scatter-free heights at the six Table I openings against Table I,
* the gas spring's stiffness n p A^2 / V beside the tube's p A / stroke
  (the paper's "air spring" explanation of the low-opening error needs it to
  matter),
* and, on a dataset the bench writes for that world, the paper model's
  (model - measured) / measured at each opening, fitted by ``host calibrate``
  in a separate process (the bench and the model never share a process).

It measures; it asserts nothing. docs/DIAGNOSE.md ("Known limits") quotes it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from host.bench import generate, get_preset
from host.bench.plant import nominal_height_mm
from host.bench.preset import TABLE1_MM, RigPreset
from host.bench.tube import static_extension_m
from host.constants import P_ATM_PA

EXAMPLE_ANGLE_DEG = 64.0  # paper: 40 % open, 8.5135 mm2 effective
EXAMPLE_HEIGHT_MM = TABLE1_MM[40.0][0]
VOLUME_BRACKET_M3 = (0.5e-6, 120e-6)


def _with(section: str, **values: float) -> Callable[[RigPreset], RigPreset]:
    def change(rig: RigPreset) -> RigPreset:
        part = dataclasses.replace(getattr(rig, section), **values)
        return dataclasses.replace(rig, **{section: part})

    return change


def _friction(scale: float) -> Callable[[RigPreset], RigPreset]:
    def change(rig: RigPreset) -> RigPreset:
        g = rig.guide
        guide = dataclasses.replace(
            g, viscous_n_s_per_m=g.viscous_n_s_per_m * scale, coulomb_n=g.coulomb_n * scale
        )
        return dataclasses.replace(rig, guide=guide)

    return change


_PAPER = get_preset("paper")
WORLDS: dict[str, Callable[[RigPreset], RigPreset]] = {
    "preset": lambda rig: rig,
    "plate 30 g": _with("catapult", plate_kg=0.030),
    "plate 120 g": _with("catapult", plate_kg=0.120),
    "isothermal gas": _with("chamber", polytropic_index=1.0),
    "adiabatic gas": _with("chamber", polytropic_index=1.4),
    "tube modulus -15 %": _with("tube", shear_modulus_pa=0.85 * _PAPER.tube.shear_modulus_pa),
    "tube modulus +15 %": _with("tube", shear_modulus_pa=1.15 * _PAPER.tube.shear_modulus_pa),
    "solenoid port 15 mm2": _with("chamber", valve_area_m2=15e-6),
    "guide friction x3": _friction(3.0),
}


def with_volume(rig: RigPreset, volume_m3: float) -> RigPreset:
    return dataclasses.replace(
        rig, chamber=dataclasses.replace(rig.chamber, dead_volume_m3=volume_m3)
    )


def fit_volume_m3(rig: RigPreset) -> float | None:
    """The dead volume at which the 40 % launch flies Table I's height (bisection;
    the height falls as the volume grows). None if the bracket does not hold it."""
    lo, hi = VOLUME_BRACKET_M3

    def excess(v: float) -> float:
        return nominal_height_mm(EXAMPLE_ANGLE_DEG, with_volume(rig, v)) - EXAMPLE_HEIGHT_MM

    if excess(lo) < 0 or excess(hi) > 0:
        return None
    for _ in range(22):
        mid = (lo * hi) ** 0.5
        lo, hi = (mid, hi) if excess(mid) > 0 else (lo, mid)
    return (lo * hi) ** 0.5


def stiffness_ratio(rig: RigPreset) -> float:
    """Gas spring n p A^2 / V_total at the supply pressure over the tube's p A / x0,
    x0 the unloaded primed extension of the bench's static law."""
    area = rig.tube.bore_area_m2
    x0 = float(static_extension_m(rig.tube, np.array(rig.supply.pressure_pa * area)))
    volume = rig.chamber.dead_volume_m3 + area * (rig.tube.rest_length_m + x0)
    p_abs = rig.supply.pressure_pa + P_ATM_PA
    k_gas = rig.chamber.polytropic_index * p_abs * area**2 / volume
    k_tube = rig.supply.pressure_pa * area / x0
    return k_gas / k_tube


def paper_model_errors(rig: RigPreset, seed: int, tmp: Path, tag: str) -> list[dict]:
    out = tmp / tag
    generate(out, preset=rig, seed=seed)
    cal = tmp / f"{tag}.json"
    subprocess.run(
        [sys.executable, "-m", "host", "calibrate", str(out), "-o", str(cal)],
        check=True,
        capture_output=True,
    )
    return json.loads(cal.read_text())["launch_table"]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", default="all", help="comma-separated names, or all")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    names = list(WORLDS) if args.worlds == "all" else args.worlds.split(",")
    unknown = [n for n in names if n not in WORLDS]
    if unknown:
        print(f"unknown world(s) {unknown}; known: {list(WORLDS)}", file=sys.stderr)
        return 2
    angles = [p * _PAPER.sofd.deg_per_percent_open for p in sorted(TABLE1_MM)]
    table = [TABLE1_MM[p][0] for p in sorted(TABLE1_MM)]
    print("Table I mm      " + " ".join(f"{h:6.1f}" for h in table))
    with tempfile.TemporaryDirectory() as tmp:
        for i, name in enumerate(names):
            world = WORLDS[name](_PAPER)
            volume = fit_volume_m3(world)
            if volume is None:
                print(f"{name}: no dead volume in {VOLUME_BRACKET_M3} m3 flies 40 % at Table I")
                continue
            world = with_volume(world, volume)
            bench = nominal_height_mm(angles, world)
            rows = paper_model_errors(world, args.seed, Path(tmp), f"w{i}")
            err = [(r["predicted_mm"] - r["measured_mean_mm"]) / r["measured_mean_mm"] * 100
                   for r in rows]  # fmt: skip
            low_over = all(e > 0 for e in err[:2])
            high_under = all(e < 0 for e in err[2:])
            print(f"{name}: dead volume {volume * 1e6:.1f} mL, gas/tube stiffness "
                  f"{stiffness_ratio(world):.2f}")  # fmt: skip
            print("  bench mm      " + " ".join(f"{h:6.1f}" for h in bench))
            print("  paper model % " + " ".join(f"{e:+6.0f}" for e in err)
                  + f"   over at 0-20 %: {low_over}, under at 40-100 %: {high_under}")  # fmt: skip
            sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
