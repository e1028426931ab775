"""``ecvt-gym geometry``: the gear report (every derived quantity with its unit), text or ``--json``.

The gear-pair options (one per :class:`ecvt_gym.gear.HelicalGearPair` field) are those of every gear command
(:func:`ecvt_gym.cli._common.add_gear_arguments`).  Writes no files.
"""

from __future__ import annotations

import argparse
import dataclasses

from ecvt_gym.cli._common import add_gear_arguments, gear_from_args
from ecvt_gym.cli._output import print_json

DESCRIPTION = (
    "Derived geometry of the helical (or spur) gear pair: transverse quantities, base/tip/"
    "root radii, working pressure angle and centre distance, line of action, contact ratios."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_gear_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print JSON (machine readable) instead of text")
    parser.add_argument(
        "--stiffness",
        action="store_true",
        help="also report the slice-stiffness fits, ISO 6336-1 stiffness and mean TVMS at 10/70/130/190 N m",
    )


def run(args: argparse.Namespace) -> int:
    gear = gear_from_args(args)
    report = gear.report()
    stiffness = None
    if args.stiffness:
        from ecvt_gym.gear.stiffness_report import stiffness_summary

        stiffness = stiffness_summary(gear)
    if args.json:
        payload: dict = {
            "gear": {f.name: getattr(gear, f.name) for f in dataclasses.fields(gear) if f.init},
            "geometry": report,
        }
        if stiffness is not None:
            payload["stiffness"] = stiffness
        print_json(payload)
        return 0
    width = max(len(k) for k in report)
    print(
        f"ecvt-gym gear report: z {gear.teeth_pinion}/{gear.teeth_gear}, m_n {gear.normal_module_mm:g} mm, "
        f"beta {gear.helix_angle_deg:g} deg"
    )
    for name, row in report.items():
        print(f"  {name:<{width}}  {row['value']:>14.6f}  {row['unit']:<7} {row['description']}")
    if stiffness is not None:
        print(
            "slice stiffness cubic fits K(X) = A0 + A1 X + A2 X^2 + A3 X^3 (N/(um mm), X = r - r_ref in mm):"
        )
        for member, fit in stiffness["slice_fit"].items():
            a = ", ".join(f"{c:.6g}" for c in fit["coefficients_n_per_um_mm"])
            print(
                f"  {member:<6} A = [{a}], r_ref {fit['x_origin_mm']:.4f} mm, "
                f"max fit error {100 * fit['max_relative_error']:.3f} % (kernel spline "
                f"{100 * fit['piecewise_roll_spline_max_relative_error']:.4f} %)"
            )
        iso = stiffness["iso6336"]
        print(
            f"ISO 6336-1 (method B): c' {iso['single_stiffness_n_per_mm_um']:.3f} N/(mm um), c_gamma_alpha "
            f"{iso['mesh_stiffness_c_gamma_alpha_n_per_mm_um']:.3f} N/(mm um), mean mesh stiffness "
            f"{iso['mean_mesh_stiffness_transverse_n_per_m']:.4e} N/m transverse = "
            f"{iso['mean_mesh_stiffness_normal_n_per_m']:.4e} N/m along the tooth normal"
        )
        print("TVMS (slice theory, along the tooth normal):")
        for row in stiffness["tvms"].values():
            print(
                f"  {row['torque_nm']:>7g} N m: mean {row['mean_normal_n_per_m']:.4e}  min "
                f"{row['min_normal_n_per_m']:.4e}  max {row['max_normal_n_per_m']:.4e} N/m  "
                f"(model / ISO {row['ratio_to_iso']:.3f})"
            )
    return 0
