"""Run the dynamic model's integrator: a small C kernel compiled on first use.

Why C: diagnosis refits the model dozens of times (one fit per candidate cause,
plus held-out folds), and a numpy loop of a few thousand RK4 steps is dominated
by per-call overhead (~1 s per simulation of the protocol). The kernel
(kernel.c, ~100 lines, no dependencies beyond libm) is compiled with the host's
C compiler on first use (:mod:`host.cbuild`, cached by its hash), then loaded with
ctypes (standard library). The equations are documented in kernel.c and
docs/DYNAMIC_MODEL.md.
"""

from __future__ import annotations

import ctypes
import os
import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from host.cbuild import CBuildError, build
from host.constants import (
    CRITICAL_PRESSURE_RATIO,
    G_M_PER_S2,
    GAMMA_AIR,
    P_ATM_PA,
    R_AIR_J_PER_KG_K,
    T_AMBIENT_K,
)
from host.jobs import in_worker

RUN_FIELDS = (
    "x0_m",
    "p0_abs_pa",
    "area_m2",
    "series_area_m2",
    "leak_m2_per_pa",
    "delay_s",
    "open_s",
    "stiffness_scale",
    "mass_attached_kg",
    "mass_free_kg",
    "load_attached_n",
    "load_free_n",
    "launch",
    "rho_ref_kg_m3",
    "t_end_s",
)
"""Per-run inputs in the kernel's order (kernel.c reads ``rp[0..14]``; t_end 0 = full)."""
N_RUN = 24  # row stride, matches NP in kernel.c (spare slots for later fields)

LINEAR_RATIO = 0.97
"""Pressure ratio above which the nozzle law is replaced by its secant.

The square-root law has an infinite slope at equal pressures, which would force
a tiny explicit step; the secant changes the flow only within 3 kPa of
atmosphere, where the pressure force on the bore is below 0.2 N.
"""

_SOURCE = Path(__file__).with_name("kernel.c")
_LIB: ctypes.CDLL | None = None


def _library() -> ctypes.CDLL:
    """Compile (once per source version, :mod:`host.cbuild`) and load the kernel."""
    global _LIB
    if _LIB is not None:
        return _LIB
    try:
        flags = ("-O2", "-shared", "-fPIC")
        lib_path = build("dynamic-kernel", [_SOURCE], "kernel.so", flags=flags, libs=("-lm",))
    except CBuildError as exc:
        raise RuntimeError(f"the dynamic model needs its C kernel: {exc}") from None
    lib = ctypes.CDLL(str(lib_path))
    dp = ctypes.POINTER(ctypes.c_double)
    lib.simulate.argtypes = [
        dp,
        dp,
        dp,
        ctypes.c_int,
        ctypes.c_double,
        ctypes.c_int,
        ctypes.c_int,
        dp,
        dp,
    ]
    lib.simulate.restype = ctypes.c_int
    _LIB = lib
    return lib


@dataclass(frozen=True)
class Globals:
    """Parameters shared by every run of one simulation (SI)."""

    bore_area_m2: float
    rest_length_m: float
    dead_volume_m3: float
    polytropic_index: float
    viscous_n_s_per_m: float
    coulomb_n: float
    buckle_n_per_m: float
    travel_ratio: float
    elastic_x_min_m: float
    elastic_dx_m: float
    elastic_force_n: np.ndarray
    fold_limit_m: float = -1.0
    contact_n_per_m: float = 5.0e4
    contact_damping_n_s_per_m: float = 0.0
    coulomb_smoothing_m_per_s: float = 0.01
    buckled_damping_n_s_per_m: float = 0.0
    """Viscous loss of the wall while it is folded past rest length (0: none)."""


@dataclass(frozen=True)
class SimResult:
    """x traces on the output grid and launch events, one column/row per run."""

    t_s: np.ndarray  # (n_out,)
    x_m: np.ndarray  # (n_out, n_runs)
    separated: np.ndarray  # bool (n_runs,)
    x_sep_m: np.ndarray
    v_sep_up_m_s: np.ndarray
    x_final_m: np.ndarray
    ok: bool

    def height_m(self, travel_ratio: float) -> np.ndarray:
        """Flight height above the plate's final position (DATASET.md, eq. 3's form)."""
        h = self.v_sep_up_m_s**2 / (2 * G_M_PER_S2) - travel_ratio * (self.x_sep_m - self.x_final_m)
        return np.where(self.separated, h, 0.0)


MAX_KERNEL_THREADS = 4
"""Threads one simulation splits its runs over (a call holds a few dozen runs)."""


