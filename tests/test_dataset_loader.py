"""The dataset loader: lenient about harmless form, strict about wrong content.

One test per "Bad input" rule of docs/DATASET.md, each asserting the message
names the file, the line and the column, plus the lenient cases.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dataset_builder import build_dataset, replace_line, rewrite
from host.dataset import load_dataset
from host.dataset.csvtable import parse_number
from host.errors import InputError


@pytest.fixture()
def ds(tmp_path: Path) -> Path:
    return build_dataset(tmp_path / "ds")


def expect_error(directory: Path, *fragments: str) -> InputError:
    with pytest.raises(InputError) as info:
        load_dataset(directory)
    text = str(info.value)
    for fragment in fragments:
        assert fragment in text, f"{fragment!r} not in {text!r}"
    return info.value


# ---- valid input and its SI conversion -------------------------------------------------


def test_loads_reference_shape_in_si(ds: Path) -> None:
    data = load_dataset(ds)
    assert data.rig.supply_pressure_pa == pytest.approx(250e3)
    assert data.rig.bore_radius_m == pytest.approx((12.77 / 2 - 1.59) * 1e-3)
    assert data.static.pressure_pa.max() == pytest.approx(300e3)
    assert data.orifice_drop.setting_unit == "m"
    assert data.orifice_drop.settings()[0] == pytest.approx(0.425e-3)
    assert data.sofd_drop.settings() == [0.0, 32.0, 64.0, 96.0, 128.0, 160.0]
    trials = data.contraction.select("orifice", 0.425e-3)
    assert [t.trial for t in trials] == [1, 2, 3]
    assert trials[0].sequence == 1
    assert data.launch is not None and data.launch.has_sequence
    assert data.launch.height_m.max() < 0.2
    assert len(data.sha256) == 64


def test_lenient_crlf_bom_blank_lines_order_extra_columns_case(ds: Path) -> None:
    before = load_dataset(ds)
    lines = (ds / "static.csv").read_text().splitlines()
    header, body = lines[0].split(","), [r.split(",") for r in lines[1:]]
    order = [2, 0, 1]  # displacement, trial, pressure
    new = [",".join(["Displacement_MM ", *[header[i] for i in order[1:]], "note"])]
    for k, row in enumerate(body):
        new.append(",".join([row[order[0]], row[order[1]], row[order[2]], f'"x, {k}"']))
        if k % 7 == 0:
            new.append("")
    text = "\ufeff" + "\r\n".join(new) + "\r\n\r\n"
    (ds / "static.csv").write_bytes(text.encode("utf-8"))
    rewrite(ds / "sofd_drop.csv", lambda s: s.replace("\n", "\r"))
    after = load_dataset(ds)
    np.testing.assert_allclose(after.static.displacement_m, before.static.displacement_m)
    np.testing.assert_array_equal(after.static.trial, before.static.trial)
    np.testing.assert_allclose(after.sofd_drop.drop_pa, before.sofd_drop.drop_pa)


def test_unknown_rig_keys_are_kept(ds: Path) -> None:
    rewrite(ds / "rig.toml", lambda s: s + "[camera]\nmodel = 'x'\n")
    rewrite(ds / "rig.toml", lambda s: s.replace("[supply]\n", "[supply]\nregulator = 'sms'\n"))
    rig = load_dataset(ds).rig
    assert rig.extra == {"camera": {"model": "x"}, "supply": {"regulator": "sms"}}


def test_launch_optional_and_optional_columns_optional(ds: Path) -> None:
    (ds / "launch.csv").unlink()
    assert load_dataset(ds).launch is None
    with pytest.raises(InputError, match=r"launch\.csv: missing file"):
        load_dataset(ds, require_launch=True)
    (ds / "launch.csv").write_text("angle_deg,trial,height_mm\r\n")
    assert load_dataset(ds).launch is None
    with pytest.raises(InputError, match="no launches"):
        load_dataset(ds, require_launch=True)
    (ds / "launch.csv").write_text("angle_deg,trial,height_mm\n64,1,100.5\n")
    launch = load_dataset(ds).launch
    assert launch is not None and not launch.has_sequence and np.isnan(launch.supply_pa[0])


def test_extensions_primed_displacement_and_weighed_plate(ds: Path) -> None:
    """launch.csv's primed_displacement_mm (empty = not measured) and rig.toml's
    [catapult] plate_mass_g are optional; without them nothing changes."""
    base = load_dataset(ds)
    assert base.rig.plate_mass_kg is None
    assert base.launch is not None and not base.launch.has_primed
    (ds / "launch.csv").write_text(
        "angle_deg,trial,height_mm,primed_displacement_mm\n64,1,100.5,51.25\n64,2,99.0,\n"
    )
    rewrite(
        ds / "rig.toml", lambda s: s.replace("[catapult]\n", "[catapult]\nplate_mass_g = 61.5\n")
    )
    loaded = load_dataset(ds)
    assert loaded.rig.plate_mass_kg == pytest.approx(0.0615)
    assert loaded.rig.extra == {}
    launch = loaded.launch
    assert launch is not None and launch.has_primed
    assert launch.primed_m[0] == pytest.approx(0.05125) and np.isnan(launch.primed_m[1])


def test_bad_extension_values_are_named(ds: Path) -> None:
    (ds / "launch.csv").write_text(
        "angle_deg,trial,height_mm,primed_displacement_mm\n64,1,100.5,x\n"
    )
    expect_error(ds, "launch.csv:2", "column 'primed_displacement_mm'", "expected a number")
    (ds / "launch.csv").write_text("angle_deg,trial,height_mm\n64,1,100.5\n")
    rewrite(ds / "rig.toml", lambda s: s.replace("[catapult]\n", "[catapult]\nplate_mass_g = -3\n"))
    expect_error(ds, "rig.toml", "plate_mass_g")


def test_exhaust_drop_is_optional_and_read_in_si(ds: Path) -> None:
    """exhaust_drop.csv (an extension): absent, the dataset is what it was (same hash);
    present, one drop test of setting 0 in SI, and part of the dataset's identity."""
    without = load_dataset(ds)
    assert without.exhaust_drop is None
    (ds / "exhaust_drop.csv").write_text(
        "trial,supply_kpa,drop_kpa\n1,100,40.5\n1,200,81.0\n2,100,40.1\n"
    )
    loaded = load_dataset(ds)
    path = loaded.exhaust_drop
    assert path is not None and path.setting_unit == "path"
    assert path.settings() == [0.0]
    assert np.array_equal(path.trial, [1, 1, 2])
    assert path.supply_pa == pytest.approx([100e3, 200e3, 100e3])
    assert path.drop_pa == pytest.approx([40.5e3, 81.0e3, 40.1e3])
    assert loaded.sha256 != without.sha256
    assert "exhaust_drop.csv" in loaded.file_sha256


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("trial,supply_kpa\n1,100\n", ("exhaust_drop.csv", "drop_kpa")),
        ("trial,supply_kpa,drop_kpa\n1,100,-9\n", ("exhaust_drop.csv:2", "column 'drop_kpa'")),
        ("trial,supply_kpa,drop_kpa\n0,100,40\n", ("exhaust_drop.csv:2", "column 'trial'")),
    ],
)
def test_bad_exhaust_drop_is_named(ds: Path, text: str, fragments: tuple[str, ...]) -> None:
    (ds / "exhaust_drop.csv").write_text(text)
    expect_error(ds, *fragments)


