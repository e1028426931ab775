"""Entry point of the ``ecvt-gym`` console command (also ``python -m ecvt_gym``).

Each subcommand ``<name>`` lives in the module ``ecvt_gym.cli.<name>_cmd`` and exposes ``DESCRIPTION`` (the
paragraph of its ``--help``), ``add_arguments(parser)`` (registers its options) and ``run(args) -> int``
(parses nothing more, calls the library, prints, returns the exit code).  Only the module of the command given
is imported, so ``ecvt-gym geometry`` does not pay for matplotlib or the agents package; the others are listed
by name and help line.  Exit codes: 0 done; 2 a bad option or an output folder that cannot be written (one
line naming it); 1 a file-system failure during the run; 130 interrupted (Ctrl-C, one line saying what was
kept).  Output folders and the staging of files are described in :mod:`ecvt_gym.cli._output`.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from ecvt_gym.cli._common import package_version
from ecvt_gym.cli._output import CommandInterrupted

# subcommand name (its module: ecvt_gym.cli.<name>_cmd) -> one-line help
SUBCOMMANDS: dict[str, str] = {
    "geometry": "gear report: every derived quantity with units",
    "tvms": "TVMS at constant torques and under torque ramps (PNG plot, CSV/NPZ data)",
    "simulate": "one operating point: DTE trace, phase portrait, Poincare map, motion class",
    "bifurcation": "speed sweep: bifurcation diagram by motion class, Lyapunov exponent, NPZ/CSV/JSON",
    "orbit": "periodic orbit by shooting: Floquet multipliers, contact pattern",
    "continue": "continue an orbit: folds, period doublings, grazing, frequency response",
    "basins": "basins of attraction on a grid of initial conditions",
    "map": "regime map over speed x torque: motion class and Lyapunov exponent",
    "reproduce": "regenerate the paper's figure set (TVMS, bifurcation, phase/Poincare) with an index page",
    "demo": "drive part of a cycle in ECVTGear-v0 with a simple rule; summary table and dashboard",
    "train": "train a PPO ratio-scheduling agent (Stable-Baselines3; the [train] extra)",
    "evaluate": "evaluate PPO and the baselines on held-out drive cycles (the [train] extra)",
}

_EPILOG = (
    "Every command that writes files takes --out (train: --log-dir), default out/<command>; the folder is "
    "checked before the work starts and the files are moved in only when the run has finished."
)


def _selected_command(argv: list[str]) -> str | None:
    for arg in argv:
        if not arg.startswith("-"):
            return arg if arg in SUBCOMMANDS else None
    return None


def build_parser(
    command: str | None = None,
) -> tuple[argparse.ArgumentParser, argparse.ArgumentParser | None]:
    """The top-level parser, with the full parser of ``command`` (None: every command as a name only).

    :return: the top-level parser and the subcommand's parser (None when no command is selected).
    """
    parser = argparse.ArgumentParser(
        prog="ecvt-gym",
        description="Helical gear dynamics of electric CVTs: geometry, TVMS, bifurcation studies, RL "
        "environment.",
        epilog=_EPILOG,
    )
    parser.add_argument("--version", action="version", version=f"ecvt-gym {package_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    selected = None
    for name, help_text in SUBCOMMANDS.items():
        if name == command:
            module = importlib.import_module(f"ecvt_gym.cli.{name}_cmd")
            selected = sub.add_parser(name, help=help_text, description=module.DESCRIPTION)
            module.add_arguments(selected)
            selected.set_defaults(func=module.run)
        else:
            sub.add_parser(name, help=help_text)
    return parser, selected


def main(argv: list[str] | None = None) -> int:
    """Run ``ecvt-gym`` with ``argv`` (default: the process arguments); return the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    command = _selected_command(argv)
    try:
        return _run(argv, command)
    except KeyboardInterrupt as exc:
        message = exc.args[0] if isinstance(exc, CommandInterrupted) else "interrupted; nothing written"
        print(f"{'ecvt-gym ' + command if command else 'ecvt-gym'}: {message}", file=sys.stderr)
        return 130


def _run(argv: list[str], command: str | None) -> int:
    try:
        parser, sub_parser = build_parser(command)
    except (ValueError, TypeError) as exc:  # the command's options need a missing extra
        print(f"ecvt-gym {command}: error: {exc}", file=sys.stderr)
        return 2
    args, extras = parser.parse_known_args(argv)
    if extras:
        before_command = extras[0] in argv and argv.index(extras[0]) < argv.index(args.command)
        (parser if before_command or sub_parser is None else sub_parser).error(
            f"unrecognized arguments: {' '.join(extras)}"
        )
    try:
        return int(args.func(args) or 0)
    except (ValueError, TypeError) as exc:
        print(f"ecvt-gym {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        where = f": {exc.filename}" if exc.filename else ""
        print(f"ecvt-gym {args.command}: error{where}: {exc.strerror or exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
