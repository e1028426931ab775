"""``ecvt-gym simulate``: one operating point -> DTE trace, phase portrait + Poincare points, spectrum, class.

Example::

    ecvt-gym simulate --speed-rpm 6000 --torque-nm 100 --out out/simulate --json

writes ``simulate_6000rpm_100Nm.png`` (and the same name ``.json``) into ``--out`` (default ``out/simulate``)
and prints the motion class and the DTE statistics (as one JSON object with ``--json``).  The work is
:func:`ecvt_gym.analysis.operating_point.simulate_point`; the gear and model options are those of every gear
command (:func:`ecvt_gym.cli._common.add_model_arguments`).
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from ecvt_gym.cli._common import add_model_arguments, add_period_arguments, gear_dynamics_from_args
from ecvt_gym.cli._output import add_output_arguments, print_json, staged_output

DESCRIPTION = (
    "Integrate the gear pair at one pinion speed and torque, discard a transient, then record mesh "
    "periods: writes a PNG panel (DTE trace, phase portrait with Poincare points, DTE spectrum) and "
    "prints the motion class (nT / QP / chaos) and DTE statistics."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--speed-rpm", type=float, required=True, help="pinion speed (rpm), in (0, 100000]")
    parser.add_argument(
        "--torque-nm", type=float, required=True, help="pinion torque (N m); negative: coast flank"
    )
    add_period_arguments(parser, n_transient=400, n_record=200)
    parser.add_argument("--lyapunov", action="store_true", help="also compute the largest Lyapunov exponent")
    parser.add_argument("--max-period", type=int, default=32, help="largest period looked for (default 32)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the 0-1 test (default 0)")
    parser.add_argument("--no-plot", action="store_true", help="skip the PNG panel")
    add_output_arguments(parser, "simulate", json_help="print one JSON object instead of text")
    add_model_arguments(parser)


def _number_tag(value: float) -> str:
    return f"{value:g}".replace("-", "m").replace(".", "p")


def _print_text(summary: dict[str, Any]) -> None:
    lam = summary["lyapunov_per_s"]
    k = summary["zero_one_k"]
    f_mesh = summary["mesh_frequency_hz"]
    print(f"{summary['speed_rpm']:g} rpm, {summary['torque_nm']:g} N m (mesh {f_mesh:.1f} Hz)")
    print(f"  motion: {summary['label']} ({summary['kind']}): {summary['reason']}")
    if k is not None:
        print(f"  0-1 test K = {k:.3f}")
    if lam is not None:
        per_period = summary["lyapunov_per_mesh_period"]
        print(f"  largest Lyapunov exponent {lam:.4g} 1/s ({per_period:.4g} per mesh period)")
    print(
        f"  DTE mean {summary['dte_mean_um']:.3f} um, rms {summary['dte_rms_um']:.4f} um, "
        f"range [{summary['dte_min_um']:.3f}, {summary['dte_max_um']:.3f}] um"
    )
    print(
        f"  contact loss {100 * summary['contact_loss_share']:.2f} % of steps, "
        f"back-flank contact {100 * summary['back_contact_share']:.2f} %"
    )
    factor = summary["dynamic_factor"]
    print(
        f"  mesh: contact deflection mean {summary['contact_deflection_mean_um']:.3f} um, "
        f"rms {summary['contact_deflection_rms_um']:.4f} um; force [{summary['mesh_force_min_n']:.1f}, "
        f"{summary['mesh_force_max_n']:.1f}] N, dynamic factor "
        + ("n/a (no load)" if factor is None else f"{factor:.4f}")
    )
    orders = ", ".join(f"{d['order']:.3f}" for d in summary["dominant_orders"][:4])
    print(f"  dominant orders of the mesh frequency: {orders}")
    if "figure" in summary:
        print(f"  figure: {summary['figure']}")


def run(args: argparse.Namespace) -> int:
    from ecvt_gym.analysis.operating_point import simulate_point

    stem = f"simulate_{_number_tag(args.speed_rpm)}rpm_{_number_tag(args.torque_nm)}Nm"
    with staged_output(args.out) as out:
        point = simulate_point(
            gear_dynamics_from_args(args),
            args.speed_rpm,
            args.torque_nm,
            n_transient=args.n_transient,
            n_record=args.n_record,
            lyapunov=args.lyapunov,
            max_period=args.max_period,
            seed=args.seed,
        )
        summary = point.summary
        if not args.no_plot:
            from ecvt_gym.analysis.plots import plot_operating_point

            title = (
                f"{args.speed_rpm:g} rpm, {args.torque_nm:g} N m: {summary['label']}  "
                f"(DTE mean {summary['dte_mean_um']:.2f} um, rms {summary['dte_rms_um']:.3f} um)"
            )
            fig = plot_operating_point(
                point.portrait, point.spectrum, point.classification, point.mesh_frequency_hz, title=title
            )
            fig.savefig(out.path(f"{stem}.png"), dpi=120)
            summary["figure"] = str(out.final(f"{stem}.png"))
        out.path(f"{stem}.json").write_text(json.dumps(summary, indent=2))
    if args.json:
        print_json(summary)
    else:
        _print_text(summary)
    return 0
