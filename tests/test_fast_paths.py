"""Each faster path of the dynamic fit gives the numbers of the path it replaces, bit for bit.

Issue 18: the frames read off the kernel's grid without one np.interp per trial,
the contraction residuals taken from the concatenated curves in one gather
instead of trial by trial, the run dedupe without np.unique's sort, the kernel's
runs split over threads,
and the independent fits (multistart starts, a round's candidates, a profile's
sides, a whole diagnosis) spread over worker processes. None of them changes
the arithmetic of a single run or a single fit, so each is compared with the
reference path for exact equality, not within a tolerance.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from host.dataset import load_dataset
from host.jobs import cpu_seconds, run_all
from host.models.dynamic import integrate
from host.models.dynamic.characterisation import characterise
from host.models.dynamic.fitting import fit, fit_multistart
from host.models.dynamic.frames import FrameSampler
from host.models.dynamic.model import DynamicModel, _distinct_rows
from host.models.dynamic.residuals import (
    FRAME_STEP,
    Selection,
    Weights,
    contraction_residuals,
    primed_residuals,
    residual_vector,
)


@pytest.fixture(scope="module")
def small(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from host.bench import generate

    out = tmp_path_factory.mktemp("fast") / "small"
    generate(out, preset="paper", effects={}, seed=5, trials=2)
    return out


@pytest.fixture(scope="module")
def small_model(small: Path):
    """The small dataset's model and a prediction of every run at its start."""
    model = DynamicModel(characterise(load_dataset(small)))
    return model, model.predict(model.start())


@given(
    n_grid=st.integers(2, 60),
    dt=st.floats(1e-4, 1e-2),
    times=st.lists(st.lists(st.floats(-0.05, 0.7), min_size=1, max_size=30), max_size=6),
    seed=st.integers(0, 2**31),
)
@settings(max_examples=200, deadline=None)
def test_frame_sampler_is_np_interp(n_grid: int, dt: float, times: list, seed: int) -> None:
    grid = np.arange(n_grid) * dt  # the kernel's grid: k * dt
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n_grid, 4))
    # frames on grid points, past both ends and in between
    arrays = [np.sort(np.r_[t, grid[rng.integers(0, n_grid, 3)]]) for t in times]
    column = rng.integers(0, 4, len(arrays))
    got = FrameSampler.of(arrays, grid).curves(x, column)
    for g, t, c in zip(got, arrays, column, strict=True):
        assert np.array_equal(g, np.interp(t, grid, x[:, c]))


