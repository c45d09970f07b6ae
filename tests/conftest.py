"""Fixtures shared by the firmware tests (the host-compiled core and a booted simulator),
and the hooks that run the slow diagnoses in the background (tests/diagnose_cases.py)."""

from __future__ import annotations

import os
from pathlib import Path

import host  # noqa: F401  first: BLAS single-threaded before numpy loads (host/__init__.py)

# isort: split
import diagnose_cases
import pytest

from host.models.dynamic.integrate import KERNEL_THREADS_ENV
from host.sim import BuildError, FirmwareSim, library_build

# The suite keeps both cores busy on its own (the pooled diagnoses beside the rest),
# so a simulation's kernel threads would only add their start-up and hand-off CPU
# (measured in docs/DIAGNOSE.md, "Speed"). Results do not depend on the thread
# count (tests/test_fast_paths.py), so the suite and every process it starts use one.
os.environ.setdefault(KERNEL_THREADS_ENV, "1")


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


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """The tests that read the pooled diagnoses go last: the pool computes while the
    rest of the suite runs (keeps the order within each group)."""

    def reads_pool(item: pytest.Item) -> bool:
        return getattr(item, "originalname", item.name) in diagnose_cases.POOLED_TESTS

    items[:] = [i for i in items if not reads_pool(i)] + [i for i in items if reads_pool(i)]


def pytest_collection_finish(session: pytest.Session) -> None:
    if session.config.option.collectonly:
        return
    session.config.stash[diagnose_cases.POOLED_KEY] = diagnose_cases.Pooled.start(session.items)


def pytest_sessionfinish(session: pytest.Session) -> None:
    pooled = session.config.stash.get(diagnose_cases.POOLED_KEY, None)
    if pooled is not None:
        pooled.close()
