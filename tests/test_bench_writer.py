"""The dataset writer: fixed formats, \\n endings, atomic directory swap."""

from __future__ import annotations

import numpy as np
import pytest

from host.dataset import writer


def test_csv_fixed_formats_and_newlines():
    text = writer.format_csv(
        [("a", [1, 2], "%d"), ("b", [0.5, -0.0001], "%.3f"), ("c", np.array(["x", "y"]), "%s")]
    )
    assert text == "a,b,c\n1,0.500,x\n2,0.000,y\n"
    assert "\r" not in text


def test_csv_rejects_nan_and_ragged_columns():
    with pytest.raises(ValueError, match="NaN"):
        writer.format_csv([("a", [np.nan], "%.1f")])
    with pytest.raises(ValueError, match="rows"):
        writer.format_csv([("a", [1, 2], "%d"), ("b", [1], "%d")])


def test_rig_toml_sections_in_order():
    text = writer.format_rig_toml({"name": "r", "supply": {"pressure_kpa": 250.0, "n": 3}})
    assert text == 'name = "r"\n[supply]\npressure_kpa = 250.0\nn = 3\n'


def test_write_dataset_replaces_directory_whole(tmp_path):
    out = tmp_path / "ds"
    writer.write_dataset(out, rig={"name": "a"}, tables={"x.csv": [("a", [1], "%d")]})
    (out / "stale.txt").write_text("old")
    writer.write_dataset(out, rig={"name": "b"}, tables={"y.csv": [("a", [2], "%d")]})
    assert sorted(p.name for p in out.iterdir()) == ["rig.toml", "y.csv"]
    assert (out / "rig.toml").read_bytes() == b'name = "b"\n'
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
