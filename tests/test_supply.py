"""Jumps at any supply pressure: the sensor conversion, the 2-D table, the refusal.

The 2-D table is built from a synthetic calibration (the paper-shaped curve
scaled with pressure), so these tests need no fit; the firmware built with it
is compared with the Python twin (codegen/lookup.py) bit for bit.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from codegen.generate import generate, write_files
from codegen.lookup import supply_at, supply_lookup, supply_margin, supply_range, table_lookup
from codegen.surface import FLASH_BUDGET_BYTES, table_bytes
from codegen.table import TOLERANCE_MM
from host.board.pressure import SensorSettings, counts_at_kpa, kpa_tenths_from_counts

HERE = Path(__file__).resolve().parent
SHAPED = HERE / "data" / "paper_shaped_calibration.json"


def _surface_calibration(path: Path) -> Path:
    """The paper-shaped curve at 150..300 kPa, heights growing as (p - 50 kPa)^1.5."""
    doc = json.loads(SHAPED.read_text())
    curve = np.asarray(doc["height_curve"]["height_mm"])
    kpa = [150.0 + 5 * i for i in range(31)]
    doc["height_surface"] = {
        "supply_kpa": kpa,
        "height_mm": [list(curve * ((k - 50.0) / 200.0) ** 1.5) for k in kpa],
    }
    doc["launch_table"] = [
        {"angle_deg": a, "supply_kpa": k, "measured_mean_mm": 1.0, "measured_sd_mm": k / 100,
         "predicted_mm": 1.0, "n": 8, "percent_open": a / 1.6, "error_percent": 0.0}
        for k in (150.0, 200.0, 250.0, 300.0) for a in (0.0, 80.0, 160.0)
    ]  # fmt: skip
    path.write_text(json.dumps(doc))
    return path


@pytest.fixture(scope="module")
def surface(tmp_path_factory: pytest.TempPathFactory):
    tmp = tmp_path_factory.mktemp("surface")
    gen = generate(_surface_calibration(tmp / "cal.json"))
    write_files(gen, tmp / "fw")
    return gen, tmp / "fw"


@pytest.fixture(scope="module")
def sim_2d(surface):
    from host.sim import FirmwareSim

    sim = FirmwareSim(table_dir=surface[1])
    sim.run(5)
    sim.read_lines()
    return sim


def test_the_2d_table_keeps_the_interpolation_bound_within_the_flash_budget(surface) -> None:
    gen, _ = surface
    s = gen.surface
    assert s is not None and 2 <= s.table.rows < 31  # rows only where the shape changes
    assert s.worst_interp_mm <= TOLERANCE_MM
    assert all(err <= TOLERANCE_MM for _, err in s.worst_by_kpa) and len(s.worst_by_kpa) == 31
    assert table_bytes(s.table) <= FLASH_BUDGET_BYTES
    assert gen.crc32 == surface[0].crc32 and f"{gen.crc32:08x}" in gen.files["src/jump_table.c"]
    # margin per pressure: twice the sd at that level (sd = kPa / 100 here)
    for kpa, margin in zip(s.table.pressure, s.table.margin, strict=True):
        assert margin == pytest.approx(2 * kpa / 10 / 100 * 10, abs=1.0)


def test_at_each_row_pressure_the_2d_lookup_is_that_rows_1d_lookup(surface) -> None:
    t = surface[0].surface.table
    for j, p in enumerate(t.pressure):
        at = supply_at(t, p)
        for target in range(0, 2500, 7):
            assert supply_lookup(t, at, target) == table_lookup(t.row(j), target)
        assert supply_margin(t, at) == t.margin[j]
        assert supply_range(t, at) == (t.min_obstacle[j], t.max_obstacle[j])


def test_the_firmware_2d_lookup_is_the_host_reference_on_every_grid_cell(surface, sim_2d) -> None:
    t = surface[0].surface.table
    for j in range(t.rows - 1):
        lo_p, hi_p = t.pressure[j], t.pressure[j + 1]
        pressures = sorted({lo_p, lo_p + 1, (lo_p + hi_p) // 2, hi_p - 1})
        apexes = sorted(set(t.row(j).apex) | set(t.row(j + 1).apex))
        # every cell: between consecutive apex breakpoints of either row, and beyond
        targets = sorted({a + d for a in apexes for d in (-1, 0, 1)} | {0, 0xFFFF})
        targets += [(a + b) // 2 for a, b in itertools.pairwise(apexes)]
        for p in pressures:
            at = supply_at(t, p)
            assert sim_2d.margin_at(p) == supply_margin(t, at)
            for target in targets:
                assert sim_2d.lookup_at(p, target) == supply_lookup(t, at, target), (p, target)
    assert sim_2d.lookup_at(t.pressure[0] - 1, 500) is None


@settings(max_examples=40, deadline=None)
@given(
    target=st.integers(0, 4000),
    kpa=st.integers(1500, 3200),
)
def test_the_2d_lookup_matches_its_twin_anywhere(surface, sim_2d, target: int, kpa: int) -> None:
    t = surface[0].surface.table
    at = supply_at(t, kpa)
    assert sim_2d.lookup_at(kpa, target) == supply_lookup(t, at, target)


def test_a_jump_below_the_lowest_tabled_pressure_is_refused_and_the_valve_stays_safe(
    surface, sim_2d
) -> None:
    t = surface[0].surface.table
    sim_2d.set_adc(0, counts_at_kpa(120.0))
    before = len(sim_2d.timeline)
    (reply,) = sim_2d.command("JUMP 20")
    assert reply.startswith("ERR PRESSURE LOW 12") and reply.endswith(f"{t.pressure[0] / 10:.1f}")
    assert sim_2d.command("STATUS?") == ["OK STATUS IDLE ANGLE 0.0 VALVE EXHAUST"]
    assert not any(s.supply for s in sim_2d.timeline[before:])


def test_a_2d_jump_reports_its_supply_and_reaims_at_the_end_of_priming(surface, sim_2d) -> None:
    sim_2d.set_adc(0, counts_at_kpa(260.0), counts_at_kpa(230.0))
    (reply, *_events) = sim_2d.command("JUMP 60")
    assert reply.startswith("OK JUMP 60.0 TARGET ") and " SUPPLY 26" in reply
    lines = _events_until(sim_2d, "DONE")
    names = [x.split()[2] for x in lines]
    assert names == ["SUPPLY", "SERVO", "EXHAUST", "DONE"] and " SUPPLY 23" in lines[0]
    # the tube settled below the lowest row: abort, gate to minimum, vent
    sim_2d.set_adc(0, counts_at_kpa(160.0), counts_at_kpa(120.0))
    assert sim_2d.command("JUMP 15")[0].startswith("OK JUMP")
    lines = _events_until(sim_2d, "ABORTED")
    assert "PRESSURE LOW 12" in lines[0] and len(lines) == 2
    assert sim_2d.command("STATUS?")[0].endswith("VALVE EXHAUST")


def _events_until(sim, last: str) -> list[str]:
    lines: list[str] = []
    while not lines or not lines[-1].endswith(last):
        lines += sim.run_until("EVT", 5000)
    return lines


@settings(max_examples=60, deadline=None)
@given(
    zero=st.integers(0, 2000),
    span=st.integers(1, 3000),
    full_kpa=st.integers(1, 2000),
    samples=st.integers(1, 64),
    counts=st.integers(0, 1023),
)
def test_pressure_query_converts_the_adc_by_the_settings(
    zero: int, span: int, full_kpa: int, samples: int, counts: int
) -> None:
    from host.sim import FirmwareSim

    sim = _shared_1d()
    full = min(zero + span, 5000)
    if full <= zero:
        return
    for key, value in (("pressure_zero_mv", 0), ("pressure_full_mv", full),
                       ("pressure_zero_mv", zero), ("pressure_full_kpa", full_kpa),
                       ("pressure_samples", samples)):  # fmt: skip
        assert sim.command(f"SET {key} {value}")[0].startswith("OK SET"), key
    sim.set_adc(0, counts)
    s = SensorSettings(zero, full, full_kpa, samples)
    want = kpa_tenths_from_counts(counts * samples, samples, s)
    assert sim.command("PRESSURE?") == [f"OK PRESSURE {want // 10}.{want % 10} ADC {counts}"]
    assert isinstance(sim, FirmwareSim)


_SIM = None


def _shared_1d():
    global _SIM
    if _SIM is None:
        from host.sim import FirmwareSim

        _SIM = FirmwareSim()
        _SIM.run(5)
        _SIM.read_lines()
        # zero below full in every order of SETs: start from the widest span
        _SIM.command("SET pressure_zero_mv 0")
        _SIM.command("SET pressure_full_mv 5000")
    return _SIM


def test_default_sensor_reads_the_common_part() -> None:
    s = SensorSettings()
    for kpa in (0.0, 150.0, 250.0, 700.0):
        got = kpa_tenths_from_counts(counts_at_kpa(kpa) * 16, 16, s) / 10
        assert got == pytest.approx(kpa, abs=0.9)  # one count is 0.85 kPa


def test_the_tank_drains_on_a_prime_and_the_pump_refills_to_its_cutoff() -> None:
    from host.bench.preset import PRESETS
    from host.bench.tank import Tank, after_draw_pa, refilled_pa

    rig, tank = PRESETS["paper"], Tank()
    after = after_draw_pa(rig, tank, 300e3)
    assert 250e3 < after < 295e3
    assert after_draw_pa(rig, Tank(volume_m3=5e-3), 300e3) > after  # a bigger tank drops less
    assert refilled_pa(tank, after, 1e3) == tank.cutoff_pa
    assert after < refilled_pa(tank, after, 1.0) < tank.cutoff_pa


def test_contraction_supply_column_is_read_and_optional(tmp_path: Path) -> None:
    from host.bench import generate as bench
    from host.dataset import load_dataset

    bench(tmp_path / "sweep", seed=3, trials=1, supply_kpa=[150.0, 250.0])
    data = load_dataset(tmp_path / "sweep")
    supplies = sorted({round(t.supply_pa / 1e3, -1) for t in data.contraction.trials})
    assert supplies == [150.0, 250.0]
    bench(tmp_path / "one", seed=3, trials=1)
    assert all(t.supply_pa is None for t in load_dataset(tmp_path / "one").contraction.trials)


def test_hil_checks_of_the_sensor_and_the_low_supply_refusal_pass_on_a_2d_build(surface) -> None:
    from host.board import Board
    from host.board.generated import load_generated
    from host.hil.checks_protocol import check_low_supply_refused, check_pressure
    from host.hil.context import HilContext
    from host.sim import FirmwareSim, SimLink

    generated = load_generated(surface[1])
    assert generated.supply is not None and generated.crc == surface[0].crc32
    board = Board(SimLink(FirmwareSim(table_dir=surface[1])))
    board.drain(0.01)
    ctx = HilContext(board, generated)
    assert check_pressure(ctx).startswith("OK PRESSURE 231.")
    assert check_low_supply_refused(ctx).startswith("ERR PRESSURE LOW 13")
