"""`host codegen`: stamps, determinism, --check, margins and bad input."""

from __future__ import annotations

import hashlib
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from codegen.lookup import table_crc32, table_make
from host.cli import main

REPO = Path(__file__).resolve().parents[1]
PROVISIONAL = REPO / "tests" / "data" / "paper_shaped_calibration.json"
"""A hand-written calibration shaped like the paper's curve, with no measured launches."""
REFERENCE = REPO / "data" / "reference_calibration.json"
"""The calibration of the shipped table (``host calibrate data/reference --model dynamic``)."""


def calibration(**changes) -> dict:
    doc = json.loads(PROVISIONAL.read_text())
    doc.update(changes)
    return doc


def write(tmp_path: Path, doc: dict, name: str = "calibration.json") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps(doc))
    return path


def generated(out: Path) -> tuple[str, str]:
    return (out / "include" / "jump_table.h").read_text(), (
        out / "src" / "jump_table.c"
    ).read_text()


def define(header: str, name: str) -> str:
    found = re.search(rf"#define {name} (\S+)", header)
    assert found is not None, name
    return found[1]


def arrays(source: str) -> dict[str, list[int]]:
    return {
        name: [int(v) for v in re.findall(r"(\d+)U?L?u?,", body)]
        for name, body in re.findall(r"const \w+ (\w+)\[[^]]*\] FLASH_ATTR = \{([^}]*)\}", source)
    }


def test_shipped_table_is_what_the_reference_calibration_generates(capsys):
    assert main(["codegen", str(REFERENCE), "-o", str(REPO / "firmware"), "--check"]) == 0
    assert "matches" in capsys.readouterr().out


def test_shipped_table_clears_the_readme_obstacle():
    """The README's `JUMP 120` must be inside the shipped table's clearable range."""
    header, _ = generated(REPO / "firmware")
    assert int(define(header, "JUMP_TABLE_MAX_OBSTACLE_TENTHS").rstrip("u")) >= 1200


def test_output_is_byte_identical_and_stamped(tmp_path, capsys):
    cal = write(tmp_path, calibration())
    assert main(["codegen", str(cal), "-o", str(tmp_path / "a")]) == 0
    assert main(["codegen", str(cal), "-o", str(tmp_path / "b")]) == 0
    first, second = generated(tmp_path / "a"), generated(tmp_path / "b")
    assert first == second
    header, source = first
    assert "DO NOT EDIT" in header and "DO NOT EDIT" in source
    sha = hashlib.sha256(cal.read_bytes()).hexdigest()
    assert define(header, "JUMP_TABLE_CAL_SHA256") == f'"{sha[:12]}"'
    assert define(header, "JUMP_TABLE_MODEL") == '"paper"'
    assert define(header, "JUMP_TABLE_HOST_VERSION") == '"0.1.0"'
    assert define(header, "JUMP_TABLE_SUPPLY_KPA_TENTHS") == "2500u"
    assert define(header, "JUMP_TABLE_PAYLOAD_G_TENTHS") == "1000u"
    cols = arrays(source)
    table = table_make(cols["jump_table_apex"], cols["jump_table_angle"])
    assert list(table.slope) == cols["jump_table_slope"]
    assert define(header, "JUMP_TABLE_CRC32") == f"0x{table_crc32(table):08x}UL"
    margin = int(define(header, "JUMP_TABLE_MARGIN_TENTHS").rstrip("u"))
    assert margin == 60  # no launch sd measured: 2 x the model's 3.0 mm sd
    low = int(define(header, "JUMP_TABLE_MIN_OBSTACLE_TENTHS").rstrip("u"))
    high = int(define(header, "JUMP_TABLE_MAX_OBSTACLE_TENTHS").rstrip("u"))
    assert (low, high) == (table.apex[0] - margin, table.apex[-1] - margin)
    assert "worst interpolation error" in capsys.readouterr().out


