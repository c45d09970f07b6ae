"""The libFuzzer harness over the firmware core, in CI: the seeds, then a bounded run.

The harness (firmware/fuzz/fuzz_protocol.c) checks the safety invariants inline and
aborts on a violation, so "exit 0" means: no crash, no sanitizer report, no hang
and no invariant violation on any input executed. The full 1,000,000-input run is
``python benchmarks/fuzz_firmware.py`` (figures in docs/SAFETY.md).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
FUZZ = ROOT / "firmware" / "fuzz"
sys.path.insert(0, str(ROOT / "benchmarks"))


def _libfuzzer_works(tmp: Path) -> bool:
    """clang with the fuzzer runtime (Debian: clang + libclang-rt-14-dev) is present."""
    if shutil.which("clang") is None:
        return False
    probe = tmp / "probe.c"
    probe.write_text(
        "#include <stdint.h>\n#include <stddef.h>\n"
        "int LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }\n"
    )
    proc = subprocess.run(
        ["clang", "-fsanitize=fuzzer,address,undefined", str(probe), "-o", str(tmp / "probe")],
        capture_output=True,
        check=False,
    )
    return proc.returncode == 0


@pytest.fixture(scope="module")
def harness(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("fuzz")
    if not _libfuzzer_works(tmp):
        pytest.skip("clang with libFuzzer (-fsanitize=fuzzer) is not installed")
    out = tmp / "fuzz_protocol"
    subprocess.run([str(FUZZ / "build.sh"), str(out)], check=True, capture_output=True)
    return out


def test_every_seed_passes_the_invariants(harness: Path) -> None:
    """Each committed seed (valid commands, and regressions of found bugs) runs clean."""
    seeds = sorted((FUZZ / "corpus").iterdir())
    assert len(seeds) >= 15
    proc = subprocess.run(
        [str(harness), *map(str, seeds)], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "INVARIANT" not in proc.stderr


SET_KEEPS_THE_GATE_INSIDE = """    } else if (servo_angle() < servo_min_angle()) {
        servo_move(servo_min_angle()); /* keep the gate inside the new limits: every */
    } else if (servo_angle() > servo_max_angle()) {
        servo_move(servo_max_angle()); /* settle budget assumes travel within them */
    }"""

FIXES = [
    # SET servo_min_deg moves the gate into the new limits (fixed in f46bd15); without
    # it a manual prime's timeout vents before the gate is closed. The fix is taken
    # out of today's handler (the file has been restructured since).
    ("f46bd15", "commands_settings.c", "regress_servo_outside_new_limits"),
    # after a reset the gate may be outside the limits the reset loaded (limits SET,
    # not saved); without it a JUMP right after the reset exhausts too early.
    ("9241891", "servo.c", "regress_gate_outside_saved_limits"),
    # a settle time SET while the gate moves applies to that move; without it a
    # JUMP to the angle the gate is heading for exhausts at the old deadline.
    ("6c45229", "servo.c", "regress_settle_set_mid_move"),
]


def _before_fix(commit: str, source: str) -> str | None:
    """``source`` as it was before ``commit``'s fix, or None without the git history."""
    if source == "commands_settings.c":
        text = (ROOT / "firmware" / "src" / source).read_text()
        assert SET_KEEPS_THE_GATE_INSIDE in text
        return text.replace(SET_KEEPS_THE_GATE_INSIDE, "    }")
    old = subprocess.run(
        ["git", "show", f"{commit}^:firmware/src/{source}"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    return old.stdout if old.returncode == 0 else None


@pytest.mark.parametrize(("commit", "source", "seed_name"), FIXES)
def test_harness_catches_a_bug_it_found(
    harness: Path, tmp_path: Path, commit: str, source: str, seed_name: str
) -> None:
    """Not vacuous: rebuilt on the firmware before a fix, that fix's regression seed fails."""
    old = _before_fix(commit, source)
    if old is None:
        pytest.skip(f"git history with commit {commit} is not available")
    src = tmp_path / "src"
    shutil.copytree(ROOT / "firmware" / "src", src)
    (src / source).write_text(old)
    binary = tmp_path / "fuzz_old"
    subprocess.run(
        [
            "clang",
            "-g",
            "-O1",
            "-std=c11",
            "-fsanitize=fuzzer,address,undefined",
            f"-I{ROOT / 'firmware' / 'include'}",
            f"-I{ROOT / 'firmware' / 'hal' / 'host'}",
            *map(str, sorted(src.glob("*.c"))),
            str(ROOT / "firmware" / "hal" / "host" / "hal_host.c"),
            str(FUZZ / "fuzz_protocol.c"),
            "-o",
            str(binary),
        ],
        check=True,
        capture_output=True,
    )
    seed = FUZZ / "corpus" / seed_name
    proc = subprocess.run([str(binary), str(seed)], capture_output=True, text=True, check=False)
    assert proc.returncode != 0
    assert "INVARIANT VIOLATED" in proc.stderr and "EXHAUST before the servo" in proc.stderr
    ok = subprocess.run([str(harness), str(seed)], capture_output=True, text=True, check=False)
    assert ok.returncode == 0, ok.stderr[-2000:]


@pytest.mark.slow
def test_bounded_fuzz_run_finds_nothing(tmp_path: Path) -> None:
    """CI's bounded run: 20,000 inputs or 60 s, whichever comes first."""
    if not _libfuzzer_works(tmp_path):
        pytest.skip("clang with libFuzzer (-fsanitize=fuzzer) is not installed")
    import fuzz_firmware

    fuzz_firmware.BINARY = tmp_path / "fuzz_protocol"  # never race the benchmark's binary
    fuzz_firmware.build()
    figures = fuzz_firmware.run(20_000, 60, 10, 7, tmp_path / "work")
    assert figures.inputs_executed > 1000, figures
    assert (figures.crashes, figures.sanitizer_reports, figures.hangs) == (0, 0, 0), figures
    assert figures.invariant_violations == []
