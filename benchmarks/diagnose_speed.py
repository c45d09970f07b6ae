"""Where a diagnosis spends its time, stage by stage, on the fast path and the reference path.

Not a test: it prints figures. Each (dataset, path) pair runs in a fresh process
(``host diagnose``'s library step, report included), so BLAS threads and
imports are those of a user's run. Per stage: wall time, CPU time (this
process and its worker processes) and the model predictions it made (counted on
the reference path, where every prediction is made in one process; the fast
path makes the same ones, elsewhere). Then the speed-up of each stage and of
the whole diagnosis, measured in the same run, and a check that both paths
report the same figures.

Paths:
  reference  the previous release: one process, a multi-threaded BLAS (one
             thread per CPU, its default), one kernel thread
  serial     this release's arithmetic on one process: BLAS single-threaded,
             one kernel thread, ``--jobs 1`` (the figures of ``fast``, bit for bit)
  fast       this release's defaults: ``--jobs`` worker processes (default one
             per CPU), BLAS single-threaded, the kernel's runs split over threads
             outside the workers
  baseline   ``fast``'s settings on the code of git revision ``--baseline REV``
             (checked out into a temporary worktree and imported from there), so a
             change's speed-up is measured against the code it replaces in one run;
             a change that keeps the arithmetic must give ``fast``'s figures

A threaded BLAS sums in an order that depends on its thread count, and the
dynamic fit's flat directions turn that into other figures; ``reference`` and
``fast`` can therefore differ where ``serial`` and ``fast`` may not.

Datasets (made in a temporary folder unless a path is given): ``reference``
(data/reference), ``null`` (the preset bench, seed 1, 4 trials, nothing hidden),
``effect`` (the preset bench, seed 1242, a 1.38 deg/launch rack drift, 4 trials),
``foreign`` (a foreign world, seed 1), or any dataset directory.

    python benchmarks/diagnose_speed.py [--datasets reference,null,effect]
                                        [--paths reference,serial,fast] [--baseline REV]
                                        [--jobs N] [--max-causes N] [--calibrate]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STAGES = (
    "paper fit",
    "base fit (multistart)",
    "screening",
    "candidate fits",
    "cross-validation",
    "profile intervals",
    "gain",
    "report",
)
BENCH_DATASETS = {
    "null": ("--seed", "1", "--trials", "4"),
    "effect": ("--seed", "1242", "--trials", "4", "--effect", "rack_drift=1.38"),
    "foreign": ("--world", "random", "--seed", "1"),
}


def child(dataset: str, out: Path, jobs: int, max_causes: int, calibrate: bool) -> None:
    """One run in this process: instrument the stages, diagnose, write the figures."""
    import host.diagnose.causes as causes_mod
    import host.diagnose.report as report_mod
    import host.diagnose.run as run
    import host.diagnose.selection as selection
    from host.jobs import cpu_seconds
    from host.models.dynamic.model import DynamicModel

    stats = {s: {"wall_s": 0.0, "cpu_s": 0.0, "predicts": 0, "calls": 0} for s in STAGES}
    stats["candidate fits"]["rounds"] = []
    active: list[str] = []
    counter = {"n": 0}
    predict = DynamicModel.predict

    def counted(self, *a, **k):
        counter["n"] += 1
        return predict(self, *a, **k)

    DynamicModel.predict = counted  # type: ignore[method-assign]

    def timed(module, name: str, stage: str) -> None:
        fn = getattr(module, name)

        def wrapper(*a, **k):
            if active:  # nested inside another stage: counted there
                return fn(*a, **k)
            active.append(stage)
            t0, c0, p0 = time.perf_counter(), cpu_seconds(), counter["n"]
            try:
                return fn(*a, **k)
            finally:
                active.pop()
                e = stats[stage]
                e["wall_s"] += time.perf_counter() - t0
                e["cpu_s"] += cpu_seconds() - c0
                e["predicts"] += counter["n"] - p0
                e["calls"] += 1
                if stage == "candidate fits":
                    e["rounds"].append(round(time.perf_counter() - t0, 2))

        setattr(module, name, wrapper)

    timed(run, "_paper_fit", "paper fit")
    timed(run, "fit_multistart", "base fit (multistart)")
    timed(selection, "score", "screening")
    timed(selection, "run_all", "candidate fits")
    timed(selection, "cv_score", "cross-validation")
    timed(selection, "_nested_cv", "cross-validation")
    timed(causes_mod, "profile_ci95", "profile intervals")
    timed(run.gain, "gain_report", "gain")
    timed(report_mod, "write", "report")
    result: dict = {"stages": stats, "jobs": jobs}
    with tempfile.TemporaryDirectory() as tmp:
        t0, c0 = time.perf_counter(), cpu_seconds()
        diag = run.diagnose_dataset(dataset, Path(tmp) / "diagnosis", jobs=jobs)
        result["total"] = {"wall_s": time.perf_counter() - t0, "cpu_s": cpu_seconds() - c0}
        result["predicts"] = counter["n"]
    result["figures"] = figures(diag.doc)
    if calibrate:
        from host.calibrate.run import calibrate as calibrate_step

        with tempfile.TemporaryDirectory() as tmp:
            t0, c0 = time.perf_counter(), cpu_seconds()
            calibrate_step(dataset, Path(tmp) / "calibration.json")
            result["calibrate"] = {"wall_s": time.perf_counter() - t0, "cpu_s": cpu_seconds() - c0}
    out.write_text(json.dumps(result))


def figures(doc: dict) -> dict:
    """What the diagnosis reports, at the precision report.md prints it."""

    def r(v, nd=2):
        return None if v is None else round(float(v), nd)

    causes = [
        {
            "name": c["name"],
            "accepted": c["accepted"],
            "magnitude": r(c["magnitude"], 3),
            "ci95": None if c["ci95"] is None else [r(x, 3) for x in c["ci95"]],
            "delta_bic": r(c["evidence"].get("delta_bic"), 1),
            "held_out": r(c["evidence"].get("held_out_error_removed_percent"), 1),
        }
        for c in doc["causes"]
    ]
    gain = {
        k: {
            "launch_mean": r(v.get("launch", {}).get("mean_abs_percent"), 1),
            "launch_max": r(v.get("launch", {}).get("max_abs_percent"), 1),
            "contraction_rmse_mm": r(v.get("contraction_rmse_mm"), 2),
        }
        for k, v in doc["gain"].items()
        if isinstance(v, dict) and "contraction_rmse_mm" in v
    }
    return {"accepted": doc["accepted"], "causes": causes, "gain": gain}


def make_dataset(name: str, tmp: Path) -> Path:
    if name == "reference":
        return ROOT / "data" / "reference"
    if name in BENCH_DATASETS:
        out = tmp / name
        argv = [sys.executable, "-m", "host", "bench", str(out), "--quiet", *BENCH_DATASETS[name]]
        subprocess.run(argv, cwd=ROOT, check=True, capture_output=True)
        return out
    return Path(name)


def baseline_tree(rev: str, tmp: Path) -> Path:
    """The project at git revision ``rev``, checked out (detached) under ``tmp``."""
    tree = tmp / "baseline"
    subprocess.run(
        ["git", "worktree", "add", "--detach", "--quiet", str(tree), rev],
        cwd=ROOT, check=True, capture_output=True,
    )  # fmt: skip
    return tree


def run_child(
    dataset: Path,
    path: str,
    jobs: int,
    args: argparse.Namespace,
    tmp: Path,
    tree: Path | None = None,
) -> dict:
    env = dict(os.environ)
    if path == "baseline":  # fast's settings, the baseline's code first on the path
        assert tree is not None
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(tree), env.get("PYTHONPATH")]))
    cpus = str(os.cpu_count() or 1)
    if path == "reference":  # the previous release: threaded BLAS (its default), one process
        env.update(OPENBLAS_NUM_THREADS=cpus, OMP_NUM_THREADS=cpus, MKL_NUM_THREADS=cpus)
        env["IPAM_KERNEL_THREADS"] = "1"
        jobs = 1
    elif path == "serial":
        for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            env.pop(var, None)
        env["IPAM_KERNEL_THREADS"] = "1"
        jobs = 1
    else:
        for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            env.pop(var, None)
    out = tmp / f"{dataset.name}-{path}.json"
    argv = [sys.executable, __file__, "--child", str(dataset), "--out", str(out)]
    argv += ["--jobs", str(jobs), "--max-causes", str(args.max_causes)]
    if args.calibrate:
        argv.append("--calibrate")
    subprocess.run(argv, cwd=ROOT, env=env, check=True)
    return json.loads(out.read_text())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--datasets", default="reference,null,effect")
    parser.add_argument("--paths", default="reference,serial,fast")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--max-causes", type=int, default=3)
    parser.add_argument("--calibrate", action="store_true", help="also time one calibration")
    parser.add_argument(
        "--baseline", default="HEAD", help="git revision of the baseline path (default HEAD)"
    )
    parser.add_argument("--child", help=argparse.SUPPRESS)
    parser.add_argument("--out", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.child, Path(args.out), args.jobs, args.max_causes, args.calibrate)
        return 0
    paths = args.paths.split(",")
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        tree = baseline_tree(args.baseline, tmp) if "baseline" in paths else None
        try:
            for name in args.datasets.split(","):
                dataset = make_dataset(name, tmp)
                runs = {p: run_child(dataset, p, args.jobs, args, tmp, tree) for p in paths}
                report(name, runs, paths)
        finally:
            if tree is not None:
                subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT,
                               check=False, capture_output=True)  # fmt: skip
    return 0


def report(name: str, runs: dict[str, dict], paths: list[str]) -> None:
    print(f"\n== {name} ({os.cpu_count()} CPUs; fast path --jobs {runs[paths[-1]]['jobs']})")
    head = f"{'stage':24s}" + "".join(f"{p + ' wall':>16s}{p + ' cpu':>14s}" for p in paths)
    head += f"{'predicts':>10s}" + (f"{'speed-up':>10s}" if len(paths) > 1 else "")
    print(head)
    ref = runs[paths[0]]
    for stage in STAGES:
        row = f"{stage:24s}"
        for p in paths:
            s = runs[p]["stages"][stage]
            row += f"{s['wall_s']:14.2f} s{s['cpu_s']:12.2f} s"
        row += f"{ref['stages'][stage]['predicts']:10d}"
        if len(paths) > 1:
            w0, w1 = ref["stages"][stage]["wall_s"], runs[paths[-1]]["stages"][stage]["wall_s"]
            row += f"{w0 / w1:9.1f}x" if w1 > 0.005 else f"{'-':>10s}"
        print(row)
    for p in paths:
        rounds = runs[p]["stages"]["candidate fits"]["rounds"]
        print(f"  {p}: selection rounds' candidate fits (wall s): {rounds}")
    total = f"{'total':24s}"
    for p in paths:
        t = runs[p]["total"]
        total += f"{t['wall_s']:14.2f} s{t['cpu_s']:12.2f} s"
    total += f"{ref['predicts']:10d}"
    if len(paths) > 1:
        total += f"{ref['total']['wall_s'] / runs[paths[-1]]['total']['wall_s']:9.1f}x"
    print(total)
    if "calibrate" in ref:
        cal = "  one dynamic calibration: " + ", ".join(
            f"{p} {runs[p]['calibrate']['wall_s']:.2f} s wall / "
            f"{runs[p]['calibrate']['cpu_s']:.2f} s cpu"
            for p in paths
        )
        print(cal)
    for a in paths:
        for b in paths[paths.index(a) + 1 :]:
            same = runs[a]["figures"] == runs[b]["figures"]
            print(f"  figures at report precision, {a} = {b}: {'yes' if same else 'NO'}")
            if not same:
                for p in (a, b):
                    print(f"    {p}: {json.dumps(runs[p]['figures'])}")
    print(f"  named: {ref['figures']['accepted'] or 'none'}")


if __name__ == "__main__":
    sys.exit(main())
