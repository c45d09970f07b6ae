"""The model plug-in interface (stable: other models build on it).

A *model* turns a :class:`~host.dataset.Dataset` into a :class:`ModelFit`: fitted
parameters (JSON-ready), fit statistics, and callables that predict launch height
and contraction curves. ``host calibrate`` writes calibration.json from a
``ModelFit``; ``host report`` and ``host diagnose`` draw and analyse with its
callables. It lives with the models, below everything that uses them. Models
are registered by id in :data:`MODELS` as ``"module:function"`` strings and
imported only when asked for, so a model that is not part of this build (or
pulls in heavy dependencies) costs nothing until it is used.

Conventions every model follows:

* SI inside: heights and displacements in m, times in s. Servo angles stay in
  degrees (they are commanded in degrees and never enter a physical equation).
* ``contraction_m(valve, setting, time_s)``: ``valve`` is ``"orifice"`` or
  ``"sofd"``; ``setting`` is exactly what :class:`host.dataset.Trial` carries:
  the orifice radius in **m** for ``"orifice"``, the servo angle in **deg** for
  ``"sofd"``. Time zero is the exhaust command; the result is the actuator's
  displacement from rest (m) at each time, the primed displacement before the
  model's stroke starts and the final displacement after it ends.
* ``height_m(angle_deg)`` is vectorised over an array of servo angles.
* ``parameters`` maps parameter name -> ``{"value": ..., "unit": ..., <fit
  statistics>}``; ``statistics`` holds whole-fit figures. Both must be plain
  JSON (dict/list/str/float/int/bool/None, no NaN: use None).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from host.dataset import Dataset
from host.errors import InputError

Progress = Callable[[str], None]
"""Progress sink: one short line per stage (``host calibrate`` prints them on stderr)."""

CO_FITS = ("paper", "lsq")
"""Discharge-coefficient search methods: the paper's band-count search, or least squares."""

DEFAULT_MODEL = "dynamic"
"""What ``host calibrate`` fits without ``--model``: the model that predicts launches
best. The paper model predicts from the characterisation alone, and on bench data
its heights run tens of mm off (docs/DIAGNOSE.md, Known limits), so a table made
from it clears only part of the obstacles a user expects."""


@dataclass(frozen=True)
class CalibrateOptions:
    """What the user chose on the command line; a model reads what applies to it.

    ``co_fit`` selects which Co(radius) fit drives the predictions; models that
    fit both (the paper model does) still report both in their parameters.
    """

    model: str = DEFAULT_MODEL
    co_fit: str = "paper"

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise InputError(
                f"unknown model {self.model!r}; expected one of {', '.join(sorted(MODELS))}",
                column="--model",
            )
        if self.co_fit not in CO_FITS:
            raise InputError(
                f"unknown Co fit {self.co_fit!r}; expected one of {', '.join(CO_FITS)}",
                column="--co-fit",
            )

    def to_json(self) -> dict[str, str]:
        return {"model": self.model, "co_fit": self.co_fit}


HeightFn = Callable[[np.ndarray], np.ndarray]
ContractionFn = Callable[[str, float, np.ndarray], np.ndarray]


@dataclass
class ModelFit:
    """The result of fitting one model to one dataset.

    ``height_m`` is the physical flight height: 0 where the payload never
    clears the plate ("no flight"), never negative. ``height_raw_m``, when the
    model has one, is its height formula before that floor (the paper's eq. 3
    goes negative when the plate's speed cannot lift the payload off it);
    calibration.json records it for the record (``height_curve.height_raw_mm``),
    nothing predicts from it. ``height_sd_m`` is the model's own uncertainty of
    ``height_m`` (1 sd, m), or None when the model cannot say. ``details`` is
    free-form, model-specific material for plots and diagnostics (fit objects,
    intermediate curves); it is never written to calibration.json.
    """

    model: str
    parameters: dict[str, Any]
    statistics: dict[str, Any]
    height_m: HeightFn
    contraction_m: ContractionFn
    height_sd_m: HeightFn | None = None
    details: dict[str, Any] = field(default_factory=dict)
    height_raw_m: HeightFn | None = None
    height_at_supply_m: Callable[[np.ndarray, float], np.ndarray] | None = None
    """``(angle_deg, supply_pa_gauge) -> height_m``: the physical height when primed at
    another supply pressure (models that take the supply as an input); None otherwise."""


def no_flight(raw_height_m: np.ndarray) -> np.ndarray:
    """The physical height of a raw height formula: a payload whose apex stays below
    the plate's final position is caught by the plate (0 mm, no flight)."""
    return np.maximum(np.asarray(raw_height_m, float), 0.0)


def negative_spans(angle_deg: np.ndarray, raw_height_m: np.ndarray) -> list[tuple[float, float]]:
    """(first, last) angle of each run of grid angles where the raw formula is below 0."""
    spans: list[tuple[float, float]] = []
    start = None
    angles = np.asarray(angle_deg, float)
    below = np.asarray(raw_height_m, float) < 0.0
    for i, neg in enumerate(below):
        if neg and start is None:
            start = float(angles[i])
        if start is not None and (not neg or i == below.size - 1):
            spans.append((start, float(angles[i] if neg else angles[i - 1])))
            start = None
    return spans


def spans_text(spans: list[tuple[float, float]]) -> str:
    """``0..37, 150..160 deg`` for :func:`negative_spans`."""
    return ", ".join(f"{a:g}" if a == b else f"{a:g}..{b:g}" for a, b in spans) + " deg"


FitFn = Callable[[Dataset, CalibrateOptions, Progress], ModelFit]

MODELS: dict[str, str] = {
    "paper": "host.models.paper.plugin:fit",
    "dynamic": "host.models.dynamic.plugin:fit",
}
"""Model id -> ``"module:function"`` of its fit function (imported lazily)."""


def get_fit_function(model: str) -> FitFn:
    """Import and return a model's fit function; InputError if it is not in this build."""
    if model not in MODELS:
        raise InputError(
            f"unknown model {model!r}; expected one of {', '.join(sorted(MODELS))}",
            column="--model",
        )
    module_name, _, attr = MODELS[model].partition(":")
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        # Only "this model's module is absent" is a user-facing condition; a
        # missing dependency *inside* an existing model module is a real bug.
        if exc.name is not None and module_name.startswith(exc.name):
            raise InputError(f"model {model!r} is not available in this build") from exc
        raise
    fn = getattr(module, attr, None)
    if fn is None:
        raise InputError(f"model {model!r} is not available in this build")
    return fn  # type: ignore[no-any-return]


def fit_model(dataset: Dataset, options: CalibrateOptions, progress: Progress) -> ModelFit:
    """Fit the model ``options.model`` names to ``dataset``."""
    return get_fit_function(options.model)(dataset, options, progress)
