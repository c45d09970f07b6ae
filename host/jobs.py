"""Independent tasks on worker processes, results in task order; one job runs them here.

A diagnosis fits a dozen models that do not depend on each other (the starts of
a multistart fit, each round's candidate causes, the two sides of a profile
interval). They run on ``jobs`` worker processes: forked, so a task's arguments
(a fit result, a model) are pickled once and the workers share the parent's
compiled kernel. A task computes exactly what it computes in the parent: the
numerics do not depend on the process (BLAS runs single-threaded, see
:mod:`host`, and the kernel integrates each run on its own), so any ``jobs``
gives bit-identical results, and ``jobs=1`` runs every task in this process, in
order (the reference path).

Inside a worker the tasks run serially (``jobs`` is forced to 1 there), so a
task that itself asks for parallel work does not fork a second level, and the
kernel's own threads stay off (:func:`in_worker`).
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

Task = tuple[Callable[..., Any], tuple[Any, ...], dict[str, Any]]
"""(function, args, kwargs): a module-level function and picklable arguments."""

_IN_WORKER = False


def default_jobs() -> int:
    """Worker processes a command uses unless told otherwise: one per CPU."""
    return max(1, os.cpu_count() or 1)


def in_worker() -> bool:
    """True inside a worker process of :func:`run_all`."""
    return _IN_WORKER


def _mark_worker() -> None:
    global _IN_WORKER
    _IN_WORKER = True


def run_all(tasks: Sequence[Task], jobs: int = 1) -> list[Any]:
    """Every task's result, in the order of ``tasks``.

    ``jobs <= 1``, a single task, or a call from inside a worker runs them here,
    one after the other. Otherwise they are spread over ``min(jobs, len(tasks))``
    forked workers; an exception in a task is raised here.
    """
    if jobs <= 1 or len(tasks) <= 1 or _IN_WORKER:
        return [fn(*args, **kwargs) for fn, args, kwargs in tasks]
    context = multiprocessing.get_context("fork")
    workers = min(jobs, len(tasks))
    with ProcessPoolExecutor(workers, mp_context=context, initializer=_mark_worker) as pool:
        futures = [pool.submit(fn, *args, **kwargs) for fn, args, kwargs in tasks]
        return [f.result() for f in futures]
