"""Closed loop from a draining tank: the 2-D table and a 1-D table, same session.

A session of jumps at random obstacle heights while a tank (:mod:`host.bench.tank`)
drains from its pump's cut-off and the pump refills it between jumps (random
gaps). Every jump is flown twice on the virtual bench, once by the firmware
built with the 2-D table (obstacle x supply) and once by the firmware built with
a 1-D table (one pressure), each primed from the same tank state: the sensor
reads the tank before the prime and the settled pressure at its end, and the
plant primes from that settled pressure. Obstacles are drawn within what the
2-D table clears at the settled pressure, so the same obstacle may lie outside
the 1-D table's range (it then refuses: ERR RANGE).
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from host.hil.sil import Flight, SimJump, fly, jump_on_sim


@dataclass(frozen=True)
class Shot:
    """One jump of the session: the tank before the prime, after it, the obstacle."""

    tank_kpa: float
    primed_kpa: float
    obstacle_tenths: int


def tank_session(table: object, n: int, seed: int, preset: str = "paper") -> list[Shot]:
    """``n`` jumps from a full tank; obstacles uniform over 10..90 % of the 2-D table's
    range at each shot's settled pressure (``table``: a :class:`codegen.lookup.SupplyTable`)."""
    from codegen.lookup import supply_at, supply_range
    from host.bench.plant import _rig
    from host.bench.tank import Tank, after_draw_pa, refilled_pa

    rig, tank = _rig(preset), Tank()
    rng = np.random.default_rng(seed)
    p = tank.cutoff_pa
    shots = []
    for _ in range(n):
        primed = after_draw_pa(rig, tank, p)
        at = supply_at(table, round(primed / 100))  # type: ignore[arg-type]
        if at is None:
            raise ValueError(f"the tank fell to {primed / 1e3:.1f} kPa, below the 2-D table")
        lo, hi = supply_range(table, at)  # type: ignore[arg-type]
        shots.append(Shot(p / 1e3, primed / 1e3, round(lo + rng.uniform(0.1, 0.9) * (hi - lo))))
        p = refilled_pa(tank, primed, float(rng.uniform(1.5, 6.0)))
    return shots


def counts_for(kpa: float) -> int:
    from host.board.pressure import counts_at_kpa

    return counts_at_kpa(kpa)


def jumps_on(sim: object, shots: list[Shot]) -> list[SimJump]:
    """Each shot on one simulated board: the sensor reads the tank, then the settled
    pressure once the valve is at SUPPLY."""
    out = []
    for s in shots:
        sim.set_adc(0, counts_for(s.tank_kpa), counts_for(s.primed_kpa))  # type: ignore[attr-defined]
        out.append(jump_on_sim(sim, s.obstacle_tenths))
    return out


def _fly(args: tuple[SimJump, str, float]) -> Flight:
    jump, preset, kpa = args
    return fly(jump, preset, supply_pa=kpa * 1e3)


@dataclass(frozen=True)
class TankReport:
    shots: list[Shot]
    two_d: list[Flight | None]
    one_d: list[Flight | None]

    @staticmethod
    def rms(flights: list[Flight | None]) -> float:
        errs = [f.error_mm for f in flights if f is not None]
        return math.sqrt(sum(e * e for e in errs) / len(errs)) if errs else math.nan

    @staticmethod
    def cleared(flights: list[Flight | None]) -> int:
        return sum(1 for f in flights if f is not None and f.cleared)

    def lines(self) -> list[str]:
        out = [
            " #  tank kPa  primed kPa  obstacle mm | 2-D target  angle  apex   error | "
            "1-D target  angle  apex   error"
        ]

        def cells(f: Flight | None) -> str:
            if f is None:
                return f"{'refused':>31}"
            return (
                f"{f.target_mm:10.1f}  {f.jump.angle_tenths / 10:5.1f}  {f.height_mm:5.1f}  "
                f"{f.error_mm:+6.1f}{'' if f.cleared else '!'}"
            )

        for i, (s, a, b) in enumerate(zip(self.shots, self.two_d, self.one_d, strict=True)):
            out.append(
                f"{i + 1:2d}  {s.tank_kpa:8.1f}  {s.primed_kpa:10.1f}  "
                f"{s.obstacle_tenths / 10:11.1f} |{cells(a)} |{cells(b)}"
            )
        lo = min(s.primed_kpa for s in self.shots)
        hi = max(s.primed_kpa for s in self.shots)
        n = len(self.shots)
        flown = sum(1 for f in self.one_d if f is not None)
        out.append(
            f"{n} jumps, primed at {lo:.1f}..{hi:.1f} kPa: 2-D table apex RMS "
            f"{self.rms(self.two_d):.2f} mm against target (target <= 3 mm), cleared "
            f"{self.cleared(self.two_d)}/{n}; 1-D table: flew {flown}/{n} (refused "
            f"{n - flown}), apex RMS {self.rms(self.one_d):.2f} mm, cleared "
            f"{self.cleared(self.one_d)}/{n}"
        )
        return out


def tank_loop(
    sim_2d: object,
    sim_1d: object,
    shots: list[Shot],
    preset: str = "paper",
    workers: int | None = None,
) -> TankReport:
    """Fly the session with both firmwares; the flights run in a process pool."""
    j2, j1 = jumps_on(sim_2d, shots), jumps_on(sim_1d, shots)
    todo = [(j, preset, s.primed_kpa) for j, s in zip(j2 + j1, shots + shots, strict=True) if j.ok]
    workers = workers or max(1, min(len(todo), os.cpu_count() or 1))
    with ProcessPoolExecutor(workers) as pool:
        flown = iter(list(pool.map(_fly, todo)))
    both = [next(flown) if j.ok else None for j in j2 + j1]
    return TankReport(shots, both[: len(shots)], both[len(shots) :])
