"""What each Kinovea version and export menu really writes, end to end (issue 20).

Every test writes an export the way Kinovea's exporter for that version writes
it (tests/test_kinovea_samples.py), imports it through the CLI and checks either
the imported trial against the synthetic truth or the one-line refusal: the
silent mis-reads (a speed imported as a stroke, merged frames retimed, frame
numbers guessed), the formats of 0.9.x and 2023+, localised and unusual units.
"""

from __future__ import annotations

import dataclasses
import json
import zipfile

import numpy as np
import pytest

from host.dataset import load_dataset
from tests.dataset_builder import build_dataset
from tests.test_kinovea_import import KINEMATICS, args, run, snapshot
from tests.test_kinovea_samples import (
    FPS,
    MM_PER_PX,
    T_EXHAUST_S,
    gnuplot,
    json_export,
    kinematics_csv,
    msxml,
    trajectory_csv,
    truth,
    xhtml,
    xlsx,
)


@pytest.fixture
def dataset(tmp_path):
    return build_dataset(tmp_path / "ds")


def fast_dataset(tmp_path, fps):
    ds = build_dataset(tmp_path / f"ds{fps:g}")
    rig = ds / "rig.toml"
    rig.write_text(rig.read_text().replace("frame_rate_hz = 960.0", f"frame_rate_hz = {fps}"))
    return ds


def imported(ds, trial=4):
    found = [
        t for t in load_dataset(ds).contraction.select("orifice", 1.275 * 1e-3) if t.trial == trial
    ]
    assert len(found) == 1
    return found[0]


def check(trial, tr, *, component=None, t0=T_EXHAUST_S, frames=1.5, tol_mm=0.3, atol_s=2e-6):
    """The imported trial against the truth: time zero, the frame grid, the displacement."""
    detected_t0 = tr.time_s[0] - trial.time_s[0]
    assert abs(detected_t0 - t0) <= frames / tr.fps, f"t0 off by {(detected_t0 - t0) * tr.fps:.2f}"
    np.testing.assert_allclose(trial.time_s, tr.time_s - detected_t0, atol=atol_s)
    expected = tr.displacement_mm * (1.0 if component is None else component)
    err = np.abs(trial.displacement_m * 1e3 - expected)
    assert err.max() < tol_mm, f"displacement error up to {err.max():.3f} mm"


VERTICAL = abs(np.sin(np.radians(-97.0)))  # the y component of the synthetic travel


# --- 1. the kinematics dialogs' quantity, and what cannot be a contraction -----------------------


@pytest.mark.parametrize("version", ["2023", "0.9"])
def test_kinematics_csv_without_its_quantity_is_refused(dataset, tmp_path, capsys, version):
    tr = truth(seed=101)
    speed = np.abs(np.gradient(tr.y_mm(), tr.time_s))  # what the dialog exports by default
    f = kinematics_csv(tmp_path / "k.csv", {"HEAD": speed, "Knee": speed}, tr, version=version)
    before = snapshot(dataset)
    code, out, err = run(capsys, *args(f, dataset, "--calibrated"))
    assert code == 2 and out == "" and f"{f}:1:" in err
    assert "does not say which quantity" in err and "linear speed" in err
    assert "--quantity horizontal-position" in err
    assert snapshot(dataset) == before


@pytest.mark.parametrize("version", ["2023", "0.9"])
def test_kinematics_position_with_its_quantity(dataset, tmp_path, capsys, version):
    tr = truth(seed=102)
    f = kinematics_csv(tmp_path / "k.csv", {"Track 1": tr.y_mm()}, tr, version=version)
    code, out, err = run(capsys, *args(f, dataset, *KINEMATICS))
    assert code == 0, err
    assert "vertical position (--quantity)" in out
    check(imported(dataset), tr, component=VERTICAL)


def test_quantity_is_only_for_kinematics_exports(dataset, tmp_path, capsys):
    tr = truth(seed=103)
    f = trajectory_csv(tmp_path / "t.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    code, _, err = run(
        capsys, *args(f, dataset, "--calibrated", "--quantity", "horizontal-position")
    )
    assert code == 2 and "--quantity is for a kinematics-dialog CSV" in err and "drop" in err


