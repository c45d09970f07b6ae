"""The full conformance suite against the real firmware's AVR build under the
simavr rig, the way CI runs it (`host hil --sim --junit`)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from device import shipped_elf

from host.cli import main

pytestmark = [pytest.mark.avr, pytest.mark.slow]


@pytest.fixture(scope="module")
def elf() -> Path:
    return shipped_elf()


def test_hil_sim_all_pass(elf: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "hil.xml"
    status = main(["hil", "--sim", "--elf", str(elf), "--speed", "2", "--junit", str(out)])
    text = capsys.readouterr().out
    assert status == 0, text
    root = ET.parse(out).getroot()
    assert root.get("failures") == "0" and root.get("errors") == "0"
    names = {case.get("name") for case in root.iter("testcase")}
    assert {"servo_pulses", "jump_timing", "abort_realtime", "burst_10k"} <= names
    assert root.find("testcase[@name='servo_pulses']/skipped") is None