def test_hash_ignores_non_contract_files(ds: Path) -> None:
    before = load_dataset(ds).sha256
    (ds / "truth.json").write_text("{}")
    assert load_dataset(ds).sha256 == before
    rewrite(ds / "static.csv", lambda s: s + "1,300,0.1\n")
    assert load_dataset(ds).sha256 != before


# ---- one test per bad-input rule ------------------------------------------------------


@pytest.mark.parametrize(
    "name", ["rig.toml", "static.csv", "orifice_drop.csv", "sofd_drop.csv", "contraction.csv"]
)
def test_missing_file(ds: Path, name: str) -> None:
    (ds / name).unlink()
    expect_error(ds, name, "missing file")


def test_directory_where_file_should_be(ds: Path) -> None:
    (ds / "static.csv").unlink()
    (ds / "static.csv").mkdir()
    expect_error(ds, "static.csv", "directory")


def test_missing_column(ds: Path) -> None:
    rewrite(ds / "orifice_drop.csv", lambda s: s.replace("drop_kpa", "drop_psi", 1))
    expect_error(ds, "orifice_drop.csv:1", "column 'drop_kpa'", "missing column")


def test_missing_rig_key_names_key(ds: Path) -> None:
    rewrite(ds / "rig.toml", lambda s: s.replace("tube_wall_mm = 1.59\n", ""))
    expect_error(ds, "rig.toml:2", "missing required key [actuator] tube_wall_mm")


