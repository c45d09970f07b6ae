"""Gate-area priors: how the drop test's own scatter becomes the prior of each correction."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from host.dataset import DropData
from host.models.dynamic.gate_areas import MIN_PRIOR_SD, GateAreas, command_scatter


def _ratio(supply: np.ndarray, drop: np.ndarray) -> tuple[float, float]:
    """A stand-in estimator: the ratio is the mean drop / supply of the points given."""
    r = float(np.mean(np.asarray(drop) / np.asarray(supply)))
    return r, 0.02


def _drop(per_trial: dict[float, list[float]]) -> DropData:
    """Two points per trial at each setting, each trial at its own ratio."""
    setting, trial, supply, drop = [], [], [], []
    for s, ratios in per_trial.items():
        for k, r in enumerate(ratios):
            for p in (100e3, 200e3):
                setting.append(s)
                trial.append(k + 1)
                supply.append(p)
                drop.append(r * p)
    return DropData(np.array(setting), "deg", np.array(trial), np.array(supply), np.array(drop))


def _scatter(drop: DropData) -> np.ndarray:
    """command_scatter as characterisation.area_ratios calls it: rows and point sd per setting."""
    rows = [drop.select(s) for s in drop.settings()]
    point_sd = np.array([_ratio(r.supply_pa, r.drop_pa)[1] for r in rows])
    return command_scatter(rows, point_sd, _ratio)


def test_each_setting_gets_its_own_scatter_or_the_pooled_one_whichever_is_larger() -> None:
    wide = [0.9, 1.0, 1.1]  # the end stop: its own scatter is large
    tight = [1.0, 1.001, 0.999]
    drop = _drop({0.0: wide, 64.0: tight, 128.0: tight})
    sd = _scatter(drop)
    own = [np.std(np.log(wide), ddof=1), np.std(np.log(tight), ddof=1)]
    pooled = np.sqrt((own[0] ** 2 + 2 * own[1] ** 2) / 3)
    assert sd[0] == pytest.approx(own[0])
    assert sd[1] == pytest.approx(pooled) and sd[2] == pytest.approx(pooled)


def test_single_trials_fall_back_to_the_points_and_the_floor_holds() -> None:
    sd = _scatter(_drop({0.0: [1.0], 64.0: [1.0]}))
    np.testing.assert_allclose(sd, [0.02, 0.02])
    same = _scatter(_drop({0.0: [1.0, 1.0], 64.0: [1.0, 1.0]}))
    np.testing.assert_allclose(same, [MIN_PRIOR_SD, MIN_PRIOR_SD])


def test_priors_are_those_of_a_difference_of_means() -> None:
    """delta compares the runs' mean area at an angle with the drop test's mean there:
    sd = s sqrt(1 / n_drop + 1 / n_runs), s interpolated between drop settings."""
    g = GateAreas.of(
        np.array([64.0, 0.0, 64.0, 160.0, 64.0, 64.0]),
        np.array([0.0, 80.0, 160.0]),
        np.array([0.1, 0.02, 0.04]),
        np.array([3.0, 3.0, 1.0]),
    )
    np.testing.assert_array_equal(g.angles_deg, [0.0, 64.0, 160.0])
    s64 = 0.1 + 0.8 * (0.02 - 0.1)
    expect = [0.1 * np.sqrt(1 / 3 + 1), s64 * np.sqrt(1 / 3 + 1 / 4), 0.04 * np.sqrt(2.0)]
    np.testing.assert_allclose(g.prior_sd, expect)
    assert [p.name for p in g.params] == ["gate_area_0deg", "gate_area_64deg", "gate_area_160deg"]
    np.testing.assert_allclose(g.prior_residuals(np.array(expect) * [1, -1, 0]), [1.0, -1.0, 0.0])
    # no drop test at all: the floor
    none = GateAreas.of(np.array([0.0]), np.zeros(0), np.zeros(0), np.zeros(0))
    np.testing.assert_allclose(none.prior_sd, [MIN_PRIOR_SD])


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-0.4, 0.4), min_size=2, max_size=6),
    st.floats(-20.0, 180.0),
)
def test_area_factor_is_exp_delta_at_the_angles_and_between_them(
    deltas: list[float], angle: float
) -> None:
    angles = np.linspace(0.0, 160.0, len(deltas))
    g = GateAreas(angles, np.full(angles.size, 0.03))
    d = np.array(deltas)
    np.testing.assert_allclose(g.scale(d, angles), np.exp(d))
    f = float(g.scale(d, np.array([angle]))[0])
    assert np.exp(d.min()) - 1e-12 <= f <= np.exp(d.max()) + 1e-12


def _copy_reference(tmp_path):
    import shutil
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    out = tmp_path / "ds"
    shutil.copytree(root / "data" / "reference", out)
    return out


def _rewrite_drop(path, setting: float, drop_over_supply: float) -> None:
    """Every point of one setting of a drop file reads drop = supply x the factor."""
    import csv

    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    key = next(iter(rows[0]))  # radius_mm or angle_deg: the setting column
    for row in rows:
        if float(row[key]) == setting:
            row["drop_kpa"] = f"{float(row['supply_kpa']) * drop_over_supply:.2f}"
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


@pytest.mark.parametrize("reads", [1.01, 0.0])
def test_an_unresolved_sofd_angle_gets_a_bounded_area_and_a_wide_prior(tmp_path, reads) -> None:
    """A gauge a kPa high makes a shut gate read drop >= supply at every point (a wide
    open one, drop = 0): the angle's area is bounded by the test, not refused."""
    from host.dataset import load_dataset
    from host.models.dynamic.characterisation import (
        UNRESOLVED_LOG_SD,
        characterise,
        point_log_ratios,
    )

    ds_dir = _copy_reference(tmp_path)
    angle = 0.0 if reads > 1 else 160.0
    before = characterise(load_dataset(ds_dir)).sofd
    _rewrite_drop(ds_dir / "sofd_drop.csv", angle, reads)
    after = characterise(load_dataset(ds_dir)).sofd
    i = int(np.flatnonzero(after.setting == angle)[0])
    s = float(np.max(load_dataset(ds_dir).sofd_drop.select(angle).supply_pa))
    edge = 0.995 * s if reads > 1 else 0.01 * s
    bound = float(np.exp(point_log_ratios(np.array([s]), np.array([edge]))[0][0]))
    if reads > 1:  # shut: below what the test resolves
        assert after.ratio[i] == pytest.approx(bound / np.e)
    else:  # wide open: above it
        assert after.ratio[i] == pytest.approx(bound * np.e)
    assert after.command_sd[i] == after.rel_sd[i] == UNRESOLVED_LOG_SD
    others = np.arange(after.setting.size) != i
    np.testing.assert_array_equal(after.ratio[others], before.ratio[others])


def test_an_unresolved_orifice_meter_is_left_out(tmp_path) -> None:
    from host.dataset import load_dataset
    from host.models.dynamic.characterisation import characterise

    ds_dir = _copy_reference(tmp_path)
    before = characterise(load_dataset(ds_dir)).resolved_meters
    _rewrite_drop(ds_dir / "orifice_drop.csv", 0.425, 1.01)
    after = characterise(load_dataset(ds_dir)).resolved_meters
    assert 0.425e-3 not in after[0]
    np.testing.assert_array_equal(after[0], [r for r in before[0] if r != 0.425e-3])
