"""The AVR build: offline PlatformIO build, budgets, and a boot on simavr."""

from __future__ import annotations

import importlib.util
import json
import math
import re
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from host.cli import main

REPO = Path(__file__).resolve().parents[1]
TOOLS = ("avr-gcc", "avr-size", "simavr", "cc")
missing = [tool for tool in TOOLS if shutil.which(tool) is None]
missing += [mod for mod in ("platformio", "SCons") if importlib.util.find_spec(mod) is None]
needs_avr = pytest.mark.skipif(bool(missing), reason=f"AVR toolchain missing: {missing}")
pytestmark = [pytest.mark.avr, needs_avr]


@pytest.fixture(scope="module")
def budget_run() -> subprocess.CompletedProcess:
    """One offline build of both envs plus the budget benchmark (also used by CI)."""
    return subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "firmware_budget.py")],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=600,
    )


def elf(env: str) -> Path:
    """The ELF the offline build made for ``env`` (its build dir is the script's to say)."""
    import runpy

    builder = runpy.run_path(str(REPO / "firmware" / "pio-offline" / "build.py"))
    return builder["elf_find"](env, builder["build_dir"]())


def test_offline_build_is_within_budget(budget_run):
    assert budget_run.returncode == 0, budget_run.stdout + budget_run.stderr
    out = budget_run.stdout
    assert "uno " in out and "nano " in out and "OVER BUDGET" not in out
    assert "AVR angles vs codegen/lookup.py: identical" in out


def test_lookup_stays_in_budget_for_a_large_table(budget_run, tmp_path):
    """A wiggly curve spends ~120 points: the deepest binary search codegen makes."""
    angles = [float(a) for a in range(161)]
    heights, top = [], 0.0
    for a in angles:
        top = max(top, 20 + 0.8 * a + 3 * math.sin(0.9 * a))
        heights.append(round(top + 0.05 * a, 3))
    doc = json.loads((REPO / "tests" / "data" / "paper_shaped_calibration.json").read_text())
    doc["height_curve"]["height_mm"] = heights
    cal = tmp_path / "calibration.json"
    cal.write_text(json.dumps(doc))
    out = tmp_path / "fw"
    assert main(["codegen", str(cal), "-o", str(out), "--points", "128"]) == 0
    script = REPO / "benchmarks" / "firmware_budget.py"
    run = subprocess.run(
        [sys.executable, str(script), "--skip-build", "--table-dir", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    assert re.search(r"table_lookup \((1[01]\d|12\d) points\)", run.stdout), run.stdout
    figures = re.search(r"table_lookup (\d+) cycles worst of \d+, (\d+) points", run.stdout)
    assert figures, run.stdout
    cycles, points = figures.groups()
    doc = " ".join((REPO / "docs" / "FIRMWARE.md").read_text().split())
    assert f"a {points}-point table from a wiggly curve" in doc and f": {cycles} cycles." in doc


def test_the_figures_in_docs_firmware_are_the_measured_ones(budget_run):
    """Issue 16 item 15: FIRMWARE.md quoted 10 points, 8268 B, 261 cycles while the
    budget measured 8 points, 8252 B, 234 cycles; now it quotes the script's line."""
    assert budget_run.returncode == 0, budget_run.stdout + budget_run.stderr
    last = budget_run.stdout.strip().splitlines()[-1]
    assert last.startswith("figures: flash ")
    assert f"\n    {last}\n" in (REPO / "docs" / "FIRMWARE.md").read_text(), last


def test_production_build_has_no_test_hooks(budget_run):
    assert budget_run.returncode == 0
    for env in ("uno", "nano"):
        data = elf(env).read_bytes()
        assert b"HANG" not in data and b"STATUS?" in data


def test_firmware_boots_on_simavr_with_the_banner(budget_run):
    assert budget_run.returncode == 0
    cmd = ["simavr", "-m", "atmega328p", "-f", "16000000", str(elf("uno"))]
    try:
        done = subprocess.run(cmd, capture_output=True, timeout=2)
        out = done.stdout + done.stderr
    except subprocess.TimeoutExpired as exc:  # the firmware never exits
        out = (exc.stdout or b"") + (exc.stderr or b"")  # simavr logs the UART to stderr
    text = out.decode("ascii", errors="replace")
    assert "READY ipam-sofd 0.1.0 TABLE " in text


@pytest.fixture(scope="module")
def scripted(tmp_path_factory) -> Callable[[str, int, int], list[str]]:
    """Run a test-hooks AVR build on simavr, type one line, return the UART lines."""
    work = tmp_path_factory.mktemp("avr-script")
    firmware = REPO / "firmware"
    elf = work / "fw-test-hooks.elf"
    sources = sorted((firmware / "src").glob("*.c")) + sorted(
        (firmware / "hal" / "avr").glob("*.c")
    )
    flags = ["-mmcu=atmega328p", "-DF_CPU=16000000UL", "-DFW_TEST_HOOKS", "-Os", "-std=gnu11"]
    flags += ["-Wall", "-Wextra", "-Werror", "-flto", "-Wl,--gc-sections"]
    includes = [f"-I{firmware / 'include'}", f"-I{firmware / 'hal' / 'avr'}"]
    subprocess.run(["avr-gcc", *flags, *includes, *map(str, sources), "-o", str(elf)], check=True)
    runner = work / "uart_script"
    simavr = ["-I/usr/include/simavr", "-lsimavr", "-lsimavrparts", "-lelf", "-lpthread", "-lutil"]
    tool = firmware / "tools" / "uart_script.c"
    subprocess.run(["cc", str(tool), *simavr, "-o", str(runner)], check=True)

    def run(line: str, wait_ms: int, run_ms: int) -> list[str]:
        cmd = [str(runner), str(elf), str(wait_ms), line, str(run_ms)]
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=True)
        return [text for text in out.stdout.splitlines() if not text.startswith("Loaded ")]

    return run


def test_watchdog_resets_a_hung_avr_and_the_boot_says_so(scripted):
    lines = scripted("HANG", 50, 1000)
    assert lines[0].startswith("READY ") and lines[2] == "OK HANG"
    assert lines[3].startswith("READY ")  # the watchdog (500 ms) reset the MCU
    assert lines[4].endswith(" RESET WATCHDOG")


def _shipped_margin_tenths() -> int:
    header = (REPO / "firmware" / "include" / "jump_table.h").read_text()
    return int(re.search(r"#define JUMP_TABLE_MARGIN_TENTHS (\d+)u", header).group(1))


def test_jump_timing_on_the_avr_build(scripted):
    lines = scripted("JUMP 100", 50, 1800)
    stamps = {line.split()[2]: int(line.split()[1]) for line in lines if line.startswith("EVT ")}
    target = (1000 + _shipped_margin_tenths()) / 10
    assert any(line.startswith(f"OK JUMP 100.0 TARGET {target:.1f} ANGLE ") for line in lines)
    assert stamps["SERVO"] == stamps["PRIME"]
    assert stamps["EXHAUST"] - stamps["PRIME"] == 1000
    assert stamps["DONE"] - stamps["EXHAUST"] == 500
