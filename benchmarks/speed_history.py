"""The core's and the environment's speed commit by commit: which change made them faster or slower.

Run ``python -m benchmarks.speed_history COMMIT [COMMIT ...] [--measure rk4|env] [--rounds 4]
[--env-kwargs JSON]`` from a git checkout.  Each commit is checked out into a temporary worktree with its own
Numba cache and, after a warm-up run that compiles it, timed in alternated rounds (A, B, C, A, B, C, ...) so
that a load change on the shared machine hits every commit alike, through the public API every version has:

* ``rk4`` (default): the headline figure of ``benchmarks/bench_core.py``, ``GearDynamics().integrate`` from
  the static state, 100 recorded mesh periods, the best of 61 runs, divided by the RK4 steps, in ns per step:
  teeth in contact at 6000 rpm and 100 N m, impacts at 12000 rpm and 10 N m;
* ``env``: ``gymnasium.make("ECVTGear-v0")`` at that commit's defaults, 3000 seeded random-action steps after
  50 warm-up steps, in steps per second, with the RK4 steps per env step (``info["steps_per_period"]`` times
  the window's periods, 20 where a version does not report them) so that equal work can be told apart from
  more physics, and the wall time per env step inside the compiled gear window (the kernel entry each
  version's env calls, wrapped with a counter) and around it (the Python of the step, the wrappers and the
  random action); ``--env-kwargs '{"settle_max_periods": 0}'`` passes keywords to ``gymnasium.make`` (a
  version that refuses one runs its defaults, and its "keywords taken" column reads 0).

Prints the best and the median round of each commit (each row's figures from one round, ranked by its first
figure), then each commit's first figure against the first commit's in the same round: the median of those
paired ratios and their quartiles (a round's commits run seconds apart, so a change of the host's speed
between rounds cancels in the ratio); the worktrees are removed at the end.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

#: the cases: label -> (pinion speed rpm, pinion torque N m)
CASES = {"contact": (6000.0, 100.0), "impacts": (12000.0, 10.0)}

_RK4_TIMING = """
import json, time
from ecvt_gym.dynamics import GearDynamics
m = GearDynamics()
out = {}
for label, (speed, torque) in CASES.items():
    s0 = m.static_state(torque)
    m.integrate(s0, speed, torque, n_periods=100, n_transient=0)
    n = m.steps_for_speed(speed) * 100
    best = float("inf")
    for _ in range(61):
        t0 = time.perf_counter()
        m.integrate(s0, speed, torque, n_periods=100, n_transient=0)
        best = min(best, time.perf_counter() - t0)
    out[label] = best / n * 1e9
print(json.dumps(out))
"""

_ENV_TIMING = """
import importlib, json, sys, time
import gymnasium as gym
import ecvt_gym
# the compiled gear window's entry where each version's env looks it up at call time (newest first)
window = [0.0]
for module_name, name in (
    ("ecvt_gym.dynamics.jobs", "integrate_stretch"),
    ("ecvt_gym.dynamics._kernels", "integrate_stretch"),
):
    try:
        module = importlib.import_module(module_name)
    except ImportError:
        continue
    if hasattr(module, name):
        kernel = getattr(module, name)
        def timed(*args, _kernel=kernel):
            t = time.perf_counter()
            status = _kernel(*args)
            window[0] += time.perf_counter() - t
            return status
        timed.signatures = kernel.signatures
        setattr(module, name, timed)
        break
kwargs = json.loads(sys.argv[1])
try:
    env = gym.make("ECVTGear-v0", **kwargs)
    taken = 1.0
except TypeError:  # a version without one of the keywords: its defaults, reported as such
    env = gym.make("ECVTGear-v0")
    taken = 0.0
env.reset(seed=0)
env.action_space.seed(0)
for _ in range(50):
    _, _, term, trunc, _ = env.step(env.action_space.sample())
    if term or trunc:
        env.reset()
rk4 = 0
window[0] = 0.0
t0 = time.perf_counter()
for _ in range(3000):
    _, _, term, trunc, info = env.step(env.action_space.sample())
    if info.get("gear_integrated"):
        rk4 += info.get("steps_per_period", 0) * info.get("gear_window_periods", 20)
    if term or trunc:
        env.reset()
