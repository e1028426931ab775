"""What the subcommands share: the output folder, the gear and model options, the version, the agents package.

**Output folders.**  Every command that writes files takes ``--out`` (``train``: ``--log-dir``), default
``out/<command>``.  The folder is checked before any work starts: a path that names a file, cannot be created
or cannot be written is refused with one line (``ecvt-gym <cmd>: error: --out PATH: <reason>``, exit 2).  The
files of a run are written into a staging folder beside the target, ``<out>.partial-<pid>/`` (inside the
target, ``<out>/.partial-<pid>/``, when the target's parent cannot be written), and moved into ``<out>`` one
by one (``os.replace``, atomic per file) only once the whole run has succeeded, replacing the files of the
same names from a previous run.  An interrupted run therefore never mixes its files with a previous one:
Ctrl-C leaves ``<out>`` as it was, keeps what was written in the staging folder and prints one line
(``interrupted; partial results in <staging>`` or ``interrupted; nothing written``), exit status 130.  A run
that fails with an error removes its staging folder.  ``train`` is the exception: its run directory is its
own resume point (checkpoints, ``run.json``), so it is written in place and only checked beforehand.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import ModuleType
from typing import Any

from ecvt_gym._validation import check_positive, check_range

__all__ = [
    "CommandInterrupted",
    "OutputFolder",
    "add_gear_arguments",
    "add_model_arguments",
    "add_out_argument",
    "agents_module",
    "check_writable_folder",
    "constant_stiffness_from_args",
    "default_out",
    "dynamic_changes_from_args",
    "gear_dynamics_from_args",
    "gear_from_args",
    "package_version",
    "remove_empty_folders",
    "set_option_default",
    "staged_output",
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


# ----- output folders ---------------------------------------------------------------------------------------


class CommandInterrupted(KeyboardInterrupt):
    """Ctrl-C during a command; ``args[0]`` is the one line that says what was kept."""


def default_out(command: str) -> Path:
    """The default output folder of a command: ``out/<command>``."""
    return Path("out") / command


def add_out_argument(parser: argparse.ArgumentParser, command: str) -> None:
    """``--out`` with the default ``out/<command>`` and the staging rule in its help."""
    parser.add_argument(
        "--out",
        type=Path,
        default=default_out(command),
        help=f"output folder (default {default_out(command)}); files are staged in OUT.partial-PID/ and "
        "moved in when the run has finished",
    )


def _refuse(option: str, path: Path, reason: str) -> ValueError:
    return ValueError(f"{option} {path}: {reason}")


def _os_reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def check_writable_folder(path: str | Path, option: str = "--out") -> tuple[Path, list[Path]]:
    """Create ``path`` (with its parents) if needed and prove a file can be written into it.

    :return: the folder and the folders this call created (outermost first), so an empty result can be undone.
    :raises ValueError: one line naming the option, the path and the reason.
    """
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise _refuse(option, folder, "is a file, not a folder")
    missing: list[Path] = []
    probe = folder
    while not probe.exists():
        missing.append(probe)
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise _refuse(option, folder, f"cannot create the folder: {probe} is a file")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _refuse(option, folder, f"cannot create the folder: {_os_reason(exc)}") from None
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        remove_empty_folders(missing)
        raise _refuse(option, folder, f"cannot write into the folder: {_os_reason(exc)}") from None
    return folder, missing[::-1]


def remove_empty_folders(created: list[Path]) -> None:
    """Remove the folders of ``created`` that are empty, innermost first."""
    for folder in sorted(created, key=lambda p: len(p.parts), reverse=True):
        try:
            folder.rmdir()
        except OSError:
            pass


class OutputFolder:
    """The target folder of a command and the staging folder its files are written into first.

    :param target: the folder the files end in.
    :param option: the option that named it (for messages).
    """

    def __init__(self, target: str | Path, option: str = "--out") -> None:
        self.option = option
        self.target, self._created = check_writable_folder(target, option)
        absolute = Path(os.path.abspath(self.target))
        beside = absolute.parent / f"{absolute.name}.partial-{os.getpid()}"
        try:
            beside.mkdir()
            self.staging = beside
        except OSError:
            inside = self.target / f".partial-{os.getpid()}"
            try:
                inside.mkdir()
            except OSError as exc:
                remove_empty_folders(self._created)
                raise _refuse(
                    option, self.target, f"cannot create a staging folder: {_os_reason(exc)}"
                ) from None
            self.staging = inside

    def path(self, name: str) -> Path:
        """Where to write the file ``name`` now (in the staging folder)."""
        return self.staging / name

    def final(self, name: str) -> Path:
        """The path the file ``name`` will have once the run is committed."""
        return self.target / name

    def _staged_files(self) -> list[Path]:
        return sorted(p for p in self.staging.rglob("*") if not p.is_dir())

    def commit(self) -> list[Path]:
        """Move every staged file into the target (replacing same-named files); return the final paths."""
        moved = []
        for src in self._staged_files():
            dest = self.target / src.relative_to(self.staging)
            dest.parent.mkdir(parents=True, exist_ok=True)
            os.replace(src, dest)
            moved.append(dest)
        shutil.rmtree(self.staging, ignore_errors=True)
        return moved

    def abandon(self, keep_partial: bool) -> str:
        """Give the run up: keep the staged files (``keep_partial``) or remove them; say what is left."""
        if keep_partial and self._staged_files():
            return f"interrupted; partial results in {self.staging}"
        shutil.rmtree(self.staging, ignore_errors=True)
        remove_empty_folders(self._created)
        return "interrupted; nothing written"


@contextmanager
def staged_output(target: str | Path, option: str = "--out") -> Iterator[OutputFolder]:
    """Check ``target``, yield its :class:`OutputFolder`; commit on success, abandon on any exception.

    Ctrl-C inside the block becomes :class:`CommandInterrupted` carrying the line to print.  A failure while
    the files are moved in (Ctrl-C, a full disk) leaves the files not yet moved in the staging folder.
    """
    folder = OutputFolder(target, option)
    try:
        yield folder
    except KeyboardInterrupt:
        raise CommandInterrupted(folder.abandon(keep_partial=True)) from None
    except BaseException:
        folder.abandon(keep_partial=False)
        raise
    try:
        folder.commit()
    except KeyboardInterrupt:
        raise CommandInterrupted(
            f"interrupted while moving the files into {folder.target}; the rest are in {folder.staging}"
        ) from None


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
        default="sinusoid",
        help="sinusoid: slice TVMS and the imposed STE (--ste-um), the paper's model; teeth: the loaded "
        "contact of the default EV micro-geometry (ev_micro_geometry) drives stiffness, STE and backlash "
        "[sinusoid]",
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


def gear_dynamics_from_args(args: argparse.Namespace) -> Any:
    """The :class:`ecvt_gym.dynamics.GearDynamics` of the gear-pair and model options."""
    from ecvt_gym.dynamics import DynamicParameters, GearDynamics

    params = DynamicParameters(**dynamic_changes_from_args(args))
    gear = gear_from_args(args)
    stiffness = constant_stiffness_from_args(args)
    excitation = getattr(args, "excitation", "sinusoid")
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
