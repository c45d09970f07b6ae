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


@pytest.mark.slow
def test_a_draining_tank_the_2d_table_holds_and_the_1d_table_does_not(tmp_path: Path) -> None:
    """12 jumps from a tank draining from 300 kPa: the 2-D table (shipped
    data/supply_calibration.json) clears every one near its target; today's 1-D
    table overshoots at high pressure and falls short below ~230 kPa."""
    from codegen.generate import generate, write_files
    from host.hil.closed_loop import apply_settings
    from host.hil.tank_loop import tank_loop, tank_session
    from host.sim import FirmwareSim

    gen = generate(REFERENCE.parent / "supply_calibration.json")
    write_files(gen, tmp_path)
    sim_2d, sim_1d = FirmwareSim(table_dir=tmp_path), FirmwareSim()
    for sim in (sim_2d, sim_1d):
        apply_settings(sim, RIG_SETTINGS)
    shots = tank_session(gen.surface.table, 12, seed=1)
    assert shots[0].primed_kpa < shots[0].tank_kpa == 300.0
    assert min(s.primed_kpa for s in shots) < 230.0  # the tank really drains
    report = tank_loop(sim_2d, sim_1d, shots)
    text = "\n".join(report.lines())
    assert report.cleared(report.two_d) == len(shots), text
    # within the margin of every shot; this session (199-277 kPa) measured 4.0 mm RMS,
    # +5-6 mm at 250-277 kPa, where the model predicts the bench low (docs/HIL.md)
    assert report.rms(report.two_d) <= 5.0, text
    assert all(abs(f.error_mm) < 8.0 for f in report.two_d if f is not None), text
    assert report.rms(report.one_d) > 3 * report.rms(report.two_d), text
    assert report.cleared(report.one_d) < len(shots), text
    assert any(j is not None and " SUPPLY " in j.jump.reply for j in report.two_d)
