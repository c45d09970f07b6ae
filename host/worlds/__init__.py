"""Foreign worlds: iPAM rigs that differ from the virtual bench in structure.

``host bench OUT --world random --seed N [--effect NAME=MAG ...]`` draws one
(:func:`generate`). Each world is a rig of the paper's kind built by someone
else: its own latex (viscoelastic, hysteretic, Mullins-softened), gate print and
servo (dead band, lash, approach direction), gas path (two or three gas nodes,
a real energy equation with wall heat exchange), linkage (lever ratio, a plate
the dataset may not weigh), camera (rate error, blur, dropped frames, offset)
and lab habits; effects carry the catalogue's names with physics of their own.
The physics is in physics.c, docs/BENCH.md "Foreign worlds" documents it.

Separation: this package imports only :mod:`host.constants`, :mod:`host.atomic`,
:mod:`host.errors`, :mod:`host.dataset.writer`, numpy and scipy. It imports
neither the fitted models nor the virtual bench (a test enforces it): a world
shares no code, and so no assumption, with either.
"""

from __future__ import annotations

from host.worlds.lab import generate, simulate_world

__all__ = ["generate", "simulate_world"]
