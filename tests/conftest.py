"""Fixtures shared by the firmware tests: the host-compiled core and a booted simulator."""

from __future__ import annotations

from pathlib import Path

import pytest

from host.sim import BuildError, FirmwareSim, library_build


@pytest.fixture(scope="module")
def library() -> Path:
    """The shipped firmware core built for the host (skips when no C compiler works)."""
    try:
        return library_build()
    except BuildError as exc:
        pytest.skip(f"no host C build: {exc}")


@pytest.fixture
def fw(library: Path) -> FirmwareSim:
    """A freshly booted simulated board with its banner already read."""
    sim = FirmwareSim(library=library)
    sim.read_lines()
    return sim
