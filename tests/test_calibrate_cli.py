"""``host calibrate`` end to end on builder datasets: schema, determinism, atomicity, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from host.cli import main
from host.dataset import load_dataset
from host.errors import InputError
from host.models.interface import CalibrateOptions, get_fit_function
from tests.dataset_builder import build_dataset, rewrite


def _run(*argv: str) -> int:
    return main(["calibrate", *argv])


def _run_paper(*argv: str) -> int:
    """The paper model: what the schema tests below inspect (it is not the default)."""
    return main(["calibrate", *argv, "--model", "paper"])


@pytest.fixture
def dataset(tmp_path: Path) -> Path:
    return build_dataset(tmp_path / "ds")


def test_writes_schema_fields(dataset: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "cal.json"
    assert _run_paper(str(dataset), "-o", str(out)) == 0
    captured = capsys.readouterr()
    assert "% open" in captured.out and "error %" in captured.out
    assert "calibrate: static fit" in captured.err
    doc = json.loads(out.read_text())
    assert doc["schema"] == "ipam-calibration"
    assert doc["schema_version"] == 1
    assert doc["model"] == "paper"
    assert doc["co_fit"] == "paper"
    ds = load_dataset(dataset)
    assert doc["dataset"] == {"name": "test-rig", "sha256": ds.sha256, "files": ds.file_sha256}
    rig = doc["rig"]
    assert rig["supply_pressure_kpa"] == pytest.approx(250.0)
    assert rig["payload_mass_g"] == pytest.approx(100.0)
    assert rig["servo_min_deg"] == 0.0 and rig["servo_max_deg"] == 160.0
    assert rig["deg_per_percent_open"] == pytest.approx(1.6)
    assert rig["plate_travel_per_stroke"] == pytest.approx(1.0)
    assert rig["bore_area_mm2"] == pytest.approx(3.14159265 * 4.795**2, rel=1e-6)
    for name, p in doc["parameters"].items():
        assert "value" in p and "unit" in p, name
    assert "static.c2" in doc["parameters"]
    assert "co_vs_radius.paper.c0" in doc["parameters"]
    assert "co_vs_radius.lsq.c0" in doc["parameters"]
    # 5 radii: a quintic is impossible, the fit falls back to degree 4 and says so.
    assert doc["statistics"]["co_vs_radius_degree"] == 4
    assert doc["parameters"]["co_vs_radius.paper.c4"]["degree"] == 4
    assert "co_vs_radius.paper.c5" not in doc["parameters"]
    table = doc["launch_table"]
    assert [r["angle_deg"] for r in table] == [0.0, 32.0, 64.0, 96.0, 128.0, 160.0]
    row = table[2]
    assert row["percent_open"] == pytest.approx(40.0)
    assert row["n"] == 3
    assert row["measured_mean_mm"] == pytest.approx(50 + 0.55 * 64 + 2)
    assert row["measured_sd_mm"] == pytest.approx(1.0)
    pred, meas = row["predicted_mm"], row["measured_mean_mm"]
    assert row["error_percent"] == pytest.approx((pred - meas) / meas * 100)
    curve = doc["height_curve"]
    assert curve["angle_deg"] == [float(a) for a in range(161)]
    assert len(curve["height_mm"]) == 161 and len(curve["height_sd_mm"]) == 161
    assert all(s >= 0 for s in curve["height_sd_mm"])
    # The curve passes through the table's predictions at the measured angles.
    assert curve["height_mm"][64] == pytest.approx(pred, rel=1e-9)
    # this tiny rig's eq. 3 is negative everywhere: recorded raw, predicted as no flight
    raw = curve["height_raw_mm"]
    assert len(raw) == 161 and min(raw) < 0
    assert curve["height_mm"] == [max(r, 0.0) for r in raw]
    assert "note: eq. 3 is negative" in captured.out and "0..160 deg" in captured.out


def test_default_model_is_dynamic(dataset: Path, tmp_path: Path, capsys) -> None:
    """Without --model the model that predicts launches best is fitted, and --help says so."""
    out = tmp_path / "cal.json"
    assert _run(str(dataset), "-o", str(out)) == 0
    doc = json.loads(out.read_text())
    assert doc["model"] == "dynamic"
    assert all(h >= 0 for h in doc["height_curve"]["height_mm"])
    raw = doc["height_curve"]["height_raw_mm"]
    assert raw is None or doc["height_curve"]["height_mm"] == [max(r, 0.0) for r in raw]
    capsys.readouterr()
    with pytest.raises(SystemExit):
        main(["calibrate", "--help"])
    assert "default: dynamic" in capsys.readouterr().out
    assert CalibrateOptions().model == "dynamic"


def test_byte_identical_on_rerun(dataset: Path, tmp_path: Path) -> None:
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    assert _run_paper(str(dataset), "-o", str(a)) == 0
    assert _run_paper(str(dataset), "-o", str(b)) == 0
    assert a.read_bytes() == b.read_bytes()
    text = a.read_text()
    assert text.endswith("\n") and "NaN" not in text


def test_lsq_option(dataset: Path, tmp_path: Path) -> None:
    out = tmp_path / "lsq.json"
    assert _run_paper(str(dataset), "-o", str(out), "--co-fit", "lsq") == 0
    doc = json.loads(out.read_text())
    assert doc["co_fit"] == "lsq"
    assert doc["statistics"]["co_fit_used"] == "lsq"


def test_without_launch_rows_for_sofd_angles(tmp_path: Path) -> None:
    ds = build_dataset(tmp_path / "nl", launch=False)
    out = tmp_path / "cal.json"
    assert _run_paper(str(ds), "-o", str(out)) == 0
    table = json.loads(out.read_text())["launch_table"]
    assert [r["angle_deg"] for r in table] == [0.0, 32.0, 64.0, 96.0, 128.0, 160.0]
    assert all(r["measured_mean_mm"] is None and r["error_percent"] is None for r in table)
    assert all(r["n"] == 0 for r in table)


def test_bad_data_exit_2_and_no_file(dataset: Path, tmp_path: Path, capsys) -> None:
    rewrite(dataset / "static.csv", lambda s: s.replace(",25,", ",nan,", 1))
    out = tmp_path / "cal.json"
    assert _run(str(dataset), "-o", str(out)) == 2
    assert "static.csv" in capsys.readouterr().err
    assert not out.exists()
    assert not list(tmp_path.glob(".cal.json*"))


def test_unfittable_static_keeps_existing_output(dataset: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "cal.json"
    out.write_text("previous\n")
    lines = (dataset / "static.csv").read_text().splitlines()
    keep = [lines[0]] + [ln for ln in lines[1:] if ln.split(",")[1] in ("0", "100")]
    (dataset / "static.csv").write_text("\n".join(keep) + "\n")
    assert _run_paper(str(dataset), "-o", str(out)) == 2
    err = capsys.readouterr().err
    assert "static.csv" in err and "at least 3 distinct pressures" in err
    assert out.read_text() == "previous\n"


def test_orifice_meter_without_high_pressure_points(dataset: Path, tmp_path: Path, capsys) -> None:
    lines = (dataset / "orifice_drop.csv").read_text().splitlines()
    keep = [lines[0]] + [
        ln for ln in lines[1:] if not (ln.startswith("0.85,") and float(ln.split(",")[2]) >= 50)
    ]
    (dataset / "orifice_drop.csv").write_text("\n".join(keep) + "\n")
    assert _run_paper(str(dataset), "-o", str(tmp_path / "c.json")) == 2
    err = capsys.readouterr().err
    assert "orifice_drop.csv" in err and "0.85 mm" in err and "50 kPa" in err


def test_no_orifice_contractions(dataset: Path, tmp_path: Path, capsys) -> None:
    lines = (dataset / "contraction.csv").read_text().splitlines()
    keep = [lines[0]] + [ln for ln in lines[1:] if not ln.startswith("orifice,")]
    (dataset / "contraction.csv").write_text("\n".join(keep) + "\n")
    assert _run_paper(str(dataset), "-o", str(tmp_path / "c.json")) == 2
    assert "contraction.csv" in capsys.readouterr().err


def test_missing_dataset_exit_2(tmp_path: Path) -> None:
    assert _run(str(tmp_path / "nope"), "-o", str(tmp_path / "c.json")) == 2


def test_bad_option_exits_2(dataset: Path, tmp_path: Path) -> None:
    with pytest.raises(SystemExit) as exc:
        _run(str(dataset), "-o", str(tmp_path / "c.json"), "--co-fit", "bogus")
    assert exc.value.code == 2


def test_options_validate() -> None:
    with pytest.raises(InputError, match="unknown Co fit"):
        CalibrateOptions(co_fit="bogus")
    with pytest.raises(InputError, match="unknown model"):
        CalibrateOptions(model="bogus")


def test_registry_is_lazy_and_clear() -> None:
    assert callable(get_fit_function("paper"))
    try:
        import host.models.dynamic  # noqa: F401
    except ModuleNotFoundError:
        with pytest.raises(InputError, match="model 'dynamic' is not available in this build"):
            get_fit_function("dynamic")


def test_help_says_what_it_reads_and_writes(capsys) -> None:
    with pytest.raises(SystemExit):
        main(["calibrate", "--help"])
    out = capsys.readouterr().out
    assert "Reads" in out and "Writes" in out and "calibration.json" in out


def test_one_reader_reads_what_the_writer_wrote(dataset: Path, tmp_path: Path) -> None:
    """calibration.json's reader takes back what its writer wrote (with the sha256 of the
    bytes), and names the file and the key when the schema or its version is not ours."""
    import hashlib

    from host.calibrate.document import SCHEMA_VERSION, read

    path = tmp_path / "c.json"
    assert _run(str(dataset), "-o", str(path)) == 0
    got = read(path)
    assert got.document == json.loads(path.read_text())
    assert got.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    for change, key in (({"schema": "other"}, "schema"),
                        ({"schema_version": SCHEMA_VERSION + 1}, "schema_version")):  # fmt: skip
        bad = tmp_path / f"{key}.json"
        bad.write_text(json.dumps({**got.document, **change}))
        with pytest.raises(InputError) as exc:
            read(bad)
        assert exc.value.column == key and f"{key}.json" in str(exc.value.file)
    with pytest.raises(InputError, match="cannot read calibration"):
        read(tmp_path / "missing.json")
