"""The slow diagnoses that tests/test_diagnose.py scores, computed in the background.

Nineteen independent diagnoses (seven hidden effects, data/reference,
data/foreign/null-a, ten null seeds) are most of the suite's CPU time.
``conftest.py`` starts them in a pool of two processes as soon as collection has
finished and moves the tests that read them to the end of the run, so the pool
works while the rest of the suite runs;
the ``pooled_diagnoses`` fixture then only waits. The workers run at a lower
priority (nice 10) so that the suite's timing-sensitive tests (serial timeouts,
the simavr rig) still get a core when they need one.

The bench makes the datasets and its truth.json is read only to score; the
library under test never sees either. ``DIAG_DUMP=DIR`` keeps every result the
tests read as JSON in DIR (the figures docs/DIAGNOSE.md quotes).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "data" / "reference"
NULL_A = ROOT / "data" / "foreign" / "null-a"
"""A rig this project did not build, no hidden effect (its README): a measurement."""
BENCH_EFFECTS = (
    "rack_drift",
    "supply_droop",
    "valve_delay",
    "softening",
    "payload_prestretch",
    "exhaust_restriction",
    "blast_leak",
)
REFERENCE_CASE = "reference"
"""Key of data/reference's diagnosis among the pooled cases."""
NULL_SEEDS = range(1, 11)
"""Bench seeds of the null datasets (no hidden effect): at least ten, by the issue."""

HIDDEN_TEST = "test_hidden_effect_is_named_first"
REFERENCE_TEST = "test_reference_attributes_the_error_to_inherent_dynamics"
NULL_TEST = "test_null_datasets_accept_no_bench_effect"
NULL_A_TEST = "test_foreign_null_names_no_cause_and_reports_the_discrepancy"
NULL_A_CASE = "null-a"
POOLED_TESTS = frozenset({HIDDEN_TEST, REFERENCE_TEST, NULL_TEST, NULL_A_TEST})
WORKERS = 2  # the CI machine has two cores
WORKER_NICE = 10


def magnitude(name: str, rng: np.random.Generator) -> float:
    """Random magnitude in the upper half of the bench's documented realistic range.

    The lower half includes magnitudes a few per cent of a tracking pixel or of
    the launch scatter; how small an effect can be and still be found is what
    benchmarks/diagnose_confusion.py measures.
    """
    from host.bench.effects import EFFECTS

    lo, hi = EFFECTS[name].realistic
    return float(rng.uniform(lo + 0.5 * (hi - lo), hi))


def diagnose_doc(path: Path, max_causes: int = 3) -> dict:
    from host.dataset import load_dataset
    from host.diagnose.run import diagnose

    return diagnose(load_dataset(path), max_causes=max_causes).doc


def hidden_effect_case(effect: str, workdir: Path) -> tuple[float, int, dict, dict]:
    """Make the effect's dataset and diagnose it: (magnitude, seed, truth, diagnosis)."""
    from host.bench import generate

    rng = np.random.default_rng(
        abs(hash(effect)) % 2**32
        if os.environ.get("DIAG_RANDOM")
        else BENCH_EFFECTS.index(effect) + 100
    )
    mag = magnitude(effect, rng)
    seed = int(rng.integers(1, 10_000))
    out = workdir / f"{effect}"
    generate(out, preset="paper", effects={effect: mag}, seed=seed)
    truth = json.loads((out / "truth.json").read_text())
    # the test asks which cause comes first: one selection round (a second round
    # would cost as much again and cannot change the first)
    return mag, seed, truth, diagnose_doc(out, max_causes=1)


