"""Distributed-study benchmark: one bifurcation sweep locally and on a local Ray instance of 1 and 2 CPUs.

Run ``python -m benchmarks.bench_distributed [--quick]`` (needs ``pip install "ecvt-gym[distributed]"``).
Measures, on this machine:

* the sweep on the local backend (this process, Numba threads on every core) - the reference;
* the same sweep on ``RayBackend`` with a Ray instance of 1 CPU and of 2 CPUs (one task per chunk of whole
  branches, one Numba thread each), after one small warm-up study that starts the workers, imports the
  package and loads the Numba cache in them (its time is reported apart: the one-time start-up);
* the per-chunk overhead of a Ray study: ``map_chunks`` of trivial chunks (submission, scheduling, result
  transfer), per chunk.

Every run returns the local numbers exactly (checked here too), so only the time differs.
"""

from __future__ import annotations

import time

import numpy as np

from ecvt_gym.analysis import bifurcation_sweep
from ecvt_gym.distributed import RayBackend, map_chunks, ray_available
from ecvt_gym.dynamics import GearDynamics

from ._common import Measure, load_average, run_script

SECTION = "distributed"


def _sweep(n_transient: int, backend=None):
    # independent points (no continuation): 8 groups of points, the chunks of the Ray study
    return bifurcation_sweep(
        np.linspace(3000.0, 12000.0, 16),
        torque_nm=60.0,
        n_transient=n_transient,
        n_record=64,
        continuation=False,
        progress=False,
        model=GearDynamics(),
        backend=backend,
    )


def _identity(chunk: int) -> int:
    return chunk


def run(quick: bool = False) -> list[Measure]:
    if not ray_available():
        return [
            Measure(
                SECTION,
                "skipped",
                float("nan"),
                "",
                note='Ray is not installed: pip install "ecvt-gym[distributed]"',
            )
        ]
    import ray

    n_transient = 100 if quick else 6000
    n_trivial = 20 if quick else 200
    out: list[Measure] = []
    _sweep(0)  # compile in the driver first
    load = load_average()[0]
    t0 = time.perf_counter()
    local = _sweep(n_transient)
    t_local = time.perf_counter() - t0
    out.append(
        Measure(
            SECTION,
            "sweep, local backend (2 Numba threads)",
            t_local,
            "s",
            note=f"16 independent points, {n_transient} + 64 mesh periods each; load {load:.2f}",
        )
    )
    times = {}
    for cpus in (1, 2):
        ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=False)
        try:
            backend = RayBackend()
            t0 = time.perf_counter()
            _sweep(0, backend)  # starts the workers, imports, loads the Numba cache
            t_start = time.perf_counter() - t0
            load = load_average()[0]
            t0 = time.perf_counter()
            got = _sweep(n_transient, backend)
            times[cpus] = time.perf_counter() - t0
            same = all(
                np.array_equal(getattr(got, a), getattr(local, a), equal_nan=True)
                for a in ("poincare_dte_m", "dte_rms_m", "status", "codes")
            )
            t0 = time.perf_counter()
            map_chunks(_identity, list(range(n_trivial)), backend)
            per_chunk = (time.perf_counter() - t0) / n_trivial
        finally:
            ray.shutdown()
        out.append(
            Measure(
                SECTION,
                f"sweep, Ray backend, {cpus} worker{'s' if cpus > 1 else ''}",
                times[cpus],
                "s",
                reference="local backend",
                ratio=t_local / times[cpus],
                note=(
                    f"ray.init(num_cpus={cpus}); {2 * cpus} chunks of whole branches; numbers identical to "
                    f"the local sweep: {same}; worker start-up (first study, not counted) {t_start:.1f} s; "
                    f"load {load:.2f}"
                ),
            )
        )
        out.append(
            Measure(
                SECTION,
                f"per-chunk overhead, Ray, {cpus} worker{'s' if cpus > 1 else ''}",
                per_chunk * 1e3,
                "ms",
                note=f"map_chunks of {n_trivial} trivial chunks (submit, schedule, fetch), per chunk",
            )
        )
    out.append(
        Measure(
            SECTION,
            "Ray scaling, 2 workers against 1",
            times[1] / times[2],
            "x",
            note="the same sweep, one run each, on this 2-core machine (shared: see the load)",
        )
    )
    return out


if __name__ == "__main__":
    run_script(run, __doc__, "distributed: local against Ray")
