"""Software in the loop: the firmware core (host-compiled) drives the virtual bench.

The chain the demo prints and the closed-loop test measures:
dataset -> calibration.json -> generated table -> firmware core with that
table -> ``JUMP`` -> the firmware's own valve/servo timeline -> the bench
plant (:func:`host.bench.plant.simulate_launch`) -> flight height. Nothing in
between is re-implemented: the angle and the timing are whatever the firmware
did, so a firmware sequencing bug shows up as a missed apex.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from host.board.generated import GeneratedTable, load_generated
from host.board.lines import Evt, format_tenths

Progress = Callable[[str], None]
Command = tuple[float, str, float]
SEQUENCE_LIMIT_S = 30.0


def _quiet(_: str) -> None:
    pass


@dataclass
class SimJump:
    """One JUMP on the host-compiled firmware: reply, events, the plant's commands."""

    obstacle_tenths: int
    reply: str
    target_tenths: int = 0
    angle_tenths: int = 0
    events: list[Evt] = field(default_factory=list)
    commands: list[Command] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.reply.startswith("OK JUMP")


def jump_on_sim(sim: object, obstacle_tenths: int) -> SimJump:
    """Send ``JUMP`` to a :class:`host.sim.FirmwareSim` and run it to its end.

    The jump goes through the one client loop (:meth:`host.board.Board.jump` over
    :class:`host.sim.SimLink`). The valve/servo commands come from the simulator's
    recorded output timeline (not from the EVT lines), in seconds since the PRIME
    stamp; the state just before the jump is the first command, so the plant
    starts where the servo really was.
    """
    from host.board import Board
    from host.sim import SimLink

    sim.run(1)  # type: ignore[attr-defined]
    sim.read_bytes()  # type: ignore[attr-defined]  # boot events belong to no jump
    before = list(sim.timeline)  # type: ignore[attr-defined]
    start_valve = "SUPPLY" if before and before[-1].supply else "EXHAUST"
    start_angle = before[-1].angle_deg if before else 0.0
    done = Board(SimLink(sim)).jump(format_tenths(obstacle_tenths), SEQUENCE_LIMIT_S)  # type: ignore[arg-type]
    result = SimJump(obstacle_tenths, done.reply.raw, events=done.events)
    if done.chosen is None:
        return result
    result.target_tenths = done.chosen.target_tenths
    result.angle_tenths = done.chosen.angle_tenths
    prime = next((e.ms for e in result.events if e.name == "PRIME"), 0)
    samples = sim.timeline[len(before) :]  # type: ignore[attr-defined]
    result.commands = [(0.0, start_valve, start_angle)] + [
        (max(0.0, (s.ms - prime) / 1000.0), "SUPPLY" if s.supply else "EXHAUST", s.angle_deg)
        for s in samples
    ]
    return result


@dataclass(frozen=True)
class Flight:
    """What the bench did with a jump's timeline."""

    jump: SimJump
    height_mm: float
    separated: bool

    @property
    def target_mm(self) -> float:
        return self.jump.target_tenths / 10.0

    @property
    def obstacle_mm(self) -> float:
        return self.jump.obstacle_tenths / 10.0

    @property
    def cleared(self) -> bool:
        return self.separated and self.height_mm >= self.obstacle_mm

    @property
    def error_mm(self) -> float:
        """Achieved apex minus the target apex."""
        return self.height_mm - self.target_mm


def fly(
    jump: SimJump, preset: str = "paper", seed: int | None = None, supply_pa: float | None = None
) -> Flight:
    """Hand the firmware's timeline to the virtual bench plant (primed from the regulated
    supply, or from a tank settling at ``supply_pa`` gauge)."""
    from host.bench.plant import simulate_launch

    result = simulate_launch(jump.commands, preset=preset, seed=seed, supply_pa=supply_pa)
    return Flight(jump, float(result.height_mm), bool(result.separated))


@dataclass
class Chain:
    """A calibration, its generated table and the firmware core built with it."""

    calibration: Path
    table_dir: Path
    generated: GeneratedTable
    sim: object
    notes: list[str] = field(default_factory=list)


def calibrate(dataset: Path, out: Path, model: str, progress: Progress) -> Path:
    """``host calibrate``'s step (:func:`host.calibrate.run.calibrate`); returns ``out``."""
    from host.calibrate.run import calibrate as calibrate_dataset
    from host.models.interface import CalibrateOptions

    calibrate_dataset(dataset, out, CalibrateOptions(model=model), progress)
    return out


def generate_table(calibration: Path, table_dir: Path) -> list[str]:
    """``host codegen``'s step (:mod:`codegen.generate`) into ``table_dir``; its summary."""
    from codegen.generate import generate, summary, write_files

    gen = generate(calibration)
    write_files(gen, table_dir)
    return summary(gen)


def build_chain(
    scratch: Path,
    dataset: Path | None = None,
    calibration: Path | None = None,
    model: str = "dynamic",
    progress: Progress = _quiet,
) -> Chain:
    """Calibrate ``dataset`` (unless ``calibration`` is given), generate, build the core."""
    from host.sim import FirmwareSim

    scratch.mkdir(parents=True, exist_ok=True)
    notes = []
    if calibration is None:
        if dataset is None:
            raise ValueError("build_chain needs a dataset or a calibration")
        progress(f"calibrating {dataset} with the {model} model")
        calibration = calibrate(dataset, scratch / "calibration.json", model, progress)
    table_dir = scratch / "firmware"
    notes += generate_table(calibration, table_dir)
    for line in notes:
        progress(line)
    progress("building the firmware core for the host with this table")
    sim = FirmwareSim(table_dir=table_dir)
    return Chain(calibration, table_dir, load_generated(table_dir), sim, notes)


def stderr_progress(prefix: str) -> Progress:
    def report(message: str) -> None:
        print(f"{prefix}: {message}", file=sys.stderr, flush=True)

    return report


def describe_flight(flight: Flight) -> list[str]:
    """The event timeline, target vs achieved apex and the verdict, as printed lines."""
    j = flight.jump
    out = [j.reply]
    t0 = j.events[0].ms if j.events else 0
    out += [f"  {e.ms - t0:>6} ms  {e.name} {' '.join(e.args)}".rstrip() for e in j.events]
    verdict = "CLEARED" if flight.cleared else "NOT cleared"
    out.append(
        f"obstacle {flight.obstacle_mm:.1f} mm, target apex {flight.target_mm:.1f} mm, "
        f"bench apex {flight.height_mm:.1f} mm ({flight.error_mm:+.1f} mm): {verdict}"
    )
    return out
