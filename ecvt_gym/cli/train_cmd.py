"""``ecvt-gym train``: PPO or SAC training on ECVTGear-v0 (the work of ``ecvt_gym_agents.train``).

Needs the ``[train]`` extra; without it the command says so in one line.  Run directories go under
``--log-dir`` (default ``out/train``).  A run directory is its own resume point (checkpoints and run record,
written as training goes), so it is written in place rather than staged; ``ecvt_gym_agents.train`` checks
``--log-dir`` and ``--export`` before training starts and answers Ctrl-C with the line to resume from.
"""

from __future__ import annotations

import argparse
import shlex
import sys

from ecvt_gym.cli._common import agents_module, set_option_default, train_extra_needed
from ecvt_gym.cli._output import default_out

DESCRIPTION = (
    "Train PPO or SAC on ECVTGear-v0 from a zoo-style YAML file (its algo key); resumable, with checkpoints, "
    "evaluation on a held-out cycle and TensorBoard logs."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``train`` (those of ``ecvt_gym_agents.train.add_arguments``)."""
    agents_module("train").add_arguments(parser)
    set_option_default(parser, "log_dir", str(default_out("train")))


def run(args: argparse.Namespace) -> int:
    """Train; prints the run directory, timesteps, wall time and fps."""
    command = " ".join(shlex.quote(a) for a in ["ecvt-gym", *sys.argv[1:]])
    with train_extra_needed():
        return agents_module("train").run_from_args(args, command=command)
