"""The worlds' physics kernel (physics.c): compiled on first use, called through ctypes.

Why C: a world's equations (several gas nodes with their own energy balance, a
viscoelastic and hysteretic latex, a series valve-and-gate exhaust solved for its
intermediate pressure) cost about 250 numpy operations per evaluation; a numpy RK4
step over ~190 runs measured 4.3 ms on the 2-core machine, and the gas network's
equalisation modes (tenths of a millisecond) would need thousands of such steps
per record, ~20 s per world. The kernel integrates each run with an implicit
(Rosenbrock) step instead, so the fast gas modes cost nothing.

Built like the dynamic model's kernel, by :mod:`host.cbuild` (the host's C
compiler, the project's one cache keyed by the source's hash). The parameter layouts are
declared once, in physics.c; :func:`layout` reads their names back and the
Python side fills arrays by name.
"""

from __future__ import annotations

import ctypes
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from host.cbuild import CBuildError, build

_SOURCE = Path(__file__).with_name("physics.c")
SAMPLE_COLUMNS = ("t_s", "x_m", "v_m_s", "tube_gauge_pa")
"""What each stored integration step holds (physics.c: SAMPLE)."""


@cache
def _library() -> ctypes.CDLL:
    try:
        flags = ("-O2", "-shared", "-fPIC")
        lib_path = build("worlds-physics", [_SOURCE], "physics.so", flags=flags, libs=("-lm",))
    except CBuildError as exc:
        raise RuntimeError(f"the foreign worlds need their C physics kernel: {exc}") from None
    lib = ctypes.CDLL(str(lib_path))
    dp, ip = ctypes.POINTER(ctypes.c_double), ctypes.c_int
    for name in ("world_fields", "run_fields", "out_fields"):
        getattr(lib, name).restype = ctypes.c_char_p
        getattr(lib, name).argtypes = []
    lib.simulate.argtypes = [dp, dp, ip, ip, dp, dp]
    lib.simulate.restype = ip
    lib.static_sweep.argtypes = [dp, dp, dp, dp, ip, dp, dp]
    lib.static_sweep.restype = None
    lib.primed.argtypes = [dp, ip, dp, dp, dp, dp, dp, dp, dp, dp, dp, dp, dp]
    lib.primed.restype = None
    lib.pull_at.argtypes = [dp, ip, dp, dp, ctypes.c_double, dp]
    lib.pull_at.restype = None
    lib.steady_drop.argtypes = [dp, dp, ip, dp, ctypes.c_double, dp]
    lib.steady_drop.restype = None
    lib.path_drop.argtypes = [dp, ip, dp, ctypes.c_double, dp]
    lib.path_drop.restype = None
    lib.exhaust_flow.argtypes = [dp, dp, ctypes.c_double, ctypes.c_double, ctypes.c_double, dp]
    lib.exhaust_flow.restype = ctypes.c_double
    return lib


@dataclass(frozen=True)
class Layout:
    world: tuple[str, ...]
    run: tuple[str, ...]
    out: tuple[str, ...]


@cache
def layout() -> Layout:
    """The field names of the kernel's world, run and output arrays, in order."""
    lib = _library()

    def names(fn: str) -> tuple[str, ...]:
        raw = getattr(lib, fn)().decode("ascii")
        return tuple(n.lower() for n in raw.split(",") if n)

    return Layout(names("world_fields"), names("run_fields"), names("out_fields"))


def _ptr(a: np.ndarray) -> ctypes._Pointer:
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


def world_array(values: Mapping[str, float]) -> np.ndarray:
    """The kernel's world array from a name -> value mapping (every field required)."""
    names = layout().world
    missing = [n for n in names if n not in values]
    extra = [n for n in values if n not in names]
    if missing or extra:
        raise KeyError(f"world fields: missing {missing}, unknown {extra}")
    return np.array([float(values[n]) for n in names])


def run_matrix(rows: Mapping[str, np.ndarray | float], n: int) -> np.ndarray:
    """(n, run fields) from name -> per-run values; absent fields are 0."""
    names = layout().run
    unknown = [k for k in rows if k not in names]
    if unknown:
        raise KeyError(f"unknown run fields {unknown}")
    m = np.zeros((n, len(names)))
    for j, name in enumerate(names):
        if name in rows:
            m[:, j] = np.broadcast_to(np.asarray(rows[name], dtype=float), (n,))
    return m


@dataclass
class Simulation:
    """Per-run results of :func:`simulate`."""

    out: dict[str, np.ndarray]  # output field -> (n,)
    samples: list[np.ndarray]  # per run: (n_samples, 4) = t, x, v, tube gauge p

    def trace(self, k: int) -> dict[str, np.ndarray]:
        s = self.samples[k]
        return {name: s[:, j] for j, name in enumerate(SAMPLE_COLUMNS)}


