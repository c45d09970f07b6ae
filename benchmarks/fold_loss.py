"""What the folding wall's loss buys: the dynamic model with and without it, paired.

Usage: python benchmarks/fold_loss.py [--worlds N] [--seed S] [--datasets DIR,DIR]
           [--refit-angle DEG] [--jobs J]

Not a test: it prints figures (docs/DYNAMIC_MODEL.md, "The folding loss"). The
foreign null worlds are the ones ``benchmarks/foreign_worlds.py --worlds N --effects
none --seed S`` draws (``host bench --world random``), then each extra dataset
(default data/foreign/null-a and data/reference). Each dataset is fitted twice in
the same run with ``fit_multistart``, the base fit of ``host diagnose``: as the model
is (the folded wall's structure chosen by the data: lossless, or lossy on strong
evidence), and with ``buckled_damping_n_s_per_m`` held at 0 (the model before the term).

Per dataset: the contraction RMSE; the launch error with each angle held out as the
gain table holds it out (the refit walked from the full fit, host/diagnose/crossval.py;
mean, off the end stop, max, per angle); and, with ``--refit-angle``, that angle's
launches held out by a real refit (a joint polish from the full fit without them), to
check the walked figure where it moves (benchmarks/held_out_check.py does every angle).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import host  # noqa: E402,F401  first: BLAS single-threaded before numpy's users load
from host.jobs import run_all  # noqa: E402

VARIANTS = ("without the loss", "with the loss")
LOSS = "buckled_damping_n_s_per_m"


def fit_one(path: str, variant: str, refit_angle: float | None) -> dict[str, Any]:
    """Fit one variant to one dataset; the figures this prints."""
    from host.dataset import load_dataset
    from host.diagnose.gain import held_out_heights_m, launch_errors
    from host.models.dynamic.characterisation import characterise
    from host.models.dynamic.fitting import fit, fit_multistart
    from host.models.dynamic.model import DynamicModel
    from host.models.dynamic.residuals import Selection

    ds = load_dataset(path)
    model = DynamicModel(characterise(ds))
    if variant == VARIANTS[0]:
        model = model.pinned_at(LOSS, 0.0)
    res = fit_multistart(model)
    out: dict[str, Any] = {
        "dataset": path,
        "variant": variant,
        "rmse_mm": 1e3 * res.contraction_rmse_m(),
        "loss_n_s_per_m": res.value(LOSS),
        "structure": "lossless" if LOSS in dict(res.model.pinned) else "lossy",
        "moving_mass_g": 1e3 * res.value("moving_mass_kg"),
    }
    la = ds.launch
    if la is None:
        return out
    walked = held_out_heights_m(res)
    held = launch_errors(la.height_m, la.angle_deg, walked, ds.rig.servo_min_deg)
    out.update(
        mean=held["mean_abs_percent"],
        off_stop=held["mean_abs_percent_off_end_stop"],
        max=held["max_abs_percent"],
        by_angle=[(r["angle_deg"], r["error_percent"]) for r in held["by_angle"]],
    )
    if refit_angle is not None and np.any(la.angle_deg == refit_angle):
        out_k = la.angle_deg == refit_angle
        sel = Selection.all(model)
        refit = fit(model, theta0=res.theta, selection=Selection(sel.trials, sel.launches & ~out_k),
                    staged=False, max_nfev=60)  # fmt: skip
        measured = float(np.mean(la.height_m[out_k]))
        out["refit"] = {
            "angle_deg": refit_angle,
            "measured_mm": 1e3 * measured,
            "walked_mm": 1e3 * float(np.mean(walked[out_k])),
            "refit_mm": 1e3 * float(np.mean(refit.prediction.height_m[out_k])),
        }
    return out


def _row(r: dict[str, Any]) -> str:
    text = (
        f"  {r['variant']:17s} {r['structure']:8s} contraction RMSE {r['rmse_mm']:.3f} mm,"
        f" loss {r['loss_n_s_per_m']:.2f} N s/m, moving mass {r['moving_mass_g']:.1f} g"
    )
    if "mean" in r:
        off = r["off_stop"]
        text += (f"; held out {r['mean']:.2f} % mean, "
                 + (f"{off:.2f} % off the end stop, " if off is not None else "")
                 + f"{r['max']:.1f} % max; by angle "
                 + " ".join(f"{a:g}:{e:+.1f}" for a, e in r["by_angle"]))  # fmt: skip
    if "refit" in r:
        f = r["refit"]
        text += (f"\n{'':19s}{f['angle_deg']:g} deg held out: measured {f['measured_mm']:.1f} mm,"
                 f" walked {f['walked_mm']:.1f} mm, refit {f['refit_mm']:.1f} mm")  # fmt: skip
    return text


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    from foreign_worlds import add_dataset_arguments, fitted_datasets

    add_dataset_arguments(ap)
    ap.add_argument("--refit-angle", type=float, default=None, metavar="DEG")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()

    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="fold-loss-") as work:
        paths = fitted_datasets(Path(work), args)
        tasks = [(fit_one, (p, v, args.refit_angle), {}) for p in paths for v in VARIANTS]
        results = run_all(tasks, args.jobs)
    for path in paths:
        print(Path(path).name)
        for r in results:
            if r["dataset"] == path:
                print(_row(r))
    worlds = [p for p in paths if Path(p).name.startswith("world-")]
    for v in VARIANTS:
        rows = [r for r in results if r["variant"] == v and r["dataset"] in worlds]
        if rows:
            offs = [r["off_stop"] for r in rows if r.get("off_stop") is not None]
            print(f"{len(rows)} worlds, {v}: contraction RMSE "
                  f"{np.mean([r['rmse_mm'] for r in rows]):.2f} mm, held out "
                  f"{np.mean([r['mean'] for r in rows]):.2f} % mean, "
                  f"{np.mean(offs):.2f} % off the end stop")  # fmt: skip
    print(f"{time.perf_counter() - t0:.0f} s wall")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
