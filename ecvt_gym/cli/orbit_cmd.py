"""``ecvt-gym orbit``: a periodic orbit by shooting, its Floquet multipliers and its contact pattern.

Example::

    ecvt-gym orbit --speed-rpm 9000 --torque-nm 10 --period 1 --out out/orbit
    ecvt-gym orbit --single-dof --omega 0.65 --alternating-force 0.1

writes into ``--out`` (default ``out/orbit``) ``orbit.png`` (the DTE and the mesh deflection over the orbit
with the backlash band; the multipliers in the complex plane with the unit circle), ``orbit.npz`` (section
state, Jacobian, multipliers, the deflection and DTE at every RK4 step) and ``orbit.json`` (the summary, also
printed with ``--json``).  The work is :func:`ecvt_gym.analysis.orbits.find_periodic_orbit`.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from ecvt_gym._validation import check_int_range
from ecvt_gym.cli._motion_options import add_system_arguments, operating_point, system_from_args
from ecvt_gym.cli._output import add_output_arguments, print_json, staged_output, write_json

DESCRIPTION = (
    "Find an nT periodic orbit by Newton shooting on the mesh-period Poincare map (Jacobian "
    "from the variational equations), with its Floquet multipliers and contact pattern."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--period", type=int, default=1, help="n of the nT orbit (default 1)")
    parser.add_argument(
        "--n-transient", type=int, default=200, help="mesh periods integrated before Newton (default 200)"
    )
    parser.add_argument(
        "--finite-differences", action="store_true", help="Newton with a finite-difference Jacobian (check)"
    )
    add_output_arguments(parser, "orbit")
    add_system_arguments(parser)


def _figure(orbit: Any, path: Any, title: str) -> None:
    import matplotlib.pyplot as plt

    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained", width_ratios=(2, 1))
    steps = np.arange(orbit.dte_m.size) / orbit.steps_per_period
    ax0.plot(steps, orbit.dte_m * 1e6, label="DTE")
    ax0.plot(steps, orbit.mesh_deflection_m * 1e6, label="mesh deflection")
    b = orbit.half_backlash_m * 1e6
    ax0.axhspan(-b, b, color="0.9", label="backlash |delta| <= b")
    ax0.set_xlabel("mesh periods")
    ax0.set_ylabel("um")
    ax0.legend(fontsize=8)
    ax0.set_title(f"{orbit.label} orbit, {title}, {'stable' if orbit.stable else 'unstable'}")
    t = np.linspace(0, 2 * np.pi, 200)
    ax1.plot(np.cos(t), np.sin(t), color="0.5", lw=0.8)
    ax1.plot(orbit.multipliers.real, orbit.multipliers.imag, "x", color="C3")
    ax1.set_aspect("equal")
    ax1.set_title("Floquet multipliers")
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(args: argparse.Namespace) -> int:
    from ecvt_gym.analysis.orbits import find_periodic_orbit

    period = check_int_range("--period", args.period, 1, 4096)
    n_transient = check_int_range("--n-transient", args.n_transient, 0)
    with staged_output(args.out) as out:
        system = system_from_args(args)
        model, speed, torque, title = operating_point(system, args)
        orbit = find_periodic_orbit(
            model,
            speed,
            torque,
            period=period,
            n_transient=n_transient,
            jacobian="finite_difference" if args.finite_differences else "variational",
        )
        _figure(orbit, out.path("orbit.png"), title)
        np.savez_compressed(
            out.path("orbit.npz"),
            state=orbit.state,
            jacobian=orbit.jacobian,
            multipliers=orbit.multipliers,
            mesh_deflection_m=orbit.mesh_deflection_m,
            dte_m=orbit.dte_m,
            poincare_states=orbit.poincare_states,
        )
        summary = write_json(out.path("orbit.json"), {"operating_point": title, **orbit.summary()})
    if args.json:
        print_json(summary)
    else:
        mu = ", ".join(f"{abs(m):.4f}" for m in orbit.multipliers[:4])
        print(f"{orbit.label} orbit at {title}: {'stable' if orbit.stable else 'unstable'}, |mu| {mu} ...")
        print(f"  Newton iterations {orbit.newton_iterations}, residual {orbit.residual:.2g}")
        print(f"  files in {args.out}: orbit.png, .npz, .json")
    return 0
