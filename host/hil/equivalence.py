"""The same table lookup three ways, compared bit for bit.

The Python reference (:func:`codegen.lookup.table_lookup`), the firmware core
compiled for the host (:mod:`host.sim`) and the AVR build under the simavr rig
must choose the identical servo angle for every obstacle. Angles travel as
the ``OK JUMP ... ANGLE <deg>`` reply, whose one decimal *is* the firmware's
integer in tenths, so comparing the replies compares the bits. The sequence
times are shortened with SET first (not saved) so a thousand JUMPs take
seconds of simulated time rather than half an hour.
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from dataclasses import dataclass

from codegen.lookup import table_lookup
from host.board import Board
from host.board.generated import GeneratedTable
from host.board.lines import format_tenths

FAST_SETTINGS = {"prime_ms": 10, "settle_base_ms": 0, "settle_ms_per_deg": 0, "exhaust_ms": 10}
"""The shortest sequence the firmware's settings rules allow."""


def obstacles(generated: GeneratedTable, n_random: int, seed: int = 0) -> list[int]:
    """Every table point (as the obstacle it serves) then ``n_random`` obstacles, in tenths."""
    g = generated
    lo, hi = g.min_obstacle_tenths, g.max_obstacle_tenths
    points = [a - g.margin_tenths for a in g.table.apex if lo <= a - g.margin_tenths <= hi]
    rng = random.Random(seed)
    return points + [rng.randint(lo, hi) for _ in range(n_random)]


def reference_angles(generated: GeneratedTable, obstacles_tenths: Sequence[int]) -> list[int]:
    return [table_lookup(generated.table, o + generated.margin_tenths) for o in obstacles_tenths]


def board_angles(board: Board, obstacles_tenths: Sequence[int]) -> list[int]:
    """Angles a board chose, via JUMP replies: a real board, the simavr rig, or the
    host-compiled firmware (``Board(SimLink(sim))``). Each JUMP runs to its end
    before the next, however long the firmware decides the sequence takes (after
    power-on it assumes the servo may be anywhere and waits for the longest travel)."""
    for key, value in FAST_SETTINGS.items():
        board.require(f"SET {key} {value}")
    out = []
    for o in obstacles_tenths:
        result = board.jump(format_tenths(o))
        if result.chosen is None:
            raise AssertionError(f"JUMP {format_tenths(o)} -> {result.reply.raw}")
        out.append(result.chosen.angle_tenths)
    return out


@dataclass(frozen=True)
class Comparison:
    """How many obstacles were compared and where two implementations differ."""

    count: int
    mismatches: list[tuple[int, int, int]]
    """(obstacle tenths, reference angle, other angle)."""


def compare(
    obstacles_tenths: Sequence[int], ref: Sequence[int], other: Sequence[int]
) -> Comparison:
    bad = [(o, r, x) for o, r, x in zip(obstacles_tenths, ref, other, strict=True) if r != x]
    return Comparison(len(obstacles_tenths), bad)
