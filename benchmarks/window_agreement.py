"""Gear-window agreement: the chaos penalty of a fixed schedule under each window setting against a long
200-period reference, and the steps per second of each setting measured in the same run.

Run ``python -m benchmarks.window_agreement [--cycle us06] [--steps N]``.  The schedule is the efficiency
rule's (:class:`ecvt_gym_agents.baselines.EfficiencyOptimalPolicy`), recorded once and replayed as commands in
every setting (the drivetrain does not depend on the gear window, so every setting drives the same ratios).
The chaos penalty is the weighted sum of the Poincare spread, aperiodicity and contact-loss terms; the
reported share is ``|P - P_ref| / P_ref`` over the cycle (not shown where ``P_ref`` is about 0: periodic
motion everywhere, as with the teeth-driven mesh on UDDS), and the excess ``|P - P_ref|`` over the
reference's cycle return.  ``--excitation sinusoid`` replays it on the imposed-STE mesh of 0.1.  Ratios
only, no wall-clock claims beyond the run.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ecvt_gym.envs import ECVTGearEnv

CHAOS_TERMS = ("poincare_spread", "aperiodic", "contact_loss_share")

#: the settings compared: name -> ECVTGearEnv keywords of the gear window
SETTINGS = {
    "reference 190+10": {"n_transient": 190, "n_record": 10, "settle_max_periods": 0},
    "fixed 10+10": {"n_transient": 10, "n_record": 10, "settle_max_periods": 0},
    "fixed 40+10": {"n_transient": 40, "n_record": 10, "settle_max_periods": 0},
    "settled 10+10 cap 100": {"n_transient": 10, "n_record": 10, "settle_max_periods": 100},
    "settled 6+10 cap 96": {"n_transient": 6, "n_record": 10, "settle_max_periods": 96},
    "settled 10+10 cap 200": {"n_transient": 10, "n_record": 10, "settle_max_periods": 200},
}


def rule_commands(cycle: str, n_steps: int | None, excitation: str = "teeth") -> list[float]:
    """The efficiency rule's commanded ratios along the whole cycle (or its first ``n_steps``)."""
    from ecvt_gym_agents.baselines import EfficiencyOptimalPolicy

    env = ECVTGearEnv(cycle=cycle, action_type="ratio", n_transient=4, n_record=8, excitation=excitation)
    obs, _ = env.reset(seed=0)
    policy = EfficiencyOptimalPolicy(env=env)
    commands = []
    done = False
    while not done and (n_steps is None or len(commands) < n_steps):
        action, _ = policy.predict(obs)
        commands.append(float(action[0]))
        obs, _, term, trunc, _ = env.step(action)
        done = term or trunc
    return commands


def replay(cycle: str, commands: list[float], excitation: str = "teeth", **window: int) -> dict[str, float]:
    """Chaos penalty, total reward and steps per second of the commands under one window setting."""
    env = ECVTGearEnv(cycle=cycle, action_type="ratio", excitation=excitation, **window)
    env.reset(seed=0)
    env.step(np.array([commands[0]], np.float32))  # compile and warm outside the clock
    env.reset(seed=0)
    w = env.reward_function.weights
    chaos = total = dte = 0.0
    periods = []
    t0 = time.perf_counter()
    for c in commands:
        _, reward, term, trunc, info = env.step(np.array([c], np.float32))
        chaos += sum(getattr(w, k) * info[k] for k in CHAOS_TERMS)
        total += reward
        dte += info["dte_ac_rms_um"]
        periods.append(info["gear_window_periods"])
        if term or trunc:
            break
    elapsed = time.perf_counter() - t0
    return {
        "chaos": chaos,
        "reward": total,
        "dte_ac_sum_um": dte,
        "steps_per_s": len(periods) / elapsed,
        "mean_periods": float(np.mean(periods)),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycle", default="us06")
    parser.add_argument("--steps", type=int, default=None, help="first N steps only (default: whole cycle)")
    parser.add_argument("--settings", nargs="*", default=list(SETTINGS), help="names of SETTINGS to run")
    parser.add_argument("--excitation", choices=("teeth", "sinusoid"), default="teeth")
    args = parser.parse_args(argv)
    commands = rule_commands(args.cycle, args.steps, args.excitation)
    rows = {name: replay(args.cycle, commands, args.excitation, **SETTINGS[name]) for name in args.settings}
    ref = rows.get("reference 190+10")
    base = rows.get("fixed 10+10")
    print(
        f"cycle {args.cycle}, {len(commands)} steps, efficiency-rule schedule, excitation {args.excitation}"
    )
    print(
        "| window | chaos penalty | share changed vs 200-period ref | excess over ref / cycle return "
        "| sum DTE ac (um) | periods/step | steps/s vs fixed 10+10 |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, r in rows.items():
        # the share is ill-posed where the reference's chaos penalty is about 0 (periodic motion everywhere)
        share = abs(r["chaos"] - ref["chaos"]) / ref["chaos"] if ref and ref["chaos"] > 0.01 else float("nan")
        excess = abs(r["chaos"] - ref["chaos"]) / abs(ref["reward"]) if ref else float("nan")
        speed = r["steps_per_s"] / base["steps_per_s"] if base else float("nan")
        print(
            f"| {name} | {r['chaos']:.2f} | {100 * share:.1f} % | {100 * excess:.3f} % "
            f"| {r['dte_ac_sum_um']:.1f} | {r['mean_periods']:.1f} | {speed:.2f} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
