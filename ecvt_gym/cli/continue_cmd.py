"""``ecvt-gym continue``: pseudo-arclength continuation of a periodic orbit, with its bifurcations.

Example::

    ecvt-gym continue --parameter speed_rpm --start 10000 --stop 12000 --torque-nm 100 --sweep
    ecvt-gym continue --single-dof --parameter frequency_ratio --start 0.4 --stop 2.5 --switch --sweep

writes into ``--out`` (default ``out/continue``) ``continue.png`` (the frequency response: the branch's
Poincare DTE and peak-to-peak DTE, stable solid, unstable dashed, folds, period doublings, Neimark-Sacker and
grazing points marked; with ``--sweep`` over an up and down :func:`bifurcation_sweep` of the same case),
``branch.npz`` (one file per branch), ``branch.csv`` and ``continue.json`` (the located points).
``--switch`` also continues the 2nT branch from the first period doubling.  The work is
:func:`ecvt_gym.analysis.continuation.continue_orbit`.
"""

from __future__ import annotations

import argparse
import csv
from typing import Any

import numpy as np

from ecvt_gym._validation import check_int_range
from ecvt_gym.cli._motion_options import add_system_arguments, system_from_args
from ecvt_gym.cli._output import add_output_arguments, print_json, staged_output, write_json

DESCRIPTION = (
    "Continue an nT orbit in a parameter by pseudo-arclength (stable and unstable parts), "
    "locating folds, period doublings, Neimark-Sacker and grazing points."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--parameter",
        default="speed_rpm",
        help="speed_rpm, torque_nm or a DynamicParameters field (gear); frequency_ratio, mean_force, "
        "alternating_force, damping_ratio or stiffness_variation (--single-dof)",
    )
    parser.add_argument(
        "--start", type=float, default=2000.0, help="start value of the parameter (default 2000)"
    )
    parser.add_argument("--stop", type=float, default=16000.0, help="end value (default 16000)")
    parser.add_argument("--period", type=int, default=1, help="n of the nT orbit (default 1)")
    parser.add_argument("--switch", action="store_true", help="continue the 2nT branch of the first doubling")
    parser.add_argument("--sweep", action="store_true", help="overlay an up and down brute-force sweep")
    parser.add_argument("--n-sweep", type=int, default=141, help="points of the --sweep (default 141)")
    parser.add_argument("--max-points", type=int, default=2000, help="branch points at most (default 2000)")
    add_output_arguments(parser, "continue")
    add_system_arguments(parser)


def _fixed(system: Any, args: argparse.Namespace) -> dict[str, float]:
    from ecvt_gym.dynamics.single_dof import SingleDofBacklash

    if isinstance(system, SingleDofBacklash):
        return {} if args.parameter == "frequency_ratio" else {"frequency_ratio": args.omega}
    return {k: getattr(args, k) for k in ("speed_rpm", "torque_nm") if k != args.parameter}


def _sweep(system: Any, args: argparse.Namespace, n: int) -> tuple[Any, Any]:
    """The up and down sweep over the branch's range and the map from its axis to the parameter."""
    from ecvt_gym.analysis import bifurcation_sweep
    from ecvt_gym.analysis.single_dof_sweep import frequency_sweep
    from ecvt_gym.dynamics.single_dof import SingleDofBacklash

    values = np.linspace(args.start, args.stop, n)
    common = {"direction": "both", "n_transient": 300, "n_record": 32, "progress": False}
    if isinstance(system, SingleDofBacklash):
        if args.parameter != "frequency_ratio":
            raise ValueError("--sweep with --single-dof needs --parameter frequency_ratio")
        res = frequency_sweep(system, values, **common)
        return res, lambda s: np.array([system.frequency_ratio(v) for v in s])
    if args.parameter == "speed_rpm":
        return bifurcation_sweep(values, args.torque_nm, model=system, **common), None
    res = bifurcation_sweep(
        args.speed_rpm,
        args.torque_nm,
        parameter=args.parameter,
        parameter_values=values,
        model=system,
        **common,
    )
    return res, None


def run(args: argparse.Namespace) -> int:
    import matplotlib.pyplot as plt

    from ecvt_gym.analysis.continuation import continue_orbit, switch_branch
    from ecvt_gym.analysis.orbit_plots import plot_frequency_response

    period = check_int_range("--period", args.period, 1, 4096)
    max_points = check_int_range("--max-points", args.max_points, 2, 100_000)
    n_sweep = check_int_range("--n-sweep", args.n_sweep, 2, 100_000)
    with staged_output(args.out) as out:
        system = system_from_args(args)
        fixed = _fixed(system, args)
        branch = continue_orbit(
            system, args.parameter, args.start, args.stop, period=period, max_points=max_points, **fixed
        )
        branches = [branch]
        if args.switch:
            pds = [sp for sp in branch.special_points if sp.kind == "period_doubling"]
            if pds:
                branches.append(
                    switch_branch(branch, pds[0], system, args.stop, max_points=max_points, **fixed)
                )
        sweep, axis_map = _sweep(system, args, n_sweep) if args.sweep else (None, None)
        fig, axes = plt.subplots(2, 1, figsize=(10, 9), layout="constrained")
        plot_frequency_response(branches, sweep, ax=axes[0], sweep_axis=axis_map)
        plot_frequency_response(branches, sweep, ax=axes[1], quantity="dte_ptp", sweep_axis=axis_map)
        fig.savefig(out.path("continue.png"), dpi=120)
        plt.close(fig)
        with open(out.path("branch.csv"), "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["branch_period", args.parameter, "stable", "max_multiplier_modulus", "dte_ptp_m"])
            for b in branches:
                for v, s, m, d in zip(b.values, b.stable, b.max_multiplier_modulus, b.dte_ptp_m, strict=True):
                    w.writerow([b.period, f"{v:.10g}", int(s), f"{m:.10g}", f"{d:.6e}"])
        for b in branches:
            b.save_npz(out.path(f"branch_{b.period}T.npz"))
        summary = {"branches": [b.summary() for b in branches]}
        if sweep is not None:
            summary["sweep_hysteresis_axis_values"] = sweep.summary()["hysteresis_axis_values"]
        summary = write_json(out.path("continue.json"), summary)
    if args.json:
        print_json(summary)
    else:
        for b in branches:
            n_stable = int(b.stable.sum())
            print(f"{b.period}T branch: {len(b.orbits)} points in {b.seconds:.2f} s, {n_stable} stable")
            for sp in b.special_points:
                print(f"  {sp.kind:22s} at {args.parameter} = {sp.parameter_value:.8g}")
        print(f"  files in {args.out}: continue.png, branch.csv, branch_*T.npz, continue.json")
    return 0
