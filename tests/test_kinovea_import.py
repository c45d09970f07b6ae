"""End-to-end: sample Kinovea exports -> ``host import kinovea`` -> a dataset that loads.

Each test writes its own export (tests/test_kinovea_samples.py) from a known
synthetic contraction, imports it through the CLI and checks the result against
the truth with :func:`host.dataset.load_dataset`, the same loader every other
tool uses.
"""

from __future__ import annotations

import dataclasses
import json
import re
import zipfile

import numpy as np
import pytest

from host.cli import main
from host.dataset import load_dataset
from tests.dataset_builder import build_dataset
from tests.test_kinovea_samples import (
    FPS,
    MM_PER_PX,
    STROKE_MM,
    T_EXHAUST_S,
    hand_edited_timecode_csv,
    kinematics_csv,
    trajectory_csv,
    truth,
    xlsx,
)

RADIUS = "1.275"
EXISTING_TRIALS = 3  # dataset_builder writes trials 1..3 per setting


@pytest.fixture
def dataset(tmp_path):
    return build_dataset(tmp_path / "ds")


def run(capsys, *argv):
    code = main(["import", "kinovea", *map(str, argv)])
    out = capsys.readouterr()
    return code, out.out, out.err


def args(f, ds, *extra):
    """The command line of an orifice import of ``f`` into ``ds``, plus ``extra`` options."""
    return [f, "--dataset", ds, "--valve", "orifice", "--setting", RADIUS, *extra]


KINEMATICS = ("--calibrated", "--quantity", "vertical-position")


def imported(ds, trial, valve="orifice", setting=1.275 * 1e-3):
    found = [t for t in load_dataset(ds).contraction.select(valve, setting) if t.trial == trial]
    assert len(found) == 1, f"trial {trial} not found once"
    return found[0]


def snapshot(ds):
    return {p.name: p.read_bytes() for p in sorted(ds.iterdir())}


def check_against_truth(trial, tr, *, tol_mm=0.25, t0=T_EXHAUST_S, frames=1.5, keep=None):
    keep = np.arange(tr.time_s.size) if keep is None else keep
    t_file = tr.time_s[keep]
    assert trial.time_s.size == t_file.size
    detected_t0 = t_file[0] - trial.time_s[0]
    assert abs(detected_t0 - t0) <= frames / FPS, (
        f"time zero off by {(detected_t0 - t0) * FPS:.2f} frames"
    )
    np.testing.assert_allclose(trial.time_s, t_file - detected_t0, atol=2e-6)
    err = np.abs(trial.displacement_m * 1e3 - tr.displacement_mm[keep])
    assert err.max() < tol_mm, f"displacement error up to {err.max():.3f} mm"


def test_trajectory_csv_en_us_pixels_with_scale(dataset, tmp_path, capsys):
    tr = truth()
    f = trajectory_csv(tmp_path / "run.csv", {"Track 1/0": (tr.x_px, tr.y_px)}, tr)
    code, out, err = run(
        capsys,
        f,
        "--dataset",
        dataset,
        "--valve",
        "orifice",
        "--setting",
        RADIUS,
        "--scale-mm-per-unit",
        MM_PER_PX,
    )
    assert code == 0, err
    assert out.count("\n") == 1 and "trial 4" in out and "detected" in out
    assert "ms-rounded times snapped to the 960 Hz frame grid" in out
    assert "480 frames kept, 0 dropped" in out and "stroke 42." in out
    check_against_truth(imported(dataset, 4), tr)


def test_european_locale_semicolons_and_decimal_commas(dataset, tmp_path, capsys):
    tr = truth(seed=2)
    f = trajectory_csv(tmp_path / "eu.csv", {"Piste/0": (tr.x_px, tr.y_px)}, tr, decimal=",")
    assert '\r\n"0,001";' in f.read_bytes().decode("utf-8-sig")
    code, _, err = run(
        capsys,
        f,
        "--dataset",
        dataset,
        "--valve",
        "orifice",
        "--setting",
        RADIUS,
        "--scale-mm-per-unit",
        MM_PER_PX,
    )
    assert code == 0, err
    check_against_truth(imported(dataset, 4), tr)


