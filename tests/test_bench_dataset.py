"""host bench writes a conforming, reproducible dataset that matches Table I."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from host.bench import effects, generate, get_preset, procedure
from host.dataset import load_dataset

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "data" / "reference"
TABLE1 = ROOT / "data" / "paper" / "table1_launch_heights.csv"
"""The project's copy of Table I (data/paper/README.md)."""
SHARED_TABLE1 = ROOT.parent / "shared" / "reference" / "table1_launch_heights.csv"
ANGLES = (0.0, 32.0, 64.0, 96.0, 128.0, 160.0)  # 0..100 % open at 1.6 deg per %


def _table1(path: Path = TABLE1) -> dict[float, tuple[float, float]]:
    with path.open(newline="") as fh:
        return {
            float(r["percent_open"]) * 1.6: (
                float(r["experimental_mean_mm"]),
                float(r["experimental_sd_mm"]),
            )
            for r in csv.DictReader(fh)
        }


def _table1_failures(angles: np.ndarray, heights: np.ndarray) -> list[str]:
    failures = []
    for angle, (mean, sd) in _table1().items():
        h = heights[angles == angle]
        assert h.size >= 2, f"no launches at {angle} deg"
        m, s = float(h.mean()), float(h.std(ddof=1))
        if abs(m - mean) > sd:
            failures.append(f"{angle:g} deg: mean {m:.1f} vs {mean:.1f} +- {sd:.1f}")
        if not 0.5 <= s / sd <= 2.0:
            failures.append(f"{angle:g} deg: sd {s:.1f} vs paper {sd:.1f}")
    return failures


@pytest.fixture(scope="module")
def small(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("bench") / "ds"
    generate(out, seed=3, trials=2)
    return out


def test_small_dataset_loads_with_the_contract_loader(small):
    ds = load_dataset(small, require_launch=True)
    assert ds.rig.supply_pressure_pa == pytest.approx(250e3)
    assert ds.launch is not None and ds.launch.has_sequence and ds.launch.has_supply
    assert len(ds.contraction.settings("orifice")) == 8
    assert len(ds.contraction.settings("sofd")) == 6
    assert set(ds.launch.angles()) == set(ANGLES)


def test_same_seed_gives_byte_identical_files(small, tmp_path):
    again = tmp_path / "again"
    generate(again, seed=3, trials=2)
    names = sorted(p.name for p in small.iterdir())
    assert names == sorted(p.name for p in again.iterdir())
    for name in names:
        assert (small / name).read_bytes() == (again / name).read_bytes(), name


def test_other_seed_differs(small, tmp_path):
    other = tmp_path / "other"
    generate(other, seed=4, trials=2)
    assert (small / "launch.csv").read_bytes() != (other / "launch.csv").read_bytes()


def test_files_use_lf_and_sequence_is_shared(small):
    for path in small.glob("*.csv"):
        assert b"\r" not in path.read_bytes()
    with (small / "contraction.csv").open() as fh:
        con = {int(r["sequence"]) for r in csv.DictReader(fh)}
    with (small / "launch.csv").open() as fh:
        lau = [int(r["sequence"]) for r in csv.DictReader(fh)]
    assert not con & set(lau)
    assert sorted(con | set(lau)) == list(range(1, len(con) + len(lau) + 1))


def test_truth_lists_parameters_effects_and_nominal_heights(small):
    truth = json.loads((small / "truth.json").read_text())
    assert set(truth["effects"]) >= {"rack_drift", "valve_delay", "blast_leak"}
    assert all(v == 0.0 for v in truth["effects"].values())
    assert set(truth["nominal_heights_mm"]) == {f"{a:g}" for a in ANGLES}
    assert truth["preset"]["sofd"]["leak_area_m2"] > 0


def test_reference_readme_says_it_is_synthesized():
    text = (REFERENCE / "README.md").read_text()
    assert "None of this data was measured" in text
    assert "python -m host bench OUT --preset paper --seed 0" in text


def test_reference_dataset_loads_and_is_small():
    ds = load_dataset(REFERENCE, require_launch=True)
    assert ds.launch is not None
    size = sum(p.stat().st_size for p in REFERENCE.iterdir())
    assert size < 2_000_000


def test_reference_matches_table1():
    ds = load_dataset(REFERENCE, require_launch=True)
    assert ds.launch is not None
    failures = _table1_failures(ds.launch.angle_deg, ds.launch.height_m * 1e3)
    assert not failures, failures


def test_reference_is_what_the_documented_command_writes(tmp_path):
    out = tmp_path / "ref"
    generate(out, preset="paper", seed=0)
    for path in sorted(REFERENCE.iterdir()):
        assert (out / path.name).read_bytes() == path.read_bytes(), path.name


def _launches_only(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The session's launches (same draws as a full session), without the contractions."""
    rig = get_preset("paper")
    fx = effects.validate({})
    runs = procedure.session_runs(rig, fx, seed, None)
    keep = [j for j, k in enumerate(runs.kind) if k == "launch"]
    sub = procedure.SessionRuns(**{f: [getattr(runs, f)[j] for j in keep] for f in vars(runs)})
    dyn = procedure.run_dynamic(rig, sub, fx)
    return np.asarray(sub.setting), dyn.height_m * 1e3


def test_launches_only_helper_reproduces_the_reference():
    _, heights = _launches_only(0)
    ds = load_dataset(REFERENCE, require_launch=True)
    np.testing.assert_allclose(heights, ds.launch.height_m * 1e3, atol=0.006)


SEEDS = range(20)


@pytest.fixture(scope="module")
def many_seeds():
    return [_launches_only(seed) for seed in SEEDS]


@pytest.mark.slow
def test_table1_strict_check_holds_for_most_seeds(many_seeds):
    """With 8 trials a setting the strict check is a random event (docs/BENCH.md):
    over seeds 0..39 it held for all six settings in 75 % of seeds."""
    passed = [not _table1_failures(a, h) for a, h in many_seeds]
    assert sum(passed) >= 0.6 * len(passed), passed


@pytest.mark.slow
def test_pooled_seeds_match_table1(many_seeds):
    """Pooled over seeds the bench sits on Table I: means within 0.35 paper sd,
    rms within-block sd within 0.7..1.5 x the paper's."""
    for angle, (mean, sd) in _table1().items():
        blocks = [h[a == angle] for a, h in many_seeds]
        pooled_mean = float(np.mean(np.concatenate(blocks)))
        rms_sd = float(np.sqrt(np.mean([np.var(b, ddof=1) for b in blocks])))
        assert abs(pooled_mean - mean) < 0.35 * sd, (angle, pooled_mean)
        assert 0.7 < rms_sd / sd < 1.5, (angle, rms_sd)


def test_nominal_heights_sit_well_inside_table1():
    """The scatter-free heights: within half a Table I sd of the paper's means."""
    truth = json.loads((REFERENCE / "truth.json").read_text())
    for angle, (mean, sd) in _table1().items():
        assert abs(truth["nominal_heights_mm"][f"{angle:g}"] - mean) < 0.5 * sd, angle


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "host", "bench", *args], cwd=ROOT, capture_output=True, text=True
    )


