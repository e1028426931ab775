"""``ecvt-gym demo``: drive a stretch of a cycle in ``ECVTGear-v0`` with a simple rule, print and draw it.

Example::

    ecvt-gym demo --out out/demo --cycle wltc3b --steps 120

The work is :func:`ecvt_gym.envs.demo.run_demo` (one episode with the loss-minimising ratio rule; it writes
``dashboard.png``, ``demo_summary.json`` and ``demo_steps.csv``); this command prints the summary table.  The
files go into ``--out`` (default ``out/demo``; staged and moved in at the end, :mod:`ecvt_gym.cli._common`).
The gear-pair and gear-model options are those of every gear command
(:func:`ecvt_gym.cli._common.add_model_arguments`), passed to the environment's ``gear``, ``dynamics``,
``mesh_stiffness`` and ``excitation`` arguments (the environment's default: the teeth drive the mesh).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from ecvt_gym.cli._common import (
    add_model_arguments,
    check_excitation_options,
    constant_stiffness_from_args,
    dynamic_changes_from_args,
    gear_from_args,
)
from ecvt_gym.cli._output import add_out_argument, staged_output

DESCRIPTION = (
    "Run one short ECVTGear-v0 episode with a loss-minimising ratio rule, print a summary (energy, "
    "DTE, motion classes, reward terms) and write OUT/dashboard.png, OUT/demo_summary.json and "
    "OUT/demo_steps.csv."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ecvt_gym.drivetrain import CYCLE_NAMES

    add_out_argument(parser, "demo")
    parser.add_argument(
        "--cycle", default="wltc3b", choices=list(CYCLE_NAMES), help="drive cycle (default wltc3b)"
    )
    parser.add_argument(
        "--steps", type=int, default=120, help="control intervals of 1 s to drive (default 120)"
    )
    parser.add_argument("--start-s", type=int, default=0, help="cycle second to start at (default 0)")
    parser.add_argument("--seed", type=int, default=0, help="reset seed (default 0)")
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    add_model_arguments(parser)


def _table(summary: dict[str, Any]) -> str:
    s = summary
    lines = [
        f"ECVTGear-v0 demo: {s['cycle']} from {s['start_s']} s, {s['steps']} steps, "
        f"{s['distance_km']:.3f} km",
        "-" * 64,
        f"{'ratio used':32s} {s['ratio_min_used']:.3f} .. {s['ratio_max_used']:.3f}",
        f"{'electrical energy (net)':32s} {s['electrical_wh']:10.2f} Wh",
        f"{'  wheel energy (delivered)':32s} {s['wheel_wh']:10.2f} Wh",
        f"{'  motor loss':32s} {s['motor_loss_wh']:10.2f} Wh",
        f"{'  driveline loss':32s} {s['driveline_loss_wh']:10.2f} Wh",
        f"{'friction brakes':32s} {s['friction_brake_wh']:10.2f} Wh",
        f"{'unmet traction':32s} {s['unmet_wh']:10.2f} Wh  ({s['unmet_steps']} steps)",
        f"{'consumption':32s} {s['consumption_wh_per_km']:10.1f} Wh/km",
        f"{'gear integrated':32s} {100 * s['gear_integrated_share']:10.1f} % of steps",
        f"{'alternating DTE rms mean / max':32s} {s['dte_ac_rms_um_mean']:6.3f} / "
        f"{s['dte_ac_rms_um_max']:.3f} um",
        f"{'motion classes (integrated steps)':32s} "
        + ", ".join(f"{k}: {v}" for k, v in sorted(s["motion_classes"].items())),
        f"{'contact-loss share (mean)':32s} {s['contact_loss_share_mean']:10.4f}",
        f"{'return':32s} {s['return']:10.2f}",
    ]
    lines += [f"{'  ' + k:32s} {v:10.2f}" for k, v in s["reward_terms"].items() if v != 0.0]
    lines += [
        f"{'numerical failure':32s} {s['numerical_failure']}",
        f"{'wall time':32s} {s['wall_s']:10.2f} s",
        f"{'env + rule per step':32s} {s['ms_per_step']:10.2f} ms median, "
        f"{s['ms_per_step_mean']:.2f} ms mean (first step {s['first_step_s']:.2f} s)",
    ]
    return "\n".join(lines)


def _env_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """The environment's gear arguments of the options given (none given: the environment's defaults)."""
    kwargs: dict[str, Any] = {}
    if any(getattr(args, name) is not None for name in vars(args) if name.startswith("gear_")):
        kwargs["gear"] = gear_from_args(args)
    changes = dynamic_changes_from_args(args)
    if changes:
        kwargs["dynamics"] = changes
    stiffness = constant_stiffness_from_args(args)
    if stiffness is not None:
        kwargs["mesh_stiffness"] = stiffness
    excitation = check_excitation_options(args, "teeth")
    if args.excitation is not None:
        kwargs["excitation"] = excitation
    return kwargs


def run(args: argparse.Namespace) -> int:
    from ecvt_gym.envs.demo import run_demo

    with staged_output(args.out) as out:
        summary = run_demo(
            out.staging,
            cycle=args.cycle,
            steps=args.steps,
            start_s=args.start_s,
            seed=args.seed,
            env_kwargs=_env_kwargs(args),
        )
    if args.json:
        print(json.dumps(summary))
    else:
        print(_table(summary))
        names = ("dashboard.png", "demo_summary.json", "demo_steps.csv")
        print("wrote " + ", ".join(str(args.out / n) for n in names))
    sys.stdout.flush()
    return 0
