"""``ecvt-gym evaluate``: every policy on held-out cycles -> results table and plots.

Needs the ``[train]`` extra; without it the command says so in one line.  The work is
``ecvt_gym_agents.evaluate.evaluate``; its files (``results.md``, ``.csv``, ``.json``, the PNGs) are staged
beside ``--out`` (default ``out/evaluate``) and moved in at the end (:mod:`ecvt_gym.cli._common`).
"""

from __future__ import annotations

import argparse

from ecvt_gym.cli._common import agents_module, set_option_default, train_extra_needed
from ecvt_gym.cli._output import default_out, staged_output

#: Wall time (s) of ``ecvt-gym evaluate`` with its defaults on the 2-core project machine (as in the README).
DEFAULT_WALL_S = 30


DESCRIPTION = (
    "Run the shipped (or a given) PPO model and the fixed, efficiency-optimal, lookahead and "
    "random baselines deterministically on drive cycles; write results.md, CSV/JSON and PNGs (defaults: "
    f"about {DEFAULT_WALL_S} s on 2 cores)."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``evaluate`` (those of ``ecvt_gym_agents.evaluate.add_arguments``)."""
    agents_module("evaluate").add_arguments(parser)
    set_option_default(parser, "out", str(default_out("evaluate")))


def run(args: argparse.Namespace) -> int:
    """Evaluate; prints the markdown table."""
    with staged_output(args.out) as out, train_extra_needed():
        agents_module("evaluate").evaluate_from_args(args, out_dir=out.staging)
        table = out.path("results.md").read_text(encoding="utf-8")
    print(table)
    return 0
