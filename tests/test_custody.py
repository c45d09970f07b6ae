"""Chain of custody: dataset -> calibration.json -> generated table -> flashed firmware.

Each link carries a hash of the one before it:

* calibration.json ``dataset.sha256`` = the dataset's sha256 (host.dataset);
* the generated table stamps the calibration's sha256 prefix and its own CRC32
  (``JUMP_TABLE_CAL_SHA256``, ``JUMP_TABLE_CRC32``);
* the firmware reports the table CRC it computed at boot (``READY``/``INFO?``) and
  the calibration stamp (``ID?``).

For every link we build a mismatch and show it is detected and *named* with both
hashes; for the last link (the board) we show ``host jump`` refuses to fire, the
valve pin never moves on the simavr rig, and ``--force`` overrides it. The dataset
link is checked again at JUMP time (``host jump --dataset``), before the port
is opened.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
from collections.abc import Iterator
from pathlib import Path

import pytest
from device import elf_build, simavr_or_skip

from dataset_builder import build_dataset
from host.cli import main
from host.dataset import load_dataset

ROOT = Path(__file__).resolve().parent.parent
PROVISIONAL = ROOT / "tests" / "data" / "paper_shaped_calibration.json"


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main(argv)
        except SystemExit as exc:
            status = int(exc.code or 0)
    return status, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def chain(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Two complete chains: A (the test dataset) and B (the provisional calibration)."""
    base = tmp_path_factory.mktemp("custody")
    ds = build_dataset(base / "ds")
    cal_a = base / "cal_a.json"
    status, _, err = run_cli(["calibrate", str(ds), "-o", str(cal_a)])
    assert status == 0, err
    # Chain A's table: the fitted curve of the tiny test dataset is too flat for a
    # table, so A's table comes from the provisional curve raised by 10 % instead,
    # stamped with A's own hashes (what matters here is that A and B differ).
    doc_a = json.loads(cal_a.read_text())
    prov = json.loads(PROVISIONAL.read_text())
    doc_a["height_curve"] = prov["height_curve"]
    doc_a["height_curve"]["height_mm"] = [1.1 * h for h in prov["height_curve"]["height_mm"]]
    doc_a["launch_table"] = prov["launch_table"]
    doc_a["rig"] = prov["rig"]
    cal_a.write_text(json.dumps(doc_a, indent=1))
    fw_a, fw_b = base / "fw_a", base / "fw_b"
    for cal, out in ((cal_a, fw_a), (PROVISIONAL, fw_b)):
        status, _, err = run_cli(["codegen", str(cal), "-o", str(out)])
        assert status == 0, err
    return {"ds": ds, "cal_a": cal_a, "cal_b": PROVISIONAL, "fw_a": fw_a, "fw_b": fw_b}


def define(fw: Path, name: str) -> str:
    text = (fw / "include" / "jump_table.h").read_text()
    match = re.search(rf"#define {name} (\S+)", text)
    assert match, name
    return match.group(1).strip('"').rstrip("UuLl")


# ---- link 1: dataset -> calibration ----------------------------------------------------


@pytest.fixture
def other(tmp_path: Path) -> Path:
    """A dataset that differs from chain A's by one static row (another sha256)."""
    ds = build_dataset(tmp_path / "other")
    (ds / "static.csv").write_text((ds / "static.csv").read_text() + "3,300,54.1\n")
    return ds


def test_calibration_records_the_dataset_hash(chain: dict[str, Path]) -> None:
    doc = json.loads(chain["cal_a"].read_text())
    assert doc["dataset"]["sha256"] == load_dataset(chain["ds"]).sha256


def test_report_names_both_hashes_for_a_dataset_mismatch(
    chain: dict[str, Path], tmp_path: Path, other: Path
) -> None:
    status, _, err = run_cli(
        ["report", str(other), str(chain["cal_a"]), "-o", str(tmp_path / "report")]
    )
    assert status == 2
    want = load_dataset(chain["ds"]).sha256
    have = load_dataset(other).sha256
    assert want in err and have in err, err
    assert not (tmp_path / "report").exists()


# ---- link 2: calibration -> generated table ------------------------------------------


def test_generated_table_stamps_the_calibration(chain: dict[str, Path]) -> None:
    import hashlib

    sha_a = hashlib.sha256(chain["cal_a"].read_bytes()).hexdigest()
    assert sha_a.startswith(define(chain["fw_a"], "JUMP_TABLE_CAL_SHA256"))
    assert define(chain["fw_a"], "JUMP_TABLE_CRC32") != define(chain["fw_b"], "JUMP_TABLE_CRC32")


def test_codegen_check_detects_a_table_from_another_calibration(chain: dict[str, Path]) -> None:
    status, out, _ = run_cli(["codegen", str(chain["cal_a"]), "-o", str(chain["fw_b"]), "--check"])
    assert status == 1
    assert "out of date" in out
    stamp_a = define(chain["fw_a"], "JUMP_TABLE_CAL_SHA256")
    stamp_b = define(chain["fw_b"], "JUMP_TABLE_CAL_SHA256")
    assert stamp_a in out and stamp_b in out, out  # the diff shows both stamps


# ---- link 3: generated table -> flashed firmware (simavr rig, real firmware) ----------