def test_unquoted_european_csv_also_reads(dataset, tmp_path, capsys):
    # Kinovea quotes every cell; a spreadsheet that re-saved the file may not.
    tr = truth(seed=3)
    f = trajectory_csv(tmp_path / "eu.csv", {"a/b": (tr.x_mm(), tr.y_mm())}, tr, decimal=",")
    f.write_bytes(f.read_bytes().replace(b'"', b""))
    code, _, err = run(
        capsys, f, "--dataset", dataset, "--valve", "sofd", "--setting", "96", "--calibrated"
    )
    assert code == 0, err
    check_against_truth(imported(dataset, 4, "sofd", 96.0), tr)


def test_kinematics_csv_in_milliseconds(dataset, tmp_path, capsys):
    tr = truth(seed=4)
    # The dialog exports one component; along the image y axis that is sin(-97 deg) of the travel.
    f = kinematics_csv(tmp_path / "kin.csv", {"Track 1": tr.y_mm()}, tr)
    code, out, err = run(capsys, *args(f, dataset, *KINEMATICS))
    assert code == 0, err
    assert "kinematics-dialog CSV" in out and "snapped" in out
    assert "axis vertical position (--quantity)" in out
    trial = imported(dataset, 4)
    scaled = truth(seed=4)
    factor = abs(np.sin(np.radians(-97.0)))
    object.__setattr__(scaled, "displacement_mm", scaled.displacement_mm * factor)
    check_against_truth(trial, scaled)


def test_xlsx_with_several_blocks_and_point_choice(dataset, tmp_path, capsys):
    tr = truth(seed=5)
    other = truth(seed=6)
    f = xlsx(
        tmp_path / "export.xlsx",
        [
            ("Base", other, {"fixed": (other.x_mm() * 0 + 10, other.y_mm() * 0 + 20)}),
            ("Marker", tr, {"tip": (tr.x_mm(), tr.y_mm()), "knot": (tr.x_mm(), tr.y_mm())}),
        ],
    )
    code, _, err = run(capsys, f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS)
    assert code == 2
    assert "export.xlsx" in err and "--point" in err and "'Marker/tip'" in err
    code, out, err = run(
        capsys, f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS, "--point", "tip"
    )
    assert code == 0, err
    assert "units mm (header)" in out and "'Marker/tip'" in out
    check_against_truth(imported(dataset, 4), tr)


def test_xlsx_inline_strings_and_seconds(dataset, tmp_path, capsys):
    tr = truth(seed=7)
    f = xlsx(
        tmp_path / "inline.xlsx",
        [("T", tr, {"p": (tr.x_mm() / 10, tr.y_mm() / 10)})],
        length_unit="cm",
        key_images=False,
        positions=False,
        shared_strings=False,
    )
    code, out, err = run(capsys, f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS)
    assert code == 0, err
    assert "units cm (header)" in out
    check_against_truth(imported(dataset, 4), tr)


def test_hand_edited_text_time_codes(dataset, tmp_path, capsys):
    # Kinovea's CSV converts every time to a number; this is a file someone retyped.
    tr = truth(seed=8, first_frame=60 * 960 + 5)  # past one minute: h:mm:ss matters
    t0 = tr.time_s[0] + T_EXHAUST_S
    tr = truth(seed=8, first_frame=60 * 960 + 5, t_exhaust_s=t0)
    f = hand_edited_timecode_csv(
        tmp_path / "tc.csv", {"t/p": (tr.x_mm(), tr.y_mm())}, tr, decimal=","
    )
    assert '"0:01:00,005208";' in f.read_text()
    code, _out, err = run(
        capsys, f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS, "--calibrated"
    )
    assert code == 0, err
    check_against_truth(imported(dataset, 4), tr, t0=t0)


def test_unitless_milliseconds_are_recognised_by_their_spacing(dataset, tmp_path, capsys):
    tr = truth(seed=16)
    f = trajectory_csv(tmp_path / "ms.csv", {"t/p": (tr.x_mm(), tr.y_mm())}, tr, code="ms")
    code, out, err = run(
        capsys, f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS, "--calibrated"
    )
    assert code == 0, err
    assert "read as ms" in out
    check_against_truth(imported(dataset, 4), tr)