def test_non_numeric_value(ds: Path) -> None:
    replace_line(ds / "static.csv", 5, "1,abc,0.5")
    expect_error(ds, "static.csv:5", "column 'pressure_kpa'", "expected a number", "'abc'")


def test_unbalanced_quote_names_the_line_where_it_opened(ds: Path) -> None:
    replace_line(ds / "static.csv", 5, '1,"100,0.5')
    error = expect_error(ds, "static.csv:5", "column 'pressure_kpa'", "unbalanced quote")
    assert "runs on to line" in str(error)


def test_quoted_cells_on_one_line_are_fine(ds: Path) -> None:
    replace_line(ds / "static.csv", 3, '"1","25","3.125000"')
    assert load_dataset(ds).static.pressure_pa[1] == pytest.approx(25e3)


@pytest.mark.parametrize("bad", ["nan", "NaN", "inf", "-Infinity"])
def test_nan_or_infinity(ds: Path, bad: str) -> None:
    replace_line(ds / "contraction.csv", 7, f"orifice,0.425,1,0.001,{bad},1")
    expect_error(ds, "contraction.csv:7", "column 'displacement_mm'", "finite")


def test_nan_in_rig(ds: Path) -> None:
    rewrite(ds / "rig.toml", lambda s: s.replace("pressure_kpa = 250.0", "pressure_kpa = nan"))
    expect_error(ds, "rig.toml:8", "[supply] pressure_kpa", "finite")


@pytest.mark.parametrize(
    ("file", "line", "text", "column"),
    [
        ("static.csv", 3, "1,-25,0.5", "pressure_kpa"),
        ("orifice_drop.csv", 4, "0.425,1,-50,1.0", "supply_kpa"),
        ("sofd_drop.csv", 2, "0,1,10,-2.5", "drop_kpa"),
    ],
)
def test_negative_pressure(ds: Path, file: str, line: int, text: str, column: str) -> None:
    replace_line(ds / file, line, text)
    expect_error(ds, f"{file}:{line}", f"column '{column}'", "negative pressure", "-2 kPa")


@pytest.mark.parametrize(
    ("file", "line", "text"),
    [
        ("static.csv", 2, "1,-0.23,0.001"),
        ("orifice_drop.csv", 4, "0.425,1,-1.9,-0.4"),
        ("sofd_drop.csv", 2, "0,1,10,-2.0"),
    ],
)
def test_gauge_noise_below_zero_is_a_reading(ds: Path, file: str, line: int, text: str) -> None:
    """A gauge at atmospheric reads slightly negative: kept as read, not rejected."""
    replace_line(ds / file, line, text)
    data = load_dataset(ds)
    if file == "static.csv":
        assert data.static.pressure_pa[0] == pytest.approx(-230.0)
    elif file == "orifice_drop.csv":
        assert np.min(data.orifice_drop.supply_pa) == pytest.approx(-1900.0)
        assert np.min(data.orifice_drop.drop_pa) == pytest.approx(-400.0)
    else:
        assert np.min(data.sofd_drop.drop_pa) == pytest.approx(-2000.0)


