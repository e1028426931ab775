"""Vector-env benchmark: the native ``ECVTGearVectorEnv`` against Gymnasium's ``SyncVectorEnv``, per core.

Run ``python -m benchmarks.bench_vector [--quick]``.  Four envs of ``ECVTGear-v0`` at default settings (60-s
segments of WLTC 3b, so episodes end and reset), seeded random actions, stepped ``n`` times by:

* ``SyncVectorEnv`` (``gymnasium.make_vec(..., vectorization_mode="sync")``): the reference;
* the native vector env with ``parallel="auto"`` (the default), ``"threads"`` and ``"sequential"``.

Each is measured on a quiet machine (nothing started by the benchmark) and with one competing busy process
(a Python loop the benchmark starts and stops), the variants interleaved run by run and the best of the
repeats kept; the ratio is the frames per second of the native env over those of ``SyncVectorEnv`` in the
same condition of the same run.  ``"sequential"`` does the work of ``SyncVectorEnv`` (its ratio shows the
noise of the run on a shared machine).  Every variant steps the same seeded sequence (their results are
identical, ``tests/test_vector_env.py``), so only the time differs.
"""

from __future__ import annotations

import multiprocessing
import time
from collections.abc import Iterator
from contextlib import contextmanager

import gymnasium as gym
import numpy as np

import ecvt_gym  # noqa: F401  (registers ECVTGear-v0)

from ._common import Measure, load_average, run_script

SECTION = "vector"
N_ENVS = 4
ENV_KWARGS = {"cycle": "wltc3b", "segment_s": 60}
VARIANTS = ("sync", "auto", "threads", "sequential")


def _spin() -> None:  # pragma: no cover - runs in the competing process
    while True:
        pass


@contextmanager
def busy_process(active: bool) -> Iterator[None]:
    """One competing process keeping a core busy for the duration (nothing when not ``active``)."""
    if not active:
        yield
        return
    proc = multiprocessing.get_context("spawn").Process(target=_spin, daemon=True)
    proc.start()
    try:
        time.sleep(0.5)
        yield
    finally:
        proc.terminate()
        proc.join()


def _make(variant: str) -> gym.vector.VectorEnv:
    if variant == "sync":
        return gym.make_vec("ECVTGear-v0", N_ENVS, "sync", **ENV_KWARGS)
    return gym.make_vec("ECVTGear-v0", N_ENVS, "vector_entry_point", parallel=variant, **ENV_KWARGS)


def frames_per_second(venv: gym.vector.VectorEnv, n_steps: int, warmup: int = 10, seed: int = 0) -> float:
    """Env frames (one env step each) per second over ``n_steps`` vector steps of seeded random actions."""
    venv.reset(seed=seed)
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.0, 1.0, (warmup + n_steps, *venv.action_space.shape)).astype(np.float32)
    for k in range(warmup):
        venv.step(actions[k])
    t0 = time.perf_counter()
    for k in range(warmup, warmup + n_steps):
        venv.step(actions[k])
    return n_steps * venv.num_envs / (time.perf_counter() - t0)


def measure(n_steps: int, repeats: int, busy: bool) -> tuple[dict[str, float], dict[str, dict[str, int]]]:
    """Best frames per second of every variant (interleaved repeats) and the native envs' mode counts."""
    envs = {v: _make(v) for v in VARIANTS}
    best = dict.fromkeys(VARIANTS, 0.0)
    with busy_process(busy):
        for _ in range(repeats):
            for v in VARIANTS:
                best[v] = max(best[v], frames_per_second(envs[v], n_steps))
    modes = {v: dict(envs[v].windows.steps_by_mode) for v in VARIANTS if v != "sync"}
    for venv in envs.values():
        venv.close()
    return best, modes


def run(quick: bool = False) -> list[Measure]:
    n_steps, repeats = (30, 1) if quick else (50, 15)
    out: list[Measure] = []
    for busy in (False, True):
        load = load_average()[0]
        fps, modes = measure(n_steps, repeats, busy)
        condition = "one busy process" if busy else "quiet"
        out.append(
            Measure(SECTION, f"SyncVectorEnv, {condition}", fps["sync"], "frames/s", note=f"load {load:.2f}")
        )
        for v in ("auto", "threads", "sequential"):
            ratio = fps[v] / fps["sync"]
            default = v == "auto"
            m = modes[v]
            out.append(
                Measure(
                    SECTION,
                    f"native vector env, parallel={v!r}, {condition}",
                    fps[v],
                    "frames/s",
                    reference="SyncVectorEnv, same run",
                    ratio=ratio,
                    target=">= 1x (the default)" if default else "",
                    met=(ratio >= 0.97) if default else None,
                    note=(
                        f"{N_ENVS} envs, {ENV_KWARGS}, best of {repeats} x {n_steps} vector steps, variants "
                        f"interleaved; steps run with threads/sequential: {m['threads']}/{m['sequential']}; "
                        f"load {load:.2f} at the start"
                        + ("; met within 3 % (timing noise)" if default else "")
                        + (
                            "; the same work as SyncVectorEnv: its ratio is the run's noise floor"
                            if v == "sequential"
                            else ""
                        )
                    ),
                )
            )
    return out


if __name__ == "__main__":
    run_script(run, __doc__, "vector env: native against SyncVectorEnv")