def test_exact_seconds_are_not_snapped(dataset, tmp_path, capsys):
    tr = truth(seed=17)
    f = trajectory_csv(
        tmp_path / "exact.csv", {"t/p": (tr.x_mm(), tr.y_mm())}, tr, code="classic_2025"
    )
    code, out, err = run(
        capsys, f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS, "--calibrated"
    )
    assert code == 0, err
    assert "snapped" not in out
    check_against_truth(imported(dataset, 4), tr)


def test_frame_number_time_column(dataset, tmp_path, capsys):
    tr = truth(seed=9)
    f = trajectory_csv(tmp_path / "frames.csv", {"t/p": (tr.x_mm(), tr.y_mm())}, tr, code="frames")
    code, _out, err = run(
        capsys, f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS, "--calibrated"
    )
    assert code == 0, err
    check_against_truth(imported(dataset, 4), tr)


def test_dropped_frames_are_skipped_not_zero(dataset, tmp_path, capsys):
    tr = truth(seed=10)
    dropped = [5, 6, 7, 150, 300]
    f = trajectory_csv(
        tmp_path / "gappy.csv",
        {"m/p": (tr.x_mm(), tr.y_mm()), "other/q": (tr.x_mm(), tr.y_mm())},
        tr,
        drop={"m/p": dropped},
    )
    code, out, err = run(
        capsys,
        f,
        "--dataset",
        dataset,
        "--valve",
        "orifice",
        "--setting",
        RADIUS,
        "--calibrated",
        "--point",
        "m/p",
    )
    assert code == 0, err
    assert "475 frames kept, 5 dropped (empty cells)" in out
    keep = np.setdiff1d(np.arange(tr.time_s.size), dropped)
    trial = imported(dataset, 4)
    check_against_truth(trial, tr, keep=keep)
    assert trial.displacement_m.min() > -1e-3  # an empty cell read as 0 would show up here


def test_onset_between_frames_and_noisy(dataset, tmp_path, capsys):
    t0 = 0.2003  # not on a frame
    tr = truth(seed=11, noise_px=0.3, t_exhaust_s=t0)
    f = trajectory_csv(tmp_path / "noisy.csv", {"m/p": (tr.x_px, tr.y_px)}, tr)
    code, _, err = run(
        capsys,
        f,
        "--dataset",
        dataset,
        "--valve",
        "orifice",
        "--setting",
        RADIUS,
        "--scale-mm-per-unit",
        MM_PER_PX,
    )
    assert code == 0, err
    check_against_truth(imported(dataset, 4), tr, t0=t0, frames=2.0, tol_mm=0.5)


def test_given_exhaust_frame_is_used_and_reported(dataset, tmp_path, capsys):
    tr = truth(seed=12)
    f = trajectory_csv(tmp_path / "run.csv", {"m/p": (tr.x_px, tr.y_px)}, tr)
    code, out, err = run(
        capsys,
        f,
        "--dataset",
        dataset,
        "--valve",
        "orifice",
        "--setting",
        RADIUS,
        "--scale-mm-per-unit",
        MM_PER_PX,
        "--exhaust-frame",
        90,
    )
    assert code == 0, err
    assert "given by --exhaust-frame: frame 90" in out
    delay_ms = float(re.search(r"motion onset \+([0-9.]+) ms after it", out).group(1))
    assert delay_ms == pytest.approx(6 / FPS * 1e3, abs=1e3 / FPS)  # planted at frame 96
    trial = imported(dataset, 4)
    assert trial.time_s[0] == pytest.approx(-90 / FPS, abs=1e-6)


def test_given_exhaust_time_code(dataset, tmp_path, capsys):
    tr = truth(seed=13)
    f = trajectory_csv(tmp_path / "run.csv", {"m/p": (tr.x_px, tr.y_px)}, tr)
    code, out, err = run(
        capsys,
        f,
        "--dataset",
        dataset,
        "--valve",
        "orifice",
        "--setting",
        RADIUS,
        "--scale-mm-per-unit",
        MM_PER_PX,
        "--exhaust-time",
        "0:00.1",
    )
    assert code == 0, err
    assert "--exhaust-time" in out
    assert imported(dataset, 4).time_s[0] == pytest.approx(-0.1, abs=1e-6)


