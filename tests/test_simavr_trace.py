"""The rig log parser: examples and robustness against a log still being written."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from host.simavr.trace import parse_trace

LOG = """RESET 0
PIN 11 VALVE 0
OCR1A 245 1000
PWM 245 500.562 T
TICK 10000
RESET 500000
PIN 968710 VALVE 1
PWM 968760 1350.438 T
PIN 1268139 VALVE 0
TICK 1270000
PWM 1290"""


def test_parse_example() -> None:
    t = parse_trace(LOG)
    assert t.resets == [0, 500000]
    assert t.valve == [(11, 0), (968710, 1), (1268139, 0)]
    assert t.pwm == [(245, 500.562), (968760, 1350.438)]  # the truncated last line is skipped
    assert t.ocr == [(245, 1000)]
    assert t.now == 1270000  # the latest stamp seen, whatever the line
    assert t.since_reset_ms(968710) == 468.71
    assert t.width_at(968759) == 500.562
    assert t.width_at(10**9) == 1350.438


@given(st.text(max_size=300))
def test_parser_never_raises(text: str) -> None:
    parse_trace(text)