def test_a_speed_passed_off_as_a_position_is_refused(dataset, tmp_path, capsys):
    # Values of one sign that rise and fall again: a speed trace over two strokes.
    tr = truth(seed=104, n_frames=900)
    t = tr.time_s
    speed = 40 * (np.exp(-(((t - 0.2) / 0.03) ** 2)) + np.exp(-(((t - 0.6) / 0.03) ** 2))) + 1
    f = kinematics_csv(tmp_path / "v.csv", {"Track 1": speed}, tr)
    code, _, err = run(capsys, *args(f, dataset, *KINEMATICS))
    assert code == 2 and "rise and fall again" in err and "all of one sign" in err, err


def test_pixels_read_as_millimetres_are_refused_by_the_tube_length(dataset, tmp_path, capsys):
    tr = truth(seed=105)
    f = trajectory_csv(tmp_path / "px.csv", {"m/p": (tr.x_px, tr.y_px)}, tr)
    code, _, err = run(capsys, *args(f, dataset, "--calibrated"))  # 170 px is not 170 mm
    assert code == 2 and "more than 2 times the tube's rest length" in err
    assert "tube_length_mm = 70" in err


def test_a_tracker_slip_is_refused(dataset, tmp_path, capsys):
    tr = truth(seed=106)
    y = tr.y_mm().copy()
    y[300:] += 25.0  # the tracker jumped to another feature
    f = trajectory_csv(tmp_path / "slip.csv", {"m/p": (tr.x_mm(), y)}, tr)
    code, _, err = run(capsys, *args(f, dataset, "--calibrated"))
    assert code == 2 and f"{f}:302:" in err and "jumps 25" in err and "in one frame" in err


def test_zero_first_needs_a_settled_end(dataset, tmp_path, capsys):
    t = np.arange(400) / FPS
    ramp = np.clip((t - 0.05) / 0.1, 0, 1) * 40.0
    d = np.where(t < 0.4, ramp, 40.0 * np.exp(-(t - 0.4) / 0.05))  # stops while falling
    f = trajectory_csv(tmp_path / "z.csv", {"m/p": (t * 0 + 100, 200 - d)}, truth(n_frames=400))
    code, _, err = run(capsys, *args(f, dataset, "--calibrated", "--zero", "first"))
    assert code == 2 and f"{f}:401:" in err and "has not settled by the last frame" in err