def simulate(world: np.ndarray, runs: np.ndarray, max_samples: int = 12000) -> Simulation:
    """Integrate every row of ``runs`` (from :func:`run_matrix`) from its primed state."""
    lib = _library()
    runs = np.ascontiguousarray(runs, dtype=float)
    n = runs.shape[0]
    lay = layout()
    buf = np.zeros((n, max_samples, len(SAMPLE_COLUMNS)))
    out = np.zeros((n, len(lay.out)))
    failed = lib.simulate(_ptr(world), _ptr(runs), n, max_samples, _ptr(buf), _ptr(out))
    res = {name: out[:, j].copy() for j, name in enumerate(lay.out)}
    if failed:
        bad = np.flatnonzero(res["status"] != 0)
        raise RuntimeError(
            f"worlds kernel: {failed} run(s) failed (rows {bad[:8].tolist()}, "
            f"status {res['status'][bad[:8]].tolist()}; 2 = sample buffer full, 3 = step underflow)"
        )
    counts = res["n_samples"].astype(int)
    return Simulation(res, [buf[k, : counts[k]].copy() for k in range(n)])


def static_sweep(
    world: np.ndarray,
    pressure_pa: np.ndarray,
    ramp_s: np.ndarray,
    dwell_s: np.ndarray,
    state: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Quasi-static readings of the held-pressure test; state = (x, q1, q2, z, w_max)."""
    lib = _library()
    p, r, d = (np.ascontiguousarray(a, dtype=float) for a in (pressure_pa, ramp_s, dwell_s))
    st = np.array(state, dtype=float)
    x = np.zeros(p.size)
    lib.static_sweep(_ptr(world), _ptr(p), _ptr(r), _ptr(d), p.size, _ptr(st), _ptr(x))
    return x, st


def primed(world: np.ndarray, **per_run: np.ndarray) -> dict[str, np.ndarray]:
    """Primed rest states (physics.c: primed); returns x0, q1, q2, energy per run."""
    lib = _library()
    keys = ("p0_gauge", "launch", "hold", "relax1", "relax2", "damage", "w_max")
    n = np.asarray(per_run["p0_gauge"]).size
    ins = [np.ascontiguousarray(np.broadcast_to(per_run[k], (n,)), dtype=float) for k in keys]
    outs = [np.zeros(n) for _ in range(4)]
    lib.primed(_ptr(world), n, *(_ptr(a) for a in ins), *(_ptr(a) for a in outs))
    return dict(zip(("x0", "q1", "q2", "energy"), outs, strict=True))


def pull(world: np.ndarray, x_m: np.ndarray, z: np.ndarray | float, w_max: float) -> np.ndarray:
    """The tube's pull (no Prony branch) at extensions x with internal-friction state z."""
    lib = _library()
    x = np.ascontiguousarray(x_m, dtype=float)
    zz = np.ascontiguousarray(np.broadcast_to(z, x.shape), dtype=float)
    out = np.zeros(x.size)
    lib.pull_at(_ptr(world), x.size, _ptr(x), _ptr(zz), float(w_max), _ptr(out))
    return out


def steady_drop(
    world: np.ndarray, devices: np.ndarray, supply_abs_pa: np.ndarray, fixture_area_m2: float
) -> np.ndarray:
    """Steady pressure drop across each device row (run matrix) at its supply."""
    lib = _library()
    dev = np.ascontiguousarray(devices, dtype=float)
    sup = np.ascontiguousarray(supply_abs_pa, dtype=float)
    out = np.zeros(sup.size)
    lib.steady_drop(_ptr(world), _ptr(dev), sup.size, _ptr(sup), float(fixture_area_m2), _ptr(out))
    return out


def path_drop(world: np.ndarray, supply_abs_pa: np.ndarray, fixture_area_m2: float) -> np.ndarray:
    """Steady pressure drop across the exhaust path (end fitting, joint, open valve port;
    the gate taken off) at each supply, the fixture's outlet downstream (physics.c)."""
    lib = _library()
    sup = np.ascontiguousarray(supply_abs_pa, dtype=float)
    out = np.zeros(sup.size)
    lib.path_drop(_ptr(world), sup.size, _ptr(sup), float(fixture_area_m2), _ptr(out))
    return out


def exhaust_flow(
    world: np.ndarray, device: np.ndarray, p_up_pa: float, t_up_k: float, p_down_pa: float
) -> tuple[float, float]:
    """(mass flow, intermediate pressure) of the open valve port + device in series."""
    lib = _library()
    dev = np.ascontiguousarray(device, dtype=float)
    pc = np.zeros(1)
    m = lib.exhaust_flow(_ptr(world), _ptr(dev), p_up_pa, t_up_k, p_down_pa, _ptr(pc))
    return float(m), float(pc[0])
