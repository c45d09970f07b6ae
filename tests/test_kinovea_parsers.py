"""Unit and property tests of the Kinovea importer's parsers and estimators.

Properties (hypothesis) cover the two parsers every cell goes through, the time
code parser and the locale number parser, and the two estimators the data
depends on, the motion-onset detector and the axis projection.
"""

from __future__ import annotations

import math
import zipfile

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from host.errors import InputError
from host.importers.kinovea import detect
from host.importers.kinovea.numbers import guess_decimal, parse_number
from host.importers.kinovea.timecode import (
    TimeUnitError,
    choose_time_column,
    parse_frame,
    parse_timecode,
)
from host.importers.kinovea.units import length_scale, split_unit
from host.importers.kinovea.xlsx import column_letters, read_grid
from host.importers.tracking.axis import AxisError, project, rest_position
from host.importers.tracking.framegrid import FrameGridError, check_frame_rate
from host.importers.tracking.onset import OnsetError, detect_onset, time_zero
from host.importers.tracking.track import Track, select_track

FPS = 960.0

# --- time codes ---------------------------------------------------------------------------


@given(
    hours=st.integers(0, 30),
    minutes=st.integers(0, 59),
    centis=st.integers(0, 5999),
    decimal=st.sampled_from([".", ","]),
    negative=st.booleans(),
)
def test_timecode_round_trips(hours, minutes, centis, decimal, negative):
    seconds = centis / 100
    sign = "-" if negative else ""
    text = f"{sign}{hours}:{minutes:02d}:{seconds:05.2f}".replace(".", decimal)
    value = hours * 3600 + minutes * 60 + seconds
    assert parse_timecode(text) == pytest.approx(-value if negative else value, abs=1e-9)
    if hours == 0:
        short = f"{sign}{minutes}:{seconds:05.2f}".replace(".", decimal)
        assert parse_timecode(short) == pytest.approx(-value if negative else value, abs=1e-9)


@given(st.floats(0, 1e5, allow_nan=False))
def test_plain_seconds_are_a_time_code(value):
    assert parse_timecode(repr(value)) == pytest.approx(value) if "e" not in repr(value) else True


@pytest.mark.parametrize(
    "bad", ["", "1:75", "1:61:00", "a:00", "1::2", "1:2:3:4", "0:00:61:00", "--1", "1.2.3"]
)
def test_timecode_rejects_malformed(bad):
    with pytest.raises(ValueError):
        parse_timecode(bad)


def test_frame_numbers_use_the_rig_frame_rate():
    assert parse_frame("96", FPS) == pytest.approx(0.1)
    assert parse_frame("-48", FPS) == pytest.approx(-0.05)
    with pytest.raises(ValueError):
        parse_frame("9.5", FPS)


def test_time_column_choice():
    assert choose_time_column(["0:01.5"], unit=None, decimal=".", frame_rate_hz=FPS).mode == (
        "timecode"
    )
    frames = [str(i) for i in range(100)]  # 100 steps of one: as ms that would be 1000 Hz
    assert choose_time_column(frames, unit=None, decimal=".", frame_rate_hz=FPS).mode == "frames"
    assert choose_time_column(["1", "2"], unit="ms", decimal=".", frame_rate_hz=FPS).mode == "ms"
    assert choose_time_column(["1", "2"], unit="F", decimal=".", frame_rate_hz=FPS).mode == (
        "frames"
    )
    assert choose_time_column(["0.5"], unit=None, decimal=".", frame_rate_hz=FPS).mode == "s"
    column = choose_time_column(["1,5"], unit="s", decimal=",", frame_rate_hz=FPS)
    assert column.parse("1,5") == 1.5
    for unit, mode in (("μs", "us"), ("µs", "us"), ("мс", "ms"), ("min/100", "min/100")):
        assert choose_time_column(["1"], unit=unit, decimal=".", frame_rate_hz=FPS).mode == mode


def test_whole_ms_at_960_hz_is_ambiguous():
    ms = [str(round(i * 1000 / FPS)) for i in range(480)]
    with pytest.raises(TimeUnitError, match="--time-unit ms or --time-unit frames"):
        choose_time_column(ms, unit=None, decimal=".", frame_rate_hz=FPS)


@pytest.mark.parametrize(
    ("unit", "message"),
    [("ts", "Timestamps time code"), ("fortnights", "unknown time unit 'fortnights'")],
)
def test_header_time_units_refused(unit, message):
    with pytest.raises(TimeUnitError, match=message):
        choose_time_column(["1"], unit=unit, decimal=".", frame_rate_hz=FPS)


