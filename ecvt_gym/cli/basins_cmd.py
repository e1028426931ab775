"""``ecvt-gym basins``: basins of attraction at one operating point.

Example::

    ecvt-gym basins --speed-rpm 10900 --torque-nm 100 --resolution 200
    ecvt-gym basins --single-dof --omega 0.65 --first-range -2 2 --second-range -2 2 --resolution 100

writes into ``--out`` (default ``out/basins``) ``basins.png`` (the grid coloured by attractor, basin
fractions in the legend), ``basins.npz`` (the label grid and the axes) and ``basins.json`` (attractors,
fractions, wall time).  The grid spans the DTE (um about the static DTE) and its rate (m/s) for the gear,
``x`` and ``x'`` for ``--single-dof``.  The work is :func:`ecvt_gym.analysis.basins.basins_of_attraction`.
"""

from __future__ import annotations

import argparse

import numpy as np

from ecvt_gym._validation import check_int_range
from ecvt_gym.cli._common import add_period_arguments
from ecvt_gym.cli._motion_options import add_system_arguments, operating_point, system_from_args
from ecvt_gym.cli._output import add_output_arguments, print_json, staged_output, write_json

DESCRIPTION = (
    "Integrate a grid of initial conditions in parallel and label each by the attractor it "
    "reaches (matched by Poincare points, classified); basin fractions and a picture."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--resolution", type=int, default=100, help="grid points per axis (default 100)")
    for axis, (lo, hi), what in (
        ("first", (-30.0, 30.0), "DTE about the static DTE (um; --single-dof: x)"),
        ("second", (-0.3, 0.3), "DTE rate (m/s; --single-dof: x')"),
    ):
        parser.add_argument(
            f"--{axis}-range",
            type=float,
            nargs=2,
            default=(lo, hi),
            metavar=("LO", "HI"),
            help=f"{what}, default {lo:g} {hi:g}",
        )
    add_period_arguments(parser, n_transient=300, n_record=32)
    add_output_arguments(parser, "basins")
    add_system_arguments(parser)


def run(args: argparse.Namespace) -> int:
    import matplotlib.pyplot as plt

    from ecvt_gym.analysis.basins import basins_of_attraction
    from ecvt_gym.dynamics._layout import S_X
    from ecvt_gym.dynamics.single_dof import SingleDofBacklash

    n = check_int_range("--resolution", args.resolution, 2, 2000)
    n_transient = check_int_range("--n-transient", args.n_transient, 0)
    n_record = check_int_range("--n-record", args.n_record, 8)
    with staged_output(args.out) as out:
        system = system_from_args(args)
        model, speed, torque, title = operating_point(system, args)
        first = np.linspace(*args.first_range, n)
        second = np.linspace(*args.second_range, n)
        if isinstance(system, SingleDofBacklash):
            result = basins_of_attraction(
                system, first, second, frequency_ratio=args.omega, n_transient=n_transient, n_record=n_record
            )
        else:
            first = first * 1e-6 + model.static_state(torque)[S_X]
            result = basins_of_attraction(
                system,
                first,
                second,
                speed_rpm=speed,
                torque_nm=torque,
                n_transient=n_transient,
                n_record=n_record,
            )
        ax = result.plot()
        ax.set_title(f"basins of attraction, {title}")
        ax.figure.savefig(out.path("basins.png"), dpi=120)
        plt.close(ax.figure)
        result.save_npz(out.path("basins.npz"))
        summary = write_json(out.path("basins.json"), {"operating_point": title, **result.summary()})
    if args.json:
        print_json(summary)
    else:
        print(f"basins at {title}: {n} x {n} grid in {result.seconds:.1f} s")
        for a in result.attractors:
            print(f"  {a.label:6s} {100 * a.fraction:5.1f} %")
        print(f"  files in {args.out}: basins.png, .npz, .json")
    return 0
