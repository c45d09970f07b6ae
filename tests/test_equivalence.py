"""Python reference vs host-compiled firmware vs AVR build under simavr: the
identical angle, bit for bit, for every table point and 1000 random obstacles."""

from __future__ import annotations

import pytest
from device import shipped_elf

from codegen.lookup import table_lookup
from host.board import Board
from host.board.generated import load_generated
from host.hil.equivalence import board_angles, compare, obstacles, reference_angles
from host.simavr import Rig

N_RANDOM = 1000


@pytest.fixture(scope="module")
def generated():
    return load_generated()


@pytest.fixture(scope="module")
def cases(generated):
    obs = obstacles(generated, N_RANDOM, seed=20261212)
    return obs, reference_angles(generated, obs)


@pytest.fixture(scope="module")
def sim():
    host_sim = pytest.importorskip("host.sim")
    try:
        return host_sim.FirmwareSim()
    except host_sim.BuildError as exc:
        pytest.skip(str(exc))


def test_host_core_lookup_whole_domain(sim, generated) -> None:
    """The C lookup called directly agrees on every possible uint16 target."""
    bad = [t for t in range(0, 65536) if sim.table_lookup(t) != table_lookup(generated.table, t)]
    assert bad == []


def test_host_core_equals_reference(sim, cases) -> None:
    obs, ref = cases
    from host.sim import SimLink

    result = compare(obs, ref, board_angles(Board.connect(SimLink(sim)), obs))
    assert result.count == len(obs) > N_RANDOM
    assert result.mismatches == []


@pytest.mark.avr
@pytest.mark.slow
def test_avr_under_simavr_equals_reference(cases) -> None:
    elf = shipped_elf()
    obs, ref = cases
    with Rig(elf, speed=0) as rig, Board.open(rig.port) as board:
        got = board_angles(board, obs)
    result = compare(obs, ref, got)
    assert result.count == len(obs)
    assert result.mismatches == []