def test_legacy_two_field_codes_need_a_unit():
    with pytest.raises(TimeUnitError, match="min/100 or --time-unit hour/10000"):
        choose_time_column(["0:28", "0:29"], unit=None, decimal=".", frame_rate_hz=FPS, legacy=True)
    column = choose_time_column(["0:28"], unit=None, decimal=".", frame_rate_hz=FPS)
    assert column.mode == "timecode" and column.parse("0:28") == 28.0  # m:ss in a hand edit
    tth = choose_time_column(
        ["0:28"], unit=None, decimal=".", frame_rate_hz=FPS, override="hour/10000"
    )
    assert tth.parse("0:28") == pytest.approx(0.28 * 0.36)


@pytest.mark.parametrize(
    ("text", "seconds"),
    [
        ("0:00:05:60", 5.6),
        ("0:00:00:104", 0.104),
        ("1:02:03:04", 3723.04),
        ("0:00:06:46 (155)", 6.46),
        ("- 0.04", -0.04),
        ("\u22120:00.04", -0.04),
        ("0:01.5 (97)", 1.5),
    ],
)
def test_kinovea_time_codes(text, seconds):
    assert parse_timecode(text) == pytest.approx(seconds, abs=1e-12)


# --- locale numbers -----------------------------------------------------------------------

finite = st.floats(-1e9, 1e9, allow_nan=False, allow_infinity=False)


@given(value=finite, decimal=st.sampled_from([".", ","]))
def test_locale_number_round_trips(value, decimal):
    text = repr(value).replace(".", decimal).replace("e", "E")
    assert parse_number(text, decimal) == value


@given(
    whole=st.integers(1000, 10**12),
    frac=st.integers(0, 99),
    decimal=st.sampled_from([".", ","]),
    group=st.sampled_from(["'", " ", "\u00a0", "\u202f", None]),
)
def test_thousands_grouping_is_accepted(whole, frac, decimal, group):
    group = group or ("," if decimal == "." else ".")
    grouped = f"{whole:,}".replace(",", group)
    text = f"{grouped}{decimal}{frac:02d}"
    assert parse_number(text, decimal) == pytest.approx(whole + frac / 100, rel=1e-15)


@pytest.mark.parametrize(
    ("text", "decimal"),
    [
        ("1,5", "."),
        ("1.5", ","),
        ("1,23", "."),
        ("12,34,5", "."),
        ("1.2.3", "."),
        ("nan", "."),
        ("-inf", ","),
        ("", "."),
        ("e5", "."),
        ("1 5", "."),
        ("abc", ","),
    ],
)
def test_locale_number_rejects(text, decimal):
    with pytest.raises(ValueError):
        parse_number(text, decimal)


@given(
    values=st.lists(st.floats(-1e4, 1e4, allow_nan=False), min_size=3, max_size=30),
    decimal=st.sampled_from([".", ","]),
)
def test_guess_decimal_on_kinovea_style_columns(values, decimal):
    # Kinovea writes shortest round-trip floats; a recording always has some fraction.
    values = [*values, 0.0010416666666666667, 391.2994908307282]
    cells = [repr(v).replace(".", decimal) for v in values]
    sep = ";" if decimal == "," else ","
    assert guess_decimal(cells, sep) == decimal
    assert [parse_number(c, decimal) for c in cells] == values


def test_guess_decimal_mixed_grouping():
    assert guess_decimal(["1.234,5", "2"], ";") == ","
    assert guess_decimal(["1,234.5", "2"], "\t") == "."
    assert guess_decimal(["1,234", "5,678"], ";") == ","
    assert guess_decimal(["1.234", "5.678"], ",") == "."


# --- sniffing -----------------------------------------------------------------------------


