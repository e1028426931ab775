"""``ecvt-gym reproduce``: regenerate the paper's figure set into a folder with an index page.

Example::

    ecvt-gym reproduce --out out/reproduce --fidelity quick

The work is :func:`ecvt_gym.paper.reproduce` (the figure set, ``index.html``, ``index.md``,
``reproduce.json``); the files are staged beside ``--out`` and moved in at the end, so an interrupted run
never mixes with the previous one (:mod:`ecvt_gym.cli._common`).
"""

from __future__ import annotations

import argparse

from ecvt_gym.cli._common import add_model_arguments, gear_dynamics_from_args
from ecvt_gym.cli._output import add_output_arguments, print_json, staged_output
from ecvt_gym.paper import FIDELITY

#: Wall time (s) of ``--fidelity quick`` on the project's 2-core machine, idle, kernels compiled (as in the
#: README; 49-82 s measured at load 2.5-6), and the kernel compilation a first run adds (s).
QUICK_WALL_S = 25
FIRST_RUN_COMPILE_S = 90


DESCRIPTION = (
    "Regenerate the source paper's figure set into a folder: TVMS at 10/70/130/190 N m and under "
    "torque ramps, bifurcation diagrams 2000-16000 rpm at the four torques and the two ramps with "
    "Lyapunov exponents, phase portraits with Poincare points at the paper's speeds, DTE against "
    "speed; index.html and index.md compare the trends with the paper's claims."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--fidelity",
        choices=tuple(FIDELITY),
        default="quick",
        help=f"quick (default; about {QUICK_WALL_S} s on 2 idle cores, plus about {FIRST_RUN_COMPILE_S} s of "
        "kernel compilation on a first run), paper (701 speeds and twice the periods: several times "
        "longer) or test (seconds, code paths only)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    add_output_arguments(parser, "reproduce")
    add_model_arguments(parser)


def run(args: argparse.Namespace) -> int:
    from ecvt_gym.paper import reproduce

    with staged_output(args.out) as out:
        result = reproduce(
            out.staging,
            fidelity=args.fidelity,
            model=gear_dynamics_from_args(args),
            progress=not args.no_progress and not args.json,
            quiet=args.json,
        )
    if args.json:
        print_json(result.to_dict())
    else:
        print(f"reproduction ({args.fidelity}) written to {args.out} in {result.wall_time_s:.0f} s")
        print(f"  open {args.out / 'index.html'} (or index.md)")
        for row in result.trends:
            print(f"  - {row['claim']}: {row['here']}")
    return 0
