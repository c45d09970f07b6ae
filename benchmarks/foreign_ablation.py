"""Which foreign physics breaks the dynamic model where: switch one axis off and refit.

Usage: python benchmarks/foreign_ablation.py [--worlds N] [--seed S] [--seeds A,B,...]
           [--axes reseat,stiction,...] [--jobs 2] [--keep DIR]

A foreign null world (``host bench --world random --seed K``, the same draws as
``benchmarks/foreign_worlds.py --effects none``) is made again with one structural
axis of its physics switched off (``--axes``, each written below as the change
to the world's parameters), everything else, its random streams included, as drawn.
Each version is fitted with the dynamic model (``fit_multistart``, the base model a
diagnosis starts from) and scored by its launch error with each angle held out
(``host.diagnose.gain``), per angle, in-sample beside it, and by the mean residual
of the launches' tracked primed displacement (a pre-stretch's evidence). An axis whose
removal takes an error away is physics the model lacks or cannot identify there.

The world's truth is what this script edits; the model only ever sees the
dataset written from it. Switching an axis off changes the data too (a slower
stroke, another seat of the gate), so the measured heights are printed beside
the errors; a version that fails the worlds' realism check is replaced by the
seed's next draw, another world, and is marked REDRAWN. A measurement, not a test:
figures in docs/DIAGNOSE.md and docs/DYNAMIC_MODEL.md.
"""

from __future__ import annotations

import argparse
import dataclasses as dc
import json
import os
import sys
import tempfile
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import host  # noqa: E402,F401  first: BLAS single-threaded before numpy's users load
from host.models.dynamic.integrate import KERNEL_THREADS_ENV  # noqa: E402
from host.worlds.world import World  # noqa: E402

Ablation = Callable[[World], World]


def _gate_reseat(w: World) -> World:
    return dc.replace(w, gate=dc.replace(w.gate, gap_scatter=0.0, gap_scatter_stop=0.0))


def _servo(w: World) -> World:
    g = dc.replace(w.gate, backlash_deg=0.0, dead_band_deg=0.05, hunt_deg=0.0, overshoot=0.0)
    return dc.replace(w, gate=g)


def _stiction(w: World) -> World:
    return dc.replace(w, guide=dc.replace(w.guide, static_ratio=1.0, coulomb_scatter=0.0))


def _visco(w: World) -> World:
    return dc.replace(w, latex=dc.replace(w.latex, prony_g1=0.0, prony_g2=0.0))


def _hysteresis(w: World) -> World:
    return dc.replace(w, latex=dc.replace(w.latex, hyst_fraction=0.0, hyst_force_n=0.0))


def _plumbing(w: World) -> World:
    wide = 5e-4  # 500 mm2: no restriction against a few-mm2 device
    p = dc.replace(w.pneumatics, join1_area_m2=wide, join2_area_m2=wide, port_area_m2=wide)
    return dc.replace(w, pneumatics=p)


def _tilt(w: World) -> World:
    return dc.replace(w, linkage=dc.replace(w.linkage, tilt_max=0.0))


def _fold(w: World) -> World:
    # the folded wall without its creasing loss; the plateau and the contact as drawn
    return dc.replace(w, latex=dc.replace(w.latex, buckle_damping_n_s_per_m=0.0))


def _adiabatic(w: World) -> World:
    # no wall heat exchange: the gas expands adiabatically, which the model's
    # polytropic law holds exactly at n = 1.4
    return dc.replace(w, pneumatics=dc.replace(w.pneumatics, heat_scale=1e-9))


def _valve(w: World) -> World:
    p = dc.replace(w.pneumatics, valve_dead_s=0.0, valve_open_s=1e-3)
    return dc.replace(w, pneumatics=p)


def _cd_slope(w: World) -> World:
    return dc.replace(w, pneumatics=dc.replace(w.pneumatics, cd_slope=0.0))


def _camera(w: World) -> World:
    c = dc.replace(
        w.camera, rate_error=0.0, jitter_m=0.0, blur_jitter=0.0, drop_prob=0.0,
        marker_offset_m=0.0, scale_error=0.0,
    )  # fmt: skip
    return dc.replace(w, camera=c)


