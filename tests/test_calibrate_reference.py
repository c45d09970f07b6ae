"""End to end on the virtual bench's reference dataset (data/reference/), when present.

These check that the pipeline runs on bench-made data and keeps its promises
(schema, determinism, report files); they assert nothing about how close the
paper model gets - that model is the baseline, not something tuned to this data.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from host.cli import main
from host.dataset import load_dataset

REFERENCE = Path(__file__).resolve().parent.parent / "data" / "reference"

pytestmark = pytest.mark.skipif(
    not (REFERENCE / "rig.toml").is_file(), reason="no data/reference (run host bench)"
)


@pytest.fixture(scope="module")
def calibrations(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("ref")
    out = {}
    for co_fit in ("paper", "lsq"):
        path = tmp / f"{co_fit}.json"
        argv = ["calibrate", str(REFERENCE), "-o", str(path), "--model", "paper"]
        argv += ["--co-fit", co_fit]
        assert main(argv) == 0
        out[co_fit] = path
    return out


def test_reference_calibration_document(calibrations: dict[str, Path]) -> None:
    ds = load_dataset(REFERENCE)
    for co_fit, path in calibrations.items():
        doc = json.loads(path.read_text())
        assert doc["co_fit"] == co_fit and doc["model"] == "paper"
        assert doc["dataset"]["sha256"] == ds.sha256
        assert ds.launch is not None
        table = doc["launch_table"]
        assert [r["angle_deg"] for r in table] == ds.launch.angles()
        for row in table:
            assert row["n"] == ds.launch.heights_at(row["angle_deg"]).size
            assert math.isfinite(row["predicted_mm"])
            assert row["measured_mean_mm"] is not None
        curve = doc["height_curve"]
        assert len(curve["angle_deg"]) == int(ds.rig.servo_max_deg - ds.rig.servo_min_deg) + 1
        assert all(math.isfinite(h) for h in curve["height_mm"])
        for name, p in doc["parameters"].items():
            if name.endswith((".co_paper", ".co_lsq")) or name.endswith("].co"):
                assert 0.0 <= p["value"] <= 1.0, name


def test_reference_calibration_is_deterministic(
    calibrations: dict[str, Path], tmp_path: Path
) -> None:
    again = tmp_path / "again.json"
    assert main(["calibrate", str(REFERENCE), "-o", str(again), "--model", "paper"]) == 0
    assert again.read_bytes() == calibrations["paper"].read_bytes()


@pytest.mark.slow
def test_reference_report(calibrations: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "report"
    assert main(["report", str(REFERENCE), str(calibrations["paper"]), "-o", str(out)]) == 0
    assert (out / "report.md").is_file()
    assert len(list(out.glob("*.png"))) == 7
