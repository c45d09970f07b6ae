"""Line protocol of the firmware core, run on the host simulator (host/sim)."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from codegen.calibration import calibration_load
from codegen.lookup import table_lookup
from codegen.render import render_tables
from host.sim import FirmwareSim

REPO = Path(__file__).resolve().parents[1]
REFERENCE = REPO / "data" / "reference_calibration.json"
"""The calibration the shipped table was generated from."""


@pytest.fixture(scope="module")
def shipped():
    cal = calibration_load(REFERENCE)
    return render_tables(cal, "auto", None, "0.1.0")


def replies(lines: list[str]) -> list[str]:
    return [line for line in lines if line.startswith(("OK", "ERR"))]


def test_banner_and_boot_event_on_a_blank_eeprom(library, shipped):
    sim = FirmwareSim(library=library)
    assert sim.read_lines() == [
        f"READY ipam-sofd 0.1.0 TABLE {shipped.crc32:08x}",
        "EVT 0 SETTINGS DEFAULTS",
    ]


def test_info_id_and_table_describe_the_flashed_table(fw, shipped):
    crc = f"{shipped.crc32:08x}"
    table = shipped.built.table
    (info,) = fw.command("INFO?")
    assert info == (
        f"OK INFO ipam-sofd 0.1.0 TABLE {crc} POINTS {len(table.apex)} MIN 34.4 MAX 124.6 "
        "MARGIN 16.0 SUPPLY 250.0 PAYLOAD 100.0"
    )
    sha = hashlib.sha256(REFERENCE.read_bytes()).hexdigest()[:12]
    assert fw.command("ID?") == [f"OK ID MODEL dynamic CAL {sha} HOST 0.1.0"]
    rows = fw.command("TABLE?")
    assert rows[-1] == f"OK TABLE {len(table.apex)} {crc}"
    expected = [
        f"ROW {i} {a / 10:.1f} {g / 10:.1f}"
        for i, (a, g) in enumerate(zip(table.apex, table.angle, strict=True))
    ]
    assert rows[:-1] == expected


def test_line_endings_case_blanks_and_control_characters(fw):
    for raw in (b"status?\n", b"  Status?  \r\n", b"STATUS?\r", b"STA\x01TUS?\x7f\n"):
        fw.write(raw)
        fw.run(2)
        assert fw.read_lines() == ["OK STATUS IDLE ANGLE 0.0 VALVE EXHAUST"], raw
    fw.write(b"\n\r\n   \n")  # blank lines get no reply
    fw.run(2)
    assert fw.read_lines() == []


def test_overlong_line_gives_one_error_and_the_next_line_works(fw):
    fw.write(b"X" * 200 + b"\nSTATUS?\n")
    fw.run(3)
    assert fw.read_lines() == ["ERR TOO_LONG", "OK STATUS IDLE ANGLE 0.0 VALVE EXHAUST"]
    assert fw.command("ANGLE " + "0" * 56 + "1") == ["OK ANGLE 1.0"]  # 63 characters: fine
    assert fw.command("ANGLE " + "0" * 57 + "1") == ["ERR TOO_LONG"]  # 64: discarded


@pytest.mark.parametrize(
    ("line", "reply"),
    [
        ("JUMP 12.34", "ERR SYNTAX NUMBER"),
        ("JUMP -5", "ERR SYNTAX NUMBER"),
        ("JUMP +5", "ERR SYNTAX NUMBER"),
        ("JUMP 1e2", "ERR SYNTAX NUMBER"),
        ("JUMP .5", "ERR SYNTAX NUMBER"),
        ("JUMP 5.", "ERR SYNTAX NUMBER"),
        ("JUMP", "ERR SYNTAX ARGS"),
        ("JUMP 50 60", "ERR SYNTAX ARGS"),
        ("JUMP 10", "ERR RANGE 34.4 124.6"),
        ("JUMP 124.9", "ERR RANGE 34.4 124.6"),
        ("JUMP 99999999999", "ERR RANGE 34.4 124.6"),
        ("ANGLE 160.1", "ERR RANGE 0.0 160.0"),
        ("ANGLE 45.5", "OK ANGLE 45.5"),
        ("FLY 3", "ERR UNKNOWN FLY"),
        ("JUMP 1 2 3 4 5", "ERR SYNTAX ARGS"),
        ("GET nothing", "ERR UNKNOWN nothing"),
    ],
)
def test_replies_to_single_lines(fw, line, reply):
    assert fw.command(line) == [reply]


def test_jump_reply_uses_the_table_and_the_margin(fw, shipped):
    lines = fw.command("jump 120")
    angle = table_lookup(shipped.built.table, 1200 + 160)
    assert lines[0] == f"OK JUMP 120.0 TARGET 136.0 ANGLE {angle / 10:.1f}"
    assert [line.split()[2] for line in lines[1:]] == ["PRIME", "SERVO"]


def test_c_lookup_is_bit_identical_to_the_python_reference(fw, shipped):
    table = shipped.built.table
    for target in [*range(0, 1500), 65535]:
        assert fw.table_lookup(target) == table_lookup(table, target), target


printable = st.text(st.characters(min_codepoint=0x20, max_codepoint=0x7E), max_size=70)


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.lists(printable, min_size=1, max_size=6))
def test_exactly_one_reply_per_line(fw, lines):
    lines = [line for line in lines if line.strip() and line.split()[0].upper() != "HANG"]
    for line in lines:
        fw.write(line.encode() + b"\n")
    fw.run(5)
    assert len(replies(fw.read_lines())) == len(lines)
    fw.command("ABORT", 100)  # leave the board idle for the next example


def test_bytes_are_delivered_in_order_around_a_realtime_abort(fw):
    fw.write(b"JUMP 50\n\x18")
    fw.run(700)  # right after boot the gate may be anywhere: a full travel (530 ms) to close
    lines = fw.read_lines()
    assert lines[0].startswith("OK JUMP 50.0 ")
    assert lines[-1].endswith("ABORTED")  # the jump started, then the byte aborted it


def test_back_to_back_lines_at_line_rate_all_get_replies(fw):
    fw.set_baud(115200)
    fw.write(b"STATUS?\n" * 200)
    fw.run(100)
    early = replies(fw.read_lines())
    assert 50 < len(early) < 200  # 1600 bytes need ~139 ms at 115200
    fw.run(100)
    assert early + replies(fw.read_lines()) == ["OK STATUS IDLE ANGLE 0.0 VALVE EXHAUST"] * 200
    assert fw.lost == 0


@settings(
    max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.integers(0, 99999), st.one_of(st.none(), st.integers(0, 9)))
def test_numbers_with_at_most_one_decimal_parse_exactly(fw, whole, digit):
    text = str(whole) if digit is None else f"{whole}.{digit}"
    tenths = whole * 10 + (digit or 0)
    (reply,) = fw.command(f"ANGLE {text}")
    if tenths <= 1600:
        assert reply == f"OK ANGLE {tenths // 10}.{tenths % 10}"
    else:
        assert reply == "ERR RANGE 0.0 160.0"


@settings(
    max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.from_regex(r"[0-9]*[.,eE+\- ]?[0-9a-z.]*", fullmatch=True))
def test_malformed_numbers_are_syntax_errors(fw, text):
    if " " in text.strip() or not text.strip():
        return  # a second word or none: an ARGS error, covered elsewhere
    text = text.strip()[:20]
    valid = text.isdigit() or (
        text.count(".") == 1
        and text.split(".")[0].isdigit()
        and len(text.split(".")[1]) == 1
        and text.split(".")[1].isdigit()
    )
    (reply,) = fw.command(f"ANGLE {text}")
    assert reply.startswith("ERR SYNTAX NUMBER") != valid


@settings(
    max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.binary(max_size=300))
def test_any_bytes_give_only_well_formed_lines_and_leave_it_responsive(fw, data):
    fw.write(data.replace(b"H", b"").replace(b"h", b""))  # no test-only HANG
    fw.run(20)
    fw.write(b"\nABORT\n")
    fw.run(1200)
    lines = fw.read_lines()
    heads = ("OK ", "ERR ", "EVT ", "ROW ")
    assert all(line.startswith(heads) for line in lines), lines
    assert fw.command("STATUS?", 600)[-1].startswith("OK STATUS IDLE ")
