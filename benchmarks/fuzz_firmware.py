"""Fuzz the firmware core with libFuzzer (ASan + UBSan) and print the figures.

Builds firmware/fuzz/fuzz_protocol.c with ``clang -fsanitize=fuzzer,address,undefined``
(firmware/fuzz/build.sh), runs a bounded number of inputs (``-runs``) with a
wall-clock cap (``-max_total_time``) and a per-input hang limit (``-timeout``),
starting from the committed seed corpus, and reports:

    inputs executed, crashes (invariant violations), sanitizer reports, hangs

Exit status 0 only when every count but the first is zero *and* the run was not cut
short of the requested inputs by the time cap (pass ``--allow-short`` to accept a
capped run, e.g. in CI on a slow machine). Usage::

    python benchmarks/fuzz_firmware.py                  # 1,000,000 inputs (docs/SAFETY.md)
    python benchmarks/fuzz_firmware.py --runs 20000 --max-time 60 --allow-short   # CI
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FUZZ = ROOT / "firmware" / "fuzz"
BINARY = ROOT / "build" / "fuzz" / "fuzz_protocol"


@dataclass
class Figures:
    """What one fuzzing run measured (the numbers docs/SAFETY.md quotes)."""

    inputs_executed: int
    requested: int
    crashes: int
    sanitizer_reports: int
    hangs: int
    invariant_violations: list[str]
    seconds: float
    corpus_entries: int
    coverage_edges: int
    artifacts: list[str]


def build(cc: str | None = None) -> Path:
    """Compile the harness (always: the build is a few seconds and sources change)."""
    env = None
    if cc:
        import os

        env = {**os.environ, "CC": cc}
    subprocess.run([str(FUZZ / "build.sh"), str(BINARY)], check=True, env=env, capture_output=True)
    return BINARY


def run(runs: int, max_time: int, timeout: int, seed: int, workdir: Path) -> Figures:
    """One libFuzzer run from a fresh copy of the seed corpus; parse its output."""
    corpus = workdir / "corpus"
    corpus.mkdir(parents=True, exist_ok=True)
    artifacts = workdir / "artifacts"
    artifacts.mkdir(exist_ok=True)
    args = [
        str(BINARY),
        f"-runs={runs}",
        f"-max_total_time={max_time}",
        f"-timeout={timeout}",
        f"-seed={seed}",
        f"-dict={FUZZ / 'protocol.dict'}",
        f"-artifact_prefix={artifacts}/",
        "-print_final_stats=1",
        "-max_len=512",
        str(corpus),
        str(FUZZ / "corpus"),
    ]
    start = time.monotonic()
    proc = subprocess.run(args, capture_output=True, text=True, check=False)
    seconds = time.monotonic() - start
    log = proc.stderr + proc.stdout
    (workdir / "fuzz.log").write_text(log)
    executed = _stat(log, "number_of_executed_units")
    if executed is None:  # a crash ends the run before the final stats
        counts = re.findall(r"^#(\d+)\s", log, re.MULTILINE)
        executed = int(counts[-1]) if counts else 0
    sanitizer = len(re.findall(r"ERROR: (?:Address|Undefined|Leak)Sanitizer|runtime error:", log))
    hangs = len(re.findall(r"ERROR: libFuzzer: timeout", log))
    violations = re.findall(r"INVARIANT VIOLATED at \d+ ms: (.+)", log)
    found = sorted(p.name for p in artifacts.iterdir())
    crashes = sum(1 for a in found if a.startswith(("crash-", "oom-")))
    if proc.returncode != 0 and not (crashes or hangs):
        crashes = 1  # died without leaving an artifact: still a finding
    edges = re.findall(r"cov: (\d+)", log)
    return Figures(
        inputs_executed=executed,
        requested=runs,
        crashes=crashes,
        sanitizer_reports=sanitizer,
        hangs=hangs,
        invariant_violations=violations,
        seconds=round(seconds, 1),
        corpus_entries=sum(1 for _ in corpus.iterdir()),
        coverage_edges=int(edges[-1]) if edges else 0,
        artifacts=found,
    )


def _stat(log: str, name: str) -> int | None:
    match = re.search(rf"stat::{name}:\s+(\d+)", log)
    return int(match.group(1)) if match else None


def main(argv: list[str] | None = None) -> int:
    """Build, fuzz, print the figures; non-zero exit on any finding."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=1_000_000, help="inputs to execute")
    parser.add_argument("--max-time", type=int, default=3600, help="wall-clock cap (s)")
    parser.add_argument("--timeout", type=int, default=10, help="per-input hang limit (s)")
    parser.add_argument("--seed", type=int, default=1, help="libFuzzer's random seed")
    parser.add_argument("--cc", default=None, help="clang to build with (default: clang)")
    parser.add_argument("--keep", type=Path, default=None, help="keep corpus/log/artifacts here")
    parser.add_argument(
        "--allow-short",
        action="store_true",
        help="accept a run the time cap ended before --runs inputs",
    )
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = parser.parse_args(argv)
    if shutil.which(args.cc or "clang") is None:
        print(
            "fuzz_firmware: clang not found (apt-get install clang libclang-rt-14-dev)",
            file=sys.stderr,
        )
        return 2
    build(args.cc)
    workdir = args.keep or Path(tempfile.mkdtemp(prefix="fuzz-firmware-"))
    figures = run(args.runs, args.max_time, args.timeout, args.seed, workdir)
    if args.json:
        print(json.dumps(asdict(figures), indent=1))
    else:
        print(
            f"inputs executed     {figures.inputs_executed} (requested {figures.requested}, "
            f"{figures.seconds} s)"
        )
        print(f"crashes             {figures.crashes}")
        print(f"sanitizer reports   {figures.sanitizer_reports}")
        print(f"hangs               {figures.hangs}")
        print(
            f"coverage            {figures.coverage_edges} edges, "
            f"{figures.corpus_entries} new corpus entries"
        )
        for v in figures.invariant_violations:
            print(f"invariant violated: {v}")
        if figures.artifacts:
            print(f"artifacts in {workdir / 'artifacts'}: {', '.join(figures.artifacts)}")
    bad = figures.crashes or figures.sanitizer_reports or figures.hangs
    short = figures.inputs_executed < figures.requested and not args.allow_short
    if short and not bad:
        print(
            f"fuzz_firmware: only {figures.inputs_executed} of {figures.requested} inputs "
            "ran within --max-time",
            file=sys.stderr,
        )
    if args.keep is None and not bad:
        shutil.rmtree(workdir, ignore_errors=True)
    return 1 if bad or short else 0


if __name__ == "__main__":
    sys.exit(main())
