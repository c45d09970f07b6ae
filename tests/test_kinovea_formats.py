"""Properties of the frame grid, the time-unit inference and the shape checks; reader refusals.

Hypothesis covers what every import leans on: putting rounded or truncated time
stamps back on the frame grid, never mistaking unrounded times for rounded
ones, inferring the unit of a unit-less time column from Kinovea's own numbers,
and accepting every clean contraction while refusing a second swing. The rest
checks each reader's refusal messages on small broken files.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from host.errors import InputError
from host.importers.kinovea import detect, gnuplot, json_export, kinematics_csv, msxml, xhtml
from host.importers.kinovea.timecode import TimeUnitError, infer_unit, parse_timecode
from host.importers.tracking.framegrid import rounding_quantum, snap_to_grid
from host.importers.tracking.plausibility import ImplausibleError, check_shape
from tests.test_kinovea_parsers import contraction
from tests.test_kinovea_samples import Truth, g7, kinovea_times
from tests.test_kinovea_samples import gnuplot as gnuplot_writer
from tests.test_kinovea_samples import json_export as json_writer
from tests.test_kinovea_samples import msxml as msxml_writer
from tests.test_kinovea_samples import xhtml as xhtml_writer

# --- the frame grid ------------------------------------------------------------------------


@settings(max_examples=200, deadline=None)
@given(
    fps=st.floats(100, 990),
    start=st.integers(-2000, 20000),
    steps=st.lists(st.integers(1, 3), min_size=40, max_size=200),
)
def test_snapping_recovers_every_rounded_frame(fps, start, steps):
    frames = start + np.concatenate([[0], np.cumsum(steps)])
    stamps = np.round(frames * 1000.0 / fps) / 1000.0
    snapped = snap_to_grid(stamps, fps, 1e-3)
    assert snapped is not None
    np.testing.assert_array_equal(np.round(snapped * fps), frames)


@settings(max_examples=100, deadline=None)
@given(fps=st.floats(100, 900), start=st.integers(0, 20000), n=st.integers(40, 300))
def test_snapping_recovers_truncated_consecutive_frames(fps, start, n):
    # Kinovea rounds; truncation is the fallback. Above 900 fps a whole millisecond is
    # nearly a frame and a truncation can read as a rounding with one frame missing.
    frames = start + np.arange(n)
    stamps = np.floor(frames * 1000.0 / fps + 1e-9) / 1000.0
    snapped = snap_to_grid(stamps, fps, 1e-3)
    assert snapped is not None
    np.testing.assert_array_equal(np.round(snapped * fps), frames)


@settings(max_examples=100, deadline=None)
@given(
    fps=st.sampled_from([960.0, 480.0, 240.0, 1200.0, 2000.0, 59.94]),
    start_s=st.floats(0, 999),
)
def test_unrounded_times_are_not_taken_for_rounded_ones(fps, start_s):
    frames = int(start_s * fps) + np.arange(50)
    written = np.array([float(g7(v)) for v in frames / fps])  # 2025.2: seconds, 7 digits
    assert rounding_quantum(written) is None


@settings(max_examples=100, deadline=None)
@given(fps=st.floats(100, 900), start=st.integers(-200, 5000))
def test_rounded_kinovea_times_are_found_rounded(fps, start):
    frames = start + np.arange(60)
    written = np.array([float(g7(v)) for v in kinovea_times(frames, fps, "classic")])
    assert rounding_quantum(written) in (1e-3, 1e-2)  # 10 ms when every frame is on it


# --- time-unit inference -----------------------------------------------------------------------

CODES = {"classic": "s", "ms": "ms", "us": "us", "frames": "frames", "min/100": "min/100"}


@settings(max_examples=150, deadline=None)
@given(
    fps=st.floats(100, 900),
    code=st.sampled_from([*CODES, "hour/10000"]),
    start=st.integers(0, 3000),
    decimal=st.sampled_from([".", ","]),
)
def test_inferred_unit_is_the_time_code_kinovea_used(fps, code, start, decimal):
    frames = start + np.arange(80)
    cells = [g7(v, decimal) for v in kinovea_times(frames, fps, code)]
    column = infer_unit(cells, decimal, fps)
    assert column.mode == CODES.get(code, code)
    times = np.array([column.parse(c) for c in cells])
    assert np.max(np.abs(times - frames / fps)) <= 0.5e-3 + 1e-6 * np.abs(frames / fps).max()


@given(fps=st.floats(960, 999), n=st.integers(50, 500))
def test_whole_milliseconds_near_1000_hz_are_ambiguous(fps, n):
    values = np.round(np.arange(n) * 1000.0 / fps)
    cells = [str(int(v)) for v in values]
    try:
        infer_unit(cells, ".", fps)
    except TimeUnitError as exc:
        assert "fit two readings" in str(exc)
    else:  # accepted only when reading them as ms or as frames makes no difference
        assert np.max(np.abs(values / 1000.0 - values / fps)) <= 0.25 / fps


def test_timestamps_are_recognised():
    cells = [str(v) for v in (np.arange(100) + 7) * 512]
    with pytest.raises(TimeUnitError, match="Timestamps time code"):
        infer_unit(cells, ".", 960.0)


# --- the shape of a contraction ----------------------------------------------------------------


@settings(max_examples=150, deadline=None)
@given(
    stroke_mm=st.floats(3, 100),
    tau_ms=st.floats(5, 100),
    fps=st.sampled_from([240.0, 500.0, 960.0, 2000.0]),
    noise_um=st.floats(0, 30),
    seed=st.integers(0, 2**16),
)
def test_every_clean_contraction_passes_the_shape_checks(stroke_mm, tau_ms, fps, noise_um, seed):
    assume(stroke_mm / tau_ms < 8.0)  # peak speed in m/s, inside MAX_SPEED_M_S
    n = int(0.1 * fps + 12 * tau_ms * 1e-3 * fps + 20)
    t, d = contraction(0.1, tau_ms * 1e-3, stroke_mm * 1e-3, noise_um * 1e-6, seed, n=n, fps=fps)
    check_shape(
        t, d - np.median(d[-5:]), frame_rate_hz=fps, tube_length_m=0.07, zero="rest", one_sign=False
    )


@settings(max_examples=60, deadline=None)
@given(stroke_mm=st.floats(5, 60), gap_ms=st.floats(60, 300), seed=st.integers(0, 1000))
def test_a_second_swing_is_refused(stroke_mm, gap_ms, seed):
    # Primed, falls, is primed again (a smooth 30 ms rise) and falls again: two strokes.
    t, d = contraction(0.1, 0.01, stroke_mm * 1e-3, 2e-6, seed, n=900, fps=960.0)
    t1 = 0.1 + gap_ms * 1e-3
    rise = np.clip((t - t1) / 0.03, 0, 1) * stroke_mm * 1e-3
    fall = np.where(t > t1 + 0.05, 1 - np.exp(-(t - t1 - 0.05) / 0.01), 0.0)
    d = d + rise * (1 - fall)
    with pytest.raises(ImplausibleError, match="rise and fall again"):
        check_shape(t, d, frame_rate_hz=960.0, tube_length_m=0.07, zero="rest", one_sign=False)


# --- each reader's refusals ----------------------------------------------------------------------


def _json(tmp_path, doc, **kwargs):
    text = doc if isinstance(doc, str) else json.dumps(doc, indent=2)
    return json_export.read(tmp_path / "f.json", text, frame_rate_hz=960.0, **kwargs)


def _series(**over):
    s = {"name": "T", "timeUnit": "s", "dataUnit": "mm", "time": [0.0, 0.001], "data": {}}
    s["data"] = {"0": [[1.0, 2.0], [1.0, 2.0]]}
    s.update(over)
    return {"metadata": {"captureFramerate": 960.0}, "data": {"timeseries": [s]}}


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        ("{not json", "not valid JSON"),
        ("[]", "expected a Kinovea JSON export"),
        ({"data": {}}, "expected 'metadata' with 'captureFramerate'"),
        ({"metadata": {"captureFramerate": 960.0}}, "expected 'data' with a 'timeseries' list"),
        (
            {"metadata": {"captureFramerate": 960.0}, "data": {"timeseries": []}},
            "has no trajectories",
        ),
        (_series(time=None), "with a 'time' list"),
        (_series(data={}), "data with the tracked points"),
        (_series(data={"0": [[1.0, 2.0]]}), "must hold one [x, y] per time"),
        (_series(data={"0": [[1.0, 2.0], [1.0]]}), "expected [x, y]"),
        (_series(data={"0": [[1.0, 2.0], [1.0, "a"]]}), "expected a number"),
        (_series(timeUnit="fortnights"), "unknown time unit"),
        (_series(time=[0.0, None]), "expected a number for timeseries[0].time[1]"),
        ({"metadata": {"captureFramerate": "fast"}, "data": {}}, "expected a number"),
    ],
)
def test_json_refusals(tmp_path, doc, message):
    with pytest.raises(InputError, match=re.escape(message)) as exc:
        _json(tmp_path, doc)
    assert str(exc.value).startswith(str(tmp_path / "f.json"))


def test_json_reads_nan_and_checks_the_rate(tmp_path):
    text = json.dumps(_series(data={"0": [[1.0, 2.0], [float("nan"), 2.0]]}))
    assert "NaN" in text  # Kinovea writes the literal too
    (track,) = _json(tmp_path, text)
    assert np.isnan(track.x[1]) and track.name == "T/0" and track.unit == "mm"
    doc = _series()
    doc["metadata"]["captureFramerate"] = 240.0
    with pytest.raises(InputError, match="captureFramerate = 240 fps"):
        _json(tmp_path, doc)
    assert len(_json(tmp_path, doc, retime=True)) == 1


MSXML = (
    '<?xml version="1.0"?><Workbook xmlns="urn:schemas-microsoft-com:office:spreadsheet" '
    'xmlns:ss="urn:schemas-microsoft-com:office:spreadsheet"><Worksheet><Table>{}</Table>'
    "</Worksheet></Workbook>"
)


def _row(*cells, index=None):
    at = f' ss:Index="{index}"' if index else ""
    return f"<Row{at}>" + "".join(f"<Cell><Data>{c}</Data></Cell>" for c in cells) + "</Row>"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("<Workbook", "damaged Excel 2003 XML"),
        (
            '<Workbook xmlns="urn:schemas-microsoft-com:office:spreadsheet"/>',
            "has no worksheet table",
        ),
        (MSXML.format(_row("Key Images")), "no track table found"),
        (MSXML.format(_row("Coords (x,y:px; t:time)") + _row("a", "b", "c")), "x, y, t"),
        (MSXML.format(_row("Coords (x,y:px; t:time)") + _row("x", "y", "t")), "no data rows"),
        (
            MSXML.format(
                _row("Coords (x,y:px; t:time)") + _row("x", "y", "t") + _row("1", "2", "0:00:61:00")
            ),
            "below 60",
        ),
    ],
)
def test_msxml_refusals(tmp_path, text, message):
    with pytest.raises(InputError, match=message):
        msxml.read(tmp_path / "f.xml", text, frame_rate_hz=960.0)


def test_msxml_rows_follow_ss_index(tmp_path):
    rows = _row("Label :", "A") + _row("Coords (x,y:mm; t:time)") + _row("x", "y", "t")
    rows += "".join(_row(f"{i}.00", "1.00", f"0:00:00:{i:03d}") for i in range(1, 6))
    rows += _row("6.00", "1.00", "0:00:00:040", index=40)  # a re-saved file skips rows
    (track,) = msxml.read(tmp_path / "f.xml", MSXML.format(rows), frame_rate_hz=1000.0)
    assert track.name == "A" and track.unit == "mm" and list(track.lines) == [4, 5, 6, 7, 8, 40]


def test_xhtml_reads_entities_and_unclosed_tags(tmp_path):
    rows = "".join(
        f"<tr><td>{i},50</td><td>2,00</td><td>0:00:00:{i:03d}</td></tr>" for i in range(1, 6)
    )
    page = (
        "<html><body><br><table><tr><td>Label:</td><td>Caf&eacute;</td></tr>"
        "<tr><td>Coordinates (x,y: px; t: time)</td></tr><tr><td>x</td><td>y</td>"
        f"<td>t</td></tr>{rows}</table></body></html>"
    )
    (track,) = xhtml.read(tmp_path / "f.html", page, frame_rate_hz=1000.0)
    assert track.name == "Café" and track.x[0] == 1.5 and track.unit == "px"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("#Kinovea Trajectory data export\n#T X Y\n\n", "no trajectory rows"),
        ("#Kinovea Trajectory data export\n#T X Y\n# A\n0 1\n", "expected a time then x y pairs"),
        ("#Kinovea Trajectory data export\n#T X Y\n# A\n0 1 2\n0.001 1\n", "expected 3 values"),
        ("#Kinovea Trajectory data export\n#T X Y\n# A\n0 1 2\n0.001 1 b\n", "expected a number"),
    ],
)
def test_gnuplot_refusals(tmp_path, text, message):
    with pytest.raises(InputError, match=message):
        gnuplot.read(tmp_path / "f.txt", text, frame_rate_hz=1000.0)


def test_gnuplot_nan_is_a_dropped_frame(tmp_path):
    text = "#Kinovea Trajectory data export\n#T X Y\n\n# A\n" + "".join(
        f"{i / 1000} {'NaN' if i == 2 else i} 1\n" for i in range(6)
    )
    (track,) = gnuplot.read(tmp_path / "f.txt", text, frame_rate_hz=1000.0)
    assert np.isnan(track.x[2]) and track.valid.sum() == 5


def test_kinematics_reader_checks_its_quantity(tmp_path):
    sniffed = detect.sniff(tmp_path / "k.csv", b'"Time (ms)","A"\r\n"0","1"\r\n"1","1"\r\n')
    with pytest.raises(InputError, match="--quantity must be one of"):
        kinematics_csv.read(tmp_path / "k.csv", sniffed, frame_rate_hz=1000.0, quantity="speed")


# --- every reader reads back what its writer wrote -----------------------------------------------

coordinate = st.floats(-5000, 5000, allow_nan=False, allow_infinity=False)
label = (
    st.text(st.characters(categories=("L", "N"), include_characters=" _-"), min_size=1, max_size=12)
    .map(str.strip)
    .filter(bool)
)


def _truth_of(xs, fps=960.0):
    frames = np.arange(len(xs))
    t = frames / fps
    return Truth(frames, fps, t, t * 0, np.array(xs), np.array(xs[::-1]))


@settings(max_examples=40, deadline=None)
@given(
    xs=st.lists(coordinate, min_size=3, max_size=30),
    name=label,
    fmt=st.sampled_from(["msxml", "xhtml", "gnuplot09", "gnuplot", "json"]),
    decimal=st.sampled_from([".", ","]),
)
def test_readers_read_back_what_kinovea_writes(tmp_path_factory, xs, name, fmt, decimal):
    tr = _truth_of(xs)
    block = [(name, tr, {"0": (tr.x_px, tr.y_px)})]
    path = tmp_path_factory.mktemp("rt") / f"f.{fmt}"
    if fmt == "msxml":
        tracks = msxml.read(path, msxml_writer(path, block).read_text(), frame_rate_hz=960.0)
    elif fmt == "xhtml":
        text = xhtml_writer(path, block, decimal=decimal).read_bytes().decode("latin-1")
        tracks = xhtml.read(path, text, frame_rate_hz=960.0)
    elif fmt == "json":
        text = json_writer(path, block).read_text()
        tracks = json_export.read(path, text, frame_rate_hz=960.0)
    else:
        version = "0.9" if fmt == "gnuplot09" else "2025"
        data = gnuplot_writer(path, block, version=version, decimal=decimal).read_bytes()
        tracks = gnuplot.read(
            path, data.decode("latin-1" if version == "0.9" else "utf-8"), frame_rate_hz=960.0
        )
    (track,) = tracks
    for got, want in ((track.x, tr.x_px), (track.y, tr.y_px)):
        if fmt in ("json", "gnuplot"):  # C# floats: 7 significant digits
            assert np.all(np.abs(got - want) <= np.maximum(1e-6 * np.abs(want), 1e-6))
        else:  # Kinovea 0.9: two decimals
            assert np.all(np.abs(got - want) <= 0.005 + 1e-9)
    assert np.all(np.abs(track.time_s - tr.time_s) <= 0.5e-3 + 1e-9)


@given(
    hours=st.integers(0, 30),
    minutes=st.integers(0, 59),
    seconds=st.integers(0, 59),
    fraction=st.integers(0, 999),
    thousandths=st.booleans(),
    negative=st.booleans(),
)
def test_09_time_codes_round_trip(hours, minutes, seconds, fraction, thousandths, negative):
    digits = f"{fraction:03d}" if thousandths else f"{fraction % 100:02d}"
    text = f"{'- ' if negative else ''}{hours}:{minutes:02d}:{seconds:02d}:{digits}"
    value = hours * 3600 + minutes * 60 + seconds + int(digits) / 10 ** len(digits)
    assert parse_timecode(text) == pytest.approx(-value if negative else value, abs=1e-9)
