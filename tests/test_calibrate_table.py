"""The Table I layout, the project's % error convention and the paper's, labelled."""

from __future__ import annotations

import pytest

from host.calibrate.document import error_percent, paper_error_percent
from host.calibrate.table import format_table, markdown_table

# The source paper's Table I: % open, measured mean, sd, model, error % as printed.
PAPER_TABLE_I = [
    (0, 50.395, 7.790, 60.400, 16.565),
    (20, 68.145, 4.252, 90.494, 24.697),
    (40, 114.150, 3.978, 88.868, -28.449),
    (60, 130.702, 6.312, 117.246, -11.476),
    (80, 138.415, 9.727, 136.846, -1.416),
    (100, 138.452, 8.169, 126.438, -9.502),
]


def _rows() -> list[dict]:
    return [
        {
            "angle_deg": pct * 1.6,
            "percent_open": float(pct),
            "n": 8,
            "measured_mean_mm": mean,
            "measured_sd_mm": sd,
            "predicted_mm": model,
            "error_percent": error_percent(model, mean),
        }
        for pct, mean, sd, model, _ in PAPER_TABLE_I
    ]


def test_paper_error_definition_reproduces_table_i() -> None:
    """The paper's (model - measured) / model matches every printed error but the 80 %
    row's. There the paper prints -1.416 where its own numbers give -1.146: a digit
    transposition (relative to the measurement it would be -1.134, no closer).
    """
    for pct, mean, _sd, model, printed in PAPER_TABLE_I:
        expected = -1.146 if pct == 80 else printed
        assert paper_error_percent(model, mean) == pytest.approx(expected, abs=2e-3)


def test_project_error_is_relative_to_the_measurement() -> None:
    """(model - measured) / measured: an under-prediction is negative whatever the
    model's sign, where the paper's convention gives +281 % for one."""
    assert error_percent(88.868, 114.150) == pytest.approx(-22.148, abs=1e-3)
    assert error_percent(-28.0, 50.7) == pytest.approx(-155.23, abs=1e-2)
    assert paper_error_percent(-28.0, 50.7) == pytest.approx(281.07, abs=1e-2)
    assert error_percent(0.0, 50.7) == pytest.approx(-100.0)
    assert error_percent(10.0, 0.0) is None  # no flight measured: no relative error


def test_text_table_layout() -> None:
    text = format_table(_rows())
    lines = text.splitlines()
    assert lines[0].split() == [
        "%",
        "open",
        "angle",
        "deg",
        "n",
        "measured",
        "mm",
        "model",
        "mm",
        "error",
        "%",
    ]
    assert set(lines[1]) <= {"-", " "}
    assert "114.2 +- 4.0" in lines[4] and "88.9" in lines[4] and "-22.1" in lines[4]
    assert len({len(line) for line in lines}) == 1  # columns aligned


def test_missing_measurements_show_dashes() -> None:
    row = {
        "angle_deg": 10.0,
        "percent_open": None,
        "n": 0,
        "measured_mean_mm": None,
        "measured_sd_mm": None,
        "predicted_mm": 12.0,
        "error_percent": None,
    }
    line = format_table([row]).splitlines()[2]
    assert line.split() == ["-", "10", "0", "-", "12.0", "-"]
    assert markdown_table([row]).splitlines()[2] == "| - | 10 | 0 | - | 12.0 | - |"
