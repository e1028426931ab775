"""``ecvt-gym tvms``: TVMS over mesh periods at constant torques and under torque ramps; PNG + CSV/NPZ.

The work is :func:`ecvt_gym.gear.stiffness_report.tvms_cases` and the files of its result.

Defaults reproduce the paper's Figures 11 and 12: the TVMS over 3 mesh periods at 10, 70, 130 and 190 N m, and
along the ramps 10 -> 190 N m and 190 -> 10 N m, each spread linearly over one pinion revolution (z_1 mesh
periods).  Stiffness is along the tooth normal (N/m), by the exact slice integral unless ``--method table``.

Files written into ``--out`` (default ``out/tvms``; staged and moved in at the end, see
:mod:`ecvt_gym.cli._common`): ``<stem>.png`` (two panels: constant torques; ramps with the torque on a second
axis), ``<stem>.csv`` (long format: case, torque_nm, pinion_angle_deg, mesh_phase_cycles,
stiffness_n_per_m) and ``<stem>.npz`` (the same arrays per case, plus the gear report values).
"""

from __future__ import annotations

import argparse
import math

from ecvt_gym.cli._common import add_gear_arguments, gear_from_args
from ecvt_gym.cli._output import add_out_argument, staged_output

DESCRIPTION = (
    "Time-varying mesh stiffness by slice theory over mesh periods at constant torques and "
    "along torque ramps over pinion rotation."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_gear_arguments(parser)
    parser.add_argument(
        "--torques",
        type=float,
        nargs="+",
        default=[10.0, 70.0, 130.0, 190.0],
        metavar="T",
        help="constant pinion torques in N m (negative: coast flank) [10 70 130 190]",
    )
    parser.add_argument(
        "--periods", type=float, default=3.0, help="mesh periods plotted at constant torque [3]"
    )
    parser.add_argument("--points-per-period", type=int, default=200, help="samples per mesh period [200]")
    parser.add_argument(
        "--ramp",
        type=float,
        nargs=2,
        action="append",
        metavar=("T_START", "T_END"),
        help="torque ramp in N m over the ramp span (repeatable) [10 190 and 190 10]",
    )
    parser.add_argument("--no-ramp", action="store_true", help="skip the ramp cases")
    parser.add_argument(
        "--ramp-revolutions", type=float, default=1.0, help="pinion revolutions over which each ramp runs [1]"
    )
    parser.add_argument(
        "--method",
        choices=["exact", "table"],
        default="exact",
        help="exact slice integral or the phase x torque table the dynamics uses [exact]",
    )
    add_out_argument(parser, "tvms")
    parser.add_argument("--stem", default="tvms", help="file name stem [tvms]")
    parser.add_argument(
        "--formats",
        nargs="+",
        choices=["csv", "npz"],
        default=["csv", "npz"],
        help="data formats written [csv npz]",
    )
    parser.add_argument("--no-plot", action="store_true", help="do not write the PNG")


def run(args: argparse.Namespace) -> int:
    gear = gear_from_args(args)
    ramps = [] if args.no_ramp else [tuple(r) for r in (args.ramp or [(10.0, 190.0), (190.0, 10.0)])]
    from ecvt_gym.gear.stiffness_report import tvms_cases

    formats = [fmt for fmt in ("csv", "npz") if fmt in args.formats] + ([] if args.no_plot else ["png"])
    with staged_output(args.out) as out:
        cases = tvms_cases(
            gear,
            args.torques,
            args.periods,
            args.points_per_period,
            ramps,
            args.ramp_revolutions,
            args.method,
        )
        writers = {"csv": cases.save_csv, "npz": cases.save_npz, "png": cases.save_figure}
        for fmt in formats:
            writers[fmt](out.path(f"{args.stem}.{fmt}"))
    cb2 = math.cos(gear.geometry.base_helix_angle_rad) ** 2
    print(
        f"TVMS ({args.method}) along the tooth normal; transverse-plane values are x cos^2(beta_b) = "
        f"{cb2:.4f}"
    )
    for t, k in cases.constant.items():
        print(
            f"  {t:>8g} N m: mean {k.mean():.4e}  min {k.min():.4e}  max {k.max():.4e} N/m  "
            f"peak-to-peak {100 * (k.max() - k.min()) / k.mean():.2f} %"
        )
    for (t0, t1), r in cases.ramps:
        print(
            f"  ramp {t0:g} -> {t1:g} N m over {args.ramp_revolutions:g} rev: k from "
            f"{r.stiffness_n_per_m[0]:.4e} to {r.stiffness_n_per_m[-1]:.4e} N/m"
        )
    for fmt in formats:
        print(f"wrote {args.out / f'{args.stem}.{fmt}'}")
    return 0
