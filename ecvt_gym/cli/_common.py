"""What the subcommands share: the version, option defaults, the gear and model options, the agents package.

The output folders of the commands (``--out``, staging, ``--json``) are :mod:`ecvt_gym.cli._output`.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
from collections.abc import Iterator
from contextlib import contextmanager
from types import ModuleType
from typing import Any

from ecvt_gym._validation import check_positive, check_range

__all__ = [
    "add_gear_arguments",
    "add_model_arguments",
    "add_period_arguments",
    "agents_module",
    "constant_stiffness_from_args",
    "dynamic_changes_from_args",
    "check_excitation_options",
    "gear_dynamics_from_args",
    "gear_from_args",
    "package_version",
    "set_option_default",
    "train_extra_needed",
]

#: The modules of the ``[train]`` extra; a missing one is reported as the missing extra.
TRAIN_EXTRA_MODULES = ("stable_baselines3", "torch", "tensorboard", "rich")


# ----- version ----------------------------------------------------------------------------------------------


def package_version() -> str:
    """The installed distribution's version (``importlib.metadata``), else ``ecvt_gym.__version__``."""
    from importlib import metadata

    try:
        return metadata.version("ecvt-gym")
    except metadata.PackageNotFoundError:
        import ecvt_gym

        return str(getattr(ecvt_gym, "__version__", "unknown"))


# ----- options ----------------------------------------------------------------------------------------------


def add_period_arguments(
    parser: argparse.ArgumentParser, n_transient: int, n_record: int, per: str = ""
) -> None:
    """``--n-transient``, ``--n-record``: mesh periods discarded, then recorded (``per``: " per speed")."""
    parser.add_argument(
        "--n-transient",
        type=int,
        default=n_transient,
        help=f"discarded mesh periods{per} (default {n_transient})",
    )
    parser.add_argument(
        "--n-record", type=int, default=n_record, help=f"recorded mesh periods{per} (default {n_record})"
    )


def set_option_default(parser: argparse.ArgumentParser, dest: str, value: Any) -> None:
    """Give the option stored in ``dest`` a new default, named in its help (for options defined elsewhere)."""
    for action in parser._actions:
        if action.dest == dest:
            action.default = value
            action.help = f"{action.help} (default {value})"
            return
    raise KeyError(dest)


# ----- gear pair and gear model options ---------------------------------------------------------------------

# HelicalGearPair field -> help text for its command-line option
_GEAR_OPTIONS: dict[str, str] = {
    "teeth_pinion": "pinion teeth z_1",
    "teeth_gear": "gear teeth z_2",
    "normal_module_mm": "normal module m_n (mm)",
    "normal_pressure_angle_deg": "normal pressure angle alpha_n (deg)",
    "helix_angle_deg": "helix angle beta (deg, 0 = spur)",
    "face_width_mm": "face width B (mm)",
    "profile_shift_pinion": "profile shift x_1",
    "profile_shift_gear": "profile shift x_2",
    "addendum_factor": "addendum factor h_a*",
    "clearance_factor": "bottom clearance factor c*",
    "youngs_modulus_pa": "Young's modulus (Pa)",
    "poisson_ratio": "Poisson ratio",
    "density_kg_m3": "density (kg/m^3)",
    "bore_diameter_pinion_mm": "pinion bore diameter (mm; default: root diameter / 2)",
    "bore_diameter_gear_mm": "gear bore diameter (mm; default: root diameter / 2)",
    "tip_diameter_pinion_mm": "pinion tip diameter from a drawing (mm; default: from h_a*, x)",
    "tip_diameter_gear_mm": "gear tip diameter from a drawing (mm; default: from h_a*, x)",
    "centre_distance_mm": "working centre distance a_w (mm; default: the backlash-free value)",
    "rack_root_radius_factor": "basic-rack root fillet radius rho_fP / m_n (default: c* / (1 - sin alpha_n))",
}


def add_gear_arguments(parser: argparse.ArgumentParser) -> None:
    """Add one ``--<field>`` option per gear-pair field (``--teeth-pinion``, ``--helix-angle-deg``, ...)."""
    from ecvt_gym.gear import HelicalGearPair

    defaults = HelicalGearPair()
    group = parser.add_argument_group("gear pair (defaults: MODEL.md section 1)")
    for f in dataclasses.fields(HelicalGearPair):
        if not f.init:
            continue
        default = getattr(defaults, f.name)
        kind = int if f.name.startswith("teeth") else float
        shown = "auto" if default is None else default
        group.add_argument(
            "--" + f.name.replace("_", "-"),
            dest="gear_" + f.name,
            type=kind,
            default=None,
            metavar="N" if kind is int else "X",
            help=f"{_GEAR_OPTIONS.get(f.name, f.name)} [{shown}]",
        )


def gear_from_args(args: argparse.Namespace) -> Any:
    """The :class:`ecvt_gym.gear.HelicalGearPair` of the options of :func:`add_gear_arguments`."""
    from ecvt_gym.gear import HelicalGearPair

    kwargs = {}
    for f in dataclasses.fields(HelicalGearPair):
        value = getattr(args, "gear_" + f.name, None)
        if f.init and value is not None:
            kwargs[f.name] = value
    return HelicalGearPair(**kwargs)