def test_sniff_kinds_and_dialects(tmp_path):
    p = tmp_path / "a.csv"
    eu = b'"Time";"Track; 1/0/X";"Track; 1/0/Y"\n"0,5";"1,25";"2"\n'
    s = detect.sniff(p, eu)
    assert (s.kind, s.delimiter, s.decimal) == ("trajectory_csv", ";", ",")
    assert s.rows[0][1][1] == "Track; 1/0/X"
    s = detect.sniff(p, b"Temps (ms),Piste 1\n0,1.5\n1,1.25\n")
    assert (s.kind, s.delimiter, s.decimal) == ("kinematics_csv", ",", ".")
    s = detect.sniff(p, "\ufeffTime\tX (mm)\tY (mm)\n0.1\t1\t2\n".encode("utf-16"))
    assert (s.kind, s.delimiter) == ("trajectory_csv", "\t")
    assert detect.sniff(p, b"PK\x03\x04rest").kind == "xlsx"
    assert detect.sniff(p, b"Time;X\n0,5;1,5\n", decimal=".").decimal == "."
    xml = b'<?xml version="1.0"?><Workbook xmlns="urn:schemas-microsoft-com:office:spreadsheet">'
    assert detect.sniff(p, xml).kind == "msxml"
    assert detect.sniff(p, b"<html><body><table></table></body></html>").kind == "xhtml"
    assert detect.sniff(p, b'{"metadata": {}}').kind == "json"
    assert detect.sniff(p, b"#Kinovea Trajectory data export\r\n#T X Y\r\n").kind == "gnuplot"
    with pytest.raises(InputError, match="--decimal must be"):
        detect.sniff(p, b"{}", decimal=";")


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"", "empty file"),
        (b"\n\n", "empty file"),
        (b'"Time","a/b/X"\n', "no data rows"),
        (b"Time\n1\n", "expected a time column"),
        (b"\xd0\xcf\x11\xe0junk", "legacy binary .xls"),
        (b'<?xml version="1.0"?><data/>', "XML is not an export this reads"),
        (b"PK\x03\x04mimetypeapplication/vnd.oasis.opendocument.spreadsheet", "OpenDocument"),
    ],
)
def test_sniff_refuses_with_file_name(tmp_path, data, message):
    with pytest.raises(InputError) as exc:
        detect.sniff(tmp_path / "f.csv", data)
    assert message in str(exc.value) and "f.csv" in str(exc.value)


def test_xy_columns():
    assert detect.xy_column("Track 1/elbow/X") == ("Track 1/elbow", "X", None)
    assert detect.xy_column("Y (cm)") == ("", "Y", "cm")
    assert detect.xy_column("Speed (m/s)") is None


# --- units and point selection ------------------------------------------------------------


def test_units():
    assert split_unit("X (mm)") == ("X", "mm")
    assert split_unit("Time") == ("Time", None)
    assert length_scale("cm", scale_mm_per_unit=None, calibrated=False, file="f", line=1)[0] == (
        pytest.approx(0.01)
    )
    assert length_scale(None, scale_mm_per_unit=0.5, calibrated=False, file="f", line=1)[0] == (
        pytest.approx(5e-4)
    )
    for unit, kwargs, text in [
        (None, {}, "--calibrated"),
        ("px", {"calibrated": True}, "--scale-mm-per-unit"),
        ("furlong", {}, "which is no length unit"),
        ("%", {}, "mm per '%'"),
        ("cm", {"calibrated": True}, "not mm"),
    ]:
        with pytest.raises(InputError, match=text) as exc:
            length_scale(
                unit,
                scale_mm_per_unit=kwargs.get("scale"),
                calibrated=kwargs.get("calibrated", False),
                file="f.csv",
                line=3,
            )
        assert str(exc.value).startswith("f.csv:3: ")


def _track(name):
    a = np.zeros(3)
    return Track("f.csv", name, a, a, a, None, 1, np.arange(3))


def test_select_track():
    tracks = [_track("Track 1/tip"), _track("Track 1/base"), _track("Other/tip")]
    assert select_track(tracks, "track 1/TIP", "f.csv", 1).name == "Track 1/tip"
    assert select_track(tracks, "base", "f.csv", 1).name == "Track 1/base"
    assert select_track(tracks[:1], None, "f.csv", 1).name == "Track 1/tip"
    with pytest.raises(InputError, match="matches several"):
        select_track(tracks, "tip", "f.csv", 1)
    with pytest.raises(InputError, match="matches no tracked point"):
        select_track(tracks, "knee", "f.csv", 1)
    with pytest.raises(InputError, match="3 tracked points"):
        select_track(tracks, None, "f.csv", 1)


# --- XLSX plumbing ------------------------------------------------------------------------


def test_column_letters():
    assert [column_letters(i) for i in (1, 26, 27, 52, 703)] == ["A", "Z", "AA", "AZ", "AAA"]


