"""Gear windows as jobs: one environment step's compiled integration, and running several at once.

``ECVTGearEnv.step_begin`` returns the step's gear window as a :class:`WindowJob` (the arguments of the
compiled stretch kernel, ready to run).  :func:`run_window_jobs` integrates the jobs of several environments
in one compiled call that spreads them over the cores (Numba ``prange``; the threads spin briefly between
calls, so a vector env pays no thread wake-up per step).  The results are those of ``job.run()`` one after
the other, bit for bit: each job writes only into its own arrays.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["WindowJob", "run_window_jobs"]

# positions of the kernel's arguments (``integrate_stretch``), by kind
_ARRAY_ARGS = (0, 6, 7, 8, 9, 10, 14, 15, 16, 17)
_FLOAT_ARGS = (1, 2, 13)
_INT_ARGS = (3, 4, 5, 11)
_BOOL_ARGS = (12,)
_N_ARGS = 18


_kernels_module: Any = None


def _dynamics_kernels() -> Any:
    """``ecvt_gym.dynamics._kernels``, imported on first use (the package's start-up time) and kept."""
    global _kernels_module
    if _kernels_module is None:
        from ecvt_gym.dynamics import _kernels

        _kernels_module = _kernels
    return _kernels_module


class WindowJob:
    """A gear window's compiled integration, ready to run: ``run()`` calls the kernel, ``status`` its result.

    ``args`` are the arguments of ``ecvt_gym.dynamics._kernels.integrate_stretch`` (the kernel a job runs,
    alone or batched by :func:`run_window_jobs`); a job writes only into its own arrays (the carried state,
    the statistics, the Poincare section, the trajectory).
    """

    __slots__ = ("args", "status")

    def __init__(self, *args: Any) -> None:
        self.args = args
        self.status: int | None = None

    def run(self) -> None:
        """Integrate the window (once; a second call does nothing)."""
        if self.status is None:
            self.status = int(_dynamics_kernels().integrate_stretch(*self.args))


def _array_kind(a: np.ndarray) -> tuple:
    return a.dtype, a.ndim, a.flags.c_contiguous, a.flags.writeable


def run_window_jobs(jobs: Sequence[WindowJob], n_slots: int | None = None) -> None:
    """Run the jobs that have not run, together, in one compiled call over the cores.

    :param jobs: the windows (of different environments: no two jobs may share an output array).
    :param n_slots: pad the call to this many entries (at least ``len(jobs)``), so that a vector env of
        ``n`` environments compiles the batched kernel once, for ``n``, whatever number of its windows is
        quasi-static in a step; default ``len(jobs)``.
    Jobs whose arrays differ in kind from the first job's (dtype, dimensions, layout, writability: the
    batched call needs one type per argument) run one after the other instead.
    """
    todo = [job for job in jobs if job.status is None]
    if not todo:
        return
    if len(todo) == 1:
        todo[0].run()
        return
    kinds = [_array_kind(todo[0].args[i]) for i in _ARRAY_ARGS]
    batch = [todo[0]]
    for job in todo[1:]:
        if all(_array_kind(job.args[i]) == kind for i, kind in zip(_ARRAY_ARGS, kinds, strict=True)):
            batch.append(job)
        else:
            job.run()
    n = max(len(batch), n_slots or 0)
    # the compiled loop hands each thread a contiguous block of slots: spread the jobs evenly over the slots
    # (the others hold inactive copies of the first job, never integrated), so that padding does not pile
    # every job onto the first threads
    slots = [(k * n) // len(batch) for k in range(len(batch))]
    padded = [batch[0]] * n
    active = np.zeros(n, dtype=np.bool_)
    for slot, job in zip(slots, batch, strict=True):
        padded[slot] = job
        active[slot] = True
    columns = list(zip(*(job.args for job in padded), strict=True))
    packed: list[Any] = [None] * _N_ARGS
    for i in _ARRAY_ARGS:
        packed[i] = columns[i]
    for i in _FLOAT_ARGS:
        packed[i] = np.array(columns[i], dtype=np.float64)
    for i in _INT_ARGS:
        packed[i] = np.array(columns[i], dtype=np.int64)
    for i in _BOOL_ARGS:
        packed[i] = np.array(columns[i], dtype=np.bool_)
    status = np.zeros(n, dtype=np.int64)
    _dynamics_kernels().integrate_stretches(active, *packed, status)
    codes = status.tolist()
    for slot, job in zip(slots, batch, strict=True):
        job.status = int(codes[slot])
