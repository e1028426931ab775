"""Sweep benchmark: bifurcation-sweep throughput on 1 and 2 threads, and the paper-scale diagram.

Run ``python -m benchmarks.bench_sweep [--quick]``.  Measures:

* throughput (RK4 steps per second and points per second) of :func:`ecvt_gym.analysis.bifurcation_sweep`
  with ``n_threads=1`` and ``n_threads=2`` on the same sweep, best of N, for the default split of a
  one-direction sweep (two contiguous segments of about equal work) and for ``direction="both"`` (the
  two directions in parallel); the speed-up, and the speed-up the split allows at most (total work /
  largest branch's work, counted in RK4 steps);
* the wall time of the paper-scale diagram: 400 speeds 2000-16000 rpm, 400 transient + 200 recorded mesh
  periods, default steps per period, all threads, classification included.

The machine is shared: the load average is recorded beside every measure.
"""

from __future__ import annotations

import math
import os
import time

import numba
import numpy as np

from ecvt_gym.analysis import bifurcation_sweep
from ecvt_gym.dynamics import GearDynamics

from ._common import Measure, load_average, run_script

SECTION = "sweep"
PAPER_SPEEDS_RPM = (2000.0, 16000.0)
PAPER_N_SPEEDS = 400
PAPER_N_TRANSIENT = 400
PAPER_N_RECORD = 200
#: the paper's low torque: nT and chaotic windows, the most contact events (the costliest case)
PAPER_TORQUE_NM = 10.0


def work_steps(model: GearDynamics, speeds_rpm: np.ndarray, n_periods: int) -> np.ndarray:
    """RK4 steps of each sweep point (the model's steps per period times the periods)."""
    return np.array([model.steps_for_speed(float(s)) * n_periods for s in speeds_rpm], dtype=np.float64)


def split_speedup_bound(work: np.ndarray, n_segments: int) -> float:
    """Largest speed-up on ``n_segments`` threads of the split ``bifurcation_sweep`` makes of one direction.

    The sweep cuts a direction into contiguous pieces of about equal work
    (``ecvt_gym.analysis.sweep._split_by_work``; equal point counts before commit 52536c7); with one thread
    per piece the piece with the most RK4 steps rules.

    :param work: RK4 steps per point, in ascending speed order.
    """
    try:
        from ecvt_gym.analysis.sweep import _split_by_work
    except ImportError:  # an older sweep: equal point counts
        pieces = np.array_split(np.arange(work.size), n_segments)
    else:
        pieces = _split_by_work(np.arange(work.size), work, n_segments)
    return float(np.sum(work)) / max(float(np.sum(work[p])) for p in pieces)


def thread_cpu_seconds() -> dict[int, float]:
    """CPU time (user + system, s) of every thread of this process, from /proc/self/task (Linux)."""
    out: dict[int, float] = {}
    tick = os.sysconf("SC_CLK_TCK")
    try:
        tids = os.listdir("/proc/self/task")
    except OSError:
        return out
    for tid in tids:
        try:
            with open(f"/proc/self/task/{tid}/stat", encoding="ascii") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        out[int(tid)] = (int(fields[11]) + int(fields[12])) / tick  # utime, stime (fields 14, 15 of stat)
    return out


def _time_sweep(
    speeds: np.ndarray, n_threads: int, repeats: int, **kwargs
) -> tuple[float, float, float, float]:
    """Best wall time, load, and the total and the largest per-thread CPU time of that best run."""
    best = float("inf")
    load = load_average()[0]
    cpu_total = cpu_max = float("nan")
    for _ in range(repeats):
        load = min(load, load_average()[0])
        before = thread_cpu_seconds()
        t0 = time.perf_counter()
        bifurcation_sweep(speeds, progress=False, n_threads=n_threads, **kwargs)
        elapsed = time.perf_counter() - t0
        after = thread_cpu_seconds()
        if elapsed < best:
            best = elapsed
            deltas = [after[t] - before.get(t, 0.0) for t in after]
            cpu_total, cpu_max = float(sum(deltas)), float(max(deltas, default=float("nan")))
    return best, load, cpu_total, cpu_max


