"""host jump / info / send against the real firmware (--sim-host): output, CRC
refusal, --force."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
from device import other_table

from host.cli import main


@pytest.fixture(scope="module")
def stale(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Generated files of another calibration: the host expects a table the board lacks."""
    return other_table(tmp_path_factory.mktemp("stale"))


def test_jump_prints_timeline(capsys) -> None:
    assert main(["jump", "120", "--sim-host"]) == 0
    out = capsys.readouterr().out
    assert "OK JUMP 120.0 TARGET" in out
    for name in ("PRIME", "SERVO", "EXHAUST", "DONE"):
        assert name in out


def test_jump_refuses_table_mismatch(stale: Path, capsys) -> None:
    assert main(["jump", "120", "--sim-host", "--firmware-dir", str(stale)]) == 1
    err = capsys.readouterr().err
    assert "table CRC" in err and "--force" in err
    assert main(["jump", "120", "--sim-host", "--firmware-dir", str(stale), "--force"]) == 0
    assert "warning" in capsys.readouterr().out


def test_jump_range_error_exits_1(capsys) -> None:
    assert main(["jump", "500", "--sim-host"]) == 1
    assert "ERR RANGE 34.4 124.6" in capsys.readouterr().out


def test_jump_bad_obstacle_is_input_error(capsys) -> None:
    assert main(["jump", "12.34", "--sim-host"]) == 2


def test_info(stale: Path, capsys) -> None:
    assert main(["info", "--sim-host"]) == 0
    assert "runs the expected table" in capsys.readouterr().out
    assert main(["info", "--sim-host", "--firmware-dir", str(stale)]) == 1
    assert "DIFFERS" in capsys.readouterr().out


def test_the_simulated_board_runs_the_table_it_is_given(stale: Path, capsys) -> None:
    argv = ["info", "--sim-host", "--sim-table", str(stale), "--firmware-dir", str(stale)]
    assert main(argv) == 0
    assert "runs the expected table" in capsys.readouterr().out


def test_send(capsys) -> None:
    assert main(["send", "--sim-host", "STATUS?", "ANGLE 10"]) == 0
    out = capsys.readouterr().out
    assert "OK STATUS IDLE" in out and "OK ANGLE 10.0" in out
    assert main(["send", "--sim-host", "FROB"]) == 1


def test_send_jump_checks_crc(stale: Path, capsys) -> None:
    assert main(["send", "--sim-host", "--firmware-dir", str(stale), "JUMP 100"]) == 1
    assert "table CRC" in capsys.readouterr().err


def test_port_missing(capsys) -> None:
    assert main(["info", "--port", "/dev/does-not-exist-ipam"]) == 1
    assert "vanished while opening" in capsys.readouterr().err


REFERENCE_CALIBRATION = Path(__file__).resolve().parents[1] / "data" / "reference_calibration.json"


@pytest.fixture(scope="module")
def points20(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The shipped calibration's table generated with ``host codegen --points 20``."""
    return other_table(tmp_path_factory.mktemp("points20"), REFERENCE_CALIBRATION, points=20)


def test_calibration_check_accepts_its_table_whatever_the_codegen_options(
    points20: Path, capsys
) -> None:
    """Issue 16 item 6: a --points 20 table (CRC c07c95de) flashed from the reference
    calibration was refused, because the check re-rendered the calibration with the
    default options (CRC 336d81a6); the board's ID? stamp is what proves the source."""
    assert "0xc07c95de" in (points20 / "include" / "jump_table.h").read_text()
    argv = ["--sim-host", "--sim-table", str(points20)]
    argv += ["--calibration", str(REFERENCE_CALIBRATION)]
    assert main(["jump", "100", *argv]) == 0
    out = capsys.readouterr().out
    assert "DONE" in out and "warning" not in out
    assert main(["info", *argv]) == 0
    shipped = hashlib.sha256(REFERENCE_CALIBRATION.read_bytes()).hexdigest()[:12]
    assert f"runs the expected table: calibration sha256 {shipped}" in capsys.readouterr().out


def test_calibration_check_refuses_another_calibrations_table(capsys) -> None:
    from device import OTHER_CALIBRATION

    argv = ["jump", "100", "--sim-host", "--calibration", str(OTHER_CALIBRATION)]
    assert main(argv) == 1
    err = capsys.readouterr().err.strip()
    shipped = hashlib.sha256(REFERENCE_CALIBRATION.read_bytes()).hexdigest()[:12]
    assert shipped in err and "paper_shaped_calibration.json" in err and "--force" in err
    assert len(err.splitlines()) == 1
    assert main([*argv, "--force"]) == 0
    out = capsys.readouterr().out
    assert f"warning: board table comes from calibration sha256 {shipped}" in out


@pytest.mark.parametrize("obstacle", ["-5", "+5", ".5", "5.", "1e2", "abc", "12.34"])
def test_an_obstacle_the_firmware_would_refuse_is_refused_here(obstacle: str, capsys) -> None:
    """Issue 16 item 14: ``host jump -5`` was sent (ERR SYNTAX NUMBER from the board)
    while ``host jump abc`` was refused locally; both are refused before any port."""
    assert main(["jump", obstacle, "--port", "/dev/does-not-exist-ipam"]) == 2
    err = capsys.readouterr().err
    assert f"obstacle {obstacle!r}: a height in mm, unsigned" in err
    assert "vanished" not in err


@pytest.mark.parametrize(
    ("argv", "sim"),
    [
        (["send", "--sim", "STATUS?"], "avr"),
        (["jump", "--sim", "120"], "avr"),
        (["send", "--sim-host", "STATUS?"], "host"),
        (["info", "--port", "/dev/ttyACM0"], None),
    ],
)
def test_the_device_flags_take_no_value(argv: list[str], sim: str | None) -> None:
    """``--sim`` never swallows the next word (a LINE or OBSTACLE_MM)."""
    from host.cli import build_parser

    args = build_parser(argv[0]).parse_args(argv)
    assert args.sim == sim
    assert getattr(args, "lines", None) in (None, ["STATUS?"])