AXES: dict[str, tuple[str, Ablation]] = {
    "reseat": ("the gate re-seats with no scatter (held or on its end stop)", _gate_reseat),
    "servo": ("no dead band, backlash, hunting or overshoot of the servo", _servo),
    "stiction": ("the guide's static friction equals its sliding friction", _stiction),
    "visco": ("the latex has no viscoelastic relaxation (Prony terms off)", _visco),
    "hysteresis": ("the latex has no rate-independent hysteresis", _hysteresis),
    "plumbing": ("end fitting, hose join and valve port wide open", _plumbing),
    "tilt": ("the payload sits centred: no tilt friction on the plate's guide", _tilt),
    "fold": ("the folding wall loses nothing (no viscous loss past rest length)", _fold),
    "adiabatic": ("no wall heat exchange (the gas expands adiabatically)", _adiabatic),
    "valve": ("the 3/2 valve opens at once (no dead time, 1 ms spool travel)", _valve),
    "cd_slope": ("orifice discharge coefficients independent of the pressure ratio", _cd_slope),
    "camera": (
        "an ideal camera: true frame rate, no jitter, drops, offset or scale error",
        _camera,
    ),
}
"""Each axis: what switching it off means, and the change to the world."""


def run_one(seed: int, axis: str, work: str) -> dict[str, Any]:
    """Make world ``seed`` with ``axis`` off ("none": as drawn), fit it, score it."""
    import host.worlds.lab as lab
    from host.dataset import load_dataset
    from host.diagnose.gain import held_out_heights_m, launch_errors
    from host.models.dynamic.characterisation import characterise
    from host.models.dynamic.fitting import fit_multistart
    from host.models.dynamic.model import DynamicModel

    original = lab.draw
    if axis != "none":
        change = AXES[axis][1]
        lab.draw = lambda s, attempt=0: change(original(s, attempt))
    out = Path(work) / f"{seed}-{axis}"
    try:
        lab.generate(out, seed)
    finally:
        lab.draw = original
    ds = load_dataset(out)
    assert ds.launch is not None
    # a version the realism check refuses is replaced by the seed's next draw, another
    # world: the attempt says which one was scored
    attempt = json.loads((out / "truth.json").read_text())["world"]["attempt"]
    fit = fit_multistart(DynamicModel(characterise(ds)))
    stop = ds.rig.servo_min_deg
    held = launch_errors(ds.launch.height_m, ds.launch.angle_deg, held_out_heights_m(fit))
    fitted = launch_errors(ds.launch.height_m, ds.launch.angle_deg, fit.prediction.height_m)
    # the contractions' misfit, and what the base parameters absorb of it: the moving
    # mass against the world's (cap, housing and marker) and the dead volume against
    # the gas the world holds outside the tube's bore
    truth = json.loads((out / "truth.json").read_text())["world"]
    pn = truth["pneumatics"]
    outside_m3 = pn["cap_volume_m3"] + pn["hose_volume_m3"] + pn["valve_volume_m3"]

    # the launches' tracked primed displacement against the model's (a pre-stretch's
    # evidence): the mean residual, model - measured, where the rig records it
    measured = ds.launch.primed_m
    simulated = fit.prediction.launch_x0_m
    seen = np.isfinite(measured)
    primed_mm = (
        float(1e3 * np.mean(simulated[seen] - measured[seen]))
        if simulated is not None and seen.any()
        else np.nan
    )

    def at(rows: list[dict], end_stop: bool) -> list[float]:
        return [abs(r["error_percent"]) for r in rows if (r["angle_deg"] == stop) == end_stop]

    return {
        "seed": seed,
        "axis": axis,
        "held_mean": held["mean_abs_percent"],
        "held_open": float(np.mean(at(held["by_angle"], False))),
        "held_stop": float(np.mean(at(held["by_angle"], True) or [np.nan])),
        "fitted_stop": float(np.mean(at(fitted["by_angle"], True) or [np.nan])),
        "stop_mm": next(
            (r["measured_mm"] for r in held["by_angle"] if r["angle_deg"] == stop), np.nan
        ),
        "held_by_angle": [round(r["error_percent"], 1) for r in held["by_angle"]],
        "primed_mm": primed_mm,
        "contraction_rmse_mm": 1e3 * fit.contraction_rmse_m(),
        "mass_ratio": fit.value("moving_mass_kg") / truth["guide"]["cap_mass_kg"],
        "dead_ratio": fit.value("dead_volume_m3") / outside_m3,
        "attempt": attempt,
    }


def _mean_of_finite(values: list[float]) -> float:
    """Mean over the finite values (a world without primed readings has none): NaN if none."""
    finite = [v for v in values if np.isfinite(v)]
    return float(np.mean(finite)) if finite else float("nan")


