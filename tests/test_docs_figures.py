"""Figures quoted in the docs are what the commands print (docs name the command).

Only deterministic figures are checked here (codegen of the shipped calibration
files: no fit involved); fitted figures are quoted with their command and date.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from host.cli import main

REPO = Path(__file__).resolve().parents[1]
REFERENCE = REPO / "data" / "reference_calibration.json"
SHAPED = REPO / "tests" / "data" / "paper_shaped_calibration.json"


def _codegen_summary(calibration: Path, out: Path, capsys: pytest.CaptureFixture) -> str:
    assert main(["codegen", str(calibration), "-o", str(out)]) == 0
    return capsys.readouterr().out


def _figures(summary: str) -> dict[str, str]:
    table = re.search(r"table: (\d+) points, .* CRC32 ([0-9a-f]{8})", summary)
    interp = re.search(r"worst interpolation error ([\d.]+) mm", summary)
    total = re.search(r"end-to-end incl. resolution ([\d.]+) mm", summary)
    margin = re.search(r"margin ([\d.]+) mm", summary)
    clear = re.search(r"clearable obstacles ([\d.]+)\.\.([\d.]+) mm", summary)
    assert table and interp and total and margin and clear, summary
    return {
        "points": table[1],
        "crc": table[2],
        "interp": interp[1],
        "total": total[1],
        "margin": margin[1],
        "clear": f"{clear[1]}..{clear[2]}",
    }


def test_codegen_md_quotes_what_codegen_prints(tmp_path: Path, capsys) -> None:
    doc = (REPO / "docs" / "CODEGEN.md").read_text()
    ref = _figures(
        _codegen_summary(REPO / "data" / "reference_calibration.json", tmp_path / "r", capsys)
    )
    shaped = _figures(
        _codegen_summary(
            REPO / "tests" / "data" / "paper_shaped_calibration.json", tmp_path / "p", capsys
        )
    )
    flat = " ".join(doc.split())
    assert (
        f"clearable {ref['clear']} mm, margin {ref['margin']} mm, {ref['points']} points, "
        f"CRC32 `{ref['crc']}`, worst interpolation error {ref['interp']} mm" in flat
    )
    assert (
        f"{ref['points']} points for the reference table, {shaped['points']} for the paper-shaped"
        in flat
    )
    assert (
        f"{shaped['interp']} mm worst interpolation error ({shaped['total']} mm end to end)" in flat
    )


def test_readme_quotes_the_shipped_table(tmp_path: Path, capsys) -> None:
    readme = " ".join((REPO / "README.md").read_text().split())
    ref = _figures(
        _codegen_summary(REPO / "data" / "reference_calibration.json", tmp_path / "r", capsys)
    )
    assert f"obstacles of {ref['clear']} mm with a {ref['margin']} mm margin" in readme
