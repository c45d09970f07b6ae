"""host simulate and host demo: the firmware's timeline flown on the bench."""

from __future__ import annotations

import pytest

from host.cli import main
from host.hil.sil import jump_on_sim

pytest.importorskip("host.bench.plant")


@pytest.fixture(scope="module")
def sim():
    from host.sim import FirmwareSim

    return FirmwareSim()


def test_jump_on_sim_timeline(sim) -> None:
    jump = jump_on_sim(sim, 800)
    assert jump.ok, jump.reply
    assert [e.name for e in jump.events] == ["PRIME", "SERVO", "EXHAUST", "DONE"]
    valves = [c[1] for c in jump.commands]
    assert valves[0] == "EXHAUST" and "SUPPLY" in valves and valves[-1] == "EXHAUST"
    exhaust_at = next(c[0] for c in jump.commands[1:] if c[1] == "EXHAUST")
    hold = jump.events[2].ms - jump.events[0].ms
    assert exhaust_at == pytest.approx(hold / 1000.0, abs=0.002)
    assert jump.commands[-1][2] == pytest.approx(jump.angle_tenths / 10)


def test_jump_on_sim_refusal(sim) -> None:
    jump = jump_on_sim(sim, 9999)
    assert not jump.ok and jump.reply.startswith("ERR RANGE")
    assert jump.commands == []


@pytest.mark.slow
def test_simulate_cli(capsys) -> None:
    status = main(["simulate", "--jump", "80"])
    out = capsys.readouterr().out
    assert status in (0, 1)
    assert "OK JUMP 80.0" in out and "bench apex" in out and "cleared" in out.lower()
    assert main(["simulate", "--jump", "9999"]) == 1
    assert "ERR RANGE" in capsys.readouterr().out


def test_simulate_bad_obstacle() -> None:
    assert main(["simulate", "--jump", "1.23"]) == 2


@pytest.mark.slow
def test_demo_no_args(capsys) -> None:
    assert main(["demo"]) == 0
    out = capsys.readouterr().out
    for token in (
        "calibrate",
        "CRC32",
        "PRIME",
        "EXHAUST",
        "bench apex",
        "CLEARED",
        "demo finished",
    ):
        assert token in out
