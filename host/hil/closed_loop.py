"""Closed loop on the virtual bench: every obstacle the table serves, flown.

For obstacles from the table's minimum to its maximum in fixed steps, the
host-compiled firmware chooses and times each jump and the bench plant flies
it. Pass: every obstacle cleared, and every apex within the clearance margin
of its target. The figure of merit is the RMS of (apex - target).

The plant is the slow part (seconds per launch), so the flights run in a
process pool; the firmware runs first, in this process, one JUMP at a time,
so the firmware's state (the servo's previous angle) evolves as on a rig.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

from host.hil.sil import Chain, Flight, SimJump, fly, jump_on_sim

STEP_TENTHS = 50


def obstacle_sweep(lo: int, hi: int, step: int = STEP_TENTHS) -> list[int]:
    """lo, lo + step, ... up to hi, and hi itself (tenths of a mm)."""
    out = list(range(lo, hi + 1, step))
    if out[-1] != hi:
        out.append(hi)
    return out


@dataclass(frozen=True)
class LoopReport:
    flights: list[Flight]
    margin_mm: float

    @property
    def rms_mm(self) -> float:
        errs = [f.error_mm for f in self.flights]
        return math.sqrt(sum(e * e for e in errs) / len(errs))

    @property
    def all_cleared(self) -> bool:
        return all(f.cleared for f in self.flights)

    @property
    def within_margin(self) -> bool:
        return all(abs(f.error_mm) <= self.margin_mm for f in self.flights)

    def lines(self) -> list[str]:
        out = ["obstacle mm  target mm  angle deg  apex mm  error mm  cleared"]
        for f in self.flights:
            out.append(
                f"{f.obstacle_mm:11.1f}  {f.target_mm:9.1f}  {f.jump.angle_tenths / 10:9.1f}  "
                f"{f.height_mm:7.1f}  {f.error_mm:+8.1f}  {'yes' if f.cleared else 'NO'}"
            )
        worst = max(self.flights, key=lambda f: abs(f.error_mm))
        out.append(
            f"{len(self.flights)} jumps: RMS apex error {self.rms_mm:.2f} mm (target <= 3 mm), "
            f"worst {worst.error_mm:+.1f} mm at {worst.obstacle_mm:.1f} mm; "
            f"all cleared: {self.all_cleared}; within the {self.margin_mm:.1f} mm margin: "
            f"{self.within_margin}"
        )
        return out


def _fly(args: tuple[SimJump, str]) -> Flight:
    return fly(*args)


def parse_settings(items: list[str]) -> dict[str, int]:
    """``KEY=VALUE`` strings (command-line ``--set``) -> settings; bad ones are InputError."""
    from host.errors import InputError

    out = {}
    for item in items:
        key, _, value = item.partition("=")
        if not key or not value.isdigit():
            raise InputError(f"--set {item!r}: expected KEY=VALUE with a whole number")
        out[key] = int(value)
    return out


def apply_settings(sim: object, settings: dict[str, int]) -> None:
    """SET firmware settings (e.g. a rig's priming time) on the simulated board."""
    from host.board import Board
    from host.sim import SimLink

    board = Board(SimLink(sim))  # type: ignore[arg-type]
    board.drain(0.001)  # boot lines belong to no command
    for key, value in settings.items():
        reply = board.command(f"SET {key} {value}")
        if not reply.raw.startswith("OK SET"):
            raise ValueError(f"SET {key} {value} -> {reply.raw}")


def closed_loop(
    chain: Chain,
    preset: str = "paper",
    step: int = STEP_TENTHS,
    workers: int | None = None,
    settings: dict[str, int] | None = None,
) -> LoopReport:
    """Jump every obstacle of the sweep on ``chain``'s firmware and fly them all."""
    g = chain.generated
    apply_settings(chain.sim, settings or {})
    jumps = [
        jump_on_sim(chain.sim, o)
        for o in obstacle_sweep(g.min_obstacle_tenths, g.max_obstacle_tenths, step)
    ]
    refused = [j for j in jumps if not j.ok]
    if refused:
        raise AssertionError(f"the firmware refused: {[j.reply for j in refused]}")
    workers = workers or max(1, min(len(jumps), os.cpu_count() or 1))
    with ProcessPoolExecutor(workers) as pool:
        flights = list(pool.map(_fly, [(j, preset) for j in jumps]))
    return LoopReport(flights, g.margin_tenths / 10.0)
