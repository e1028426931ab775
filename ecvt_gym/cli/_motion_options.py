"""Options shared by the motion-analysis commands (``orbit``, ``continue``, ``basins``, ``map``).

The system is the gear model of the gear and model options (:func:`ecvt_gym.cli._common.add_model_arguments`)
or, with ``--single-dof``, the nondimensional backlash oscillator :class:`ecvt_gym.dynamics.SingleDofBacklash`
(``--zeta``, ``--mean-force``, ``--alternating-force``, ``--kappa``; operating point ``--omega``).
"""

from __future__ import annotations

import argparse
from typing import Any

from ecvt_gym.cli._common import add_model_arguments, gear_dynamics_from_args

__all__ = ["add_system_arguments", "system_from_args", "operating_point"]


def add_system_arguments(parser: argparse.ArgumentParser, operating_point: bool = True) -> None:
    """The gear options, the single-DOF options and (``operating_point``) ``--speed-rpm``, ``--torque-nm``,
    ``--omega``."""
    if operating_point:
        g = parser.add_argument_group("operating point")
        g.add_argument("--speed-rpm", type=float, default=9000.0, help="pinion speed (rpm, default 9000)")
        g.add_argument("--torque-nm", type=float, default=10.0, help="pinion torque (N m, default 10)")
        g.add_argument(
            "--omega", type=float, default=0.65, help="--single-dof: frequency ratio (default 0.65)"
        )
    s = parser.add_argument_group("single-DOF backlash oscillator (Kahraman & Singh form)")
    s.add_argument("--single-dof", action="store_true", help="use the nondimensional single-DOF oscillator")
    s.add_argument("--zeta", type=float, default=0.05, help="damping ratio (default 0.05)")
    s.add_argument("--mean-force", type=float, default=0.1, help="F_m (default 0.1)")
    s.add_argument("--alternating-force", type=float, default=0.1, help="F_a (default 0.1)")
    s.add_argument("--kappa", type=float, default=0.0, help="stiffness variation (default 0)")
    s.add_argument("--steps-per-period", type=int, default=None, help="RK4 steps per mesh period")
    add_model_arguments(parser)


def system_from_args(args: argparse.Namespace) -> Any:
    """The :class:`SingleDofBacklash` (``--single-dof``) or the :class:`GearDynamics` of the options."""
    if args.single_dof:
        from ecvt_gym.dynamics.single_dof import SingleDofBacklash

        extra = {} if args.steps_per_period is None else {"steps_per_period": args.steps_per_period}
        return SingleDofBacklash(
            damping_ratio=args.zeta,
            mean_force=args.mean_force,
            alternating_force=args.alternating_force,
            stiffness_variation=args.kappa,
            **extra,
        )
    return gear_dynamics_from_args(args)


def operating_point(system: Any, args: argparse.Namespace) -> tuple[Any, float, float, str]:
    """(model, speed_rpm, torque_nm, title) of the operating-point options."""
    from ecvt_gym.dynamics.single_dof import SingleDofBacklash

    if isinstance(system, SingleDofBacklash):
        speed = system.speed_rpm(args.omega)
        return system.model, speed, system.torque_nm(), f"single DOF, Omega {args.omega:g}"
    return system, args.speed_rpm, args.torque_nm, f"{args.speed_rpm:g} rpm, {args.torque_nm:g} N m"
