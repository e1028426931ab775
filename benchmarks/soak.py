"""Soak test of ``ECVTGear-v0``: many random-policy steps over every cycle with randomised parameters.

``python -m benchmarks.soak`` (default 10^6 steps on 2 worker processes; ``--steps`` and ``--workers`` change
it) counts what a long run must never show: non-finite observations or rewards, observations outside the
box, exceptions (by type, with the first message), and growth of resident memory; it reports the step rate.
Each episode draws a cycle, a segment, the vehicle mass, the gear pair's bearing stiffness, damping, backlash
and transmission error, the reward weights and an action convention from a seeded generator, then steps a
random policy (uniform actions, with a share of actions outside the box and occasional extreme values).
Deterministic for a given ``--seed``.  Writes ``benchmarks/SOAK.md`` (or ``--output``).
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import os
import resource
import time
import traceback
from pathlib import Path

import numpy as np

from ._common import load_average, machine_info

DEFAULT_OUTPUT = Path(__file__).resolve().parent / "SOAK.md"
CYCLES = ("wltc3b", "udds", "hwfet", "us06", "nedc")
#: episodes (random starts) per randomised environment
EPISODES_PER_DRAW = 5
#: environments in a row that fail to build before a worker gives up (the keywords are then wrong)
MAX_FAILED_DRAWS = 20


def _rss_mb() -> float:
    """Resident set size of this process now (MB), from /proc (ru_maxrss is the peak, not the current)."""
    try:
        with open("/proc/self/statm") as fh:
            pages = int(fh.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _episode_kwargs(rng: np.random.Generator) -> dict:
    """Keywords of one randomised environment (every value inside its documented range)."""
    excitation = str(rng.choice(["teeth", "sinusoid"]))
    dynamics = {
        "pinion_bearing_radial_stiffness_n_per_m": float(10 ** rng.uniform(8.0, 9.5)),
        "gear_bearing_radial_stiffness_n_per_m": float(10 ** rng.uniform(8.0, 9.5)),
        "mesh_damping_ratio": float(rng.uniform(0.02, 0.12)),
        "half_backlash_m": float(rng.uniform(5e-6, 60e-6)),
    }
    if excitation == "sinusoid":  # the imposed STE acts only there
        dynamics["ste_amplitude_m"] = float(rng.uniform(0.0, 8e-6))
    return {
        "cycle": str(rng.choice(CYCLES)),
        "segment_s": int(rng.integers(20, 200)),
        "action_type": str(rng.choice(["normalized", "ratio"])),
        "vehicle": {"mass_kg": float(rng.uniform(1100.0, 3500.0))},
        "excitation": excitation,
        "dynamics": dynamics,
        "reward_weights": {
            "dte_excess_rms_um": float(rng.uniform(0.1, 2.0)),
            "motor_loss_kw": float(rng.uniform(0.5, 2.0)),
        },
    }


def _worker(args: tuple[int, int]) -> dict:
    """Step ``n_steps`` environment steps from seed ``seed``; the counts of what went wrong."""
    seed, n_steps = args
    import ecvt_gym  # noqa: F401
    from ecvt_gym.envs import ECVTGearEnv

    rng = np.random.default_rng(seed)
    counts = {"steps": 0, "episodes": 0, "nan": 0, "out_of_box": 0, "failures": 0, "exceptions": {}}
    env = None
    rss_start = rss_after_warmup = _rss_mb()
    t_start = time.perf_counter()
    t_warm = None
    failed_in_a_row = 0
    while counts["steps"] < n_steps:
        if failed_in_a_row >= MAX_FAILED_DRAWS:  # a soak whose environments cannot be built says so and stops
            counts["aborted"] = f"{failed_in_a_row} environments in a row could not be built"
            break
        kwargs = _episode_kwargs(rng)
        env = None
        try:
            env = ECVTGearEnv(**kwargs)
            failed_in_a_row = 0
            low, high = env.action_space.low[0], env.action_space.high[0]
            span = high - low
            for _ in range(EPISODES_PER_DRAW):
                if counts["steps"] >= n_steps:
                    break
                obs, _ = env.reset(seed=int(rng.integers(2**31)))
                counts["episodes"] += 1
                done = False
                while not done and counts["steps"] < n_steps:
                    u = rng.uniform(-0.2, 1.2)  # a share of actions outside the box (clipped and counted)
                    a = low + u * span if rng.random() > 0.002 else rng.choice([-1e9, 1e9])
                    obs, reward, terminated, truncated, info = env.step(np.array([a], np.float32))
                    done = terminated or truncated
                    counts["steps"] += 1
                    if not (np.all(np.isfinite(obs)) and math.isfinite(reward)):
                        counts["nan"] += 1
                    if not env.observation_space.contains(obs):
                        counts["out_of_box"] += 1
                    counts["failures"] += bool(info["numerical_failure"])
                    if t_warm is None and counts["steps"] >= 2000:
                        t_warm, rss_after_warmup = time.perf_counter(), _rss_mb()
                        steps_warm = counts["steps"]
        except Exception as exc:  # noqa: BLE001 - counted and reported, the soak goes on
            failed_in_a_row += env is None
            key = type(exc).__name__
            entry = counts["exceptions"].setdefault(key, {"count": 0, "first": ""})
            entry["count"] += 1
            if not entry["first"]:
                entry["first"] = "".join(traceback.format_exception_only(type(exc), exc)).strip()[:300]
                entry["kwargs"] = json.dumps(kwargs)
        finally:
            if env is not None:
                env.close()
    elapsed = time.perf_counter() - (t_warm if t_warm is not None else t_start)
    counts["steps_per_s"] = (counts["steps"] - (steps_warm if t_warm is not None else 0)) / max(elapsed, 1e-9)
    counts["rss_start_mb"] = rss_start
    counts["rss_after_warmup_mb"] = rss_after_warmup
    counts["rss_end_mb"] = _rss_mb()
    return counts


def run(steps: int, workers: int, seed: int) -> dict:
    """Run the soak on ``workers`` processes (the parent compiles first: parallel cache writes race)."""
    _worker((seed + 10_000, 50))  # compile / load the kernels once in the parent
    per = [steps // workers + (1 if k < steps % workers else 0) for k in range(workers)]
    load_start = load_average()
    t0 = time.perf_counter()
    with mp.get_context("spawn").Pool(workers) as pool:
        parts = pool.map(_worker, [(seed + k, n) for k, n in enumerate(per)])
    wall = time.perf_counter() - t0
    total = {"steps": 0, "episodes": 0, "nan": 0, "out_of_box": 0, "failures": 0, "exceptions": {}}
    total["aborted"] = "; ".join(p["aborted"] for p in parts if p.get("aborted"))
    for part in parts:
        for key in ("steps", "episodes", "nan", "out_of_box", "failures"):
            total[key] += part[key]
        for name, entry in part["exceptions"].items():
            agg = total["exceptions"].setdefault(name, {"count": 0, "first": entry["first"]})
            agg["count"] += entry["count"]
    total.update(
        workers=workers,
        seed=seed,
        wall_s=wall,
        steps_per_s_total=total["steps"] / wall,
        steps_per_s_per_worker=[p["steps_per_s"] for p in parts],
        rss_mb=[(p["rss_after_warmup_mb"], p["rss_end_mb"]) for p in parts],
        load_start=load_start,
        load_end=load_average(),
    )
    return total


def render(result: dict) -> str:
    info = machine_info()
    rows = [
        ("environment steps", f"{result['steps']:,} in {result['episodes']:,} episodes"),
        ("non-finite observations or rewards", f"{result['nan']}"),
        ("observations outside the box", f"{result['out_of_box']}"),
        ("episodes ended by a numerical failure (flagged, no exception)", f"{result['failures']}"),
        ("aborted", result["aborted"] or "no"),
        ("exceptions", ", ".join(f"{k}: {v['count']} ({v['first']})" for k, v in result["exceptions"].items())
         or "0"),
        ("resident memory per worker after warm-up -> end (MB)",
         ", ".join(f"{a:.1f} -> {b:.1f}" for a, b in result["rss_mb"])),
        ("steps/s (all workers, wall clock)", f"{result['steps_per_s_total']:.0f}"),
        ("steps/s per worker after warm-up", ", ".join(f"{v:.0f}" for v in result["steps_per_s_per_worker"])),
        ("wall time", f"{result['wall_s']:.0f} s on {result['workers']} workers"),
        ("load average at start / end", f"{result['load_start'][0]:.2f} / {result['load_end'][0]:.2f}"),
    ]  # fmt: skip
    lines = [
        "# ecvt-gym soak test",
        "",
        f"Written by `python -m benchmarks.soak --steps {result['steps']} --workers {result['workers']} "
        f"--seed {result['seed']}` on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
        f"{info['cpu']}, {info['logical_cpus']} logical CPUs, commit `{info['commit']}`.",
        "",
        "Random policies over every cycle with randomised vehicle mass, bearing stiffness, mesh damping, "
        "backlash, mesh excitation (the teeth, or the imposed sinusoid with a random STE), reward weights "
        "and action convention (benchmarks/soak.py).",
        "",
        "| what | result |",
        "|---|---|",
    ]
    lines += [f"| {a} | {b} |" for a, b in rows]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.soak", description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1_000_000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--output", type=Path, default=DEFAULT_OUTPUT)
    args = parser.parse_args(argv)
    if args.steps < 1 or args.workers < 1:
        parser.error("--steps and --workers must be >= 1")
    result = run(args.steps, args.workers, args.seed)
    text = render(result)
    print(text)
    tmp = args.output.with_name(args.output.name + ".partial")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, args.output)
    bad = result["nan"] + result["out_of_box"] + sum(v["count"] for v in result["exceptions"].values())
    bad += bool(result["aborted"])
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