def test_xlsx_rich_text_and_bad_containers(tmp_path):
    ns = 'xmlns="http://schemas.openxmlformats.org/spreadsheetml/2006/main"'
    p = tmp_path / "r.xlsx"
    with zipfile.ZipFile(p, "w") as zf:
        zf.writestr(
            "xl/workbook.xml", f'<workbook {ns}><sheets><sheet name="S"/></sheets></workbook>'
        )
        zf.writestr(
            "xl/sharedStrings.xml",
            f"<sst {ns}><si><r><t>Ti</t></r><r><t>me (s)</t></r></si></sst>",
        )
        zf.writestr(
            "xl/worksheets/sheet1.xml",
            f'<worksheet {ns}><sheetData><row r="4"><c r="A4" t="s"><v>0</v></c>'
            '<c r="C4"><v>1.5</v></c></row></sheetData></worksheet>',
        )
    name, grid = read_grid(p)
    assert name == "S" and grid == {4: {1: "Time (s)", 3: 1.5}}
    ods = tmp_path / "o.xlsx"
    with zipfile.ZipFile(ods, "w") as zf:
        zf.writestr("content.xml", "<x/>")
    with pytest.raises(InputError, match="OpenDocument"):
        read_grid(ods)
    broken = tmp_path / "b.xlsx"
    broken.write_bytes(b"PK\x03\x04 not really")
    with pytest.raises(InputError, match=r"b\.xlsx"):
        read_grid(broken)


# --- frame grid ---------------------------------------------------------------------------


def test_ms_rounded_times_snap_to_the_frame_grid_and_gaps_are_counted():
    frames = np.r_[np.arange(0, 50), np.arange(53, 100)]
    rounded = np.round(frames / FPS * 1e3) / 1e3
    times, missing, note = check_frame_rate(rounded, FPS, retime=False)
    np.testing.assert_allclose(times, frames / FPS)
    assert missing == 3 and "snapped" in note


def test_frame_rate_mismatch_is_reported():
    with pytest.raises(FrameGridError, match="capture frame rate and export again"):
        check_frame_rate(np.arange(20) / 30.0, FPS, retime=False)
    times, _, _ = check_frame_rate(np.arange(20) / 30.0, FPS, retime=True)
    np.testing.assert_allclose(times, np.arange(20) / FPS)


# --- onset and axis -----------------------------------------------------------------------


def contraction(t0, tau, stroke_m, noise_m, seed, n=600, fps=FPS):
    """A primed plateau, then an exponential fall from ``t0`` (seeded noise)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fps
    d = np.where(t < t0, stroke_m, stroke_m * np.exp(-(t - t0) / tau))
    return t, d + rng.normal(0, noise_m, n)


@settings(max_examples=150, deadline=None)
@given(
    t0=st.floats(0.02, 0.25),
    tau=st.floats(0.02, 0.2),
    stroke_mm=st.floats(20, 60),
    noise_mm=st.floats(0, 0.03),
    seed=st.integers(0, 2**16),
)
def test_detected_onset_is_within_two_frames(t0, tau, stroke_mm, noise_mm, seed):
    t, d = contraction(t0, tau, stroke_mm * 1e-3, noise_mm * 1e-3, seed)
    onset = detect_onset(t, d)
    assert abs(onset.time_s - t0) <= 2.0 / FPS


def test_onset_errors():
    t = np.arange(100) / FPS
    with pytest.raises(OnsetError, match=r"does not contract|never falls"):
        detect_onset(t, np.full(100, 0.04) + t * 1e-3)
    zero = time_zero(
        t,
        0.04 * np.exp(-np.maximum(t - 0.05, 0) / 0.01),
        frame_rate_hz=FPS,
        exhaust_time_s=parse_timecode("0:00.05"),
    )
    assert zero.method == "--exhaust-time" and zero.time_s == pytest.approx(0.05)
    with pytest.raises(OnsetError, match="outside the tracked span"):
        time_zero(t, np.ones(100), frame_rate_hz=FPS, exhaust_frame=5000)


@settings(max_examples=40, deadline=None)
@given(angle=st.floats(-180, 180), seed=st.integers(0, 1000))
def test_projection_recovers_the_displacement_at_any_camera_roll(angle, seed):
    t, d = contraction(0.1, 0.05, 0.04, 0.0, seed)
    u = np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle))])
    rng = np.random.default_rng(seed)
    x = 0.3 + d * u[0] + rng.normal(0, 2e-5, t.size)
    y = 0.2 + d * u[1] + rng.normal(0, 2e-5, t.size)
    p = project(x, y)
    assert np.abs(p.displacement_m - d).max() < 2e-4
    assert p.off_axis_rms_m < 1e-4


def test_rest_needs_settled_frames_and_axis_checks():
    with pytest.raises(AxisError, match="not settled"):
        rest_position(np.linspace(1, 0, 50))
    assert rest_position(np.r_[np.linspace(1, 0, 50), np.zeros(20)]) == (0.0, 21)
    with pytest.raises(AxisError, match="one coordinate"):
        project(np.ones(10), None, axis="y")
