"""Firmware budgets: flash and static RAM per PlatformIO env, and lookup cycles.

Builds the envs offline (firmware/pio-offline/build.py), reads the section sizes
of each ELF with avr-size, then measures ``table_lookup()`` on simavr's
ATmega328P: a bench program (firmware/tools/lookup_bench.c) calls it for every
table segment's edges and middle, both clamps and random targets, and
firmware/tools/lookup_cycles.c counts the CPU cycles of each call. The angles
are checked against the Python reference (codegen/lookup.py) on the way.

With a 2-D table (``--table-dir`` of a ``host codegen -o`` output made from a
calibration with ``height_surface``) the timed call is table_at_pressure() then
table_lookup_at() over (pressure, target) pairs: every gap's ends and middle at
the rows' points, below the lowest row, and random pairs.

Exit status 0 within budget, 1 over budget or a mismatch, 2 a tool missing.
Usage: python benchmarks/firmware_budget.py [--skip-build] [--table-dir DIR]
"""

from __future__ import annotations

import argparse
import itertools
import random
import re
import runpy
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from codegen.lookup import supply_at, supply_lookup, table_lookup, table_make  # noqa: E402
from host.board.generated import load_generated  # noqa: E402

FLASH_BUDGET = 12 * 1024
RAM_BUDGET = 1024
CYCLE_BUDGET = 400
CYCLE_BUDGET_2D = 3000
"""A 2-D lookup (0.19 ms at 16 MHz): the pressure's row (a scan of the rows), two
1-D lookups, one 32-bit division (~600 cycles on the AVR) and five Q15/Q16
multiplies. It runs twice per JUMP (at the command and at the end of priming),
never in a loop, beside a 16-conversion sensor reading of 1.7 ms."""
FIRMWARE = REPO / "firmware"
SIMAVR_FLAGS = [
    "-I/usr/include/simavr",
    "-lsimavr",
    "-lsimavrparts",
    "-lelf",
    "-lpthread",
    "-lutil",
]
AVR_FLAGS = ["-mmcu=atmega328p", "-DF_CPU=16000000UL", "-Os", "-std=gnu11", "-Wall", "-Werror"]


def sizes(elf: Path) -> tuple[int, int]:
    """(flash, static RAM) bytes: .text + .data, and .data + .bss + .noinit."""
    out = subprocess.run(["avr-size", "-A", str(elf)], capture_output=True, text=True, check=True)
    section = {m[1]: int(m[2]) for m in re.finditer(r"^(\.\w+)\s+(\d+)", out.stdout, re.M)}
    flash = section.get(".text", 0) + section.get(".data", 0)
    ram = section.get(".data", 0) + section.get(".bss", 0) + section.get(".noinit", 0)
    return flash, ram


def table_read(table_dir: Path) -> tuple[list[int], list[int]]:
    """A generated table's points, read back from its C file."""
    text = (table_dir / "src" / "jump_table.c").read_text()

    def column(name: str) -> list[int]:
        body = re.search(rf"{name}\[[^]]*\][^=]*=\s*\{{([^}}]*)\}}", text)
        assert body is not None, name
        return [int(v) for v in re.findall(r"(\d+)u", body[1])]

    return column("jump_table_apex"), column("jump_table_angle")