def test_zero_first_when_tracking_starts_at_rest(dataset, tmp_path, capsys):
    # At rest, then pressurised (ramp up), held, exhausted: extension relative to frame 0.
    t = np.arange(600) / FPS
    ramp = np.clip((t - 0.05) / 0.1, 0, 1) * STROKE_MM
    d = np.where(t < 0.3, ramp, STROKE_MM * np.exp(-(t - 0.3) / 0.05))
    rng = np.random.default_rng(14)
    x = 100 + rng.normal(0, 0.01, t.size)
    y = 200 - d + rng.normal(0, 0.01, t.size)  # extension is up the image (y decreases)
    f = trajectory_csv(tmp_path / "fromrest.csv", {"m/p": (x, y)}, truth(n_frames=600))
    code, _out, err = run(
        capsys,
        f,
        "--dataset",
        dataset,
        "--valve",
        "orifice",
        "--setting",
        RADIUS,
        "--calibrated",
        "--zero",
        "first",
    )
    assert code == 0, err
    trial = imported(dataset, 4)
    assert trial.time_s[0] == pytest.approx(-0.3, abs=1.5 / FPS)
    np.testing.assert_allclose(trial.displacement_m * 1e3, d, atol=0.1)


def test_forced_axis_sign(dataset, tmp_path, capsys):
    tr = truth(seed=15)
    f = trajectory_csv(tmp_path / "run.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    code, out, err = run(
        capsys,
        f,
        "--dataset",
        dataset,
        "--valve",
        "orifice",
        "--setting",
        RADIUS,
        "--calibrated",
        "--axis=-y",
    )
    assert code == 0, err
    assert "axis -y (--axis)" in out
    trial = imported(dataset, 4)
    expected = tr.displacement_mm * abs(np.sin(np.radians(-97.0)))
    assert np.abs(trial.displacement_m * 1e3 - expected).max() < 0.25