def test_check_reports_stale_and_missing_files(tmp_path, capsys):
    cal = write(tmp_path, calibration())
    out = tmp_path / "fw"
    assert main(["codegen", str(cal), "-o", str(out), "--check"]) == 1
    assert "missing" in capsys.readouterr().out
    assert main(["codegen", str(cal), "-o", str(out)]) == 0
    assert main(["codegen", str(cal), "-o", str(out), "--check"]) == 0
    c_file = out / "src" / "jump_table.c"
    c_file.write_text(c_file.read_text().replace("300u", "301u", 1))
    before = c_file.read_bytes()
    capsys.readouterr()
    assert main(["codegen", str(cal), "-o", str(out), "--check"]) == 1
    report = capsys.readouterr().out
    assert "out of date" in report and "line(s) differ" in report
    assert c_file.read_bytes() == before  # --check writes nothing


def test_auto_margin_uses_measured_launch_scatter(tmp_path):
    doc = calibration()
    doc["launch_table"][1]["measured_sd_mm"] = 4.04
    doc["launch_table"][2]["measured_sd_mm"] = 2.0
    assert main(["codegen", str(write(tmp_path, doc)), "-o", str(tmp_path / "fw")]) == 0
    header, _ = generated(tmp_path / "fw")
    assert define(header, "JUMP_TABLE_MARGIN_TENTHS") == "81u"  # 2 x 4.04 = 8.08, rounded up


def test_auto_margin_ignores_scatter_beyond_the_tables_top_angle(tmp_path):
    """Past the curve's peak the table never commands an angle, so its scatter does not count.

    The paper-shaped curve peaks at 128 deg; a large sd measured at 160 deg only
    enters through the interpolation between 128 and 160 deg, i.e. not at all.
    """
    doc = calibration()
    for row in doc["launch_table"]:
        row["measured_sd_mm"] = 3.0
    doc["launch_table"][-1]["measured_sd_mm"] = 30.0  # the full-open row, at 160 deg
    assert doc["launch_table"][-1]["angle_deg"] == 160.0
    assert main(["codegen", str(write(tmp_path, doc)), "-o", str(tmp_path / "fw")]) == 0
    header, source = generated(tmp_path / "fw")
    top_angle = max(arrays(source)["jump_table_angle"]) / 10
    assert top_angle <= 128.0
    assert define(header, "JUMP_TABLE_MARGIN_TENTHS") == "60u"


def test_auto_margin_interpolates_scatter_in_angle(tmp_path):
    """sd is linear in commanded angle between measured settings: the top angle's share counts."""
    doc = calibration()
    for row in doc["launch_table"]:
        row["measured_sd_mm"] = 2.0
    at_96 = next(r for r in doc["launch_table"] if r["angle_deg"] == 96.0)
    at_128 = next(r for r in doc["launch_table"] if r["angle_deg"] == 128.0)
    # gentle enough that the table still ends between 96 and 128 deg (a steeper rise
    # moves its end below 96 deg: test_auto_margin_table_ends_where_the_clearable_...)
    at_96["measured_sd_mm"], at_128["measured_sd_mm"] = 2.0, 4.0
    assert main(["codegen", str(write(tmp_path, doc)), "-o", str(tmp_path / "fw")]) == 0
    header, source = generated(tmp_path / "fw")
    top_angle = max(arrays(source)["jump_table_angle"]) / 10
    assert 100.0 < top_angle < 128.0
    expected_sd = 2.0 + 2.0 * (top_angle - 96.0) / 32.0
    margin = int(define(header, "JUMP_TABLE_MARGIN_TENTHS").rstrip("u"))
    assert margin == math.ceil(2 * expected_sd * 10 - 1e-9)