def test_gauge_noise_tolerance_from_rig_toml(ds: Path) -> None:
    replace_line(ds / "static.csv", 2, "1,-0.23,0.001")
    rewrite(ds / "rig.toml", lambda s: s + "[sensors]\npressure_noise_kpa = 0.1\n")
    expect_error(ds, "static.csv:2", "column 'pressure_kpa'", "-0.1 kPa", "pressure_noise_kpa")
    key = "pressure_noise_kpa"
    rewrite(ds / "rig.toml", lambda s: s.replace(f"{key} = 0.1", f"{key} = 5"))
    assert load_dataset(ds).rig.pressure_noise_pa == pytest.approx(5e3)
    rewrite(ds / "rig.toml", lambda s: s.replace(f"{key} = 5", f"{key} = -1"))
    expect_error(ds, "rig.toml", "[sensors] pressure_noise_kpa", ">= 0")


@pytest.mark.parametrize(
    ("file", "line", "text", "column"),
    [
        ("orifice_drop.csv", 6, "-0.5,1,100,50", "radius_mm"),
        ("contraction.csv", 3, "orifice,-0.425,1,-0.003,50,1", "setting"),
    ],
)
def test_negative_radius(ds: Path, file: str, line: int, text: str, column: str) -> None:
    replace_line(ds / file, line, text)
    expect_error(ds, f"{file}:{line}", f"column '{column}'", "negative radius")


def test_radius_larger_than_bore(ds: Path) -> None:
    replace_line(ds / "orifice_drop.csv", 9, "2.5,1,100,40")
    expect_error(ds, "orifice_drop.csv:9", "column 'radius_mm'", "larger than the bore")


def test_time_going_backwards(ds: Path) -> None:
    lines = (ds / "contraction.csv").read_text().split("\n")
    row = lines[11].split(",")
    row[3] = "-0.004"
    lines[11] = ",".join(row)
    (ds / "contraction.csv").write_text("\n".join(lines))
    expect_error(ds, "contraction.csv:12", "column 'time_s'", "backwards")


def test_repeated_time_stamp(ds: Path) -> None:
    lines = (ds / "contraction.csv").read_text().split("\n")
    row, prev = lines[11].split(","), lines[10].split(",")
    row[3] = prev[3]
    lines[11] = ",".join(row)
    (ds / "contraction.csv").write_text("\n".join(lines))
    expect_error(ds, "contraction.csv:12", "column 'time_s'", "repeats")


@pytest.mark.parametrize(
    ("file", "line", "text", "column"),
    [
        ("sofd_drop.csv", 2, "170,1,0,0", "angle_deg"),
        ("launch.csv", 2, "-5,1,50,1", "angle_deg"),
        ("contraction.csv", 2, "sofd,200,1,-0.005,20,1", "setting"),
    ],
)
def test_angle_outside_servo_range(ds: Path, file: str, line: int, text: str, column: str) -> None:
    replace_line(ds / file, line, text)
    expect_error(ds, f"{file}:{line}", f"column '{column}'", "outside the servo range")


def test_trial_with_fewer_than_five_frames(ds: Path) -> None:
    lines = (ds / "contraction.csv").read_text().split("\n")
    extra = [f"orifice,0.425,9,{k / 960:.6f},20.0,99" for k in range(4)]
    (ds / "contraction.csv").write_text("\n".join(lines[:1] + extra + lines[1:]))
    expect_error(ds, "contraction.csv:2", "trial 9", "4 frames", "at least 5")


# ---- other wrong content --------------------------------------------------------------


def test_unknown_valve(ds: Path) -> None:
    replace_line(ds / "contraction.csv", 2, "needle,0.425,1,-0.005,20,1")
    expect_error(ds, "contraction.csv:2", "column 'valve'", "'orifice' or 'sofd'")


