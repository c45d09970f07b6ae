"""Protocol line parsers: examples from the contract plus hypothesis round trips."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from host.board.lines import (
    Err,
    Evt,
    Ok,
    Other,
    ProtocolError,
    Ready,
    Row,
    format_tenths,
    parse_argument_tenths,
    parse_info,
    parse_jump,
    parse_line,
    parse_status,
    parse_table_end,
    parse_tenths,
)


@given(st.integers(min_value=-(10**7), max_value=10**7))
def test_tenths_round_trip(value: int) -> None:
    assert parse_tenths(format_tenths(value)) == value


@pytest.mark.parametrize("text", ["", "1.23", "1.", ".5", "1e3", "abc", "--1", "1.2.3"])
def test_tenths_rejects(text: str) -> None:
    with pytest.raises(ProtocolError):
        parse_tenths(text)


def test_examples() -> None:
    assert parse_line("READY ipam-sofd 0.1.0 TABLE 4ab10da3\r") == Ready(
        "ipam-sofd", "0.1.0", 0x4AB10DA3
    )
    assert parse_line("EVT 12 PRIME") == Evt(12, "PRIME", (), "EVT 12 PRIME")
    assert parse_line("ERR RANGE 24.0 130.8") == Err("RANGE", "24.0 130.8", "ERR RANGE 24.0 130.8")
    assert parse_line("ROW 3 74.8 20.6") == Row(3, 748, 206)
    assert isinstance(parse_line("READY x"), Other)
    assert isinstance(parse_line("ROW 1 1.23 4"), Other)
    jump = parse_line("OK JUMP 120.0 TARGET 126.0 ANGLE 65.1")
    assert isinstance(jump, Ok)
    assert parse_jump(jump).angle_tenths == 651
    st_ = parse_line("OK STATUS PRIMING ANGLE 65.1 VALVE SUPPLY")
    assert isinstance(st_, Ok)
    assert parse_status(st_).state == "PRIMING"
    end = parse_line("OK TABLE 11 4ab10da3")
    assert isinstance(end, Ok)
    assert parse_table_end(end) == (11, 0x4AB10DA3)


def test_info() -> None:
    line = parse_line(
        "OK INFO ipam-sofd 0.1.0 TABLE 4ab10da3 POINTS 11 MIN 24.0 MAX 130.8 MARGIN 6.0 "
        "SUPPLY 250.0 PAYLOAD 100.0"
    )
    assert isinstance(line, Ok)
    info = parse_info(line)
    assert (info.crc, info.points, info.min_tenths, info.max_tenths) == (0x4AB10DA3, 11, 240, 1308)
    bad = parse_line("OK INFO ipam-sofd 0.1.0 TABLE 4ab10da3 POINTS x")
    assert isinstance(bad, Ok)
    with pytest.raises(ProtocolError):
        parse_info(bad)


@given(st.text(max_size=80))
def test_parse_line_never_raises(text: str) -> None:
    parse_line(text)


@given(
    st.integers(min_value=0, max_value=2**32 - 1),
    st.sampled_from(["PRIME", "SERVO", "EXHAUST", "DONE"]),
    st.lists(st.integers(min_value=0, max_value=1800), max_size=3),
)
def test_evt_round_trip(ms: int, name: str, args: list[int]) -> None:
    text = " ".join(["EVT", str(ms), name, *map(format_tenths, args)])
    evt = parse_line(text)
    assert isinstance(evt, Evt)
    assert (evt.ms, evt.name, tuple(map(parse_tenths, evt.args))) == (ms, name, tuple(args))


_NUMBERISH = st.text(alphabet="0123456789.-+e ", min_size=1, max_size=9).map(str.strip).filter(
    lambda t: t != "" and " " not in t
)


@pytest.fixture(scope="module")
def board_sim(library):
    from host.sim import FirmwareSim

    sim = FirmwareSim(library=library)
    sim.read_lines()
    return sim


@given(text=_NUMBERISH)
def test_the_host_reads_an_argument_exactly_as_the_firmware_does(board_sim, text: str) -> None:
    """parse_argument_tenths accepts what the firmware's JUMP/ANGLE accept, nothing else
    (the firmware itself answers here: ERR SYNTAX NUMBER or not)."""
    (reply,) = [ln for ln in board_sim.command(f"ANGLE {text}") if not ln.startswith("EVT")]
    firmware_accepts = reply != "ERR SYNTAX NUMBER"
    try:
        value = parse_argument_tenths(text)
        host_accepts = True
    except ProtocolError:
        host_accepts = False
    assert host_accepts == firmware_accepts, (text, reply)
    if host_accepts and reply.startswith("OK ANGLE"):
        assert reply == f"OK ANGLE {format_tenths(value)}"
