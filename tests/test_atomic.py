"""host.atomic: outputs get the permissions a plain open()/mkdir() would give them."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from host import atomic


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def mode(path: Path) -> int:
    return path.stat().st_mode & 0o7777


def test_new_file_follows_the_umask(tmp_path: Path, umask_022) -> None:
    target = tmp_path / "calibration.json"
    atomic.write_text(target, "{}\n")
    assert mode(target) == 0o644  # not mkstemp's private 0600


def test_replaced_file_keeps_its_mode(tmp_path: Path, umask_022) -> None:
    target = tmp_path / "jump_table.h"
    target.write_text("old\n")
    target.chmod(0o640)
    atomic.write_text(target, "new\n")
    assert target.read_text() == "new\n" and mode(target) == 0o640


def test_new_directory_follows_the_umask(tmp_path: Path, umask_022) -> None:
    target = tmp_path / "report"
    with atomic.directory(target) as staging:
        (staging / "report.md").write_text("# r\n")
    assert mode(target) == 0o755  # not mkdtemp's private 0700
    assert (target / "report.md").read_text() == "# r\n"


def test_replaced_directory_keeps_its_mode(tmp_path: Path, umask_022) -> None:
    target = tmp_path / "dataset"
    target.mkdir()
    target.chmod(0o750)
    with atomic.directory(target) as staging:
        (staging / "static.csv").write_text("trial,pressure_kpa,displacement_mm\n")
    assert mode(target) == 0o750 and (target / "static.csv").exists()