@pytest.fixture(scope="module")
def board_b(chain: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """ELF of a board flashed with chain B's table (skips without the AVR tools)."""
    simavr_or_skip()
    yield elf_build(tmp_path_factory.mktemp("elf") / "board_b.elf", chain["fw_b"])


@contextlib.contextmanager
def rig(elf: Path) -> Iterator[object]:
    from host.simavr import Rig

    with Rig(elf) as r:
        yield r


def _supply_edges(r: object) -> list[tuple[int, int]]:
    return [e for e in r.trace().valve if e[1] == 1]  # type: ignore[attr-defined]


@pytest.mark.avr
@pytest.mark.slow
def test_jump_refused_when_the_board_runs_another_table(
    chain: dict[str, Path], board_b: Path
) -> None:
    """Board flashed with B, host holds A: refused, both CRCs named, valve untouched."""
    crc_a = define(chain["fw_a"], "JUMP_TABLE_CRC32")[2:]
    crc_b = define(chain["fw_b"], "JUMP_TABLE_CRC32")[2:]
    with rig(board_b) as r:
        status, _, err = run_cli(
            ["jump", "100", "--port", r.port, "--firmware-dir", str(chain["fw_a"])]  # type: ignore[attr-defined]
        )
        assert status == 1
        lines = err.strip().splitlines()
        assert len(lines) == 1 and crc_a in lines[0] and crc_b in lines[0], err
        assert "force" in lines[0]
        assert _supply_edges(r) == [], "the valve opened although JUMP was refused"


@pytest.mark.avr
@pytest.mark.slow
def test_jump_refused_against_another_calibration(chain: dict[str, Path], board_b: Path) -> None:
    """``--calibration A`` against board B: both calibration stamps (the board's ID?
    and A's sha256 prefix) are named."""
    with rig(board_b) as r:
        status, _, err = run_cli(
            ["jump", "100", "--port", r.port, "--calibration", str(chain["cal_a"])]  # type: ignore[attr-defined]
        )
        assert status == 1
        assert define(chain["fw_a"], "JUMP_TABLE_CAL_SHA256") in err, err
        assert define(chain["fw_b"], "JUMP_TABLE_CAL_SHA256") in err, err
        assert str(chain["cal_a"]) in err
        assert _supply_edges(r) == []


@pytest.mark.avr
@pytest.mark.slow
def test_force_overrides_and_says_so(chain: dict[str, Path], board_b: Path) -> None:
    with rig(board_b) as r:
        status, out, err = run_cli(
            ["jump", "100", "--port", r.port, "--firmware-dir", str(chain["fw_a"]), "--force"]  # type: ignore[attr-defined]
        )
        assert "warning: board table CRC" in out and "--force" in out, out
        assert status == 0, err
        assert _supply_edges(r), "a forced JUMP primes the valve"


@pytest.mark.avr
@pytest.mark.slow
def test_matching_chain_jumps(chain: dict[str, Path], board_b: Path) -> None:
    with rig(board_b) as r:
        status, out, err = run_cli(
            ["jump", "100", "--port", r.port, "--firmware-dir", str(chain["fw_b"])]  # type: ignore[attr-defined]
        )
        assert status == 0, err
        assert "DONE" in out and "warning" not in out


# ---- link 1 again, at JUMP time ---------------------------------------------------------


def test_jump_refuses_a_calibration_fitted_to_other_data(
    chain: dict[str, Path], tmp_path: Path, other: Path
) -> None:
    """Link 1 at JUMP time: refused before the port is opened, both hashes named."""
    missing_port = str(tmp_path / "no-such-port")  # opening it would be another error
    argv = ["jump", "100", "--port", missing_port, "--calibration", str(chain["cal_a"])]
    status, out, err = run_cli([*argv, "--dataset", str(other)])
    assert status == 1
    lines = err.strip().splitlines()
    want, have = load_dataset(chain["ds"]).sha256, load_dataset(other).sha256
    assert len(lines) == 1 and want in lines[0] and have in lines[0], err
    assert "--force" in lines[0] and "no-such-port" not in err
    assert out == ""


def test_jump_dataset_link_force_and_match(chain: dict[str, Path], other: Path) -> None:
    """The matching dataset passes silently; --force overrides a mismatch and warns."""
    argv = ["jump", "100", "--sim-host", "--sim-table", str(chain["fw_a"])]
    argv += ["--calibration", str(chain["cal_a"])]
    status, out, err = run_cli([*argv, "--dataset", str(chain["ds"])])
    assert status == 0, err
    assert "warning" not in out and "DONE" in out
    status, out, err = run_cli([*argv, "--dataset", str(other), "--force"])
    assert status == 0, err
    assert "warning: dataset" in out and "--force" in out


def test_jump_dataset_needs_a_calibration(chain: dict[str, Path]) -> None:
    status, _, err = run_cli(["jump", "100", "--port", "/dev/null", "--dataset", str(chain["ds"])])
    assert status == 2
    assert "--dataset needs --calibration" in err


def test_jump_dataset_check_needs_the_recorded_hash(chain: dict[str, Path], tmp_path: Path) -> None:
    doc = json.loads(chain["cal_a"].read_text())
    del doc["dataset"]["sha256"]
    cal = tmp_path / "no_hash.json"
    cal.write_text(json.dumps(doc))
    argv = ["jump", "100", "--port", "/dev/null", "--calibration", str(cal)]
    status, _, err = run_cli([*argv, "--dataset", str(chain["ds"])])
    assert status == 2
    assert "no_hash.json" in err and "dataset.sha256" in err
