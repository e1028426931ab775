"""The RK4 step's cost commit by commit: which change made the core faster or slower.

Run ``python -m benchmarks.rk4_history COMMIT [COMMIT ...] [--rounds 4]`` from a git checkout.  Each commit is
checked out into a temporary worktree with its own Numba cache and, after a warm-up run that compiles it,
timed in alternated rounds (A, B, C, A, B, C, ...) so that a load change on the shared machine hits every
commit alike.  The timing is the one of ``benchmarks/bench_core.py``'s headline figure through the public
API every version has (``GearDynamics().integrate`` from the static state, 100 recorded mesh periods, the
best of 61 runs, divided by the RK4 steps): teeth in contact at 6000 rpm and 100 N m, impacts at 12000 rpm
and 10 N m.  Prints the best and the median round of each commit (ns per RK4 step); the worktrees are removed
at the end.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

#: the cases: label -> (pinion speed rpm, pinion torque N m)
CASES = {"contact": (6000.0, 100.0), "impacts": (12000.0, 10.0)}

_TIMING = """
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


def _time_commit(worktree: Path, cache: Path, workdir: Path) -> dict[str, float]:
    """One timing round of the checkout in ``worktree`` (ns per RK4 step by case), in a fresh interpreter."""
    code = f"CASES = {CASES!r}\n{_TIMING}"
    env = {"PYTHONPATH": str(worktree), "NUMBA_CACHE_DIR": str(cache), "PATH": "/usr/bin:/bin"}
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=workdir, env=env, capture_output=True, text=True, check=True
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("commits", nargs="+", help="commits to compare (any git revision)")
    parser.add_argument("--rounds", type=int, default=4, help="alternated timing rounds (default 4)")
    args = parser.parse_args(argv)
    if args.rounds < 1:
        parser.error(f"--rounds must be >= 1, got {args.rounds}")
    repo = Path(subprocess.run(["git", "rev-parse", "--show-toplevel"], capture_output=True, text=True,
                               check=True).stdout.strip())  # fmt: skip
    results: dict[str, list[dict[str, float]]] = {c: [] for c in args.commits}
    with tempfile.TemporaryDirectory(prefix="ecvt_rk4_history_") as tmp:
        root = Path(tmp)
        trees = {}
        try:
            for k, commit in enumerate(args.commits):
                tree = root / f"tree{k}"
                subprocess.run(["git", "-C", str(repo), "worktree", "add", "--detach", str(tree), commit],
                               capture_output=True, text=True, check=True)  # fmt: skip
                trees[commit] = tree
                print(f"{commit}: compiling", file=sys.stderr, flush=True)
                _time_commit(tree, root / f"cache{k}", root)  # warm-up: the compile
            for r in range(args.rounds):
                for k, commit in enumerate(args.commits):
                    results[commit].append(_time_commit(trees[commit], root / f"cache{k}", root))
                print(f"round {r + 1} of {args.rounds} done", file=sys.stderr, flush=True)
        finally:
            for tree in trees.values():
                subprocess.run(["git", "-C", str(repo), "worktree", "remove", "--force", str(tree)],
                               capture_output=True, text=True, check=False)  # fmt: skip
    header = " | ".join(f"{label} best / median (ns)" for label in CASES)
    print(f"| commit | {header} |")
    print("|---|" + "---|" * len(CASES))
    for commit, rounds in results.items():
        cells = []
        for label in CASES:
            values = [r[label] for r in rounds]
            cells.append(f"{min(values):.1f} / {statistics.median(values):.1f}")
        print(f"| {commit} | {' | '.join(cells)} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