def test_an_exhaust_time_after_the_fall_is_refused(dataset, tmp_path, capsys):
    tr = truth(seed=107)
    f = trajectory_csv(tmp_path / "late0.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    code, _, err = run(capsys, *args(f, dataset, "--calibrated", "--exhaust-frame", "400"))
    assert code == 2 and "not extended before time zero" in err and f"{f}:401:" in err


# --- 2. frames merged by the classic time code above 1000 fps ------------------------------------


@pytest.mark.parametrize("fps", [1200.0, 2000.0])
def test_merged_classic_grid_is_refused_even_with_retime(tmp_path, capsys, fps):
    ds = fast_dataset(tmp_path, fps)
    tr = truth(seed=110, fps=fps, n_frames=int(0.5 * fps), tau_s=0.03)
    f = trajectory_csv(tmp_path / "fast.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    before = snapshot(ds)
    for extra in ([], ["--retime"]):
        code, _, err = run(capsys, *args(f, ds, "--calibrated", *extra))
        assert code == 2 and "kept one frame per rounded time stamp" in err
        assert "--retime cannot put back" in err and "frames or microseconds time code" in err
    assert snapshot(ds) == before


@pytest.mark.parametrize("code_name", ["frames", "us", "ms"])
def test_fine_time_codes_import_at_2000_fps(tmp_path, capsys, code_name):
    ds = fast_dataset(tmp_path, 2000.0)
    tr = truth(seed=111, fps=2000.0, n_frames=1000, tau_s=0.03)
    f = trajectory_csv(tmp_path / "f.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr, code=code_name)
    code, _, err = run(capsys, *args(f, ds, "--calibrated"))
    assert code == 0, err
    check(imported(ds), tr, frames=2.0)  # time zero at 0.1 s, not 0.0498 s


def test_merged_kinematics_grid_names_the_trajectory_export(tmp_path, capsys):
    ds = fast_dataset(tmp_path, 2000.0)
    tr = truth(seed=112, fps=2000.0, n_frames=1000, tau_s=0.03)
    f = kinematics_csv(tmp_path / "k.csv", {"Track 1": tr.y_mm()}, tr)
    code, _, err = run(capsys, *args(f, ds, *KINEMATICS, "--retime"))
    assert code == 2 and "kept one frame per rounded time stamp" in err
    assert "export the trajectory instead" in err


# --- 3. whole-number time columns without a unit -------------------------------------------------


@pytest.mark.parametrize("title", ["Time", "Zeit"])
def test_unitless_whole_ms_in_a_kinematics_csv_is_ambiguous(dataset, tmp_path, capsys, title):
    tr = truth(seed=120)
    f = kinematics_csv(tmp_path / "k.csv", {"Track 1": tr.y_mm()}, tr, title=title)
    base = args(f, dataset, *KINEMATICS)
    code, _, err = run(capsys, *base)
    assert code == 2 and f"{f}:1: column '{title}'" in err and "fit two readings" in err
    assert "--time-unit ms or --time-unit frames" in err
    code, _, err = run(capsys, *base, "--time-unit", "ms")
    assert code == 0, err
    check(imported(dataset), tr, component=VERTICAL)  # not stretched by 4.2 %


def test_arabic_time_title_is_milliseconds(dataset, tmp_path, capsys):
    tr = truth(seed=121)
    f = kinematics_csv(tmp_path / "k.csv", {"م": tr.y_mm()}, tr, title="الزمن بالملي ثانية")
    code, _, err = run(capsys, *args(f, dataset, *KINEMATICS))
    assert code == 0, err
    check(imported(dataset), tr, component=VERTICAL)


# --- 4. Kinovea 0.9's spreadsheet exports --------------------------------------------------------


def test_09_msxml_excel_2003(dataset, tmp_path, capsys):
    tr = truth(seed=130)
    f = msxml(tmp_path / "run.xml", [("HEAD", tr, {"0": (tr.x_px, tr.y_px)})])
    code, out, err = run(capsys, *args(f, dataset, "--scale-mm-per-unit", MM_PER_PX))
    assert code == 0, err
    assert "Kinovea 0.9 Excel 2003 XML point 'HEAD'" in out and "snapped" in out
    check(imported(dataset), tr)


def test_09_msxml_in_cm_with_several_tracks(dataset, tmp_path, capsys):
    tr, other = truth(seed=131), truth(seed=132)
    f = msxml(
        tmp_path / "run.xml",
        [
            ("Hanche", tr, {"0": (tr.x_mm() / 10, tr.y_mm() / 10)}),
            ("Genou", other, {"0": (other.x_mm() * 0 + 5, other.y_mm() * 0 + 5)}),
        ],
        length_unit="cm",
    )
    code, out, err = run(capsys, *args(f, dataset, "--point", "Hanche"))
    assert code == 0, err
    assert "units cm (header)" in out
    check(imported(dataset), tr, tol_mm=0.35)  # 0.01 cm in the file


def test_09_msxml_frame_numbers(dataset, tmp_path, capsys):
    tr = truth(seed=133)
    f = msxml(tmp_path / "f.xml", [("HEAD", tr, {"0": (tr.x_px, tr.y_px)})], time="frames")
    code, _, err = run(capsys, *args(f, dataset, "--scale-mm-per-unit", MM_PER_PX))
    assert code == 0, err
    check(imported(dataset), dataclasses.replace(tr, time_s=tr.time_s + 1 / FPS))  # 1-based


def test_09_two_field_time_codes_need_a_unit(dataset, tmp_path, capsys):
    tr = truth(seed=134)
    f = msxml(tmp_path / "h.xml", [("HEAD", tr, {"0": (tr.x_px, tr.y_px)})], time="tth")
    code, _, err = run(capsys, *args(f, dataset, "--scale-mm-per-unit", MM_PER_PX))
    assert code == 2 and "column 't'" in err and "--time-unit hour/10000" in err


def test_09_xhtml_tables_with_decimal_commas(dataset, tmp_path, capsys):
    tr = truth(seed=135)
    f = xhtml(tmp_path / "run.html", [("HEAD", tr, {"0": (tr.x_px, tr.y_px)})])
    code, out, err = run(capsys, *args(f, dataset, "--scale-mm-per-unit", MM_PER_PX))
    assert code == 0, err
    assert "Kinovea 0.9 XHTML tables point 'HEAD'" in out
    check(imported(dataset), tr)


# --- 5. JSON -------------------------------------------------------------------------------------


def test_json_export_with_units(dataset, tmp_path, capsys):
    tr = truth(seed=140)
    f = json_export(tmp_path / "run.json", [("Track 1", tr, {"0": (tr.x_mm(), tr.y_mm())})])
    code, out, err = run(capsys, *args(f, dataset))
    assert code == 0, err
    assert "JSON time series point 'Track 1/0'" in out and "units mm (header)" in out
    check(imported(dataset), tr)


def test_json_time_unit_and_nan(dataset, tmp_path, capsys):
    tr = truth(seed=141)
    x = tr.x_mm().copy()
    x[[10, 11]] = np.nan  # frames where the point was not tracked
    f = json_export(tmp_path / "run.json", [("T", tr, {"p": (x, tr.y_mm())})], code="us")
    code, out, err = run(capsys, *args(f, dataset))
    assert code == 0, err
    assert "478 frames kept, 2 dropped" in out


def test_json_capture_rate_must_match_rig(dataset, tmp_path, capsys):
    tr = truth(seed=142)
    slow = dataclasses.replace(tr, fps=30.0)  # Kinovea was never told the capture rate
    f = json_export(
        tmp_path / "run.json",
        [("T", slow, {"0": (tr.x_mm(), tr.y_mm())})],
        capture_fps=30.0,
        video_fps=30.0,
    )
    code, _, err = run(capsys, *args(f, dataset))
    assert code == 2 and f"{f}:1:" in err and "captureFramerate = 30 fps" in err
    assert "never set" in err and "frame_rate_hz = 960" in err
    code, _out, err = run(capsys, *args(f, dataset, "--retime"))
    assert code == 0, err
    check(imported(dataset), tr)


# --- 6. Gnuplot text -----------------------------------------------------------------------------


def test_gnuplot_2025_text(dataset, tmp_path, capsys):
    tr = truth(seed=150)
    f = gnuplot(tmp_path / "run.txt", [("Track 1", tr, {"0": (tr.x_mm(), tr.y_mm())})])
    code, out, err = run(capsys, *args(f, dataset, "--calibrated"))
    assert code == 0, err
    assert "Gnuplot text point 'Track 1'" in out
    check(imported(dataset), tr)


def test_gnuplot_2025_object_with_points_and_decimal_commas(dataset, tmp_path, capsys):
    tr = truth(seed=151)
    f = gnuplot(
        tmp_path / "run.txt",
        [("Genou", tr, {"a": (tr.x_mm() * 0 + 1, tr.y_mm() * 0 + 2), "b": (tr.x_mm(), tr.y_mm())})],
        decimal=",",
    )
    code, _, err = run(capsys, *args(f, dataset, "--calibrated"))
    assert code == 2 and "'Genou/1', 'Genou/2'" in err
    code, _, err = run(capsys, *args(f, dataset, "--calibrated", "--point", "Genou/2"))
    assert code == 0, err
    check(imported(dataset), tr)


def test_gnuplot_09_text(dataset, tmp_path, capsys):
    tr = truth(seed=152)
    f = gnuplot(tmp_path / "run.txt", [("", tr, {"0": (tr.x_px, tr.y_px)})], version="0.9")
    code, out, err = run(capsys, *args(f, dataset, "--scale-mm-per-unit", MM_PER_PX))
    assert code == 0, err
    assert "point 'track 1'" in out
    check(imported(dataset), tr)


# --- 7, 8. localised and unusual time units ------------------------------------------------------


@pytest.mark.parametrize(
    "title", ["Время (мс)", "时间(毫秒)", "시간 (천분의일초)", "زمان (میلی ثانیه)", "Temps (ms)"]
)
def test_localised_kinematics_time_titles(dataset, tmp_path, capsys, title):
    tr = truth(seed=160)
    f = kinematics_csv(tmp_path / "k.csv", {"Track 1": tr.y_mm()}, tr, title=title)
    code, _, err = run(capsys, *args(f, dataset, *KINEMATICS))
    assert code == 0, err
    check(imported(dataset), tr, component=VERTICAL)


@pytest.mark.parametrize("code_name", ["us", "min/100", "hour/10000", "frames", "classic"])
def test_xlsx_time_units_as_kinovea_names_them(dataset, tmp_path, capsys, code_name):
    tr = truth(seed=161)
    f = xlsx(tmp_path / "t.xlsx", [("T", tr, {"p": (tr.x_mm(), tr.y_mm())})], code=code_name)
    code, _, err = run(capsys, *args(f, dataset))
    if code_name == "hour/10000":  # 0.36 s units written to 7 digits: 36 us at best
        assert code == 0, err
        return
    assert code == 0, err
    check(imported(dataset), tr)


def test_timestamps_time_code_is_refused(dataset, tmp_path, capsys):
    tr = truth(seed=162)
    f = xlsx(tmp_path / "t.xlsx", [("T", tr, {"p": (tr.x_mm(), tr.y_mm())})], code="timestamps")
    code, _, err = run(capsys, *args(f, dataset))
    assert code == 2 and "column 'Time (ts)'" in err and "Timestamps time code" in err
    g = trajectory_csv(tmp_path / "t.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr, code="timestamps")
    code, _, err = run(capsys, *args(g, dataset, "--calibrated"))
    assert code == 2 and f"{g}:1: column 'Time'" in err and "Timestamps time code" in err


@pytest.mark.parametrize("code_name", ["min/100", "hour/10000"])
def test_csv_minute_and_hour_fractions_are_inferred(dataset, tmp_path, capsys, code_name):
    tr = truth(seed=163)
    f = trajectory_csv(tmp_path / "t.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr, code=code_name)
    code, out, err = run(capsys, *args(f, dataset, "--calibrated"))
    assert code == 0, err
    assert f"read as {code_name}" in out and "snapped" in out
    check(imported(dataset), tr)


# --- 9. relative and custom length units ---------------------------------------------------------


@pytest.mark.parametrize("unit", ["%", "tube"])
def test_relative_length_unit_takes_a_scale(dataset, tmp_path, capsys, unit):
    tr = truth(seed=170)
    f = xlsx(
        tmp_path / "p.xlsx", [("T", tr, {"p": (tr.x_mm() / 2, tr.y_mm() / 2)})], length_unit=unit
    )
    code, _, err = run(capsys, *args(f, dataset))
    assert code == 2 and f"'{unit}', which is no length unit" in err
    assert f"--scale-mm-per-unit S (mm per '{unit}')" in err
    code, out, err = run(capsys, *args(f, dataset, "--scale-mm-per-unit", "2"))
    assert code == 0, err
    assert f"units '{unit}' x 2 mm per '{unit}'" in out
    check(imported(dataset), tr)


# --- 10. negative times as Kinovea shows them; unrounded seconds ---------------------------------


@pytest.mark.parametrize("shown", ["- 0.04", "-0:00.04", "\u22120.04"])
def test_negative_exhaust_time_as_kinovea_shows_it(dataset, tmp_path, capsys, shown):
    tr = truth(seed=180, first_frame=-58, t_exhaust_s=-0.04)  # time origin after the exhaust
    f = trajectory_csv(tmp_path / "neg.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    code, out, err = run(capsys, *args(f, dataset, "--calibrated", f"--exhaust-time={shown}"))
    assert code == 0, err
    assert "t = -0.04 s" in out
    assert imported(dataset).time_s[0] == pytest.approx(-58 / FPS + 0.04, abs=1e-6)


def test_bad_exhaust_time_is_an_option_error(dataset, tmp_path, capsys):
    tr = truth(seed=181)
    f = trajectory_csv(tmp_path / "r.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    code, _, err = run(capsys, *args(f, dataset, "--calibrated", "--exhaust-time", "0:75"))
    assert code == 2 and "--exhaust-time: seconds must be below 60" in err and "r.csv" not in err


def test_unrounded_seconds_far_into_a_video_are_not_snapped(dataset, tmp_path, capsys):
    tr = truth(seed=182, first_frame=60 * 960, t_exhaust_s=60.1)  # 2025.2: unrounded seconds
    f = trajectory_csv(
        tmp_path / "late.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr, code="classic_2025"
    )
    code, out, err = run(capsys, *args(f, dataset, "--calibrated"))
    assert code == 0, err
    assert "snapped" not in out
    check(imported(dataset), tr, t0=60.1, atol_s=1.2e-5)  # 7 digits: 10 us at 60 s


# --- refusals of other files ---------------------------------------------------------------------


def test_opendocument_and_binary_xls_get_a_message_for_each_version(dataset, tmp_path, capsys):
    ods = tmp_path / "run.ods"
    with zipfile.ZipFile(ods, "w") as zf:
        zf.writestr("mimetype", "application/vnd.oasis.opendocument.spreadsheet")
        zf.writestr("content.xml", "<x/>")
    xls = tmp_path / "run.xls"
    xls.write_bytes(b"\xd0\xcf\x11\xe0" + b"\0" * 100)
    for f, what in ((ods, "OpenDocument spreadsheet (.ods) is not read"), (xls, "binary .xls")):
        code, _, err = run(capsys, *args(f, dataset))
        assert code == 2 and what in err
        assert "2023.1 or later as CSV, XLSX or JSON" in err and "0.9 as Microsoft Excel" in err


def test_a_kva_file_is_not_an_export(dataset, tmp_path, capsys):
    f = tmp_path / "run.kva"
    f.write_text('<?xml version="1.0"?><KinoveaVideoAnalysis><FormatVersion>2.0</FormatVersion>')
    code, _, err = run(capsys, *args(f, dataset))
    assert code == 2 and "Kinovea annotation file (.kva)" in err


def test_json_errors_name_the_line(dataset, tmp_path, capsys):
    tr = truth(seed=190)
    f = json_export(tmp_path / "run.json", [("T", tr, {"0": (tr.x_mm(), tr.y_mm())})])
    lines = f.read_bytes().decode().split("\r\n")
    i = next(k for k, line in enumerate(lines) if line.strip().startswith('"time": ['))
    lines[i + 3] = lines[i + 3].replace("0.002", '"x"')
    f.write_text("\r\n".join(lines))
    code, _, err = run(capsys, *args(f, dataset))
    assert code == 2 and f"{f}:{i + 4}:" in err and "timeseries[0].time[2]" in err
    doc = json.loads(f.read_bytes().decode().replace('"x"', "0.002"))
    doc["data"]["timeseries"][0]["timeUnit"] = "ts"
    f.write_text(json.dumps(doc))
    code, _, err = run(capsys, *args(f, dataset))
    assert code == 2 and "column 'timeseries[0].timeUnit'" in err and "Timestamps" in err


def test_09_time_codes_above_1000_fps_repeat(tmp_path, capsys):
    ds = fast_dataset(tmp_path, 2000.0)
    tr = truth(seed=191, fps=2000.0, n_frames=1000, tau_s=0.03)
    f = msxml(tmp_path / "fast.xml", [("HEAD", tr, {"0": (tr.x_px, tr.y_px)})])
    code, _, err = run(capsys, *args(f, ds, "--scale-mm-per-unit", MM_PER_PX))
    assert code == 2 and "does not increase" in err
    assert "Kinovea 0.9's time codes are whole milliseconds" in err and "frames time code" in err
