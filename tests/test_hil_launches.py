"""Recording measured launch heights into a dataset's launch.csv."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from device import sim_board

from host.board import Board
from host.errors import InputError
from host.hil.launches import record_launches


@pytest.fixture
def board():
    with sim_board() as b:
        yield b


def test_appends_rows_with_sequence(board: Board, tmp_path: Path) -> None:
    (tmp_path / "launch.csv").write_text("angle_deg,trial,height_mm,sequence\n10.0,1,50.0,7\n")
    answers = iter(["81.5", "", "99"])
    n = record_launches(board, tmp_path, [800, 1000], 2, lambda _: next(answers, "100"))
    assert n == 3
    lines = (tmp_path / "launch.csv").read_text().splitlines()
    assert lines[0].startswith("angle_deg,trial,height_mm")
    assert lines[2].split(",")[2:4] == ["81.5", "8"]
    assert lines[-1].split(",")[3] == "10"


def test_rows_follow_the_files_own_columns(board: Board, tmp_path: Path) -> None:
    """A file with reordered and extra columns (the bench writes primed_displacement_mm,
    which the recorder cannot measure) gets rows in its own order, unknown cells empty,
    and still loads as a dataset file."""
    from host.dataset.load import _load_launch
    from host.dataset.rigfile import load_rig

    rig = load_rig(Path(__file__).resolve().parents[1] / "data" / "reference" / "rig.toml")
    (tmp_path / "launch.csv").write_text(
        "trial,angle_deg,height_mm,primed_displacement_mm,sequence\n1,10.0,50.0,51.2,7\n"
    )
    assert record_launches(board, tmp_path, [800], 1, lambda _: "81.5") == 1
    lines = (tmp_path / "launch.csv").read_text().splitlines()
    trial, angle, height, primed, sequence = lines[-1].split(",")
    assert (trial, height, primed, sequence) == ("1", "81.5", "", "8")
    assert float(angle) > 0
    launch = _load_launch(tmp_path / "launch.csv", rig, required=True)
    assert launch is not None and launch.height_m.size == 2
    assert np.isnan(launch.primed_m[1]) and launch.primed_m[0] == pytest.approx(51.2e-3)
    assert launch.has_primed


def test_bom_and_padded_header_are_read_like_the_loader_reads_them(
    board: Board, tmp_path: Path
) -> None:
    (tmp_path / "launch.csv").write_text("\ufeffangle_deg, trial ,height_mm\n10.0,1,50.0\n")
    assert record_launches(board, tmp_path, [800], 1, lambda _: "81.5") == 1
    last = (tmp_path / "launch.csv").read_text().splitlines()[-1].split(",")
    assert last[1:] == ["1", "81.5"]


def test_header_without_required_columns_is_refused(board: Board, tmp_path: Path) -> None:
    (tmp_path / "launch.csv").write_text("angle_deg,height_mm\n")
    with pytest.raises(InputError, match="lacks the columns"):
        record_launches(board, tmp_path, [800], 1, lambda _: "81.5")


def test_new_file_gets_header(board: Board, tmp_path: Path) -> None:
    assert record_launches(board, tmp_path, [800], 1, lambda _: "70.2") == 1
    text = (tmp_path / "launch.csv").read_text()
    assert text.startswith("angle_deg,trial,height_mm,sequence,supply_kpa,payload_g\n")


def test_bad_answer_is_input_error(board: Board, tmp_path: Path) -> None:
    with pytest.raises(InputError, match="not a height"):
        record_launches(board, tmp_path, [800], 1, lambda _: "tall")
    assert not (tmp_path / "launch.csv").exists()


def test_cli_records_from_a_sensor_command(tmp_path: Path, capsys) -> None:
    from host.cli import main

    args = ["hil", "--sim-host", "-k", "info", "--record-launch", str(tmp_path)]
    args += ["--obstacles", "80,100", "--height-command", "echo 91.25"]
    assert main(args) == 0
    rows = (tmp_path / "launch.csv").read_text().splitlines()
    assert len(rows) == 3 and rows[1].split(",")[2] == "91.2"
    assert "appended 2 launches" in capsys.readouterr().out