wall = time.perf_counter() - t0
print(json.dumps({
    "steps/s": 3000 / wall,
    "RK4 steps per env step": rk4 / 3000,
    "us per step in the compiled window": window[0] / 3000 * 1e6,
    "us per step around it": (wall - window[0]) / 3000 * 1e6,
    "keywords taken": taken,
}))
"""

#: what each measure prints, and whether more is better
MEASURES = {
    "rk4": (CASES, False),
    "env": (
        (
            "steps/s",
            "RK4 steps per env step",
            "us per step in the compiled window",
            "us per step around it",
            "keywords taken",
        ),
        True,
    ),
}


def _time_commit(
    worktree: Path, cache: Path, workdir: Path, measure: str, env_kwargs: str = "{}"
) -> dict[str, float]:
    """One timing round of the checkout in ``worktree`` (the measure's figures by name), in a fresh
    interpreter (``env_kwargs``: the JSON keywords of ``gymnasium.make`` for the env measure)."""
    code = f"CASES = {CASES!r}\n{_RK4_TIMING}" if measure == "rk4" else _ENV_TIMING
    env = {"PYTHONPATH": str(worktree), "NUMBA_CACHE_DIR": str(cache), "PATH": "/usr/bin:/bin"}
    done = subprocess.run(
        [sys.executable, "-c", code, env_kwargs],
        cwd=workdir,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("commits", nargs="+", help="commits to compare (any git revision)")
    parser.add_argument("--measure", choices=list(MEASURES), default="rk4", help="what to time (default rk4)")
    parser.add_argument("--rounds", type=int, default=4, help="alternated timing rounds (default 4)")
    parser.add_argument(
        "--env-kwargs",
        default="{}",
        help="JSON keywords of gymnasium.make for --measure env (a commit whose env refuses one runs its "
        "defaults; the column 'keywords taken' says which)",
    )
    args = parser.parse_args(argv)
    if args.rounds < 1:
        parser.error(f"--rounds must be >= 1, got {args.rounds}")
    try:
        if not isinstance(json.loads(args.env_kwargs), dict):
            raise ValueError
    except ValueError:
        parser.error(f"--env-kwargs must be a JSON object, got {args.env_kwargs!r}")
    repo = Path(subprocess.run(["git", "rev-parse", "--show-toplevel"], capture_output=True, text=True,
                               check=True).stdout.strip())  # fmt: skip
    results: dict[str, list[dict[str, float]]] = {c: [] for c in args.commits}
    with tempfile.TemporaryDirectory(prefix="ecvt_speed_history_") as tmp:
        root = Path(tmp)
        trees = {}
        try:
            for k, commit in enumerate(args.commits):
                tree = root / f"tree{k}"
                subprocess.run(["git", "-C", str(repo), "worktree", "add", "--detach", str(tree), commit],
                               capture_output=True, text=True, check=True)  # fmt: skip
                trees[commit] = tree
                print(f"{commit}: compiling", file=sys.stderr, flush=True)
                _time_commit(tree, root / f"cache{k}", root, args.measure, args.env_kwargs)  # the compile
            for r in range(args.rounds):
                for k, commit in enumerate(args.commits):
                    results[commit].append(
                        _time_commit(trees[commit], root / f"cache{k}", root, args.measure, args.env_kwargs)
                    )
                print(f"round {r + 1} of {args.rounds} done", file=sys.stderr, flush=True)
        finally:
            for tree in trees.values():
                subprocess.run(["git", "-C", str(repo), "worktree", "remove", "--force", str(tree)],
                               capture_output=True, text=True, check=False)  # fmt: skip
    names, more_is_better = MEASURES[args.measure]
    header = " | ".join(f"{name} best / median" for name in names)
    print(f"| commit | {header} |")
    print("|---|" + "---|" * len(names))
    for commit, rounds in results.items():
        best, median = best_and_median(rounds, names[0], more_is_better)
        cells = [f"{best[name]:.1f} / {median[name]:.1f}" for name in names]
        print(f"| {commit} | {' | '.join(cells)} |")
    first = args.commits[0]
    if len(args.commits) > 1:
        print(f"\n| commit | {names[0]} against {first} in the same round: median (quartiles) | rounds |")
        print("|---|---|---|")
        for commit in args.commits[1:]:
            ratios = paired_ratios(results[commit], results[first], names[0])
            low, mid, high = quartiles(ratios)
            print(f"| {commit} | {mid:.3f} ({low:.3f} - {high:.3f}) | {len(ratios)} |")
    return 0


def paired_ratios(rounds: list[dict[str, float]], reference: list[dict[str, float]], key: str) -> list[float]:
    """``key`` of each round over the reference's in the same round."""
    return [r[key] / ref[key] for r, ref in zip(rounds, reference, strict=True)]


def quartiles(values: list[float]) -> tuple[float, float, float]:
    """``(q1, median, q3)`` of the values (linear interpolation between order statistics)."""
    ordered = sorted(values)
    n = len(ordered)

    def at(q: float) -> float:
        x = q * (n - 1)
        i = int(x)
        j = min(i + 1, n - 1)
        return ordered[i] + (x - i) * (ordered[j] - ordered[i])

    return at(0.25), at(0.5), at(0.75)


def best_and_median(
    rounds: list[dict[str, float]], key: str, more_is_better: bool
) -> tuple[dict[str, float], dict[str, float]]:
    """The best and the median round by the measure's first figure ``key`` (the lower median for an even
    count), each whole: every figure of a row comes from one round."""
    ordered = sorted(rounds, key=lambda r: r[key], reverse=more_is_better)
    return ordered[0], ordered[(len(ordered) - 1) // 2]


if __name__ == "__main__":
    raise SystemExit(main())
