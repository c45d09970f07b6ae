"""The whole diagnosis of one dataset (schema in docs/DIAGNOSE.md).

:func:`diagnose` fits the models and assembles diagnosis.json from the sections
the modules that compute them build (:mod:`breakdown`: where each model is
wrong and the attribution of the paper's error pattern; :mod:`causes`: the
ranked causes; :mod:`selection`: the selection rounds; :mod:`parameters`: the
inherent dynamics, the gate areas, the confounded pairs; :mod:`gain`: the
held-out errors).
:func:`diagnose_dataset` is the pipeline step ``host diagnose`` runs: load,
diagnose, write the report directory.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from host.dataset import Dataset
from host.diagnose import breakdown, causes, discrepancy, gain, parameters, selection
from host.jobs import cpu_seconds
from host.jsonclean import clean
from host.models.causes import EXTENSIONS
from host.models.dynamic.characterisation import characterise
from host.models.dynamic.fitting import FitResult, fit_multistart
from host.models.dynamic.model import DynamicModel
from host.models.interface import CalibrateOptions, ModelFit, get_fit_function

SCHEMA = "ipam-diagnosis/1"


@dataclass
class Diagnosis:
    """The JSON document plus the objects the report draws from."""

    doc: dict[str, Any]
    dataset: Dataset
    paper: ModelFit | None
    base: FitResult
    selection: selection.SelectionResult
    extras: dict[str, Any] = field(default_factory=dict)


def _paper_fit(dataset: Dataset, say: Callable[[str], None]) -> tuple[ModelFit | None, str | None]:
    try:
        return get_fit_function("paper")(dataset, CalibrateOptions(model="paper"), say), None
    except Exception as exc:  # the paper model is another module; report, do not die
        return None, f"{type(exc).__name__}: {exc}"


def diagnose(
    dataset: Dataset,
    *,
    progress: Callable[[str], None] | None = None,
    candidates: tuple[str, ...] = EXTENSIONS,
    max_causes: int = selection.MAX_CAUSES,
    jobs: int = 1,
) -> Diagnosis:
    """Diagnose ``dataset``: the paper model's errors, the causes, the gain.

    ``max_causes`` bounds the selection rounds (each accepted cause costs a round
    of candidate fits); a test that only asks which cause comes first needs one.
    ``jobs`` worker processes fit the independent fits (multistart starts, a
    round's candidates, a profile's two sides) at once; the document does not
    depend on it (:mod:`host.jobs`).
    """
    say = progress or (lambda _m: None)
    t0, cpu0 = time.perf_counter(), cpu_seconds()
    say("diagnose: fitting the paper model")
    paper, paper_error = _paper_fit(dataset, say)
    say("diagnose: fitting the dynamic model (inherent dynamics: air spring, overshoot)")
    base = fit_multistart(DynamicModel(characterise(dataset)), jobs=jobs)
    say(f"diagnose: trying {len(candidates)} candidate causes")
    sel = selection.forward_select(base, candidates=candidates, max_causes=max_causes,
                                   progress=say, jobs=jobs)  # fmt: skip
    fits = {"dynamic": base, "dynamic_with_causes": sel.final}
    paper_curves = paper_heights = None
    if paper is not None:
        paper_curves = [
            np.asarray(paper.contraction_m(t.valve, t.setting, t.time_s), float)
            for t in dataset.contraction.trials
        ]
        if dataset.launch is not None:
            paper_heights = np.asarray(paper.height_m(dataset.launch.angle_deg), float)
    wrong = breakdown.where_wrong(dataset, paper, paper_curves, paper_heights, fits)
    doc = {
        "schema": SCHEMA,
        "dataset": {"path": dataset.path, "sha256": dataset.sha256},
        "accepted": list(sel.accepted),
        "discrepancy": discrepancy.discrepancy_report(dataset, sel),
        "causes": causes.causes_report(sel, dataset, say, jobs=jobs),
        "inherent": parameters.inherent_report(base),
        "gate_areas": parameters.gate_area_report(sel.final),
        "gain": gain.gain_report(dataset, paper_curves, paper_heights, paper_error, fits),
        "attribution": breakdown.attribution(wrong, base),
        "where_wrong": wrong,
        "confounded": parameters.confounded_rows(sel.final),
        "selection": selection.selection_report(sel),
        "paper_model_error": paper_error,
        "wall_time_s": time.perf_counter() - t0,
        "cpu_time_s": cpu_seconds() - cpu0,
    }
    return Diagnosis(clean(doc), dataset, paper, base, sel)


def diagnose_dataset(
    path: str | Path,
    output: str | Path | None = None,
    *,
    progress: Callable[[str], None] | None = None,
    jobs: int = 1,
) -> Diagnosis:
    """``host diagnose``: load the dataset at ``path``, diagnose it (``jobs`` worker
    processes, :func:`diagnose`) and write report.md, the figures and
    diagnosis.json into ``output`` (default ``path/diagnosis``), the directory
    replaced whole, atomically."""
    from host.atomic import directory
    from host.dataset import load_dataset
    from host.diagnose import report

    say = progress or (lambda _m: None)
    say(f"diagnose: loading {path}")
    diag = diagnose(load_dataset(path), progress=say, jobs=jobs)
    out = Path(output) if output else Path(path) / "diagnosis"
    with directory(out) as staging:
        report.write(diag, staging)
    say(f"diagnose: wrote {out}/report.md, diagnosis.json")
    return diag