def test_auto_margin_table_ends_where_the_clearable_obstacle_peaks(tmp_path):
    """On a flat top, the last tenths of a mm of apex can cost more margin than they add.

    The curve rises only 1 mm over the last 30 deg before its peak while the
    measured sd there doubles: the table must stop where ``apex - margin`` is
    highest (checked against every candidate end), not at the curve's peak. A
    given margin does not depend on the angles, so there the table keeps the peak.
    """
    doc = calibration()
    curve = doc["height_curve"]
    angles = curve["angle_deg"]
    h96 = curve["height_mm"][angles.index(96.0)]
    heights = [h if a <= 96 else h96 + min(a - 96.0, 30.0) / 30.0 - max(a - 126.0, 0.0) / 10.0
               for a, h in zip(angles, curve["height_mm"], strict=True)]  # fmt: skip
    curve["height_mm"] = heights
    for row in doc["launch_table"]:
        row["measured_sd_mm"] = {96.0: 4.0, 128.0: 8.0}.get(row["angle_deg"], 3.0)
    path = write(tmp_path, doc)
    assert main(["codegen", str(path), "-o", str(tmp_path / "auto")]) == 0
    header, source = generated(tmp_path / "auto")
    top = max(arrays(source)["jump_table_angle"]) / 10
    peak = angles[max(range(len(heights)), key=lambda i: (heights[i], -i))]
    assert top < peak - 10
    got = int(define(header, "JUMP_TABLE_MAX_OBSTACLE_TENTHS").rstrip("u"))

    def clearable(end_deg: float) -> int:
        up_to = [h for a, h in zip(angles, heights, strict=True) if a <= end_deg]
        sd = max(float(np.interp(a, [32, 96, 128], [3.0, 4.0, 8.0]))
                 for a in [*[a for a in angles if 32 <= a <= end_deg], end_deg])  # fmt: skip
        sd = max(sd, 3.0)
        return math.floor(max(up_to) * 10 + 1e-6) - math.ceil(2 * sd * 10 - 1e-9)

    candidates = [a for a in angles if 1 <= a <= peak]
    assert got == max(clearable(a) for a in candidates)
    assert got > clearable(peak)
    assert main(["codegen", str(path), "-o", str(tmp_path / "given"), "--margin-mm", "16"]) == 0
    _, given = generated(tmp_path / "given")
    # (the top tenth of a mm is reached up to 3 deg before the peak on a 1/30 mm/deg slope)
    assert max(arrays(given)["jump_table_angle"]) / 10 > peak - 3.5


def test_given_margin_and_points(tmp_path):
    cal = write(tmp_path, calibration())
    argv = ["codegen", str(cal), "-o", str(tmp_path / "fw"), "--margin-mm", "12.5"]
    assert main([*argv, "--points", "30"]) == 0
    header, _ = generated(tmp_path / "fw")
    assert define(header, "JUMP_TABLE_MARGIN_TENTHS") == "125u"
    assert int(define(header, "JUMP_TABLE_POINTS").rstrip("u")) <= 30


def without(doc: dict, *path: str) -> dict:
    target = doc
    for key in path[:-1]:
        target = target[key]
    del target[path[-1]]
    return doc


def rig_with(doc: dict, **changes) -> dict:
    doc["rig"].update(changes)
    return doc


def curve_with(doc: dict, **changes) -> dict:
    doc["height_curve"].update(changes)
    return doc


