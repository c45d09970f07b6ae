"""`host diagnose --table1`: the dynamic model against the paper's real Table I."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from host.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_bad_table_is_an_input_error(tmp_path: Path, capsys) -> None:
    table = tmp_path / "t1.csv"
    table.write_text("percent_open,mean\n0,50\n")
    assert main(["diagnose", "--table1", "--table", str(table), "-o", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert "t1.csv" in err and "Table I layout" in err
    assert not (tmp_path / "r").exists()


@pytest.mark.slow
def test_leave_one_out_beats_the_paper_model(tmp_path: Path) -> None:
    """Each row predicted from a fit to the other five, with two free parameters.

    The paper's own model misses Table I by 15.4 % mean (28.4 % max, its
    definition). Measured here: about 2.5 % mean, 6.4 % max; the bound leaves
    room for the stand-in dataset's regeneration, not for a model that fails.
    """
    out = tmp_path / "table1.json"
    assert main(["diagnose", "--table1", "--quiet", "-o", str(out)]) == 0
    doc = json.loads(out.read_text())
    rows = doc["rows"]
    assert [r["percent_open"] for r in rows] == [0, 20, 40, 60, 80, 100]
    table = (ROOT / "data" / "paper" / "table1_launch_heights.csv").read_text().splitlines()[1:]
    measured = [float(t.split(",")[1]) for t in table]
    assert [r["measured_mm"] for r in rows] == pytest.approx(measured, abs=1e-9)
    loo = doc["dynamic_loo_paper_definition"]
    assert loo["mean_abs_percent"] < 0.5 * doc["paper"]["mean_abs_percent"]
    assert loo["max_abs_percent"] < doc["paper"]["max_abs_percent"]
    assert set(doc["free_parameters"]) == {"plate_mass_kg", "cd_scale"}
