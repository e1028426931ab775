"""Start-up benchmark: cached start-up (import + first env step) and the cold JIT compile time.

Run ``python -m benchmarks.bench_startup [--quick]``.  Each measure is a fresh Python subprocess timed from
outside (interpreter start included):

* cached: ``import ecvt_gym, gymnasium; env = gymnasium.make('ECVTGear-v0'); env.reset(seed=0);
  env.step(env.action_space.sample())`` with the Numba cache warm (run once before), best of N;
* cold: the same with ``NUMBA_CACHE_DIR`` pointing to an empty temporary folder, so every kernel the
  first step needs is compiled (the cost a user pays once after install or after a kernel changes);
* references: ``python -c pass`` (the interpreter alone) and ``import ecvt_gym, gymnasium`` alone.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

from ._common import REPO_ROOT, Measure, load_average, run_script

SECTION = "startup"
FIRST_STEP = (
    "import ecvt_gym, gymnasium; env = gymnasium.make('ECVTGear-v0'); env.reset(seed=0); "
    "env.step(env.action_space.sample())"
)
IMPORT_ONLY = "import ecvt_gym, gymnasium"


def time_subprocess(code: str, env_overrides: dict[str, str] | None = None, repeats: int = 1) -> float:
    """Best wall time (s) of ``python -c code`` in a fresh interpreter, run from the repository root."""
    env = dict(os.environ)
    if env_overrides:
        env.update(env_overrides)
    best = float("inf")
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], cwd=REPO_ROOT, env=env, check=True, capture_output=True)
        best = min(best, time.perf_counter() - t0)
    return best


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
            "cached start-up: import + make + reset + first step",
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
        t_cold = time_subprocess(FIRST_STEP, env_overrides={"NUMBA_CACHE_DIR": cache_dir})
        n_files = sum(len(files) for _, _, files in os.walk(cache_dir))
    out.append(
        Measure(
            SECTION,
            "cold start-up: JIT compile of everything the first step needs",
            t_cold,
            "s",
            reference=f"cached {t_cached:.2f} s",
            ratio=t_cold / t_cached,
            note=(
                f"NUMBA_CACHE_DIR = empty temporary folder ({n_files} cache files written); compile time "
                f"about {t_cold - t_cached:.1f} s, paid once per install or kernel change; "
                f"load average {load:.2f}"
            ),
        )
    )
    return out


if __name__ == "__main__":
    run_script(run, __doc__, "start-up: cached and cold")
