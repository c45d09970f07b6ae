"""Settings in EEPROM, servo limits, and building against another table."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from host.cli import main
from host.sim import FirmwareSim

REPO = Path(__file__).resolve().parents[1]
PROVISIONAL = REPO / "tests" / "data" / "paper_shaped_calibration.json"
DEFAULTS = {
    "prime_ms": 1000,
    "prime_timeout_ms": 3000,
    "settle_base_ms": 50,
    "settle_ms_per_deg": 3,
    "exhaust_ms": 500,
    "servo_min_us": 500,
    "servo_max_us": 2400,
    "servo_min_deg": 0,
    "servo_max_deg": 160,
}


def test_defaults(fw):
    for key, value in DEFAULTS.items():
        assert fw.command(f"GET {key}") == [f"OK GET {key} {value}"]
    assert fw.command("get PRIME_MS") == ["OK GET prime_ms 1000"]


def test_save_survives_reset_and_unsaved_changes_do_not(fw):
    assert fw.command("SET exhaust_ms 700") == ["OK SET exhaust_ms 700"]
    assert fw.command("SAVE") == ["OK SAVE"]
    assert fw.command("SET exhaust_ms 800") == ["OK SET exhaust_ms 800"]
    fw.reset()
    assert not any("DEFAULTS" in line for line in fw.read_lines())
    assert fw.command("GET exhaust_ms") == ["OK GET exhaust_ms 700"]


def test_eeprom_starts_erased(fw):
    assert fw.eeprom_size == 1024
    assert {fw.eeprom_read(a) for a in range(fw.eeprom_size)} == {0xFF}


@pytest.mark.parametrize("addr", [0, 1, 2, 7, 20])
def test_corrupt_eeprom_loads_defaults_and_says_so(fw, addr):
    fw.command("SET exhaust_ms 700")
    fw.command("SAVE")
    fw.eeprom_write(addr, fw.eeprom_read(addr) ^ 0x01)
    fw.reset()
    assert fw.read_lines()[-1].endswith("SETTINGS DEFAULTS")
    assert fw.command("GET exhaust_ms") == ["OK GET exhaust_ms 500"]


@pytest.mark.parametrize(
    ("line", "reply"),
    [
        ("SET prime_ms 5", "ERR RANGE 10 10000"),
        ("SET prime_ms 2.5", "ERR SYNTAX NUMBER"),
        ("SET colour 3", "ERR UNKNOWN colour"),
        ("SET servo_min_deg 170", "ERR CONFLICT ORDER"),
        ("SET servo_max_us 400", "ERR CONFLICT ORDER"),
        ("SET prime_timeout_ms 1500", "ERR CONFLICT TIMING"),
        ("SET settle_ms_per_deg 20", "ERR CONFLICT TIMING"),
        ("SET prime_timeout_ms 1530", "OK SET prime_timeout_ms 1530"),
    ],
)
def test_set_checks_bounds_and_rules(fw, line, reply):
    assert fw.command(line) == [reply]


def test_settings_are_refused_while_primed(fw):
    fw.command("PRIME")
    assert fw.command("SET prime_ms 900") == ["ERR BUSY"]
    assert fw.command("SAVE") == ["ERR BUSY"]


def test_servo_limits_and_pulse_scale(fw):
    assert fw.command("ANGLE 90") == ["OK ANGLE 90.0"]
    assert fw.timeline[-1].pulse_us == 1450  # 500 + 1900 * 90 / 180
    fw.command("SET servo_max_us 2500")
    assert fw.timeline[-1].pulse_us == 1500  # applied at once
    fw.command("SET servo_max_deg 50")
    assert fw.command("ANGLE 60") == ["ERR RANGE 0.0 50.0"]
    assert fw.command("JUMP 120")[0].startswith("ERR LIMIT ")


def scratch_table(tmp_path: Path, offset_mm: float = 0.0, **rig) -> Path:
    doc = json.loads(PROVISIONAL.read_text())
    doc["rig"].update(rig)
    heights = doc["height_curve"]["height_mm"]
    # a physical curve: where the offset takes it below zero it is 0 (no flight)
    doc["height_curve"]["height_mm"] = [max(h * 0.5 + offset_mm, 0.0) for h in heights]
    cal = tmp_path / "calibration.json"
    cal.write_text(json.dumps(doc))
    out = tmp_path / "fw"
    assert main(["codegen", str(cal), "-o", str(out), "--margin-mm", "4"]) == 0
    return out


def test_firmware_builds_against_a_scratch_table(tmp_path):
    out = scratch_table(tmp_path, supply_pressure_kpa=300.0, servo_max_deg=150.0)
    sim = FirmwareSim(table_dir=out)
    assert sim.read_lines()[0].startswith("READY ")
    info = sim.command("INFO?")[0]
    assert " MARGIN 4.0 SUPPLY 300.0 " in info and " MIN 11.0 " in info
    assert sim.command("GET servo_max_deg") == ["OK GET servo_max_deg 150"]


def test_a_curve_starting_at_no_flight_gives_a_zero_minimum(tmp_path):
    sim = FirmwareSim(table_dir=scratch_table(tmp_path, offset_mm=-30.0))
    sim.read_lines()
    assert " MIN 0.0 " in sim.command("INFO?")[0]
    assert sim.command("JUMP 0")[0].startswith("OK JUMP 0.0 TARGET 4.0 ANGLE ")


def test_a_table_that_fails_its_crc_refuses_jump(tmp_path):
    out = scratch_table(tmp_path)
    c_file = out / "src" / "jump_table.c"
    text = c_file.read_text()
    marker = "jump_table_angle[JUMP_TABLE_POINTS] FLASH_ATTR = {\n    0u,"
    assert marker in text
    c_file.write_text(text.replace(marker, marker.replace("0u,", "1u,")))
    sim = FirmwareSim(table_dir=out)
    assert sim.read_lines()[-1].endswith("TABLE BAD")
    assert sim.command("JUMP 40") == ["ERR TABLE CRC"]
