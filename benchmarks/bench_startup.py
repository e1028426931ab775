"""Start-up benchmark: cached start-up (import + first integrated env step), the cold JIT compile, the demo.

Run ``python -m benchmarks.bench_startup [--quick]``.  Each measure is a fresh Python subprocess timed from
outside (interpreter start included), wall time and the child's CPU time:

* cached: ``import ecvt_gym, gymnasium; env = gymnasium.make('ECVTGear-v0'); env.reset(seed=0)``, then
  ``env.step(env.action_space.sample())`` until the first step that integrates the gear
  (``info["gear_integrated"]``; the first steps from standstill are quasi-static), with the Numba cache
  warm (run once before), best of N;
* cold: the same with ``NUMBA_CACHE_DIR`` pointing to an empty temporary folder, so every kernel the
  first integrated step needs is compiled (the cost a user pays once after install or after a kernel
  changes);
* ``ecvt-gym demo`` on an empty cache and then with it filled (skipped with ``--quick``);
* references: ``python -c pass`` (the interpreter alone) and ``import ecvt_gym, gymnasium`` alone.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time

from ._common import REPO_ROOT, Measure, load_average, run_script

SECTION = "startup"
FIRST_STEP = (
    "import ecvt_gym, gymnasium; env = gymnasium.make('ECVTGear-v0'); env.reset(seed=0)\n"
    "while not env.step(env.action_space.sample())[4]['gear_integrated']: pass"
)
IMPORT_ONLY = "import ecvt_gym, gymnasium"


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def time_command(
    argv: list[str], env_overrides: dict[str, str] | None = None, repeats: int = 1
) -> tuple[float, float]:
    """Best wall time and best CPU time (s) of the command ``argv``, run from the repository root."""
    env = dict(os.environ)
    if env_overrides:
        env.update(env_overrides)
    best_wall = best_cpu = float("inf")
    for _ in range(max(1, repeats)):
        t0, c0 = time.perf_counter(), _children_cpu_s()
        subprocess.run(argv, cwd=REPO_ROOT, env=env, check=True, capture_output=True)
        best_wall = min(best_wall, time.perf_counter() - t0)
        best_cpu = min(best_cpu, _children_cpu_s() - c0)
    return best_wall, best_cpu


def time_subprocess(code: str, env_overrides: dict[str, str] | None = None, repeats: int = 1) -> float:
    """Best wall time (s) of ``python -c code`` in a fresh interpreter, run from the repository root."""
    return time_command([sys.executable, "-c", code], env_overrides, repeats)[0]


def run(quick: bool = False) -> list[Measure]:
    """All start-up measures (``quick``: one repeat; the cold compile still runs once)."""
    repeats = 1 if quick else 5
    out: list[Measure] = []
    time_subprocess(FIRST_STEP)  # fill the cache (no-op when it is already warm)
    load = load_average()[0]
    t_python = time_subprocess("pass", repeats=repeats)
    t_import = time_subprocess(IMPORT_ONLY, repeats=repeats)
    t_cached = time_subprocess(FIRST_STEP, repeats=repeats)
    why = ""
    if t_cached >= 2.0:
        why = f" Missed by {t_cached - 2.0:.2f} s."
    out.append(
        Measure(
            SECTION,
            "cached start-up: import + make + reset + first integrated step",
            t_cached,
            "s",
            reference=f"interpreter alone {t_python:.2f} s",
            target="< 2 s",
            met=t_cached < 2.0,
            note=(
                f"fresh subprocess, warm Numba cache, best of {repeats}; import ecvt_gym + gymnasium alone "
                f"{t_import:.2f} s, so make + reset + first step {t_cached - t_import:.2f} s; "
                f"load average {load:.2f}.{why}"
            ),
        )
    )
    with tempfile.TemporaryDirectory(prefix="ecvt_bench_numba_cache_") as cache_dir:
        load = load_average()[0]
        t_cold, cpu_cold = time_command(
            [sys.executable, "-c", FIRST_STEP], env_overrides={"NUMBA_CACHE_DIR": cache_dir}
        )
        n_files = sum(len(files) for _, _, files in os.walk(cache_dir))
    out.append(
        Measure(
            SECTION,
            "cold start-up: JIT compile of everything the first integrated step needs (CPU)",
            cpu_cold,
            "s",
            reference=f"cached {t_cached:.2f} s wall",
            target="< 20 s",
            met=cpu_cold < 20.0,
            note=(
                f"NUMBA_CACHE_DIR = empty temporary folder ({n_files} cache files written); wall "
                f"{t_cold:.1f} s; paid once per install or kernel change; load average {load:.2f}"
            ),
        )
    )
    if not quick:
        out.append(_demo_measure())
    return out


def _demo_measure() -> Measure:
    """``ecvt-gym demo`` (default cycle and steps) on an empty Numba cache, then with it filled."""
    with tempfile.TemporaryDirectory(prefix="ecvt_bench_demo_") as tmp:
        demo = [sys.executable, "-m", "ecvt_gym", "demo", "--out", os.path.join(tmp, "out")]
        overrides = {"NUMBA_CACHE_DIR": os.path.join(tmp, "numba_cache"), "MPLBACKEND": "Agg"}
        load = load_average()[0]
        t_cold, cpu_cold = time_command(demo, overrides)
        t_warm, cpu_warm = time_command(demo, overrides)
    return Measure(
        SECTION,
        "ecvt-gym demo on an empty Numba cache (wall)",
        t_cold,
        "s",
        reference=f"cache filled {t_warm:.1f} s",
        ratio=t_cold / t_warm,
        note=f"CPU {cpu_cold:.1f} s cold, {cpu_warm:.1f} s warm; load average {load:.2f}",
    )


if __name__ == "__main__":
    run_script(run, __doc__, "start-up: cached and cold")
