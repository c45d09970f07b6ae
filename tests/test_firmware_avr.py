"""The AVR build: offline PlatformIO build, budgets, and a boot on simavr."""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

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
    (found,) = (REPO / ".pio" / "build" / env).glob("*.elf")
    return found


def test_offline_build_is_within_budget(budget_run):
    assert budget_run.returncode == 0, budget_run.stdout + budget_run.stderr
    out = budget_run.stdout
    assert "uno " in out and "nano " in out and "OVER BUDGET" not in out
    assert "AVR angles vs codegen/lookup.py: identical" in out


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