@given(st.integers(1, 8), st.integers(1, 40), st.integers(0, 2**31))
def test_distinct_rows_is_a_dedupe(n_distinct: int, n_rows: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    base = rng.normal(size=(n_distinct, 5))
    mat = base[rng.integers(0, n_distinct, n_rows)]
    uniq, inverse = _distinct_rows(mat)
    assert np.array_equal(uniq[inverse], mat)
    assert uniq.shape[0] == np.unique(mat, axis=0).shape[0]


def test_split_values_are_the_curves() -> None:
    grid = np.arange(40) * 0.01
    times = [np.array([0.0, 0.013, 0.2]), np.array([0.05]), np.array([0.39, 0.5, -0.1, 0.021])]
    sampler = FrameSampler.of(times, grid)
    x = np.random.default_rng(3).normal(size=(40, 3))
    column = np.array([2, 0, 1])
    flat = sampler.values(x, column)
    parts = sampler.split(flat)
    assert [p.size for p in parts] == [3, 1, 4]
    assert all(np.array_equal(p, c) for p, c in zip(parts, sampler.curves(x, column), strict=True))
    assert all(np.shares_memory(p, flat) for p in parts)  # views: nothing copied


def _trialwise_residuals(model: DynamicModel, pred, w: Weights, sel: Selection) -> np.ndarray:
    """The residual vector the slow way: the contraction block and the primed means
    trial by trial (the prediction without its concatenated curves)."""
    return residual_vector(model, replace(pred, contraction_flat_m=None), w, sel)


@given(mask_seed=st.integers(0, 2**31))
@settings(max_examples=25, deadline=None)
def test_gathered_residuals_are_the_trialwise_ones(small_model, mask_seed: int) -> None:
    """Every contraction selection (a cross-validation fold, a stage without some
    trials) gives the trial-by-trial residuals bit for bit."""
    model, pred = small_model
    rng = np.random.default_rng(mask_seed)
    n_trials = len(pred.contraction_m)
    sel = Selection(rng.random(n_trials) < 0.6, rng.random(model.runs.n_launch) < 0.8)
    w = Weights.start()
    assert pred.contraction_flat_m is not None
    fast = residual_vector(model, pred, w, sel)
    assert np.array_equal(fast, _trialwise_residuals(model, pred, w, sel))
    # and the blocks themselves, against their definitions
    rc = contraction_residuals(model, pred)
    want = np.concatenate(
        [r[::FRAME_STEP] * w.contraction_per_m for r, k in zip(rc, sel.trials, strict=True) if k]
        or [np.zeros(0)]
    )
    assert np.array_equal(fast[: want.size], want)
    slow = replace(pred, contraction_flat_m=None)
    assert np.array_equal(primed_residuals(model, pred), primed_residuals(model, slow))


def test_a_partial_prediction_has_no_concatenated_curves(small_model) -> None:
    """A Jacobian column over some runs takes the others from its base: its curves are not
    one array, and the residuals fall back to trial by trial."""
    model, pred = small_model
    only = np.zeros(model.runs.size, bool)
    only[0] = True
    part = model.predict(pred.theta, only=only, base=pred)
    assert part.contraction_flat_m is None
    sel = Selection.all(model)
    assert np.array_equal(
        residual_vector(model, part, Weights.start(), sel),
        residual_vector(model, pred, Weights.start(), sel),
    )


def test_kernel_threads_do_not_change_a_simulation(small: Path, monkeypatch) -> None:
    model = DynamicModel(characterise(load_dataset(small)))
    theta = model.start()
    monkeypatch.setenv(integrate.KERNEL_THREADS_ENV, "1")
    one = model.predict(theta)
    monkeypatch.setenv(integrate.KERNEL_THREADS_ENV, "3")
    three = model.predict(theta)
    pairs = zip(one.contraction_m, three.contraction_m, strict=True)
    assert all(np.array_equal(a, b) for a, b in pairs)
    assert np.array_equal(one.height_m, three.height_m)
    assert np.array_equal(one.launch_x0_m, three.launch_x0_m)


def _square(x: float) -> float:
    return x * x


def test_run_all_keeps_task_order_and_raises() -> None:
    tasks = [(_square, (float(i),), {}) for i in range(7)]
    assert run_all(tasks, 1) == run_all(tasks, 3) == [float(i * i) for i in range(7)]
    with pytest.raises(TypeError):
        run_all([(_square, ("a",), {}), (_square, (2.0,), {})], 2)


def _burn(cpu_s: float) -> float:
    """Spend ``cpu_s`` of this process's own CPU time (not wall time)."""
    import time

    start = time.process_time()
    while time.process_time() - start < cpu_s:
        pass
    return time.process_time() - start


def test_cpu_seconds_counts_the_workers() -> None:
    """The CPU a diagnosis prints includes its workers' (reaped by run_all)."""
    before = cpu_seconds()
    spent = run_all([(_burn, (0.15,), {}), (_burn, (0.15,), {})], 2)
    assert cpu_seconds() - before >= 0.95 * sum(spent)


def _same_fit(a, b) -> None:
    assert np.array_equal(a.theta, b.theta)
    assert a.cost == b.cost
    assert np.array_equal(a.jac_fit, b.jac_fit)
    assert a.multistart == b.multistart


@pytest.mark.slow
def test_a_multistart_fit_does_not_depend_on_its_worker_processes(small: Path) -> None:
    model = DynamicModel(characterise(load_dataset(small)))
    _same_fit(fit_multistart(model, jobs=1), fit_multistart(model, jobs=2))
    # and a worker computes what this process computes
    (remote,) = run_all([(fit, (model,), {"max_nfev": 5}), (fit, (model,), {"max_nfev": 5})], 2)[:1]
    _same_fit(remote, fit(model, max_nfev=5))


@pytest.mark.slow
def test_a_diagnosis_does_not_depend_on_its_worker_processes(tmp_path: Path) -> None:
    """One round over two candidates on a dataset with a clear valve delay, so that the
    accepted cause's profile (its two sides in parallel) is in the document too: the
    whole document is the same with one process and with two."""
    from host.bench import generate
    from host.diagnose.run import diagnose

    generate(tmp_path / "delay", preset="paper", effects={"valve_delay": 14.5}, seed=5, trials=2)
    ds = load_dataset(tmp_path / "delay")
    kw = {"candidates": ("rack_drift", "valve_delay"), "max_causes": 1}
    serial = diagnose(ds, jobs=1, **kw).doc
    parallel = diagnose(ds, jobs=2, **kw).doc
    for doc in (serial, parallel):  # the clocks are the only fields allowed to differ
        doc.pop("wall_time_s")
        doc.pop("cpu_time_s")
    assert serial["accepted"] == ["valve_delay"]
    assert serial == parallel
