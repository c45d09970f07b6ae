"""The dynamic model's tracking offset: what the camera reads is the cap plus a constant.

A video track's origin is placed by hand on a marker that is not the end cap the
static test measures; the model carries that as ``tracking_offset_m``. These tests
check the term does what its name says (every tracked frame and tracked primed
launch displacement moves by it, no launch height does) and that a fit finds an
offset hidden in a bench dataset, which the model cannot have read.
"""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import numpy as np
import pytest

from host.dataset import load_dataset
from host.models.dynamic.characterisation import characterise
from host.models.dynamic.fitting import fit_multistart
from host.models.dynamic.model import DynamicModel


@pytest.fixture(scope="module")
def bench(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from host.bench import generate

    out = tmp_path_factory.mktemp("tracking") / "bench"
    generate(out, preset="paper", effects={}, seed=7, trials=2)
    return out


def _shifted(src: Path, dst: Path, shift_mm: float) -> Path:
    """A copy of dataset ``src`` whose tracked displacements all read ``shift_mm`` more."""
    shutil.copytree(src, dst)
    for name, column in (
        ("contraction.csv", "displacement_mm"),
        ("launch.csv", "primed_displacement_mm"),
    ):
        path = dst / name
        with path.open(newline="") as f:
            rows = list(csv.DictReader(f))
        if not rows or column not in rows[0]:
            continue
        for row in rows:
            if row[column] not in ("", "nan"):
                row[column] = f"{float(row[column]) + shift_mm:.4f}"
        with path.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    return dst


def test_the_offset_moves_every_tracked_reading_and_no_height(bench: Path) -> None:
    model = DynamicModel(characterise(load_dataset(bench)))
    theta = model.start()
    i = model.names.index("tracking_offset_m")
    shifted = theta.copy()
    shifted[i] = theta[i] + 1.25e-3
    a, b = model.predict(theta), model.predict(shifted)
    for ca, cb in zip(a.contraction_m, b.contraction_m, strict=True):
        np.testing.assert_allclose(cb - ca, 1.25e-3, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.launch_x0_m - a.launch_x0_m, 1.25e-3, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(a.height_m, b.height_m)
    # a partial prediction on top of a base keeps the base's readings as they are
    only = model.runs.is_launch.copy()
    part = model.predict(shifted, only=only, base=b)
    for cp, cb in zip(part.contraction_m, b.contraction_m, strict=True):
        np.testing.assert_array_equal(cp, cb)
    np.testing.assert_array_equal(part.launch_x0_m, b.launch_x0_m)


@pytest.mark.slow
def test_a_fit_finds_an_origin_hidden_in_the_tracks(bench: Path, tmp_path: Path) -> None:
    """Shift every tracked reading by 0.9 mm: the fitted offset moves by most of it.

    The difference of two fits (shifted minus as recorded) is what is checked, so
    the bench's own small offset (its tracked cap and static curve are not exactly
    the model's) does not enter. Not all of it: the offset is found after the
    structure, which on the shifted tracks settles elsewhere in the fit's Cd /
    trapped-air valley (on this dataset 0.68 of the 0.9 mm, at a cost only 0.3
    above the fit pinned at the full shift; docs/DYNAMIC_MODEL.md, "Tracking
    offset"). The launch heights must not have to move.
    """
    shift_mm = 0.9
    plain = fit_multistart(DynamicModel(characterise(load_dataset(bench))), jobs=2)
    moved_ds = load_dataset(_shifted(bench, tmp_path / "moved", shift_mm))
    moved = fit_multistart(DynamicModel(characterise(moved_ds)), jobs=2)
    i = plain.model.names.index("tracking_offset_m")
    found_mm = (moved.theta[i] - plain.theta[i]) * 1e3
    assert found_mm == pytest.approx(shift_mm, abs=0.3)
    heights = moved.prediction.height_m, plain.prediction.height_m
    np.testing.assert_allclose(heights[0], heights[1], rtol=0.02, atol=0.5e-3)
