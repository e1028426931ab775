"""``ecvt-gym bifurcation``: speed sweep with continuation -> bifurcation diagram, Lyapunov, NPZ/CSV/JSON.

Example::

    ecvt-gym bifurcation --speed-min 2000 --speed-max 16000 --n-speeds 141 --torque-nm 10 --direction both \\
        --n-transient 300 --n-record 100 --lyapunov --out out/bif10 --json

writes into ``--out`` (default ``out/bifurcation``; staged and moved in at the end) ``bifurcation.png``
(diagram coloured by motion class, up and down branches; the Lyapunov exponent against speed below it with
``--lyapunov``), ``bifurcation.npz``, ``bifurcation.csv`` and ``bifurcation.json`` (the summary, also printed
with ``--json``).  ``--torque-ramp START END`` makes the torque change linearly
with speed across the sweep (the paper's 190 -> 10 and 10 -> 190 N m cases).  The work is
:func:`ecvt_gym.analysis.bifurcation_sweep`; the summary counts come from
:func:`ecvt_gym.analysis.sweep_report.sweep_class_counts`.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ecvt_gym._validation import check_int_range, check_range
from ecvt_gym.cli._common import add_model_arguments, add_period_arguments, gear_dynamics_from_args
from ecvt_gym.cli._output import add_output_arguments, print_json, staged_output, write_json

MAX_SPEED_RPM = 100_000.0


DESCRIPTION = (
    "Sweep the pinion speed at a constant torque (or a torque ramp across the sweep), continuing the "
    "state from one speed to the next, up, down or both; classify each point (nT / QP / chaos) and "
    "plot the Poincare DTE against speed."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--speed-min", type=float, default=2000.0, help="lowest pinion speed (rpm, default 2000)"
    )
    parser.add_argument(
        "--speed-max", type=float, default=16000.0, help="highest pinion speed (rpm, default 16000)"
    )
    parser.add_argument(
        "--n-speeds", type=int, default=141, help="number of speeds, evenly spaced (default 141)"
    )
    torque = parser.add_mutually_exclusive_group()
    torque.add_argument(
        "--torque-nm", type=float, default=None, help="constant pinion torque (N m, default 100)"
    )
    torque.add_argument(
        "--torque-ramp",
        type=float,
        nargs=2,
        metavar=("START", "END"),
        default=None,
        help="torque (N m) changing linearly from START at --speed-min to END at --speed-max",
    )
    parser.add_argument("--direction", choices=("up", "down", "both"), default="up", help="sweep direction")
    add_period_arguments(parser, n_transient=400, n_record=200, per=" per speed")
    parser.add_argument(
        "--lyapunov", action="store_true", help="compute the largest Lyapunov exponent per speed"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_output_arguments(parser, "bifurcation")
    add_model_arguments(parser)


def sweep_speeds_and_torques(args: argparse.Namespace) -> tuple[np.ndarray, float | np.ndarray]:
    """Speed grid (rpm) and torque (scalar, or one value per speed for a ramp) from the parsed options."""
    lo = check_range("--speed-min", args.speed_min, 0.0, MAX_SPEED_RPM, "rpm", low_inclusive=False)
    hi = check_range("--speed-max", args.speed_max, 0.0, MAX_SPEED_RPM, "rpm", low_inclusive=False)
    if hi <= lo:
        raise ValueError(f"--speed-max must be > --speed-min = {lo:g} rpm, got {hi:g}")
    n = check_int_range("--n-speeds", args.n_speeds, 2, 100_000)
    speeds = np.linspace(lo, hi, n)
    if args.torque_ramp is not None:
        t0 = check_range("--torque-ramp START", args.torque_ramp[0], -10_000.0, 10_000.0, "N m")
        t1 = check_range("--torque-ramp END", args.torque_ramp[1], -10_000.0, 10_000.0, "N m")
        return speeds, np.linspace(t0, t1, n)
    torque = 100.0 if args.torque_nm is None else args.torque_nm
    return speeds, check_range("--torque-nm", torque, -10_000.0, 10_000.0, "N m")


def _statistics_range(statistics: dict[str, np.ndarray]) -> dict[str, dict[str, float | None]]:
    """Smallest and largest value of each per-point statistic over the points that have one (None: none)."""
    out: dict[str, dict[str, float | None]] = {}
    for name, values in statistics.items():
        finite = values[np.isfinite(values)]
        out[name] = {
            "min": float(finite.min()) if finite.size else None,
            "max": float(finite.max()) if finite.size else None,
        }
    return out


def run(args: argparse.Namespace) -> int:
    from ecvt_gym.analysis import bifurcation_sweep
    from ecvt_gym.analysis.sweep_report import save_sweep_figure, sweep_class_counts

    speeds, torque = sweep_speeds_and_torques(args)
    check_int_range("--n-transient", args.n_transient, 0)
    check_int_range("--n-record", args.n_record, 8)
    if np.ndim(torque) == 0:
        torque_text = f"{float(torque):g} N m"
    else:
        torque_text = f"{float(torque[0]):g} -> {float(torque[-1]):g} N m"
    title = f"{torque_text}, {speeds[0]:g}-{speeds[-1]:g} rpm, sweep {args.direction}"
    names = {"figure": "bifurcation.png", "npz": "bifurcation.npz", "csv": "bifurcation.csv"}
    names["json"] = "bifurcation.json"
    with staged_output(args.out) as out:
        model = gear_dynamics_from_args(args)
        t0 = time.perf_counter()
        result = bifurcation_sweep(
            speeds,
            torque_nm=torque,
            direction=args.direction,
            n_transient=args.n_transient,
            n_record=args.n_record,
            lyapunov=args.lyapunov,
            progress=not args.no_progress and not args.json,
            model=model,
        )
        wall = time.perf_counter() - t0
        save_sweep_figure(result, out.path(names["figure"]), title=title, lyapunov=args.lyapunov)
        result.save_npz(out.path(names["npz"]))
        result.save_csv(out.path(names["csv"]))
        summary = {
            "speed_min_rpm": float(speeds[0]),
            "speed_max_rpm": float(speeds[-1]),
            "n_speeds": int(speeds.size),
            "torque_nm": torque if np.ndim(torque) == 0 else [float(torque[0]), float(torque[-1])],
            "torque_ramp": np.ndim(torque) != 0,
            "direction": args.direction,
            "n_transient": args.n_transient,
            "n_record": args.n_record,
            "lyapunov": bool(args.lyapunov),
            "class_counts": sweep_class_counts(result),
            "wall_time_s": wall,
            "files": {key: str(out.final(name)) for key, name in names.items()},
            "sweep": result.summary(),
            "mesh_statistics_range": _statistics_range(result.mesh_statistics),
        }
        summary = write_json(out.path(names["json"]), summary)
    if args.json:
        print_json(summary)
    else:
        print(f"bifurcation sweep: {title}, {speeds.size} speeds, {wall:.1f} s")
        for direction, groups in summary["class_counts"].items():
            text = ", ".join(f"{g}: {n}" for g, n in groups.items())
            print(f"  {direction}: {text}")
        print(f"  files in {args.out}: bifurcation.png, .npz, .csv, .json")
    return 0