def inputs_make(apex: list[int], count: int = 200) -> list[int]:
    """Every segment's edges and middle, both clamps, and seeded random targets."""
    picks = {0, max(0, apex[0] - 1), min(0xFFFF, apex[-1] + 1), 0xFFFF}
    for lo, hi in itertools.pairwise(apex):
        picks |= {lo, lo + 1, (lo + hi) // 2, hi - 1}
    rng = random.Random(328)
    picks |= {rng.randint(apex[0], apex[-1]) for _ in range(count)}
    return sorted(picks)


def inputs_make_2d(supply: object) -> list[tuple[int, int]]:
    """(pressure, target) pairs: per gap its ends and middle, per row its points' edges,
    below the lowest row, and seeded random pairs."""
    rng = random.Random(328)
    pairs = {(supply.pressure[0] - 1, 500)}  # type: ignore[attr-defined]
    for j in range(supply.rows - 1):  # type: ignore[attr-defined]
        lo, hi = supply.pressure[j], supply.pressure[j + 1]  # type: ignore[attr-defined]
        apex = sorted(set(supply.row(j).apex) | set(supply.row(j + 1).apex))  # type: ignore[attr-defined]
        for p in (lo, (lo + hi) // 2, hi - 1):
            pairs |= {(p, a) for a in apex[:: max(1, len(apex) // 6)]}
    top = supply.pressure[-1]  # type: ignore[attr-defined]
    pairs |= {(rng.randint(supply.pressure[0], top + 50), rng.randint(0, 2500)) for _ in range(200)}  # type: ignore[attr-defined]
    return sorted(pairs)


def lookup_cycles(
    inputs: list[int], table_dir: Path, work: Path, pressures: list[int] | None = None
) -> list[tuple[int, int]]:
    """(cycles, angle) per input, from the AVR build on simavr."""
    header = work / "bench_inputs.h"
    values = ", ".join(f"{v}u" for v in inputs)
    text = (
        "#include <avr/pgmspace.h>\n#include <stdint.h>\n"
        f"#define BENCH_INPUT_COUNT {len(inputs)}u\n"
        f"static const uint16_t bench_inputs[] PROGMEM = {{{values}}};\n"
    )
    if pressures is not None:
        kpa = ", ".join(f"{v}u" for v in pressures)
        text += f"static const uint16_t bench_pressures[] PROGMEM = {{{kpa}}};\n"
    header.write_text(text)
    elf = work / "lookup_bench.elf"
    sources = [FIRMWARE / "tools" / "lookup_bench.c"]
    sources += [FIRMWARE / "src" / n for n in ("table_lookup.c", "crc32.c")]
    sources.append(table_dir / "src" / "jump_table.c")
    include_dirs = (work, table_dir / "include", FIRMWARE / "include", FIRMWARE / "hal" / "avr")
    includes = [f"-I{d}" for d in include_dirs]
    subprocess.run(
        ["avr-gcc", *AVR_FLAGS, *includes, *map(str, sources), "-o", str(elf)], check=True
    )
    runner = work / "lookup_cycles"
    subprocess.run(
        ["cc", str(FIRMWARE / "tools" / "lookup_cycles.c"), *SIMAVR_FLAGS, "-o", str(runner)],
        check=True,
    )
    out = subprocess.run([str(runner), str(elf)], capture_output=True, text=True, check=True)
    pairs = re.findall(r"^(\d+) (\d+)$", out.stdout, re.M)  # simavr logs to stdout too
    return [(int(c), int(a)) for c, a in pairs]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--skip-build", action="store_true", help="use the ELFs of the last offline build"
    )
    parser.add_argument(
        "--table-dir",
        type=Path,
        default=FIRMWARE,
        help="time the lookup on this `host codegen -o` output instead of the shipped table",
    )
    args = parser.parse_args()
    for tool in ("avr-gcc", "avr-size", "cc"):
        if shutil.which(tool) is None:
            print(f"firmware_budget: {tool} not found", file=sys.stderr)
            return 2
    builder = runpy.run_path(str(FIRMWARE / "pio-offline" / "build.py"))
    if args.skip_build:
        elves = {env: builder["elf_find"](env, builder["build_dir"]()) for env in builder["ENVS"]}
    else:
        elves = builder["build"](builder["ENVS"], REPO / "build" / "pio-core", [])
    failed = False
    print(f"{'env':<6} {'flash':>7} {'budget':>7} {'RAM':>6} {'budget':>7}")
    measured = {}
    for env, elf in elves.items():
        flash, ram = sizes(elf)
        measured[env] = (flash, ram)
        over = flash > FLASH_BUDGET or ram > RAM_BUDGET
        failed |= over
        verdict = "OVER BUDGET" if over else "ok"
        print(f"{env:<6} {flash:>7} {FLASH_BUDGET:>7} {ram:>6} {RAM_BUDGET:>7}  {verdict}")
    supply = load_generated(args.table_dir).supply
    if supply is not None:
        failed |= lookup_2d(supply, args.table_dir)
        print(figures_line(measured, -1, len(supply.points.apex)))
        return 1 if failed else 0
    apex, angle = table_read(args.table_dir)
    table = table_make(apex, angle)
    inputs = inputs_make(apex)
    with tempfile.TemporaryDirectory(prefix="lookup-bench.") as tmp:
        results = lookup_cycles(inputs, args.table_dir, Path(tmp))
    mismatches = [
        (t, a) for t, (_, a) in zip(inputs, results, strict=True) if table_lookup(table, t) != a
    ]
    worst, at = max((c, t) for t, (c, _) in zip(inputs, results, strict=True))
    over = worst > CYCLE_BUDGET
    failed |= over or bool(mismatches) or len(results) != len(inputs)
    print(
        f"table_lookup ({len(apex)} points): worst {worst} cycles (target {at / 10:.1f} mm) "
        f"over {len(inputs)} inputs, budget {CYCLE_BUDGET}: {'OVER BUDGET' if over else 'ok'}"
    )
    agreement = "identical" if not mismatches else f"{len(mismatches)} MISMATCHES {mismatches[:3]}"
    print(f"AVR angles vs codegen/lookup.py: {agreement}")
    print(figures_line(measured, worst, len(apex)))
    return 1 if failed else 0


def lookup_2d(supply: object, table_dir: Path) -> bool:
    """Time the 2-D lookup and check it against codegen/lookup.py; True on a failure."""
    pairs = inputs_make_2d(supply)
    with tempfile.TemporaryDirectory(prefix="lookup-bench.") as tmp:
        results = lookup_cycles([t for _, t in pairs], table_dir, Path(tmp), [p for p, _ in pairs])
    want = []
    for p, t in pairs:
        at = supply_at(supply, p)  # type: ignore[arg-type]
        want.append(0xFFFF if at is None else supply_lookup(supply, at, t))  # type: ignore[arg-type]
    mismatches = [(pt, a) for pt, (_, a), w in zip(pairs, results, want, strict=True) if a != w]
    worst, at = max((c, pt) for pt, (c, _) in zip(pairs, results, strict=True))
    over = worst > CYCLE_BUDGET_2D
    print(
        f"2-D lookup ({supply.rows} rows, {len(supply.points.apex)} points): worst {worst} "  # type: ignore[attr-defined]
        f"cycles (at {at[0] / 10:.1f} kPa, target {at[1] / 10:.1f} mm) over {len(pairs)} inputs, "
        f"budget {CYCLE_BUDGET_2D}: {'OVER BUDGET' if over else 'ok'}"
    )
    agreement = "identical" if not mismatches else f"{len(mismatches)} MISMATCHES {mismatches[:3]}"
    print(f"AVR angles vs codegen/lookup.py: {agreement}")
    return over or bool(mismatches) or len(results) != len(pairs)


def figures_line(measured: dict[str, tuple[int, int]], cycles: int, points: int) -> str:
    """The one line docs/FIRMWARE.md quotes (tests/test_firmware_avr.py keeps it current)."""
    if len(set(measured.values())) == 1:
        (flash, ram), envs = next(iter(measured.values())), " and ".join(measured)
        sizes_text = f"flash {flash} B of {FLASH_BUDGET}, static RAM {ram} B of {RAM_BUDGET} "
        sizes_text += f"({envs} alike)"
    else:
        sizes_text = "; ".join(
            f"{env}: flash {f} B of {FLASH_BUDGET}, static RAM {r} B of {RAM_BUDGET}"
            for env, (f, r) in measured.items()
        )
    lookup = f"table_lookup {cycles} cycles worst of {CYCLE_BUDGET}, {points} points"
    if cycles < 0:
        lookup = f"2-D table, {points} points (lookup above)"
    return f"figures: {sizes_text}; {lookup}"


if __name__ == "__main__":
    sys.exit(main())