def _row(r: dict[str, Any], attempt: int) -> str:
    redrawn = f" REDRAWN (attempt {r['attempt']}, another world)" if r["attempt"] != attempt else ""
    return (
        f"  {r['axis']:11s}{redrawn} held out {r['held_mean']:6.1f} % "
        f"(off the stop {r['held_open']:5.1f} %,"
        f" at the stop {r['held_stop']:6.1f} %; fitted at the stop {r['fitted_stop']:6.1f} %);"
        f" end-stop height {r['stop_mm']:6.1f} mm; launch primed, model - measured "
        f"{r['primed_mm']:+.2f} mm; by angle {r['held_by_angle']}; contraction RMSE "
        f"{r['contraction_rmse_mm']:.2f} mm, fitted / true moving mass {r['mass_ratio']:.2f},"
        f" dead volume / gas outside the bore {r['dead_ratio']:.2f}"
    )


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--worlds", type=int, default=4, help="null worlds (default 4)")
    ap.add_argument("--seed", type=int, default=2027, help="draws them, as foreign_worlds.py")
    ap.add_argument("--seeds", default=None, help="world seeds instead of a draw: A,B,...")
    ap.add_argument("--axes", default=",".join(AXES), help=f"of {', '.join(AXES)}")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument(
        "--keep", type=Path, default=None, metavar="DIR",
        help="keep the datasets in DIR (DIR/<seed>-<axis>), to diagnose them with host diagnose",
    )  # fmt: skip
    args = ap.parse_args()
    axes = [a.strip() for a in args.axes.split(",") if a.strip()]
    unknown = [a for a in axes if a not in AXES]
    if unknown:
        ap.error(f"unknown axis {unknown}; valid: {', '.join(AXES)}")
    if args.seeds:
        seeds = [int(s) for s in args.seeds.split(",")]
    else:
        from foreign_worlds import tasks_for

        seeds = [t["seed"] for t in tasks_for(["none"], args.worlds, args.seed)]
    # the fits run one per process: a kernel thread each would only contend
    os.environ.setdefault(KERNEL_THREADS_ENV, "1")
    print("axes switched off, one at a time:")
    for a in axes:
        print(f"  {a:11s} {AXES[a][0]}")
    t0 = time.perf_counter()
    tasks = [(s, a) for s in seeds for a in ("none", *axes)]
    with (
        tempfile.TemporaryDirectory(prefix="foreign-ablation-") as scratch,
        ProcessPoolExecutor(max_workers=max(args.jobs, 1)) as pool,
    ):
        work = str(args.keep) if args.keep else scratch
        Path(work).mkdir(parents=True, exist_ok=True)
        futures = [pool.submit(run_one, s, a, work) for s, a in tasks]
        results = [f.result() for f in futures]
    for seed in seeds:
        print(f"\nworld {seed}:")
        drawn = next(r["attempt"] for r in results if r["seed"] == seed and r["axis"] == "none")
        for r in results:
            if r["seed"] == seed:
                print(_row(r, drawn))
    print(
        f"\nmean over {len(seeds)} worlds, redrawn versions left out "
        f"({time.perf_counter() - t0:.0f} s wall):"
    )
    first = {r["seed"]: r["attempt"] for r in results if r["axis"] == "none"}
    for axis in ("none", *axes):
        rows = [r for r in results if r["axis"] == axis and r["attempt"] == first[r["seed"]]]
        if not rows:
            continue
        keys = (
            "held_mean", "held_open", "held_stop", "fitted_stop", "primed_mm",
            "contraction_rmse_mm", "mass_ratio", "dead_ratio",
        )  # fmt: skip
        mean = {k: _mean_of_finite([r[k] for r in rows]) for k in keys}
        print(
            f"  {axis:11s} held out {mean['held_mean']:6.1f} % (off the stop "
            f"{mean['held_open']:5.1f} %, at the stop {mean['held_stop']:6.1f} %; fitted at the "
            f"stop {mean['fitted_stop']:6.1f} %; launch primed {mean['primed_mm']:+.2f} mm;"
            f" contraction RMSE {mean['contraction_rmse_mm']:.2f} mm, moving mass x"
            f"{mean['mass_ratio']:.2f}, dead volume x{mean['dead_ratio']:.2f})"
        )
    print("\n" + json.dumps(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
