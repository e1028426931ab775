"""ECVTGear-v0 per-step speed beside its own short-window configuration and the peer RL users know best.

Run ``python -m benchmarks.bench_env_peer [--steps 2000] [--rounds 3]``.  Random actions (seeded), resetting
at episode end, measured in interleaved rounds (A, B, C, A, B, C, ...) so that a load change on the shared
machine hits every contender alike; the best round of each is reported, and only ratios are claimed.  For
the ECVTGear-v0 rows the time inside the compiled gear integration is measured too (the same run's
best round): it bounds the env's rate from above whatever the Python around it costs.


* ``ECVTGear-v0`` at its defaults (settled gear window, ``settle_max_periods=100``);
* ``ECVTGear-v0`` with the fixed short window of 0.1 (``n_transient=10, n_record=10, settle_max_periods=0``);
* gym-electric-motor 3.0.3 ``Cont-CC-PMSM-v0`` (optional: ``pip install gym-electric-motor==3.0.3``; skipped
  with a line when it is not installed);
* ``CartPole-v1``.
"""

from __future__ import annotations

import argparse

import gymnasium

import ecvt_gym  # noqa: F401  (registers ECVTGear-v0)

from .bench_env import env_steps_per_second


def _makers() -> dict[str, object]:
    makers = {
        "ECVTGear-v0 settled (default)": lambda: gymnasium.make("ECVTGear-v0"),
        "ECVTGear-v0 fixed 10+10 window": lambda: gymnasium.make(
            "ECVTGear-v0", n_transient=10, n_record=10, settle_max_periods=0
        ),
        "CartPole-v1": lambda: gymnasium.make("CartPole-v1"),
    }
    try:
        import gym_electric_motor as gem  # noqa: F401

        makers["gym-electric-motor Cont-CC-PMSM-v0"] = lambda: gem.make("Cont-CC-PMSM-v0")
    except ImportError:
        print(
            "gym-electric-motor is not installed: its row is skipped (pip install gym-electric-motor==3.0.3)"
        )
    return makers


def steps_per_second(env: gymnasium.Env, n_steps: int, seed: int) -> tuple[float, float]:
    """Random-action steps per second after a warm-up, and the wall time per step (us) inside the compiled
    gear integration (0 for an env without it): :func:`.bench_env.env_steps_per_second` on ``env``."""
    run = env_steps_per_second(n_steps, seed=seed, env=env)
    return run["rate"], run["kernel_us"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args(argv)
    makers = _makers()
    envs = {name: make() for name, make in makers.items()}
    best = {name: (0.0, 0.0) for name in envs}
    for r in range(args.rounds):
        for name, env in envs.items():
            best[name] = max(best[name], steps_per_second(env, args.steps, seed=r))
    ref = best["ECVTGear-v0 settled (default)"][0]
    print(
        "| env | random-action steps/s (best round) | ECVTGear-v0 default over it | "
        "of which in the compiled gear integration (us/step) | steps/s with nothing else |"
    )
    print("|---|---|---|---|---|")
    for name, (rate, kernel_us) in best.items():
        bound = f"{1e6 / kernel_us:.0f}" if kernel_us > 0.0 else ""
        kernel = f"{kernel_us:.0f}" if kernel_us > 0.0 else ""
        print(f"| {name} | {rate:.0f} | {ref / rate:.2f} | {kernel} | {bound} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
