"""``host report`` end to end: files written, hash check, bad calibration input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from host.cli import main
from tests.dataset_builder import build_dataset, rewrite


@pytest.fixture
def calibrated(tmp_path: Path) -> tuple[Path, Path]:
    ds = build_dataset(tmp_path / "ds")
    cal = tmp_path / "cal.json"
    assert main(["calibrate", str(ds), "-o", str(cal)]) == 0
    return ds, cal


def test_report_writes_page_and_plots(calibrated: tuple[Path, Path], tmp_path: Path) -> None:
    ds, cal = calibrated
    out = tmp_path / "report"
    assert main(["report", str(ds), str(cal), "-o", str(out)]) == 0
    md = (out / "report.md").read_text()
    for name in (
        "static_fit.png",
        "drop_fits.png",
        "drop_coefficients.png",
        "co_radius.png",
        "contraction_orifice.png",
        "contraction_sofd.png",
        "launch_height.png",
    ):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert f"]({name})" in md
    assert "| % open |" in md
    assert not list(tmp_path.glob(".report.*"))


def test_report_rejects_other_dataset(
    calibrated: tuple[Path, Path], tmp_path: Path, capsys
) -> None:
    ds, cal = calibrated
    sha = json.loads(cal.read_text())["dataset"]["sha256"]
    rewrite(
        ds / "launch.csv", lambda s: s.replace("50.000", "51.000", 1) if "50.000" in s else s + "\n"
    )
    out = tmp_path / "report"
    assert main(["report", str(ds), str(cal), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert sha in err and "sha256" in err
    assert not out.exists()


def test_report_rejects_non_calibration(
    calibrated: tuple[Path, Path], tmp_path: Path, capsys
) -> None:
    ds, _ = calibrated
    bad = tmp_path / "bad.json"
    bad.write_text('{"schema": "other"}')
    assert main(["report", str(ds), str(bad), "-o", str(tmp_path / "r")]) == 2
    assert "bad.json" in capsys.readouterr().err
    bad.write_text("{not json")
    assert main(["report", str(ds), str(bad), "-o", str(tmp_path / "r")]) == 2


def test_report_help(capsys) -> None:
    with pytest.raises(SystemExit):
        main(["report", "--help"])
    out = capsys.readouterr().out
    assert "Reads" in out and "Writes" in out and "report.md" in out
