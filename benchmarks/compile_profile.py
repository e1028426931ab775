"""Where the cold compile of the first integrated env step goes: Numba's compile events as a tree.

Run ``python -m benchmarks.compile_profile [--min-s 0.15]``.  In a fresh subprocess with an empty
``NUMBA_CACHE_DIR``, the same work as :mod:`benchmarks.bench_startup`'s cold start (``gymnasium.make``,
``reset``, random steps up to the first one that integrates the gear), with a listener on Numba's
``numba:compile`` events: every compiled function with its inclusive CPU seconds (its callees compiled
during its typing included) and its own (without them), nested as Numba compiled them.  One run; the
machine's load moves every figure alike.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile

from ._common import REPO_ROOT

PROFILE = r"""
import sys, time
from numba.core import event
tree, stack = [], []
class Listener(event.Listener):
    def on_start(self, ev):
        node = [ev.data["dispatcher"].py_func.__qualname__, time.process_time(), 0.0, []]
        (stack[-1][3] if stack else tree).append(node)
        stack.append(node)
    def on_end(self, ev):
        node = stack.pop()
        node[2] = time.process_time() - node[1]
event.register("numba:compile", Listener())
c0 = time.process_time()
import gymnasium, ecvt_gym
env = gymnasium.make("ECVTGear-v0"); env.reset(seed=0); env.action_space.seed(0)
while not env.step(env.action_space.sample())[4]["gear_integrated"]:
    pass
print("first integrated step: %.1f s CPU in all, %.1f s of it in compilations" % (
    time.process_time() - c0, sum(n[2] for n in tree)))
min_s = float(sys.argv[1])
def show(nodes, depth):
    for name, _, incl, children in nodes:
        if incl >= min_s:
            own = incl - sum(c[2] for c in children)
            print("%-44s %6.2f s  own %5.2f s" % ("  " * depth + name, incl, own))
        show(children, depth + 1)
show(tree, 0)
"""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--min-s", type=float, default=0.15, help="list compilations of at least this CPU s")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache, "MPLBACKEND": "Agg"}
        done = subprocess.run(
            [sys.executable, "-c", PROFILE, str(args.min_s)], cwd=REPO_ROOT, env=env, check=False
        )
    return done.returncode


if __name__ == "__main__":
    raise SystemExit(main())
