"""The virtual bench: the world the fitted models try to understand.

``generate(out_dir, preset="paper", effects={}, seed=0, trials=None)`` runs the
paper's whole measurement procedure on the bench's physics and writes a dataset
in the contract format (../shared/spec/DATASET.md) plus ``truth.json`` (every
hidden parameter; only tests read it). Modules: :mod:`preset` (the worlds as
data), :mod:`procedure` (the measurement procedure, scatter and effects),
:mod:`dynamics`, :mod:`flow`, :mod:`tube` (the physics), :mod:`noise` (the
sensors), :mod:`effects`, :mod:`generate`, :mod:`plant` (the firmware's plant).

Separation: this package imports only :mod:`host.constants`, :mod:`host.atomic`,
:mod:`host.errors`, :mod:`host.dataset.writer`, :mod:`host.jsonclean`, numpy and
scipy. It never imports the fitted models (a test enforces it).
"""

from __future__ import annotations

from host.bench.generate import generate, simulate_session
from host.bench.preset import PRESETS, RigPreset, get_preset

__all__ = ["PRESETS", "RigPreset", "generate", "get_preset", "simulate_session"]
