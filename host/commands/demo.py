"""``host demo``: the whole chain on the shipped reference data, no hardware."""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from host.board.cliopts import obstacle_tenths
from host.board.lines import format_tenths

HELP = (
    "calibrate the reference data, generate the table, simulate JUMP 120 on the bench, "
    "then one jump from a drained tank"
)
DESCRIPTION = """\
With no arguments: calibrates data/reference, generates the lookup table into a
scratch folder, builds the firmware core for the host with it, runs JUMP 120 and
flies the firmware's valve/servo timeline on the virtual bench, printing every
step (fits, table CRC, timeline, apex vs obstacle). Then one jump from a tank
that has drained (the bench's tank model), flown with that 1-D table and with
the 2-D table of data/supply_calibration.json (obstacle x supply pressure). No
hardware needed.
"""
REFERENCE = Path(__file__).resolve().parents[2] / "data" / "reference"
SUPPLY_CALIBRATION = Path(__file__).resolve().parents[2] / "data" / "supply_calibration.json"
"""The dynamic model fitted to the bench's supply sweep (docs/CODEGEN.md, "2-D table")."""
LOW_TANK_KPA = 235.0
"""The tank before the demo's low-pressure jump (the prime settles it near 215 kPa)."""
LOW_TANK_OBSTACLE = "60"
REFERENCE_RIG_SETTINGS = ("prime_timeout_ms=6000", "prime_ms=3000")
"""The reference rig's tube needs ~3 s of priming to settle at the static extension
its dataset launched from (the firmware's default is 1 s); see docs/HIL.md."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``host demo`` (all optional)."""
    parser.add_argument("--dataset", type=Path, default=REFERENCE, help="(data/reference)")
    parser.add_argument("--model", default="dynamic", help="model to fit (dynamic)")
    parser.add_argument("--jump", default="120", metavar="OBSTACLE_MM", help="(120)")
    parser.add_argument("--preset", default="paper", help="virtual bench preset (paper)")
    parser.add_argument("--keep", type=Path, help="keep the scratch folder here")
    parser.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="firmware setting to SET before the jump (repeatable; default: "
        + " ".join(REFERENCE_RIG_SETTINGS)
        + ")",
    )


def _step(title: str) -> None:
    print(f"\n== {title}", flush=True)


def run(args: argparse.Namespace) -> int:
    """Run and print the chain; 0 when the bench cleared the obstacle."""
    from host.calibrate.document import read
    from host.calibrate.table import format_table
    from host.hil.closed_loop import apply_settings, parse_settings
    from host.hil.sil import build_chain, describe_flight, fly, jump_on_sim

    obstacle = obstacle_tenths(args.jump, "--jump")
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="ipam-demo-") as tmp:
        scratch = args.keep or Path(tmp)
        _step(f"1. calibrate {args.dataset} ({args.model} model)")
        chain = build_chain(scratch, args.dataset, None, args.model, progress=_progress)
        document = read(chain.calibration).document
        print(format_table(document["launch_table"]), end="")
        _step("2. table generated into a scratch folder")
        g = chain.generated
        print(f"{chain.table_dir}: CRC32 {g.crc:08x}, {len(g.table.apex)} points")
        _step(f"3. firmware core (host build) runs JUMP {format_tenths(obstacle)}")
        settings = parse_settings(args.set or list(REFERENCE_RIG_SETTINGS))
        apply_settings(chain.sim, settings)
        for key, value in settings.items():
            print(f"SET {key} {value}")
        jump = jump_on_sim(chain.sim, obstacle)
        if not jump.ok:
            lo, hi = g.min_obstacle_tenths, g.max_obstacle_tenths
            print(f"JUMP {format_tenths(obstacle)} -> {jump.reply}")
            obstacle = min(max(obstacle, lo), hi)
            print(
                f"(this calibration's table clears {format_tenths(lo)}..{format_tenths(hi)} mm "
                f"with a {format_tenths(g.margin_tenths)} mm margin; jumping "
                f"{format_tenths(obstacle)} mm instead)"
            )
            jump = jump_on_sim(chain.sim, obstacle)
        _step(f"4. virtual bench ({args.preset} preset) flies the firmware's timeline")
        flight = fly(jump, args.preset)
        print("\n".join(describe_flight(flight)))
        low_ok = _low_tank(scratch, chain.sim, settings, args.preset)
    print(f"\ndemo finished in {time.monotonic() - start:.1f} s")
    return 0 if flight.cleared and low_ok else 1


def _low_tank(scratch: Path, sim_1d: object, settings: dict[str, int], preset: str) -> bool:
    """Step 5: one jump from a tank that has drained, with the 1-D table and the 2-D one."""
    from codegen.generate import generate, summary, write_files
    from host.bench.plant import _rig
    from host.bench.tank import Tank, after_draw_pa
    from host.hil.closed_loop import apply_settings
    from host.hil.sil import describe_flight, fly
    from host.hil.tank_loop import Shot, jumps_on
    from host.sim import FirmwareSim

    primed = after_draw_pa(_rig(preset), Tank(), LOW_TANK_KPA * 1e3) / 1e3
    shot = Shot(LOW_TANK_KPA, primed, obstacle_tenths(LOW_TANK_OBSTACLE, "obstacle"))
    _step(
        f"5. the tank has drained to {LOW_TANK_KPA:g} kPa (the prime settles at {primed:.1f}): "
        f"JUMP {LOW_TANK_OBSTACLE}"
    )
    print("with the 1-D table above (made at 250 kPa; JUMP does not read the sensor):")
    (one_d,) = jumps_on(sim_1d, [shot])
    print("\n".join(describe_flight(fly(one_d, preset, supply_pa=primed * 1e3))))
    gen = generate(SUPPLY_CALIBRATION)
    write_files(gen, scratch / "firmware-2d")
    print(f"\nwith the 2-D table of {SUPPLY_CALIBRATION.name} (bench supply sweep 150-300 kPa):")
    for line in summary(gen)[:1]:
        print(f"  {line}")
    sim_2d = FirmwareSim(table_dir=scratch / "firmware-2d")
    apply_settings(sim_2d, settings)
    (two_d,) = jumps_on(sim_2d, [shot])
    flight = fly(two_d, preset, supply_pa=primed * 1e3)
    print("\n".join(describe_flight(flight)))
    return flight.cleared


def _progress(message: str) -> None:
    print(f"  {message}", flush=True)