def test_ragged_row(ds: Path) -> None:
    replace_line(ds / "static.csv", 4, "1,50,0.5,7")
    expect_error(ds, "static.csv:4", "expected 3 cells")


def test_header_only(ds: Path) -> None:
    (ds / "static.csv").write_text("trial,pressure_kpa,displacement_mm\n")
    expect_error(ds, "static.csv:1", "no data rows")


def test_empty_required_cell(ds: Path) -> None:
    replace_line(ds / "static.csv", 4, "1,,0.5")
    expect_error(ds, "static.csv:4", "column 'pressure_kpa'", "empty cell")


def test_not_utf8(ds: Path) -> None:
    data = (ds / "static.csv").read_bytes().split(b"\n")
    data[3] = b"1,\xff\xfe,0.5"
    (ds / "static.csv").write_bytes(b"\n".join(data))
    expect_error(ds, "static.csv:4", "not UTF-8")


def test_fractional_trial(ds: Path) -> None:
    replace_line(ds / "static.csv", 4, "1.5,50,0.5")
    expect_error(ds, "static.csv:4", "column 'trial'", "whole number")


def test_bad_toml(ds: Path) -> None:
    rewrite(ds / "rig.toml", lambda s: s.replace("tube_length_mm = 70.0", "tube_length_mm = = 7"))
    expect_error(ds, "rig.toml:5", "not valid TOML")


def test_rig_wrong_type(ds: Path) -> None:
    rewrite(ds / "rig.toml", lambda s: s.replace("frame_rate_hz = 960.0", 'frame_rate_hz = "fast"'))
    expect_error(ds, "rig.toml:19", "[tracking] frame_rate_hz", "expected a number")


def test_dataset_is_not_a_directory(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match="found a file"):
        load_dataset(tmp_path / "file")
    with pytest.raises(InputError, match="does not exist"):
        load_dataset(tmp_path / "nothing")


# ---- properties -----------------------------------------------------------------------


@given(st.floats(allow_nan=False, allow_infinity=False, width=64))
def test_number_round_trip(value: float) -> None:
    assert parse_number(repr(value), "float") == value


@given(st.text(alphabet="0123456789.eE+-_ xnaif", min_size=1, max_size=12))
@settings(max_examples=300)
def test_parse_number_accepts_only_finite_decimals(text: str) -> None:
    try:
        value = parse_number(text, "float")
    except ValueError as exc:
        assert "expected" in str(exc)
    else:
        assert np.isfinite(value)
        assert "_" not in text and " " not in text


cell_text = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**6), 10**6).map(str),
    st.sampled_from(["", "1_0", "abc", "1e400", "2.5", " 7 ", ".5", "-0", "NaN"]),
)


@given(st.lists(st.tuples(cell_text, cell_text), min_size=1, max_size=12))
@settings(max_examples=200, deadline=None)
def test_column_fast_path_agrees_with_cell_by_cell(tmp_path_factory, rows) -> None:
    """The whole-column fast path gives the same values, or the same first error, as
    parsing each cell in file order."""
    from host.dataset.csvtable import Column, _parse_cell, read_table

    path = tmp_path_factory.mktemp("fast") / "t.csv"
    path.write_text("a,b\n" + "".join(f"{a},{b}\n" for a, b in rows))
    columns = [Column("a", "int"), Column("b", "float", required=False)]
    expected: dict[str, list[object]] = {"a": [], "b": []}
    first_error = None
    for k, (a, b) in enumerate(rows):
        if not (a.strip() or b.strip()):
            continue  # a blank line is skipped, not a row
        for col, cell in zip(columns, (a.strip(), b.strip()), strict=True):
            try:
                expected[col.name].append(_parse_cell(cell, col, "t.csv", k + 2))
            except InputError as exc:
                first_error = first_error or str(exc)
    if not expected["a"] and first_error is None:
        first_error = "t.csv:1: no data rows after the header"
    try:
        table = read_table(path, columns)
    except InputError as exc:
        assert str(exc) == first_error
    else:
        assert first_error is None
        assert table.columns == expected