def reference_case(workdir: Path) -> dict[str, Any]:
    """data/reference diagnosed the way a user does it: ``host diagnose DATASET -o DIR
    --json`` in its own process. Returns the JSON printed on stdout (``doc``), the
    files written (``files``) and whether diagnosis.json is that same JSON."""
    out = workdir / "reference-diagnosis"
    run = subprocess.run(
        [sys.executable, "-m", "host", "diagnose", str(REFERENCE), "-o", str(out), "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    doc = json.loads(run.stdout)
    written = json.loads((out / "diagnosis.json").read_text())
    return {"doc": doc, "files": sorted(p.name for p in out.iterdir()), "same": doc == written}


def null_accepted(seed: int, workdir: Path) -> dict[str, Any]:
    """On a bench dataset with no hidden effect: the causes forward selection accepts
    (``accepted``) and the discrepancy section of the result (``discrepancy``)."""
    from host.bench import generate
    from host.dataset import load_dataset
    from host.diagnose.discrepancy import discrepancy_report
    from host.diagnose.selection import forward_select
    from host.models.dynamic.characterisation import characterise
    from host.models.dynamic.fitting import fit_multistart
    from host.models.dynamic.model import DynamicModel

    out = workdir / f"null{seed}"
    generate(out, preset="paper", effects={}, seed=seed, trials=4)
    dataset = load_dataset(out)
    # forward_select would refit a single-start base from the same starts anyway
    base = fit_multistart(DynamicModel(characterise(dataset)))
    sel = forward_select(base, max_causes=1)
    return {"accepted": sel.accepted, "discrepancy": discrepancy_report(dataset, sel)}


def null_a_case(workdir: Path) -> dict[str, Any]:
    """data/foreign/null-a diagnosed (one selection round: the question is whether a
    cause is named at all)."""
    del workdir
    return diagnose_doc(NULL_A, max_causes=1)


def wanted(items: list[Any]) -> list[tuple[Any, Any, tuple]]:
    """(key, function, args) of every case the collected ``items`` will read; the
    function takes ``*args, workdir``. The long ones come first (hidden effects and
    the reference take about twice a null's time), so that the pool's two workers
    finish together."""
    names = {getattr(item, "originalname", item.name) for item in items}
    effects = [
        item.callspec.params["effect"]
        for item in items
        if getattr(item, "originalname", "") == HIDDEN_TEST
    ]
    cases: list[tuple[Any, Any, tuple]] = []
    if REFERENCE_TEST in names and REFERENCE.is_dir():
        cases.append((REFERENCE_CASE, reference_case, ()))
    cases += [(e, hidden_effect_case, (e,)) for e in effects]
    if NULL_A_TEST in names:
        cases.append((NULL_A_CASE, null_a_case, ()))
    if NULL_TEST in names:
        cases += [(("null", seed), null_accepted, (seed,)) for seed in NULL_SEEDS]
    return cases


@dataclass
class Pooled:
    """The cases of one pytest session: futures while they run, then results."""

    workdir: Path
    futures: dict[Any, Future] = field(default_factory=dict)
    pool: ProcessPoolExecutor | None = None

    @classmethod
    def start(cls, items: list[Any]) -> Pooled:
        cases = wanted(items)
        pooled = cls(Path(tempfile.mkdtemp(prefix="diagnose-cases-")))
        if not cases or os.environ.get("DIAG_RANDOM"):
            return pooled  # nothing to run, or serially in the fixture (str hashes)
        pooled.pool = ProcessPoolExecutor(
            max_workers=WORKERS, initializer=os.nice, initargs=(WORKER_NICE,)
        )
        for key, fn, args in cases:
            pooled.futures[key] = pooled.pool.submit(fn, *args, pooled.workdir)
        return pooled

    def results(self, items: list[Any]) -> dict[Any, Any]:
        """Every wanted case's result (computed here, serially, when not pooled)."""
        out = {}
        for key, fn, args in wanted(items):
            if key in self.futures:
                out[key] = self.futures[key].result()
            else:
                out[key] = fn(*args, self.workdir)
        dump = os.environ.get("DIAG_DUMP")
        if dump:  # keep what the tests read, to quote the figures (docs/DIAGNOSE.md)
            Path(dump).mkdir(parents=True, exist_ok=True)
            for key, value in out.items():
                name = "-".join(map(str, key)) if isinstance(key, tuple) else str(key)
                text = json.dumps(value, default=str, indent=1)
                (Path(dump) / f"{name}.json").write_text(text, encoding="utf-8")
        return out

    def close(self) -> None:
        """End of the session: stop what still runs (an interrupted or failed run
        must not wait minutes for diagnoses nobody reads), remove the datasets."""
        if self.pool is not None:
            if not all(f.done() for f in self.futures.values()):
                # the executor has no public way to stop a running task
                for proc in list(getattr(self.pool, "_processes", {}).values()):
                    proc.terminate()
            self.pool.shutdown(wait=True, cancel_futures=True)
            self.pool = None
        shutil.rmtree(self.workdir, ignore_errors=True)


POOLED_KEY = pytest.StashKey[Pooled]()
"""Where conftest.py keeps the session's :class:`Pooled` (``config.stash``)."""
