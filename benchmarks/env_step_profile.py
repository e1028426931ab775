"""Where an ``ECVTGear-v0`` step's time goes: wall time per env step inside each part of the interval.

Run ``python -m benchmarks.env_step_profile [--steps 2500] [--fixed-window]``. Seeded random actions at the
default settings (``--fixed-window``: 0.1's fixed 10 + 10 window, ``settle_max_periods=0``), after a warm-up;
each listed function is wrapped with a wall-clock counter (``bench_env.counted``) for the measured steps (the
wrappers add well under a microsecond per call), and the table gives the time per env step inside it and its
calls per step. The rows nest (``read_window`` holds the compiled window, its settling chunks and the
results): they do not sum. It is the map for the compiled interval step (docs/performance.md, open levers),
not a target.
"""

from __future__ import annotations

import argparse

import gymnasium

import ecvt_gym  # noqa: F401  (registers ECVTGear-v0)
from ecvt_gym.drivetrain import powertrain, variator
from ecvt_gym.dynamics import jobs, model
from ecvt_gym.envs import actions, ecvt_gear, gear_window, indicators, interval, reward

from .bench_env import counted, random_steps, seeded_warm_up

#: (label, owner, attribute): the parts of a step, outermost first; a module attribute is wrapped where its
#: caller looks it up (the env calls interval.begin_interval through ecvt_gear, and so on)
PARTS = (
    ("env.step", ecvt_gear.ECVTGearEnv, "step"),
    ("begin_interval", ecvt_gear, "begin_interval"),
    ("  variator.apply", variator.Variator, "apply"),
    ("  drivetrain.interval_ramp", powertrain.Drivetrain, "interval_ramp"),
    ("  prepare_window", interval, "prepare_window"),
    ("    window_breakpoints", gear_window, "window_breakpoints"),
    ("    GearDynamics.job", model.GearDynamics, "job"),
    ("end_interval", ecvt_gear, "end_interval"),
    ("  read_window", interval, "read_window"),
    ("    compiled gear window", jobs, "integrate_stretch"),
    ("    StretchJob.section_dte", jobs.StretchJob, "section_dte"),
    ("    StretchJob.result", jobs.StretchJob, "result"),
    ("    motion_code", indicators, "motion_code"),
    ("  GearReward", reward.GearReward, "__call__"),
    ("RatioActions.command", actions.RatioActions, "command"),
    ("env._finish (incl. observation)", ecvt_gear.ECVTGearEnv, "_finish"),
    ("  env._get_obs", ecvt_gear.ECVTGearEnv, "_get_obs"),
)


def profile(n_steps: int, fixed_window: bool = False, seed: int = 0) -> tuple[float, dict[str, list[float]]]:
    """``(us per env step, {label: [us per env step, calls per env step]})`` over ``n_steps`` seeded steps."""
    kwargs = {"settle_max_periods": 0} if fixed_window else {}
    env = gymnasium.make("ECVTGear-v0", **kwargs)
    seeded_warm_up(env, seed, 100)
    with counted(PARTS) as counters:
        wall, _ = random_steps(env, n_steps)
    env.close()
    per_step = {label: [s / n_steps * 1e6, calls / n_steps] for label, (s, calls) in counters.items()}
    return wall / n_steps * 1e6, per_step


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2500)
    parser.add_argument("--fixed-window", action="store_true", help="0.1's fixed 10 + 10 window")
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error(f"--steps must be >= 1, got {args.steps}")
    step_us, parts = profile(args.steps, args.fixed_window)
    print(f"{step_us:.0f} us per env step ({1e6 / step_us:.0f} steps/s with the counters)")
    print("| part | us per env step | calls per env step |")
    print("|---|---|---|")
    for label, (us, calls) in parts.items():
        indent = len(label) - len(label.lstrip())  # nesting, kept visible in rendered Markdown
        print(f"| {'&nbsp;' * indent}{label.lstrip()} | {us:.1f} | {calls:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
