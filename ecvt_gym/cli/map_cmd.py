"""``ecvt-gym map``: a regime map over speed and torque, each point classified with its Lyapunov exponent.

Example::

    ecvt-gym map --speed-min 2000 --speed-max 16000 --n-speeds 200 --torque-min 10 --torque-max 190 \\
        --n-torques 50

writes into ``--out`` (default ``out/map``) ``map.png`` (motion class and largest Lyapunov exponent per
point), ``map.npz`` (the grids) and ``map.json`` (class shares, wall time).  The work is
:func:`ecvt_gym.analysis.regime_maps.regime_map`.
"""

from __future__ import annotations

import argparse

import numpy as np

from ecvt_gym._validation import check_int_range
from ecvt_gym.cli._common import add_model_arguments, add_period_arguments, gear_dynamics_from_args
from ecvt_gym.cli._output import add_output_arguments, print_json, staged_output, write_json

DESCRIPTION = (
    "Classify the motion (nT / QP / chaos) and its largest Lyapunov exponent on a speed x "
    "torque grid, every point independent and in parallel."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--speed-min", type=float, default=2000.0, help="lowest speed (rpm, default 2000)")
    parser.add_argument("--speed-max", type=float, default=16000.0, help="highest speed (rpm, default 16000)")
    parser.add_argument("--n-speeds", type=int, default=50, help="speeds (default 50)")
    parser.add_argument("--torque-min", type=float, default=10.0, help="lowest torque (N m, default 10)")
    parser.add_argument("--torque-max", type=float, default=190.0, help="highest torque (N m, default 190)")
    parser.add_argument("--n-torques", type=int, default=10, help="torques (default 10)")
    add_period_arguments(parser, n_transient=200, n_record=64)
    parser.add_argument(
        "--no-lyapunov", action="store_true", help="skip the Lyapunov exponents (half the time)"
    )
    add_output_arguments(parser, "map")
    add_model_arguments(parser)


def run(args: argparse.Namespace) -> int:
    import matplotlib.pyplot as plt

    from ecvt_gym.analysis.regime_maps import regime_map

    n_s = check_int_range("--n-speeds", args.n_speeds, 1, 10_000)
    n_t = check_int_range("--n-torques", args.n_torques, 1, 10_000)
    speeds = np.linspace(args.speed_min, args.speed_max, n_s)
    torques = np.linspace(args.torque_min, args.torque_max, n_t)
    with staged_output(args.out) as out:
        model = gear_dynamics_from_args(args)
        result = regime_map(
            speeds,
            torques,
            model=model,
            n_transient=args.n_transient,
            n_record=args.n_record,
            lyapunov=not args.no_lyapunov,
        )
        axes = result.plot()
        axes[0].figure.savefig(out.path("map.png"), dpi=120)
        plt.close(axes[0].figure)
        result.save_npz(out.path("map.npz"))
        summary = write_json(out.path("map.json"), result.summary())
    if args.json:
        print_json(summary)
    else:
        shares = ", ".join(f"{k} {100 * v:.1f}%" for k, v in summary["shares"].items())
        print(f"regime map {n_s} speeds x {n_t} torques in {result.seconds:.1f} s: {shares}")
        print(f"  files in {args.out}: map.png, .npz, .json")
    return 0