def run(quick: bool = False) -> list[Measure]:
    """All sweep measures (``quick``: a small sweep and a reduced 'paper-scale' run)."""
    model = GearDynamics()
    n_speeds = 12 if quick else 200
    n_transient, n_record = (20, 10) if quick else (400, 200)
    repeats = 1 if quick else 3
    speeds = np.linspace(*PAPER_SPEEDS_RPM, n_speeds)
    torque = 100.0
    work = work_steps(model, speeds, n_transient + n_record)
    total = float(np.sum(work))
    bifurcation_sweep(speeds[:2], torque, n_transient=2, n_record=8, progress=False)  # compile / load cache
    out: list[Measure] = []
    layer = numba.threading_layer()
    max_threads = numba.config.NUMBA_NUM_THREADS
    if max_threads < 2:
        out.append(
            Measure(SECTION, "sweep speed-up", float("nan"), "", note=f"only {max_threads} Numba thread here")
        )
    for direction, work_total in (("up", total), ("both", 2.0 * total)):
        times: dict[tuple[int, bool], float] = {}
        loads: dict[tuple[int, bool], float] = {}
        cpu: dict[tuple[int, bool], tuple[float, float]] = {}
        for n_threads in (1, 2) if max_threads >= 2 else (1,):
            for classify in (False, True):
                key = (n_threads, classify)
                times[key], loads[key], *cpu[key] = _time_sweep(
                    speeds,
                    n_threads,
                    repeats,
                    torque_nm=torque,
                    direction=direction,
                    n_transient=n_transient,
                    n_record=n_record,
                    classify=classify,
                )
            t_int = times[(n_threads, False)]
            t_all = times[(n_threads, True)]
            out.append(
                Measure(
                    SECTION,
                    f"sweep throughput, {n_threads} thread(s), direction={direction}",
                    work_total / t_int / 1e6,
                    "M RK4 steps/s",
                    note=(
                        f"{n_speeds} speeds x {n_transient}+{n_record} periods at {torque:g} N m: "
                        f"{work_total / 1e6:.2f} M steps in {t_int:.2f} s without classification, "
                        f"{t_all:.2f} s with it "
                        f"({n_speeds * (2 if direction == 'both' else 1) / t_all:.1f} points/s); "
                        f"load average {loads[(n_threads, False)]:.2f}"
                    ),
                )
            )
        if (2, False) in times:
            bound = 2.0 if direction == "both" else split_speedup_bound(work, 2)
            speedup = times[(1, False)] / times[(2, False)]
            speedup_all = times[(1, True)] / times[(2, True)]
            # load-independent: the 1-thread CPU time over the busiest thread's CPU time with 2 threads
            # (the wall time that run would take if each thread had a core to itself); 10 ms tick resolution
            busiest = cpu[(2, False)][1]
            cpu_speedup = cpu[(1, False)][0] / busiest if busiest > 0.0 else float("nan")
            why = ""
            if speedup < 1.8:
                why = (
                    f" The split allows at most {bound:.2f}x: the two contiguous speed segments carry "
                    "unequal work."
                    if bound < 1.8
                    else " The split allows it: the loss is the other load on the shared cores (see the "
                    "per-thread CPU measure below)."
                )
            out.append(
                Measure(
                    SECTION,
                    f"sweep speed-up 1 -> 2 threads, direction={direction}",
                    speedup,
                    "x",
                    reference=f"split bound {bound:.2f}x",
                    target=">= 1.8x on 2 cores",
                    met=speedup >= 1.8,
                    note=(
                        f"wall time, integration only (classify=False), best of {repeats}; with the serial "
                        f"classification {speedup_all:.2f}x; threading layer {layer}, load average "
                        f"{loads[(2, False)]:.2f}.{why}"
                    ),
                )
            )
            out.append(
                Measure(
                    SECTION,
                    f"sweep speed-up with a core per thread, direction={direction}",
                    cpu_speedup,
                    "x",
                    reference=f"split bound {bound:.2f}x",
                    target=">= 1.8x on 2 cores",
                    met=(cpu_speedup >= 1.8) if math.isfinite(cpu_speedup) else None,
                    note=(
                        f"load-independent: CPU time of the 1-thread run {cpu[(1, False)][0]:.2f} s over the "
                        f"busiest thread's CPU time in the 2-thread run {cpu[(2, False)][1]:.2f} s "
                        "(/proc/self/task, 10 ms ticks): the wall-time speed-up when each thread has a core "
                        "to itself, spin-waiting and imbalance included"
                    ),
                )
            )
    # ---- paper scale ---------------------------------------------------------------------------------
    n_paper = 40 if quick else PAPER_N_SPEEDS
    nt_paper, nr_paper = (40, 20) if quick else (PAPER_N_TRANSIENT, PAPER_N_RECORD)
    paper_speeds = np.linspace(*PAPER_SPEEDS_RPM, n_paper)
    paper_work = float(np.sum(work_steps(model, paper_speeds, nt_paper + nr_paper)))
    load = load_average()[0]
    t0 = time.perf_counter()
    result = bifurcation_sweep(
        paper_speeds, PAPER_TORQUE_NM, n_transient=nt_paper, n_record=nr_paper, progress=False
    )
    elapsed = time.perf_counter() - t0
    n_failed = int(np.sum(result.status != 0))
    scale = "" if not quick else " (QUICK: reduced size, not the paper scale)"
    out.append(
        Measure(
            SECTION,
            "paper-scale bifurcation diagram" + (" (quick, reduced)" if quick else ""),
            elapsed,
            "s",
            target="< 30 s on 2 cores" if not quick else "",
            met=(elapsed < 30.0) if not quick else None,
            note=(
                f"{n_paper} speeds {PAPER_SPEEDS_RPM[0]:g}-{PAPER_SPEEDS_RPM[1]:g} rpm at "
                f"{PAPER_TORQUE_NM:g} N m, "
                f"{nt_paper}+{nr_paper} periods, {paper_work / 1e6:.1f} M RK4 steps "
                f"({paper_work / elapsed / 1e6:.2f} M steps/s), direction up, {max_threads} threads, "
                f"classification included, {n_failed} failed points; load average {load:.2f}{scale}"
            ),
        )
    )
    return out


if __name__ == "__main__":
    run_script(run, __doc__, "sweep: threads and the paper-scale diagram")
