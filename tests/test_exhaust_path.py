"""The exhaust path's drop test (exhaust_drop.csv): measured plumbing in series with every run.

The gate's and the meters' drop tests leave out what sits between the tube and the
device: the tube's end fitting, the hose, the solenoid valve's body and its exhaust
port. Without a measurement of that path, strokes slowed by the plumbing look like
an added restriction. With it, the dynamic model puts the path in series with the
gate or the meter of every run, and a restriction the diagnosis names is one the
path test does not hold. The foreign worlds measure their own path with their own
steady-flow physics (physics.c ``path_drop``), never with the model's series law.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from dataset_builder import build_dataset
from host.dataset import load_dataset
from host.errors import InputError
from host.models.dynamic import integrate
from host.models.dynamic.characterisation import characterise
from host.models.dynamic.model import DynamicModel
from host.worlds import kernel, lab, session
from host.worlds.world import P_ATM_PA

PATH_ROWS = "trial,supply_kpa,drop_kpa\n1,100,45.0\n1,200,90.5\n2,100,44.6\n2,200,89.9\n"


def _series_column(model: DynamicModel, monkeypatch: pytest.MonkeyPatch) -> np.ndarray:
    """The kernel's series-area input of every run the model simulates at its start."""
    seen: list[np.ndarray] = []
    real = integrate.simulate

    def spy(glob, runs, *args, **kwargs):
        seen.append(np.array(runs[:, integrate.col("series_area_m2")]))
        return real(glob, runs, *args, **kwargs)

    monkeypatch.setattr(integrate, "simulate", spy)
    model.predict(model.start())
    return np.concatenate(seen)


def test_the_measured_path_is_in_series_with_every_run(tmp_path: Path, monkeypatch) -> None:
    ds = build_dataset(tmp_path / "ds")
    plain = DynamicModel(characterise(load_dataset(ds)))
    assert plain.characterisation.exhaust is None
    assert np.all(_series_column(plain, monkeypatch) == 0.0)  # no path: the device alone

    (ds / "exhaust_drop.csv").write_text(PATH_ROWS)
    model = DynamicModel(characterise(load_dataset(ds)))
    area = model.exhaust_path_area_m2(model.start())
    assert area is not None and 1e-7 < area < 1e-4
    series = _series_column(model, monkeypatch)
    assert series.size > 0
    assert series == pytest.approx(np.full(series.size, area), rel=1e-12)
    # a path that drops less (more open) is a larger area
    opener = {"45.0": "30.0", "90.5": "60.0", "44.6": "29.8", "89.9": "59.7"}
    text = PATH_ROWS
    for old, new in opener.items():
        text = text.replace(old, new)
    (ds / "exhaust_drop.csv").write_text(text)
    wider = DynamicModel(characterise(load_dataset(ds)))
    assert wider.exhaust_path_area_m2(wider.start()) > area


def test_a_path_test_without_a_usable_point_is_named(tmp_path: Path) -> None:
    ds = build_dataset(tmp_path / "ds")
    (ds / "exhaust_drop.csv").write_text("trial,supply_kpa,drop_kpa\n1,100,100\n1,200,200\n")
    with pytest.raises(InputError) as info:
        characterise(load_dataset(ds))
    assert "exhaust_drop.csv" in str(info.value) and "exhaust path" in str(info.value)


@pytest.mark.parametrize("seed", [1, 53892, 990128])
def test_a_world_drops_across_its_plumbing_like_one_orifice_of_it(seed: int) -> None:
    """The world's path test (every element a nozzle, steady, the same flow through each)
    loses more than its narrowest element alone would, and about what one orifice of the
    elements' series area (1/A^2 = sum 1/A_k^2) loses."""
    d = lab.draw_real_world(seed)
    w, pn = d.world, d.world.pneumatics
    elements = [pn.join1_area_m2, pn.port_area_m2] + ([pn.join2_area_m2] if pn.nodes == 3 else [])
    supply = np.array([50e3, 150e3, 250e3]) + P_ATM_PA
    path = kernel.path_drop(d.kw, supply, w.supply.fixture_area_m2)

    def one(area: float) -> np.ndarray:
        rows = session._device_rows(supply.size, device_area=area, device_sharp=0.0)
        return kernel.steady_drop(d.kw, rows, supply, w.supply.fixture_area_m2)

    narrowest = one(min(elements))
    series = one(1.0 / math.sqrt(sum(a**-2 for a in elements)))
    assert np.all(path > narrowest)
    assert path == pytest.approx(series, rel=0.15)
    assert np.all(np.diff(path) > 0)  # more supply, more drop


def test_the_path_test_holds_the_plumbing_not_a_later_restriction(tmp_path: Path) -> None:
    """A hidden exhaust restriction (a muffler fitted after the rig was characterised)
    leaves the path test as it was; a lab that does not test its path writes no file."""
    null = lab.simulate_world(5, trials=1)
    blocked = lab.simulate_world(5, {"exhaust_restriction": 0.08}, trials=1)
    for key in ("trial", "supply_kpa", "drop_kpa"):
        assert np.array_equal(null.tables["exhaust_drop"][key], blocked.tables["exhaust_drop"][key])
    lab.generate(tmp_path / "none", seed=5, trials=1, exhaust_path=False)
    assert not (tmp_path / "none" / "exhaust_drop.csv").exists()
    assert load_dataset(tmp_path / "none").exhaust_drop is None


def test_the_bench_cli_leaves_the_path_test_out_only_for_a_world(tmp_path: Path, capsys) -> None:
    from host.cli import main

    assert main(["bench", str(tmp_path / "w"), "--world", "random", "--seed", "5",
                 "--trials", "1", "--quiet", "--no-exhaust-drop"]) == 0  # fmt: skip
    assert not (tmp_path / "w" / "exhaust_drop.csv").exists()
    assert "--no-exhaust-drop" in (tmp_path / "w" / "README.md").read_text()  # regenerates it
    capsys.readouterr()
    assert main(["bench", str(tmp_path / "p"), "--no-exhaust-drop", "--quiet"]) == 2
    assert "--no-exhaust-drop" in capsys.readouterr().err
    assert not (tmp_path / "p").exists()


def test_calibration_statistics_report_the_path_only_when_measured(tmp_path: Path) -> None:
    from host.models.dynamic.plugin import fit

    ds = build_dataset(tmp_path / "ds")
    assert "exhaust_path_area_mm2" not in fit(load_dataset(ds)).statistics
    (ds / "exhaust_drop.csv").write_text(PATH_ROWS)
    measured = fit(load_dataset(ds))
    area_mm2 = measured.statistics["exhaust_path_area_mm2"]
    fitted = measured.details["fit"]
    assert area_mm2 == pytest.approx(1e6 * fitted.model.exhaust_path_area_m2(fitted.theta))
    assert 0.1 < area_mm2 < 100.0