def test_trial_numbering_per_setting_and_explicit_trial(dataset, tmp_path, capsys):
    files = []
    for seed in (20, 21, 22):
        tr = truth(seed=seed)
        files.append(trajectory_csv(tmp_path / f"r{seed}.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr))
    code, out, err = run(
        capsys,
        files[0],
        files[1],
        "--dataset",
        dataset,
        "--valve",
        "orifice",
        "--setting",
        RADIUS,
        "--calibrated",
    )
    assert code == 0, err
    assert "trial 4" in out.splitlines()[0] and "trial 5" in out.splitlines()[1]
    code, out, err = run(
        capsys,
        files[2],
        "--dataset",
        dataset,
        "--valve",
        "orifice",
        "--setting",
        "0.425",
        "--calibrated",
    )
    assert code == 0 and "trial 4" in out  # numbering is per (valve, setting)
    before = snapshot(dataset)
    code, out, err = run(
        capsys,
        files[2],
        "--dataset",
        dataset,
        "--valve",
        "orifice",
        "--setting",
        RADIUS,
        "--calibrated",
        "--trial",
        "2",
        "--force",
    )
    assert code == 2 and "--trial 2 is taken" in err and "next free trial is 6" in err
    assert snapshot(dataset) == before
    code, out, err = run(
        capsys,
        files[2],
        "--dataset",
        dataset,
        "--valve",
        "orifice",
        "--setting",
        RADIUS,
        "--calibrated",
        "--trial",
        "9",
        "--force",
    )
    assert code == 0 and "trial 9" in out
    assert sorted(
        t.trial for t in load_dataset(dataset).contraction.select("orifice", 1.275 * 1e-3)
    ) == [1, 2, 3, 4, 5, 9]


def test_duplicate_refused_unless_force(dataset, tmp_path, capsys):
    tr = truth(seed=30)
    f = trajectory_csv(tmp_path / "run.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    args = [f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS, "--calibrated"]
    assert run(capsys, *args)[0] == 0
    before = snapshot(dataset)
    copy = tmp_path / "renamed.csv"
    copy.write_bytes(f.read_bytes())
    code, _, err = run(capsys, copy, *args[1:])
    assert code == 2 and "renamed.csv" in err and "already imported" in err and "--force" in err
    assert snapshot(dataset) == before
    code, out, _ = run(capsys, *args, "--force")
    assert code == 0 and "trial 5" in out
    records = json.loads((dataset / "imports.json").read_text())["imports"]
    assert [r["trial"] for r in records] == [4, 5]
    assert records[0]["sha256"] == records[1]["sha256"]


def test_same_file_twice_in_one_command(dataset, tmp_path, capsys):
    tr = truth(seed=31)
    f = trajectory_csv(tmp_path / "run.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    before = snapshot(dataset)
    code, _, err = run(
        capsys,
        f,
        f,
        "--dataset",
        dataset,
        "--valve",
        "orifice",
        "--setting",
        RADIUS,
        "--calibrated",
    )
    assert code == 2 and "same content" in err
    assert snapshot(dataset) == before


def test_stale_provenance_record_does_not_block(dataset, tmp_path, capsys):
    tr = truth(seed=32)
    f = trajectory_csv(tmp_path / "run.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    args = [f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS, "--calibrated"]
    original = (dataset / "contraction.csv").read_bytes()
    assert run(capsys, *args)[0] == 0
    (dataset / "contraction.csv").write_bytes(original)  # the user deleted the imported rows
    code, _out, err = run(capsys, *args)
    assert code == 0, err


def test_a_bad_file_among_good_ones_writes_nothing(dataset, tmp_path, capsys):
    tr = truth(seed=40)
    good = trajectory_csv(tmp_path / "good.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    bad = tmp_path / "bad.csv"
    lines = good.read_text().splitlines()
    lines[57] = lines[57].replace('"', "", 2).replace(",", "x,", 1)
    bad.write_text("\n".join(lines) + "\n")
    before = snapshot(dataset)
    code, out, err = run(
        capsys,
        good,
        bad,
        "--dataset",
        dataset,
        "--valve",
        "orifice",
        "--setting",
        RADIUS,
        "--calibrated",
    )
    assert code == 2 and out == ""
    assert err.startswith("host import: error: ") and f"{bad}:58" in err and "Time" in err
    assert err.count("\n") == 1
    assert snapshot(dataset) == before


@pytest.mark.parametrize(
    ("mutate", "expect"),
    [
        (
            lambda ls: ls.__setitem__(40, ls[40].split(",")[0] + ',"abc",' + ls[40].split(",")[2]),
            ":41: column 'm/p/X'",
        ),
        (lambda ls: ls.__setitem__(41, ls[39]), ":42: time"),
        (lambda ls: ls.__setitem__(30, '"","1","2"'), ":31: column 'Time': empty time cell"),
        (lambda ls: ls.__setitem__(30, ls[30] + ',"9"'), ":31: expected 3 cells"),
        (lambda ls: ls.__setitem__(30, '"0:75","1","2"'), ":31: column 'Time'"),
        (lambda ls: ls.__setitem__(30, '"0.03","nan","2"'), ":31: column 'm/p/X'"),
    ],
)
def test_errors_name_file_and_row(dataset, tmp_path, capsys, mutate, expect):
    tr = truth(seed=41)
    f = trajectory_csv(tmp_path / "in.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    lines = f.read_text().splitlines()
    mutate(lines)
    f.write_text("\n".join(lines) + "\n")
    before = snapshot(dataset)
    code, _, err = run(
        capsys, f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS, "--calibrated"
    )
    assert code == 2
    assert f"{f}{expect}" in err, err
    assert snapshot(dataset) == before


def test_units_must_be_given_when_the_file_has_none(dataset, tmp_path, capsys):
    tr = truth(seed=42)
    f = trajectory_csv(tmp_path / "nounit.csv", {"m/p": (tr.x_px, tr.y_px)}, tr)
    code, _, err = run(capsys, f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS)
    assert code == 2 and f"{f}:1:" in err and "--calibrated" in err and "--scale-mm-per-unit" in err


def test_pixels_in_the_header_need_a_scale(dataset, tmp_path, capsys):
    tr = truth(seed=43)
    f = xlsx(tmp_path / "px.xlsx", [("T", tr, {"p": (tr.x_px, tr.y_px)})], length_unit="px")
    code, _, err = run(
        capsys, f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS, "--calibrated"
    )
    assert code == 2 and "pixels" in err and "--scale-mm-per-unit" in err
    code, _, err = run(
        capsys,
        f,
        "--dataset",
        dataset,
        "--valve",
        "orifice",
        "--setting",
        RADIUS,
        "--scale-mm-per-unit",
        MM_PER_PX,
    )
    assert code == 0, err
    check_against_truth(imported(dataset, 4), tr)


def test_header_units_conflict_with_scale(dataset, tmp_path, capsys):
    tr = truth(seed=44)
    f = xlsx(tmp_path / "mm.xlsx", [("T", tr, {"p": (tr.x_mm(), tr.y_mm())})])
    code, _, err = run(
        capsys,
        f,
        "--dataset",
        dataset,
        "--valve",
        "orifice",
        "--setting",
        RADIUS,
        "--scale-mm-per-unit",
        "2",
    )
    assert code == 2 and "mm.xlsx" in err and "drop it" in err


def test_playback_time_base_is_caught_and_retime_fixes_it(dataset, tmp_path, capsys):
    tr = truth(seed=45)
    slow = dataclasses.replace(tr, fps=30.0)  # the capture frame rate was never set
    f = trajectory_csv(tmp_path / "slow.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, slow)
    args = [f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS, "--calibrated"]
    code, _, err = run(capsys, *args)
    assert code == 2 and "Configure video timing" in err and "--retime" in err
    code, _out, err = run(capsys, *args, "--retime")
    assert code == 0, err
    check_against_truth(imported(dataset, 4), tr)


def test_setting_out_of_range_and_bad_dataset(dataset, tmp_path, capsys):
    tr = truth(seed=46)
    f = trajectory_csv(tmp_path / "run.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    code, _, err = run(
        capsys, f, "--dataset", dataset, "--valve", "orifice", "--setting", "3", "--calibrated"
    )
    assert code == 2 and "--setting 3" in err and "bore_radius_mm" in err
    code, _, err = run(
        capsys, f, "--dataset", dataset, "--valve", "sofd", "--setting", "170", "--calibrated"
    )
    assert code == 2 and "SOFD angle must be 0..160 deg" in err
    code, _, err = run(
        capsys,
        f,
        "--dataset",
        tmp_path / "nope",
        "--valve",
        "sofd",
        "--setting",
        "10",
        "--calibrated",
    )
    assert code == 2 and "nope" in err
    code, _, err = run(
        capsys,
        tmp_path / "missing.csv",
        "--dataset",
        dataset,
        "--valve",
        "sofd",
        "--setting",
        "10",
        "--calibrated",
    )
    assert code == 2 and "missing.csv" in err


def test_unsettled_track_is_refused_with_a_hint(dataset, tmp_path, capsys):
    tr = truth(seed=47, n_frames=130)  # stops 30 ms after the exhaust, still moving
    f = trajectory_csv(tmp_path / "short.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    code, _, err = run(
        capsys, f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS, "--calibrated"
    )
    assert code == 2 and "short.csv:131" in err and "not settled" in err


def test_track_starting_after_the_exhaust_is_refused(dataset, tmp_path, capsys):
    tr = truth(seed=48, first_frame=100)  # tracking starts 4 frames after the exhaust
    f = trajectory_csv(tmp_path / "late.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    args = [f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS, "--calibrated"]
    # Even with the exhaust frame given: the primed plateau, which the fit needs, is missing.
    for extra in ([], ["--exhaust-frame", "96"]):
        code, _, err = run(capsys, *args, *extra)
        assert code == 2 and f"{f}:6:" in err and "does not start still" in err, err


def test_normalized_kinematics_time_is_refused(dataset, tmp_path, capsys):
    tr = truth(seed=49)
    f = tmp_path / "norm.csv"
    rows = ['"Time","Track 1"'] + [f'"{i / 479:.3f}","{v!r}"' for i, v in enumerate(tr.y_mm())]
    f.write_text("\r\n".join(rows) + "\r\n")
    code, _, err = run(capsys, *args(f, dataset, *KINEMATICS))
    assert code == 2 and "norm.csv:1" in err and "normalized" in err


def test_dry_run_writes_nothing(dataset, tmp_path, capsys):
    tr = truth(seed=50)
    f = trajectory_csv(tmp_path / "run.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    before = snapshot(dataset)
    code, out, _ = run(
        capsys,
        f,
        "--dataset",
        dataset,
        "--valve",
        "orifice",
        "--setting",
        RADIUS,
        "--calibrated",
        "--dry-run",
    )
    assert code == 0 and "trial 4" in out and "dry run" in out
    assert snapshot(dataset) == before


def test_existing_crlf_and_sequence_column_are_kept(dataset, tmp_path, capsys):
    path = dataset / "contraction.csv"
    original = path.read_text().replace("\n", "\r\n")
    path.write_bytes(original.encode())
    tr = truth(seed=51)
    f = trajectory_csv(tmp_path / "run.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    code, _, err = run(
        capsys, f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS, "--calibrated"
    )
    assert code == 0, err
    data = path.read_bytes().decode()
    assert data.startswith(original)
    added = data[len(original) :].split("\r\n")
    assert added[0].startswith("orifice,1.275,4,") and added[0].endswith(",")  # empty sequence
    assert "\n" not in data.replace("\r\n", "")
    assert imported(dataset, 4).sequence is None


def test_fresh_dataset_without_contraction_csv(tmp_path, capsys):
    ds = build_dataset(tmp_path / "fresh")
    (ds / "contraction.csv").unlink()
    tr = truth(seed=52)
    f = trajectory_csv(tmp_path / "run.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    code, out, err = run(
        capsys, f, "--dataset", ds, "--valve", "sofd", "--setting", "64", "--calibrated"
    )
    assert code == 0 and "trial 1" in out, err
    assert (
        (ds / "contraction.csv")
        .read_text()
        .startswith("valve,setting,trial,time_s,displacement_mm\n")
    )
    check_against_truth(imported(ds, 1, "sofd", 64.0), tr)


def test_help_says_what_it_reads_and_writes(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["import", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "Reads:" in out and "Writes:" in out and "imports.json" in out


def test_bad_command_line_exits_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["import", "kinovea", "x.csv", "--valve", "orifice", "--setting", "1"])
    assert exc.value.code == 2


def test_xlsx_errors_name_the_sheet_row_and_cell(dataset, tmp_path, capsys):
    tr = truth(seed=60)
    f = xlsx(tmp_path / "bad.xlsx", [("T", tr, {"p": (tr.x_mm(), tr.y_mm())})])
    with zipfile.ZipFile(f) as zf:
        parts = {n: zf.read(n) for n in zf.namelist()}
    sheet = parts["xl/worksheets/sheet1.xml"].decode()
    # Sheet rows: key images 2-4, positions 7-9, block header 12-14, data from 15.
    target = re.search(r'<x:c r="B17" s="7"><x:v>[^<]*</x:v></x:c>', sheet).group(0)
    parts["xl/worksheets/sheet1.xml"] = sheet.replace(
        target, '<x:c r="B17" t="inlineStr"><x:is><x:t>12..5</x:t></x:is></x:c>'
    ).encode()
    with zipfile.ZipFile(f, "w") as zf:
        for name, data in parts.items():
            zf.writestr(name, data)
    before = snapshot(dataset)
    code, _, err = run(capsys, f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS)
    assert code == 2 and f"{f}:17: column 'B17 X (mm)'" in err and "12..5" in err
    assert snapshot(dataset) == before


def test_byte_order_mark_of_contraction_csv_is_kept(dataset, tmp_path, capsys):
    path = dataset / "contraction.csv"
    original = b"\xef\xbb\xbf" + path.read_bytes()
    path.write_bytes(original)
    tr = truth(seed=61)
    f = trajectory_csv(tmp_path / "run.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    code, _, err = run(
        capsys, f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS, "--calibrated"
    )
    assert code == 0, err
    assert path.read_bytes().startswith(original)
    check_against_truth(imported(dataset, 4), tr)


def test_failed_csv_write_restores_the_sidecar(dataset, tmp_path, capsys, monkeypatch):
    from host import atomic

    tr = truth(seed=62)
    f = trajectory_csv(tmp_path / "run.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    args = [f, "--dataset", dataset, "--valve", "orifice", "--setting", RADIUS, "--calibrated"]
    assert run(capsys, *args, "--force")[0] == 0
    before = snapshot(dataset)
    real = atomic.write_text

    def failing(path, text):
        if str(path).endswith("contraction.csv"):
            raise OSError("disk full")
        real(path, text)

    monkeypatch.setattr(atomic, "write_text", failing)
    with pytest.raises(OSError, match="disk full"):
        main(["import", "kinovea", *map(str, args), "--force"])
    assert snapshot(dataset) == before