def test_cli_rejects_unknown_effect_with_the_valid_list(tmp_path):
    res = _cli(str(tmp_path / "x"), "--effect", "gremlins=1")
    assert res.returncode == 2
    assert "gremlins" in res.stderr and "rack_drift" in res.stderr
    assert not (tmp_path / "x").exists()


def test_cli_rejects_bad_magnitude_with_the_range(tmp_path):
    res = _cli(str(tmp_path / "x"), "--effect", "valve_delay=-3")
    assert res.returncode == 2
    assert "valve_delay" in res.stderr and "0..200" in res.stderr
    res = _cli(str(tmp_path / "x"), "--effect", "valve_delay=soon")
    assert res.returncode == 2 and "not a number" in res.stderr


def test_cli_writes_a_dataset(tmp_path):
    out = tmp_path / "cli"
    res = _cli(str(out), "--trials", "2", "--seed", "1", "--effect", "rack_drift=0.5", "--quiet")
    assert res.returncode == 0, res.stderr
    truth = json.loads((out / "truth.json").read_text())
    assert truth["effects"]["rack_drift"] == 0.5
    load_dataset(out)


def test_project_table1_is_the_shared_one():
    if not SHARED_TABLE1.exists():
        pytest.skip("../shared/reference/table1_launch_heights.csv not available")
    assert TABLE1.read_bytes() == SHARED_TABLE1.read_bytes()


def test_embedded_table1_is_the_shared_one():
    from host.bench.preset import TABLE1_MM

    shared = {round(angle / 1.6, 6): v for angle, v in _table1().items()}
    assert sorted(shared) == sorted(TABLE1_MM)
    for percent, (mean, sd) in TABLE1_MM.items():
        assert shared[percent] == pytest.approx((mean, sd))


def test_cli_rejects_unknown_preset_and_bad_trials(tmp_path):
    res = _cli(str(tmp_path / "x"), "--preset", "moon-rig")
    assert res.returncode == 2 and "paper" in res.stderr
    res = _cli(str(tmp_path / "x"), "--trials", "0")
    assert res.returncode == 2 and "1..50" in res.stderr
    assert not (tmp_path / "x").exists()


def test_launches_record_the_primed_displacement_and_the_plate_is_weighed(
    tmp_path: Path,
) -> None:
    """The launch video's frames before the exhaust give the primed cap: measured =
    the run's true primed extension (pre-stretch included) + the tracker's noise on a
    10-frame average; rig.toml carries the plate's weighed mass."""
    out = tmp_path / "d"
    generate(out, preset="paper", effects={"payload_prestretch": 5.0}, seed=11)
    ds = load_dataset(out)
    truth = json.loads((out / "truth.json").read_text())["runs"]
    kind = np.array(truth["kind"])
    true_mm = np.array(truth["primed_extension_mm"], float)[kind == "launch"]
    assert ds.launch is not None and ds.launch.has_primed
    err_mm = ds.launch.primed_m * 1e3 - true_mm
    jitter_mm = get_preset("paper").noise.marker_jitter_m * 1e3
    assert abs(err_mm.mean()) < 3 * jitter_mm / np.sqrt(10 * err_mm.size)
    assert 0.5 < err_mm.std() / (jitter_mm / np.sqrt(10)) < 1.5
    pre_mm = np.array(truth["prestretch_mm"], float)[kind == "launch"]
    assert pre_mm.mean() == pytest.approx(5.0, abs=0.5)
    assert ds.rig.plate_mass_kg == pytest.approx(get_preset("paper").catapult.plate_kg)