BAD = {
    "missing rig": lambda: without(calibration(), "rig"),
    "missing heights": lambda: without(calibration(), "height_curve", "height_mm"),
    "wrong type": lambda: calibration(model=3),
    "non-finite": lambda: curve_with(calibration(), height_mm=[math.nan] * 161),
    "off grid": lambda: curve_with(
        calibration(), angle_deg=[0.0, 1.0, 3.0] + [float(a) for a in range(3, 161)]
    ),
    "flat": lambda: curve_with(calibration(), height_mm=[50.0] * 161),
    "no sd anywhere": lambda: without(calibration(), "height_curve", "height_sd_mm"),
    "wrong schema": lambda: calibration(schema="other"),
    "negative supply": lambda: rig_with(calibration(), supply_pressure_kpa=-1.0),
    "servo range outside curve": lambda: rig_with(calibration(), servo_max_deg=170.0),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_calibration_exits_2_and_writes_nothing(tmp_path, capsys, case):
    cal = write(tmp_path, BAD[case]())
    assert main(["codegen", str(cal), "-o", str(tmp_path / "fw")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("host codegen: error:") and err.count("\n") == 1
    assert not (tmp_path / "fw").exists()


def test_bad_margin_and_missing_file(tmp_path):
    cal = write(tmp_path, calibration())
    assert main(["codegen", str(cal), "-o", str(tmp_path / "fw"), "--margin-mm", "-1"]) == 2
    assert main(["codegen", str(tmp_path / "nope.json")]) == 2
    assert main(["codegen", str(cal), "-o", str(tmp_path / "fw"), "--margin-mm", "500"]) == 2


def test_fractional_servo_limits_keep_every_table_angle_inside_whole_degrees(tmp_path):
    doc = rig_with(calibration(), servo_min_deg=0.5, servo_max_deg=120.7)
    assert main(["codegen", str(write(tmp_path, doc)), "-o", str(tmp_path / "fw")]) == 0
    header, source = generated(tmp_path / "fw")
    assert define(header, "JUMP_TABLE_SERVO_MIN_DEG") == "1u"
    assert define(header, "JUMP_TABLE_SERVO_MAX_DEG") == "120u"
    angles = arrays(source)["jump_table_angle"]
    assert angles[0] >= 10 and angles[-1] <= 1200


# ---- guards: a curve that is not a launch height, a calibration that misses its launches


def _curve(doc: dict, heights: list[float]) -> dict:
    doc["height_curve"]["height_mm"] = heights
    doc["height_curve"]["height_sd_mm"] = None
    return doc


def test_negative_heights_are_refused_unless_forced(tmp_path, capsys):
    """A model's raw formula below zero is not a height: exit 2, one line, nothing written."""
    doc = calibration()
    heights = [h - 40.0 for h in doc["height_curve"]["height_mm"]]  # 0 deg at -10 mm
    cal = write(tmp_path, _curve(doc, heights))
    out = tmp_path / "fw"
    margin = ["--margin-mm", "10"]
    assert main(["codegen", str(cal), "-o", str(out), *margin]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "negative predicted height (-10.0 mm at 0 deg)" in err[0]
    assert "calibration.json" in err[0] and "--force" in err[0]
    assert not out.exists()
    assert main(["codegen", str(cal), "-o", str(out), *margin, "--force"]) == 0
    assert (out / "include" / "jump_table.h").is_file()


def test_a_curve_that_falls_inside_the_table_span_is_refused(tmp_path, capsys):
    """Opening the gate further may not throw clearly lower before the curve's top."""
    doc = calibration()
    heights = list(doc["height_curve"]["height_mm"])
    for i in range(40, 60):  # a 12 mm dip between 40 and 60 deg, well below the top at 128
        heights[i] = heights[39] - 12.0 * math.sin(math.pi * (i - 39) / 21)
    cal = write(tmp_path, _curve(doc, heights))
    argv = ["codegen", str(cal), "-o", str(tmp_path / "fw"), "--margin-mm", "10"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "falls from" in err and "at 39 deg" in err and "more than the launch scatter" in err
    assert main([*argv, "--force"]) == 0


def test_a_dip_within_the_launch_scatter_is_accepted(tmp_path):
    """data/reference's curve dips 1.9 mm from 0 to 16 deg (end-stop leak of the closed
    gate) against a launch sd of 5.6-6.9 mm: not a reason to refuse its table."""
    doc = json.loads(REFERENCE.read_text())
    h = doc["height_curve"]["height_mm"]
    assert max(h[:20]) - min(h[:20]) > 1.5  # the dip is there
    assert main(["codegen", str(REFERENCE), "-o", str(tmp_path / "fw")]) == 0


def test_a_calibration_that_misses_its_launches_warns_naming_the_worst(tmp_path, capsys):
    doc = json.loads(REFERENCE.read_text())
    rows = doc["launch_table"]
    rows[1]["measured_mean_mm"] = rows[1]["predicted_mm"] + 3 * rows[1]["measured_sd_mm"]
    rows[3]["measured_mean_mm"] = rows[3]["predicted_mm"] - 1.5 * rows[3]["measured_sd_mm"]
    cal = write(tmp_path, doc)
    assert main(["codegen", str(cal), "-o", str(tmp_path / "fw")]) == 0
    err = capsys.readouterr().err
    assert "WARNING" in err and "worst at 32 deg (20 % open)" in err and "3.0 sd" in err
    capsys.readouterr()
    assert main(["codegen", str(REFERENCE), "-o", str(tmp_path / "fw2")]) == 0
    assert "WARNING" not in capsys.readouterr().err  # the shipped calibration fits its launches
