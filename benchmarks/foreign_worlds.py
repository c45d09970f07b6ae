"""The diagnosis on foreign worlds: confusion, false positives, coverage, launch error.

Usage: python benchmarks/foreign_worlds.py --worlds N --jobs 2
           [--effects all|none|NAME,...] [--seed S] [--keep DIR] [--timeout S]
           [--no-exhaust-drop]
       python benchmarks/foreign_worlds.py --rescore DIR [--rescore DIR ...]

For each case ("none", and each hidden effect asked for) N random foreign worlds
are drawn (``host bench DIR --world random --seed K [--effect NAME=MAG]``, the
magnitude uniform in the effect's realistic range, in its comparable unit), and
``host diagnose DIR -o OUT --json --quiet`` runs on each, ``--jobs`` at a time,
each in its own process. Printed: one line per world, the confusion matrix (true
effect x first named cause, "none" when nothing is accepted), the false-positive
rate on the nulls, for each effect the share ranked first and the share of those
whose truth falls inside the reported 95 % interval, and the held-out launch
error (diagnosis.json ``gain.dynamic.launch`` and ``gain.dynamic_with_causes``).
Each world's lab drop-tests its exhaust path (exhaust_drop.csv, docs/DATASET.md);
``--no-exhaust-drop`` draws the same worlds without that test, as labs that never
measured their plumbing (the datasets of earlier runs).

Units: the diagnosis reports the catalogue's magnitude (e.g. deg per launch); the
worlds' effects have other forms, so truth.json gives each effect's magnitude in a
unit that survives the change of form (e.g. the total drift over a block) and the
affine map from the catalogue's unit onto it. The coverage printed here maps the
reported interval through that map and compares it with the truth in the
comparable unit; both values are printed.

All scoring is in :func:`score`, which reads one diagnosis.json and one truth.json.
A null world where nothing is named is a correct "none", whether or not the
diagnosis reports an unexplained discrepancy (counted apart); an effect world is
a hit when the right cause is named first. Coverage is printed twice: the
reported interval mapped by truth.json's map, and the diagnosis's own
``comparable`` interval (host/models/causes: each cause's Comparable). This is a
measurement, not a test: the datasets' truth is read only to score.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from host.dataset.rigfile import load_rig  # noqa: E402
from host.diagnose.causes import REFUSAL_CONDITIONS, refusals  # noqa: E402
from host.diagnose.gain import off_end_stop_mean  # noqa: E402
from host.worlds.effects import EFFECTS, to_comparable  # noqa: E402

CAUSES = ["none", *EFFECTS]
MISS_CONDITIONS = {
    "second": "accepted, but behind another cause",
    "absent": "not in the diagnosis's list of causes",
}
"""The benchmark's own miss codes, beside the diagnosis's refusal conditions."""


def exhaust_path_m2(truth: Mapping[str, Any]) -> float:
    """The world's own exhaust path before the valve under test, as one area (m2).

    In a stroke the gas leaves through the tube's end fitting, the hose (into the
    valve body, on a 3-node world) and the 3/2 valve's exhaust port before it
    reaches the orifice meter or the SOFD; the drop test measures the device alone.
    Quasi-steady, restrictions in series add as ``1 / a^2``. Part of every world's
    topology, not a hidden effect, but it is the physics the catalogue's
    ``exhaust_restriction`` describes; read only to score.
    """
    pn = truth["world"]["pneumatics"]
    inv2 = 1.0 / pn["join1_area_m2"] ** 2 + 1.0 / pn["port_area_m2"] ** 2
    if int(pn["nodes"]) == 3:
        inv2 += 1.0 / pn["join2_area_m2"] ** 2
    return float(inv2**-0.5)


def score(
    diagnosis: Mapping[str, Any],
    truth: Mapping[str, Any],
    bore_area_m2: float | None = None,
    end_stop_deg: float | None = None,
) -> dict[str, Any]:
    """One world's result: what was named, whether it is the truth, the interval in
    the comparable unit, and the held-out launch errors.

    ``bore_area_m2`` (the dataset's rig.toml tube bore) turns a named
    ``exhaust_restriction`` (an open-area fraction of that bore) into an area, printed
    beside the world's own exhaust path (:func:`exhaust_path_m2`). ``end_stop_deg``
    (rig.toml's ``servo_min_deg``, where the rack drives the gate onto its stop) gives
    the held-out launch error over the other angles too (``*_open_mean_pct``)."""
    hidden = list(truth["effects"])
    true = hidden[0] if hidden else "none"
    accepted = list(diagnosis.get("accepted", []))
    named = accepted[0] if accepted else "none"
    out: dict[str, Any] = {
        "true": true,
        "named": named,
        "accepted": accepted,
        "ranked_first": named == true,
    }
    if true != "none":
        eff = truth["effects"][true]
        mapping = eff["catalogue"]["to_comparable"]
        out["truth"] = eff["magnitude"]
        out["truth_catalogue"] = eff["catalogue"]["equivalent"]
        cause = next((c for c in diagnosis.get("causes", []) if c["name"] == true), None)
        out["missed_because"] = [] if named == true else missed_because(cause, accepted)
        if cause is not None and cause.get("magnitude") is not None:
            out["reported_catalogue"] = cause["magnitude"]
            out["reported"] = to_comparable(mapping, cause["magnitude"])
            ci = cause.get("ci95")
            if ci and None not in ci:
                lo, hi = sorted(to_comparable(mapping, v) for v in ci)
                out["ci95_catalogue"] = ci
                out["ci95"] = [lo, hi]
                out["inside"] = lo <= eff["magnitude"] <= hi
            # the diagnosis's own comparable magnitude (host/models/causes: Comparable)
            comp = cause.get("comparable") or {}
            if comp.get("value") is not None:
                out["comparable"] = comp["value"]
                if comp.get("ci95"):
                    out["comparable_ci95"] = comp["ci95"]
                    out["inside_comparable"] = (
                        comp["ci95"][0] <= eff["magnitude"] <= comp["ci95"][1]
                    )
    gain = diagnosis.get("gain", {})
    for label in ("dynamic", "dynamic_with_causes"):
        launch = (gain.get(label) or {}).get("launch") or {}
        out[f"{label}_mean_pct"] = launch.get("mean_abs_percent")
        out[f"{label}_max_pct"] = launch.get("max_abs_percent")
        off = off_end_stop_mean(launch.get("by_angle", []), end_stop_deg)
        if off is not None:
            out[f"{label}_open_mean_pct"] = off
    if "pneumatics" in truth.get("world", {}):
        out["exhaust_path_mm2"] = 1e6 * exhaust_path_m2(truth)
    restriction = next(
        (c for c in diagnosis.get("causes", []) if c["name"] == "exhaust_restriction"), None
    )
    comp = (restriction or {}).get("comparable") or {}
    if bore_area_m2 and "exhaust_restriction" in accepted and comp.get("value") is not None:
        out["restriction_mm2"] = 1e6 * bore_area_m2 * comp["value"]
        if comp.get("ci95"):
            out["restriction_ci95_mm2"] = sorted(1e6 * bore_area_m2 * v for v in comp["ci95"])
    out["stopped_alone"] = stopped_alone(diagnosis, true)
    disc = diagnosis.get("discrepancy") or {}
    out["discrepancy"] = bool(disc.get("present"))
    out["resembles"] = disc.get("closest")
    # a null world: correct when nothing is named, an unexplained discrepancy or not
    out["correct"] = named == true
    return out


def missed_because(cause: Mapping[str, Any] | None, accepted: list[str]) -> list[dict[str, str]]:
    """Why the hidden cause was not named first: accepted behind another, or the
    conditions its entry failed (diagnosis.json ``refused_because``; derived by the
    diagnosis's own :func:`refusals` for a diagnosis written before that field)."""
    if cause is None:
        return [{"condition": "absent", "why": "not among the diagnosis's causes"}]
    if cause["accepted"]:
        return [{"condition": "second", "why": f"accepted, after {accepted[0]}"}]
    evidence = cause.get("evidence") or {}
    if "refused_because" in evidence:
        return list(evidence["refused_because"])
    return refusals(evidence)


def _run(
    task: dict[str, Any], work: Path, timeout: float, exhaust_drop: bool = True
) -> dict[str, Any]:
    """Make one world and diagnose it, each in its own process (``exhaust_drop``: the
    world's lab also drop-tests its exhaust path, exhaust_drop.csv)."""
    tag = f"{task['case']}-{task['seed']}"
    data, diag = work / tag, work / f"{tag}-diagnosis"
    cmd = [sys.executable, "-m", "host", "bench", str(data), "--world", "random", "--seed",
           str(task["seed"]), "--quiet"]  # fmt: skip
    if not exhaust_drop:
        cmd.append("--no-exhaust-drop")
    if task["case"] != "none":
        cmd += ["--effect", f"{task['case']}={task['magnitude']:.6g}"]
    t0 = time.perf_counter()
    made = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if made.returncode != 0:
        return {**task, "error": f"bench: {made.stderr.strip()[-300:]}"}
    t1 = time.perf_counter()
    try:
        ran = subprocess.run(
            [sys.executable, "-m", "host", "diagnose", str(data), "-o", str(diag), "--json",
             "--quiet"],
            cwd=ROOT, capture_output=True, text=True, timeout=timeout,
        )  # fmt: skip
    except subprocess.TimeoutExpired:
        return {**task, "error": f"diagnose: timed out after {timeout:g} s"}
    if ran.returncode != 0:
        return {**task, "error": f"diagnose: {ran.stderr.strip()[-300:]}"}
    result = _scored(task, data, json.loads(ran.stdout))
    result["bench_s"], result["diagnose_s"] = t1 - t0, time.perf_counter() - t1
    print(_line(result), file=sys.stderr, flush=True)
    return result


def _scored(task: dict[str, Any], data: Path, diagnosis: Mapping[str, Any]) -> dict[str, Any]:
    """One world's line of results: its diagnosis scored against the truth beside it."""
    truth = json.loads((data / "truth.json").read_text())
    rig = load_rig(data / "rig.toml")
    scored = score(diagnosis, truth, rig.bore_area_m2, rig.servo_min_deg)
    return {**task, **scored, "structure": truth["structure"]}


def rescored(dirs: list[Path]) -> tuple[list[dict[str, Any]], list[str]]:
    """Every world kept by earlier ``--keep DIR`` runs, scored again (nothing is re-run):
    ``DIR/<case>-<seed>`` with its ``DIR/<case>-<seed>-diagnosis/diagnosis.json``."""
    results = []
    for work in dirs:
        for diag in sorted(work.glob("*-diagnosis/diagnosis.json")):
            data = work / diag.parent.name.removesuffix("-diagnosis")
            case, _, seed = data.name.rpartition("-")
            truth = json.loads((data / "truth.json").read_text())
            effect = truth["effects"].get(case, {})
            task = {"case": case, "seed": int(seed), "magnitude": effect.get("magnitude", 0.0)}
            result = _scored(task, data, json.loads(diag.read_text()))
            result["bench_s"] = result["diagnose_s"] = float("nan")
            results.append(result)
    cases = [c for c in CAUSES if any(r["case"] == c for r in results)]
    return results, cases


def _fmt(v: Any, spec: str = ".3g") -> str:
    return "-" if v is None else format(v, spec)


def _line(r: Mapping[str, Any]) -> str:
    if "error" in r:
        return f"{r['case']:20s} seed {r['seed']:6d}: ERROR {r['error']}"
    text = f"{r['case']:20s} seed {r['seed']:6d}"
    if r["case"] != "none":
        text += f" truth {_fmt(r['truth'])} (catalogue {_fmt(r['truth_catalogue'])})"
    text += f": named {','.join(r['accepted']) or 'none'}"
    if "restriction_mm2" in r:
        ci = r.get("restriction_ci95_mm2")
        text += f" ({_fmt(r['restriction_mm2'])} mm2"
        text += f" [{_fmt(ci[0])}, {_fmt(ci[1])}])" if ci else ")"
    if r.get("discrepancy"):
        text += f" + unexplained discrepancy (resembles {r.get('resembles') or '-'})"
    if "reported" in r:
        ci = r.get("ci95")
        text += f"; {r['true']} {_fmt(r['reported'])}"
        text += f" [{_fmt(ci[0])}, {_fmt(ci[1])}]" if ci else " [-]"
        text += f" (catalogue {_fmt(r['reported_catalogue'])}); inside: {r.get('inside')}"
        if "comparable_ci95" in r:
            lo, hi = r["comparable_ci95"]
            text += (
                f"; diagnosis's comparable {_fmt(r['comparable'])} [{_fmt(lo)}, {_fmt(hi)}]"
                f" inside: {r.get('inside_comparable')}"
            )
    text += (
        f"; launch held out {_fmt(r['dynamic_mean_pct'], '.1f')} / "
        f"{_fmt(r['dynamic_max_pct'], '.1f')} %, with causes "
        f"{_fmt(r['dynamic_with_causes_mean_pct'], '.1f')} / "
        f"{_fmt(r['dynamic_with_causes_max_pct'], '.1f')} %"
        f" (off the end stop {_fmt(r.get('dynamic_open_mean_pct'), '.1f')} %)"
    )
    if r.get("missed_because"):
        text += f"; {r['true']} missed: " + "; ".join(m["why"] for m in r["missed_because"])
    if np.isfinite(r["bench_s"]):  # a rescored world has no timings
        text += f" ({r['bench_s']:.0f} + {r['diagnose_s']:.0f} s)"
    if r["case"] == "none" and "exhaust_path_mm2" in r:
        text += f"; its exhaust path {_fmt(r['exhaust_path_mm2'])} mm2"
    return text


def _holds_path(r: Mapping[str, Any]) -> bool:
    """A named restriction's 95 % interval (mm2) holds the world's own exhaust path."""
    lo, hi = r.get("restriction_ci95_mm2") or (np.inf, -np.inf)
    return bool(lo <= r["exhaust_path_mm2"] <= hi)


def stopped_alone(diagnosis: Mapping[str, Any], true: str) -> list[dict[str, Any]]:
    """The causes one condition alone refused: each passed every other condition, so
    that condition decided it. ``hidden`` says whether the cause is the world's own
    hidden effect (a true cause lost) or not (a false one stopped). Over many worlds
    this is each rule's measured trade: false causes it alone stops against true
    causes it alone loses."""
    out = []
    for cause in diagnosis.get("causes", []):
        if cause.get("accepted"):
            continue
        evidence = cause.get("evidence") or {}
        why = evidence.get("refused_because")
        if why is None:
            why = refusals(evidence)
        if len(why) == 1:
            condition = why[0]["condition"]
            out.append(
                {"cause": cause["name"], "condition": condition, "hidden": cause["name"] == true}
            )
    return out


def rule_trade(results: list[dict[str, Any]]) -> list[str]:
    """Per condition: false causes it alone stopped, true causes it alone lost."""
    alone = [m for r in results for m in r.get("stopped_alone", [])]
    false = Counter(m["condition"] for m in alone if not m["hidden"])
    true = Counter(m["condition"] for m in alone if m["hidden"])
    if not false and not true:
        return []
    lines = [
        "",
        "causes one condition alone refused (they passed all the others): "
        "false ones stopped / true ones lost",
    ]
    for cond in sorted({*false, *true}, key=lambda c: (-false[c] - true[c], c)):
        lines.append(f"  {cond:22s} {false[cond]:3d} / {true[cond]:d}")
    return lines


def report(results: list[dict[str, Any]], cases: list[str], wall_s: float, jobs: int) -> str:
    ok = [r for r in results if "error" not in r]
    lines = [f"\n{len(results)} worlds, {wall_s:.0f} s wall, {jobs} job(s)", ""]
    lines += [_line(r) for r in results]
    lines += ["", "confusion (rows: hidden effect; columns: first named cause)"]
    short = [c[:8] for c in CAUSES]
    lines.append("hidden \\ named".ljust(22) + " ".join(f"{s:>8}" for s in short))
    for case in cases:
        row = [sum(1 for r in ok if r["case"] == case and r["named"] == c) for c in CAUSES]
        lines.append(f"{case:22s}" + " ".join(f"{n:8d}" for n in row))
    nulls = [r for r in ok if r["case"] == "none"]
    if nulls:
        fp = sum(1 for r in nulls if r["accepted"])
        lines.append(f"\nfalse-positive rate on nulls: {fp}/{len(nulls)} = {fp / len(nulls):.0%}")
        disc = sum(1 for r in nulls if not r["accepted"] and r.get("discrepancy"))
        lines.append(
            f"nulls with no cause named: {len(nulls) - fp}/{len(nulls)} (correct 'none'), "
            f"of which {disc} report an unexplained discrepancy"
        )
        plumbing = [r for r in nulls if "restriction_mm2" in r and "exhaust_path_mm2" in r]
        if plumbing:
            ratios = [r["restriction_mm2"] / r["exhaust_path_mm2"] for r in plumbing]
            inside = sum(1 for r in plumbing if _holds_path(r))
            lines.append(
                f"of the false positives, {len(plumbing)} name exhaust_restriction: its area / "
                f"the world's own exhaust path {min(ratios):.2f}..{max(ratios):.2f}, the path "
                f"inside its interval on {inside}"
            )
        for r in nulls:
            if r["accepted"]:
                lines.append(f"  seed {r['seed']}: named {', '.join(r['accepted'])}")
                if "restriction_mm2" in r:
                    lines.append(
                        f"    its exhaust_restriction, {_fmt(r['restriction_mm2'])} mm2, against "
                        f"the world's own exhaust path (end fitting, hose, valve port in series; "
                        f"not in its drop test): {_fmt(r.get('exhaust_path_mm2'))} mm2"
                    )
    effects = [c for c in cases if c != "none"]
    if effects:
        lines += [
            "",
            "per effect: ranked first; of those, truth inside the 95 % interval (compared in "
            "the comparable unit: the",
            "diagnosis's catalogue-unit interval mapped by truth.json catalogue.to_comparable)",
        ]
        for case in effects:
            rows = [r for r in ok if r["case"] == case]
            first = [r for r in rows if r["ranked_first"]]
            inside = [r for r in first if r.get("inside")]
            own = [r for r in first if r.get("inside_comparable")]
            lines.append(
                f"  {case:20s} first {len(first)}/{len(rows)}"
                + (
                    f", inside {len(inside)}/{len(first)} (truth's map), "
                    f"{len(own)}/{len(first)} (the diagnosis's comparable interval)"
                    if first
                    else ""
                )
                + f"   [{EFFECTS[case].unit}]"
            )
            missed = Counter(m["condition"] for r in rows for m in r.get("missed_because", []))
            if missed:
                lines.append(
                    "      missed, by the condition failed (a world can fail several): "
                    + ", ".join(f"{c} {n}" for c, n in missed.most_common())
                )
        seen = sorted({m["condition"] for r in ok for m in r.get("missed_because", [])})
        if seen:
            words = {**REFUSAL_CONDITIONS, **MISS_CONDITIONS}
            lines.append("  conditions: " + "; ".join(f"{c}: {words.get(c, c)}" for c in seen))
    lines += rule_trade(ok)
    for label in ("dynamic", "dynamic_with_causes"):
        means = [r[f"{label}_mean_pct"] for r in ok if r[f"{label}_mean_pct"] is not None]
        maxes = [r[f"{label}_max_pct"] for r in ok if r[f"{label}_max_pct"] is not None]
        opens = [r[f"{label}_open_mean_pct"] for r in ok if f"{label}_open_mean_pct" in r]
        if means:
            lines.append(
                f"held-out launch error, {label}: mean over worlds {np.mean(means):.1f} % "
                f"(worst world {np.max(means):.1f} %), max per world up to {np.max(maxes):.1f} %"
                + (f"; off the end stop {np.mean(opens):.1f} %" if opens else "")
            )
    errors = [r for r in results if "error" in r]
    if errors:
        lines.append(f"\n{len(errors)} world(s) failed: see the lines marked ERROR")
    return "\n".join(lines)


def tasks_for(cases: list[str], n: int, seed: int) -> list[dict[str, Any]]:
    """Every world's seed and magnitude, drawn up front (so --jobs changes only time)."""
    rng = np.random.default_rng(seed)
    tasks = []
    for case in cases:
        for _ in range(n):
            world_seed = int(rng.integers(1, 1_000_000))
            mag = 0.0
            if case != "none":
                lo, hi = EFFECTS[case].realistic
                mag = float(rng.uniform(lo, hi))
            tasks.append({"case": case, "seed": world_seed, "magnitude": mag})
    return tasks


def null_worlds(work: Path, n: int, seed: int) -> list[str]:
    """Generate the ``n`` null worlds that ``--effects none --seed seed`` draws into
    ``work`` (``world-SEED`` each); their paths. For the benchmarks that fit the same
    worlds without diagnosing them."""
    import host.worlds.lab as lab

    paths = []
    for task in tasks_for(["none"], n, seed):
        out = work / f"world-{task['seed']}"
        lab.generate(out, task["seed"])
        paths.append(str(out))
    return paths


def add_dataset_arguments(ap: argparse.ArgumentParser) -> None:
    """``--worlds``, ``--seed`` and ``--datasets`` of the benchmarks that fit this draw's
    null worlds, then extra datasets, without diagnosing them (:func:`fitted_datasets`)."""
    ap.add_argument("--worlds", type=int, default=8, help="foreign null worlds (default 8)")
    ap.add_argument("--seed", type=int, default=2032, help="draws them, as foreign_worlds.py")
    ap.add_argument("--datasets", default="data/foreign/null-a,data/reference")


def fitted_datasets(work: Path, args: argparse.Namespace) -> list[str]:
    """The null worlds of :func:`add_dataset_arguments`' draw, generated into ``work``,
    then the extra datasets (paths relative to the repository)."""
    paths = null_worlds(work, args.worlds, args.seed)
    return paths + [str(ROOT / d) for d in args.datasets.split(",") if d]


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--worlds", type=int, default=20, help="worlds per case (default 20)")
    ap.add_argument("--jobs", type=int, default=2, help="diagnoses at a time (default 2)")
    ap.add_argument("--effects", default="all", help="all | none | NAME,NAME,... (default all)")
    ap.add_argument("--seed", type=int, default=2026, help="draws the worlds (default 2026)")
    ap.add_argument("--keep", default=None, help="keep the datasets and diagnoses in DIR")
    ap.add_argument("--timeout", type=float, default=3600.0, help="per diagnosis, s")
    ap.add_argument(
        "--no-exhaust-drop",
        action="store_true",
        help="the worlds' labs do not drop-test their exhaust path (no exhaust_drop.csv)",
    )
    ap.add_argument(
        "--rescore",
        action="append",
        type=Path,
        metavar="DIR",
        help="score the worlds kept in DIR by earlier --keep runs again, run nothing "
        "(repeat to pool several runs)",
    )
    args = ap.parse_args()
    if args.rescore:
        t0 = time.perf_counter()
        results, cases = rescored(args.rescore)
        print(report(results, cases, time.perf_counter() - t0, 0))
        return 0
    if args.effects == "all":
        cases = CAUSES
    elif args.effects == "none":
        cases = ["none"]
    else:
        cases = [c.strip() for c in args.effects.split(",") if c.strip()]
        unknown = [c for c in cases if c not in CAUSES]
        if unknown:
            ap.error(f"unknown effect(s) {unknown}; valid: {', '.join(CAUSES)}")
    tasks = tasks_for(cases, args.worlds, args.seed)
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="foreign-worlds-"))
    work.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    try:
        with ThreadPoolExecutor(max_workers=max(args.jobs, 1)) as pool:
            results = list(
                pool.map(lambda t: _run(t, work, args.timeout, not args.no_exhaust_drop), tasks)
            )
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    print(report(results, cases, time.perf_counter() - t0, args.jobs))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
