"""Closed loop on the virtual bench with the reference data: every obstacle from
the table's minimum to its maximum in 5 mm steps is cleared, each apex stays
within the clearance margin of its target, and the RMS apex error is <= 3 mm."""

from __future__ import annotations

from pathlib import Path

import pytest

from host.hil.closed_loop import obstacle_sweep

REFERENCE = Path(__file__).resolve().parents[1] / "data" / "reference"
RIG_SETTINGS = {"prime_timeout_ms": 6000, "prime_ms": 3000}
"""The dataset's launches start from a tube settled at its static extension; on the
bench plant the tube still creeps after the firmware's default 1 s of priming
(at 144 deg: 127.9 mm after 1 s, 137.1 mm after 3 s, nominal 137.6 mm) and the charge
is still warm from filling, so the rig is configured to prime for 3 s, as an operator
would SET it for this rig."""


def test_sweep_covers_both_ends() -> None:
    assert obstacle_sweep(290, 1188) == [*range(290, 1189, 50), 1188]
    assert obstacle_sweep(0, 100) == [0, 50, 100]


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory):
    pytest.importorskip("host.bench.plant")
    from host.hil.closed_loop import closed_loop
    from host.hil.sil import build_chain

    chain = build_chain(tmp_path_factory.mktemp("chain"), REFERENCE, model="dynamic")
    return closed_loop(chain, "paper", settings=RIG_SETTINGS)


@pytest.mark.slow
def test_closed_loop_clears_within_margin(report) -> None:
    text = "\n".join(report.lines())
    assert report.all_cleared, text
    assert report.within_margin, text


@pytest.mark.slow
def test_closed_loop_rms_target(report) -> None:
    assert report.rms_mm <= 3.0, "\n".join(report.lines())