KERNEL_THREADS_ENV = "IPAM_KERNEL_THREADS"
"""Set to fix the threads of one simulation (benchmarks/diagnose_speed.py sets 1 for
the previous release's path); results do not depend on it."""


def kernel_threads() -> int:
    """Threads for one simulation: ``$IPAM_KERNEL_THREADS``, else one per CPU up to
    :data:`MAX_KERNEL_THREADS`; one inside a worker process of :mod:`host.jobs`
    (the processes share the CPUs)."""
    if in_worker():
        return 1
    if os.environ.get(KERNEL_THREADS_ENV):
        return max(1, int(os.environ[KERNEL_THREADS_ENV]))
    return max(1, min(os.cpu_count() or 1, MAX_KERNEL_THREADS))


def run_matrix(n_runs: int) -> np.ndarray:
    """A zeroed per-run input matrix; fill columns by :data:`RUN_FIELDS` index."""
    return np.zeros((n_runs, N_RUN))


def col(name: str) -> int:
    return RUN_FIELDS.index(name)


def simulate(
    glob: Globals, runs: np.ndarray, t_end_s: float, dt_s: float, stride: int
) -> SimResult:
    """Integrate every row of ``runs`` from its primed rest state to ``t_end_s``."""
    lib = _library()
    runs = np.ascontiguousarray(runs, dtype=float)
    n_runs = runs.shape[0]
    n_steps = round(t_end_s / dt_s)
    n_steps -= n_steps % stride
    n_out = n_steps // stride + 1
    g = np.array(
        [
            glob.bore_area_m2,
            glob.rest_length_m,
            glob.dead_volume_m3,
            glob.polytropic_index,
            glob.viscous_n_s_per_m,
            glob.coulomb_n,
            glob.coulomb_smoothing_m_per_s,
            glob.buckle_n_per_m,
            P_ATM_PA,
            R_AIR_J_PER_KG_K,
            T_AMBIENT_K,
            GAMMA_AIR,
            CRITICAL_PRESSURE_RATIO,
            LINEAR_RATIO,
            G_M_PER_S2,
            glob.travel_ratio,
            glob.elastic_x_min_m,
            glob.elastic_dx_m,
            float(glob.elastic_force_n.size),
            glob.fold_limit_m,
            glob.contact_n_per_m,
            glob.contact_damping_n_s_per_m,
            glob.buckled_damping_n_s_per_m,
        ]
    )
    force = np.ascontiguousarray(glob.elastic_force_n, dtype=float)
    if force.size < 2:
        raise ValueError("the elastic table needs at least two points")
    x_out = np.zeros((n_out, n_runs))
    ev = np.zeros((n_runs, 4))
    dp = ctypes.POINTER(ctypes.c_double)

    codes = []

    def chunk(rows: np.ndarray | None) -> None:
        """Integrate ``rows`` (None: every run, written straight into the outputs)."""
        whole = rows is None
        sub = runs if whole else np.ascontiguousarray(runs[rows])
        xo = x_out if whole else np.zeros((n_out, sub.shape[0]))
        eo = ev if whole else np.zeros((sub.shape[0], 4))
        rc = lib.simulate(
            g.ctypes.data_as(dp),
            force.ctypes.data_as(dp),
            sub.ctypes.data_as(dp),
            sub.shape[0],
            dt_s,
            n_steps,
            stride,
            xo.ctypes.data_as(dp),
            eo.ctypes.data_as(dp),
        )
        if not whole:
            x_out[:, rows] = xo
            ev[rows] = eo
        codes.append(int(rc))

    # every run is integrated on its own, so the runs can be split between threads
    # (ctypes releases the GIL) with results identical to one call; interleaved
    # rows balance long and short records
    n_threads = min(kernel_threads(), n_runs)
    groups: list[np.ndarray | None] = (
        [None] if n_threads == 1 else [np.arange(k, n_runs, n_threads) for k in range(n_threads)]
    )
    others = [threading.Thread(target=chunk, args=(rows,)) for rows in groups[1:]]
    for t in others:
        t.start()
    if n_runs:
        chunk(groups[0])
    for t in others:
        t.join()
    rc = max(codes, default=0)
    return SimResult(
        t_s=np.arange(n_out) * dt_s * stride,
        x_m=x_out,
        separated=ev[:, 0] > 0.5,
        x_sep_m=ev[:, 1],
        v_sep_up_m_s=ev[:, 2],
        x_final_m=ev[:, 3],
        ok=rc == 0,
    )
