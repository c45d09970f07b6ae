"""host jump / info / send against the real firmware (--sim host): output, CRC
refusal, --force."""

from __future__ import annotations

from pathlib import Path

import pytest
from device import other_table

from host.cli import main


@pytest.fixture(scope="module")
def stale(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Generated files of another calibration: the host expects a table the board lacks."""
    return other_table(tmp_path_factory.mktemp("stale"))


def test_jump_prints_timeline(capsys) -> None:
    assert main(["jump", "120", "--sim", "host"]) == 0
    out = capsys.readouterr().out
    assert "OK JUMP 120.0 TARGET" in out
    for name in ("PRIME", "SERVO", "EXHAUST", "DONE"):
        assert name in out


def test_jump_refuses_table_mismatch(stale: Path, capsys) -> None:
    assert main(["jump", "120", "--sim", "host", "--firmware-dir", str(stale)]) == 1
    err = capsys.readouterr().err
    assert "table CRC" in err and "--force" in err
    assert main(["jump", "120", "--sim", "host", "--firmware-dir", str(stale), "--force"]) == 0
    assert "warning" in capsys.readouterr().out


def test_jump_range_error_exits_1(capsys) -> None:
    assert main(["jump", "500", "--sim", "host"]) == 1
    assert "ERR RANGE 34.4 124.6" in capsys.readouterr().out


def test_jump_bad_obstacle_is_input_error(capsys) -> None:
    assert main(["jump", "12.34", "--sim", "host"]) == 2


def test_info(stale: Path, capsys) -> None:
    assert main(["info", "--sim", "host"]) == 0
    assert "generated table matches" in capsys.readouterr().out
    assert main(["info", "--sim", "host", "--firmware-dir", str(stale)]) == 1
    assert "DIFFERS" in capsys.readouterr().out


def test_the_simulated_board_runs_the_table_it_is_given(stale: Path, capsys) -> None:
    argv = ["info", "--sim", "host", "--sim-table", str(stale), "--firmware-dir", str(stale)]
    assert main(argv) == 0
    assert "generated table matches" in capsys.readouterr().out


def test_send(capsys) -> None:
    assert main(["send", "--sim", "host", "STATUS?", "ANGLE 10"]) == 0
    out = capsys.readouterr().out
    assert "OK STATUS IDLE" in out and "OK ANGLE 10.0" in out
    assert main(["send", "--sim", "host", "FROB"]) == 1


def test_send_jump_checks_crc(stale: Path, capsys) -> None:
    assert main(["send", "--sim", "host", "--firmware-dir", str(stale), "JUMP 100"]) == 1
    assert "table CRC" in capsys.readouterr().err


def test_port_missing(capsys) -> None:
    assert main(["info", "--port", "/dev/does-not-exist-ipam"]) == 1
    assert "vanished while opening" in capsys.readouterr().err