def add_model_arguments(parser: argparse.ArgumentParser) -> None:
    """The gear-pair options and the gear-model options (damping, backlash, STE, a constant stiffness)."""
    add_gear_arguments(parser)
    g = parser.add_argument_group("gear model (defaults: docs/dynamics.md)")
    g.add_argument("--mesh-damping-ratio", type=float, default=None, help="mesh damping ratio zeta_m (-)")
    g.add_argument("--bearing-damping-ratio", type=float, default=None, help="bearing damping ratio (-)")
    g.add_argument(
        "--half-backlash-um", type=float, default=None, help="half backlash b along the normal (um)"
    )
    g.add_argument("--ste-um", type=float, default=None, help="static transmission error amplitude (um)")
    g.add_argument(
        "--constant-stiffness-n-per-m",
        type=float,
        default=None,
        help="replace the TVMS table by a constant mesh stiffness (N/m) for quick studies",
    )
    g.add_argument(
        "--excitation",
        choices=("sinusoid", "teeth"),
        default=None,
        help="sinusoid: slice TVMS and the imposed STE (--ste-um), the paper's model; teeth: the loaded "
        "contact of the default EV micro-geometry (ev_micro_geometry) drives stiffness, STE and backlash "
        "[analysis commands: sinusoid; demo: teeth, the environment's default]",
    )


def dynamic_changes_from_args(args: argparse.Namespace) -> dict[str, float]:
    """The :class:`ecvt_gym.dynamics.DynamicParameters` fields the model options change (SI units)."""
    changes: dict[str, float] = {}
    if args.mesh_damping_ratio is not None:
        changes["mesh_damping_ratio"] = args.mesh_damping_ratio
    if args.bearing_damping_ratio is not None:
        changes["bearing_damping_ratio"] = args.bearing_damping_ratio
    if args.half_backlash_um is not None:
        changes["half_backlash_m"] = (
            check_range("--half-backlash-um", args.half_backlash_um, 0.0, 1000.0) * 1e-6
        )
    if args.ste_um is not None:
        changes["ste_amplitude_m"] = check_range("--ste-um", args.ste_um, 0.0, 1000.0) * 1e-6
    return changes


def constant_stiffness_from_args(args: argparse.Namespace) -> float | None:
    """``--constant-stiffness-n-per-m`` checked (N/m), or None for the TVMS table."""
    if args.constant_stiffness_n_per_m is None:
        return None
    return check_positive("--constant-stiffness-n-per-m", args.constant_stiffness_n_per_m, "N/m")


def check_excitation_options(args: argparse.Namespace, default: str) -> str:
    """``--excitation`` (or the command's ``default``), refusing ``--ste-um`` where the teeth set the STE."""
    excitation = getattr(args, "excitation", None) or default
    if excitation == "teeth" and getattr(args, "ste_um", None) is not None:
        raise ValueError(
            "--ste-um acts only with --excitation sinusoid (the teeth set the transmission error)"
        )
    return excitation


def gear_dynamics_from_args(args: argparse.Namespace) -> Any:
    """The :class:`ecvt_gym.dynamics.GearDynamics` of the gear-pair and model options."""
    from ecvt_gym.dynamics import DynamicParameters, GearDynamics

    params = DynamicParameters(**dynamic_changes_from_args(args))
    gear = gear_from_args(args)
    stiffness = constant_stiffness_from_args(args)
    excitation = check_excitation_options(args, "sinusoid")
    if excitation == "teeth":
        if stiffness is not None:
            raise ValueError(
                "--excitation teeth takes the stiffness from the loaded contact: "
                "drop --constant-stiffness-n-per-m"
            )
        from ecvt_gym.gear import LoadedContact, ev_micro_geometry

        stiffness = LoadedContact(gear, ev_micro_geometry(gear))
    elif stiffness is None:
        from ecvt_gym.gear.tvms import MeshStiffness

        stiffness = MeshStiffness(gear)
    return GearDynamics(gear=gear, params=params, stiffness=stiffness)


# ----- the agents package (the [train] extra) ---------------------------------------------------------------


def _missing_extra(exc: ModuleNotFoundError) -> ValueError:
    return ValueError(f"needs the [train] extra (pip install 'ecvt-gym[train]'); missing module {exc.name!r}")


def agents_module(name: str) -> ModuleType:
    """``ecvt_gym_agents.<name>`` (the installed agents package), imported when a command needs it.

    :raises ValueError: one line naming the ``[train]`` extra when the package or a dependency is missing.
    """
    try:
        return importlib.import_module(f"ecvt_gym_agents.{name}")
    except ModuleNotFoundError as exc:
        missing = exc.name or ""
        if (
            missing in ("ecvt_gym_agents", f"ecvt_gym_agents.{name}")
            or missing.split(".")[0] in TRAIN_EXTRA_MODULES
        ):
            raise _missing_extra(exc) from None
        raise


@contextmanager
def train_extra_needed() -> Iterator[None]:
    """Turn a missing ``[train]`` dependency met while the command runs into the one-line message."""
    try:
        yield
    except ModuleNotFoundError as exc:
        if exc.name and exc.name.split(".")[0] in TRAIN_EXTRA_MODULES:
            raise _missing_extra(exc) from None
        raise
