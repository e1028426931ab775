"""Environment benchmark: ``ECVTGear-v0`` steps per second, and PPO training speed with the env's share.

Run ``python -m benchmarks.bench_env [--quick]``.  Measures:

* env steps per second at default settings: ``gymnasium.make("ECVTGear-v0")``, seeded random actions,
  after a warm-up, resetting at episode end (each step is one second of the drive cycle);
* SB3 PPO training with the repository's hyperparameters (``agents/hyperparams/ppo.yml``, through
  :func:`ecvt_gym_agents.train.train`, DummyVecEnv) for four rollouts: frames per second, and the share of the
  training loop's wall time (``PPO.learn``: what a long run consists of; the one-time set-up of envs, model
  and callbacks is reported apart) spent inside the environment.  The time inside is measured by wrapping
  ``ECVTGearEnv.step``/``reset`` (the environment itself) and ``DummyVecEnv.step_wait``/``reset`` (the
  environment plus the gymnasium and Monitor wrappers) with counters for the duration of the run.
"""

from __future__ import annotations

import contextlib
import functools
import tempfile
import time
from collections.abc import Iterator

import gymnasium

import ecvt_gym  # noqa: F401  (registers ECVTGear-v0)
from ecvt_gym.envs.ecvt_gear import ECVTGearEnv

from ._common import Measure, load_average, run_script

SECTION = "env"


@contextlib.contextmanager
def gear_kernel_timer() -> Iterator[dict[str, float]]:
    """Count the wall time (``"s"``) and the RK4 steps (``"rk4"``) inside the compiled stretch kernel
    (``integrate_stretch``, as :meth:`ecvt_gym.dynamics.StretchJob.run` calls it for the window and for each
    settling chunk) while the block runs."""
    from ecvt_gym.dynamics import jobs as kernels  # StretchJob.run calls jobs.integrate_stretch

    original = kernels.integrate_stretch
    kernel = {"s": 0.0, "rk4": 0}

    def timed(*args):
        t = time.perf_counter()
        status = original(*args)
        kernel["s"] += time.perf_counter() - t
        kernel["rk4"] += (args[3] + args[4]) * args[5]  # (n_transient + n_record) * steps per period
        return status

    timed.signatures = original.signatures  # compiled already: announce_compile stays quiet
    kernels.integrate_stretch = timed
    try:
        yield kernel
    finally:
        kernels.integrate_stretch = original


def random_steps(env: gymnasium.Env, n_steps: int) -> tuple[float, int]:
    """Wall time (s) of ``n_steps`` random-action steps of ``env`` (reset at episode ends), and the resets."""
    resets = 0
    t0 = time.perf_counter()
    for _ in range(n_steps):
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            env.reset()
            resets += 1
    return time.perf_counter() - t0, resets


def seeded_warm_up(env: gymnasium.Env, seed: int, n_steps: int) -> None:
    """Reset ``env`` and seed its action space with ``seed``, then take ``n_steps`` random steps (compilation,
    caches)."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    random_steps(env, n_steps)


def env_steps_per_second(
    n_steps: int, warmup: int = 20, seed: int = 0, env: gymnasium.Env | None = None
) -> dict[str, float]:
    """Steps per second of an env (default: ``ECVTGear-v0`` at its defaults) under seeded random actions,
    and the gear kernel's part of it.

    Returns the rate, the episodes reset, the wall time inside the compiled gear-window kernel
    (:func:`gear_kernel_timer`) and the RK4 steps it took, both per env step.
    """
    owned = env is None
    env = gymnasium.make("ECVTGear-v0") if owned else env
    seeded_warm_up(env, seed, warmup)
    with gear_kernel_timer() as kernel:
        wall, resets = random_steps(env, n_steps)
    if owned:
        env.close()
    return {
        "rate": n_steps / wall,
        "resets": resets,
        "step_us": wall / n_steps * 1e6,
        "kernel_us": kernel["s"] / n_steps * 1e6,
        "rk4_per_step": kernel["rk4"] / n_steps,
    }


@contextlib.contextmanager
def counted(parts) -> Iterator[dict[str, list[float]]]:
    """Wrap every ``(label, owner, attribute)`` of ``parts`` (a method, a module function, a compiled kernel)
    with a wall-clock counter for the duration of the block (restored after): ``{label: [seconds, calls]}``.

    Parts may share a label; only the outermost call of a label counts (a wrapped callable called from inside
    another one of the same label is not counted twice).
    """
    counters: dict[str, list[float]] = {label: [0.0, 0] for label, _, _ in parts}
    depth = dict.fromkeys(counters, 0)
    saved = []
    for label, owner, name in parts:
        original = getattr(owner, name)
        saved.append((owner, name, original))

        @functools.wraps(original)
        def wrapped(*args, _original=original, _label=label, **kwargs):
            if depth[_label]:
                return _original(*args, **kwargs)
            depth[_label] += 1
            t0 = time.perf_counter()
            try:
                return _original(*args, **kwargs)
            finally:
                counters[_label][0] += time.perf_counter() - t0
                counters[_label][1] += 1
                depth[_label] -= 1

        if hasattr(original, "signatures"):  # a compiled kernel: announce_compile reads its signatures
            wrapped.signatures = original.signatures
        setattr(owner, name, wrapped)
    try:
        yield counters
    finally:
        for owner, name, original in reversed(saved):
            setattr(owner, name, original)


def ppo_training_profile(n_timesteps: int, vec_env: str = "batched") -> dict[str, float]:
    """Train PPO with the repository's hyperparameters; fps and time inside the environment.

    Times the whole :func:`ecvt_gym_agents.train.train` call (set-up of the envs, the model and the
    callbacks, and the final save included) and, inside it, ``PPO.learn`` (the training loop: rollouts and
    updates, which is what a long run consists of), ``collect_rollouts`` and ``PPO.train``
    (the gradient updates).
    ``env_s`` is the time in the environment's own methods (``step``, ``begin_step``, ``reset``; with the
    batched vector env the gear windows run outside them, in the vector env), ``vec_env_s`` the time in the
    vector env's ``step_wait``/``reset``: everything on the env side (env, gymnasium and Monitor wrappers,
    the batched windows, the copies of the info dicts).
    :param n_timesteps: total timesteps (all envs together); keep it below the eval and checkpoint
        frequencies of the YAML (20000) so that only training is timed.
    :param vec_env: ``ecvt_gym_agents.train.train``'s ``vec_env`` (``"batched"``: its default; ``"dummy"``).
    """
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    from ecvt_gym_agents.train import load_hyperparams, train
    from ecvt_gym_agents.vec_env import BatchedVecEnv

    hp = load_hyperparams()
    parts = [
        ("env", ECVTGearEnv, "step"),
        ("env", ECVTGearEnv, "begin_step"),
        ("env", ECVTGearEnv, "reset"),
        ("vec_env", DummyVecEnv, "step_wait"),
        ("vec_env", BatchedVecEnv, "step_wait"),
        ("vec_env", DummyVecEnv, "reset"),
        ("learn", PPO, "learn"),
        ("rollouts", PPO, "collect_rollouts"),
        ("updates", PPO, "train"),
    ]
    with tempfile.TemporaryDirectory(prefix="ecvt_bench_ppo_") as log_dir, counted(parts) as timers:
        t0 = time.perf_counter()
        train(
            n_timesteps=n_timesteps,
            log_dir=log_dir,
            vec_env=vec_env,
            progress_bar=False,
            verbose=0,
            command="benchmark",
        )
        wall = time.perf_counter() - t0
    out = {f"{name}_s": seconds for name, (seconds, _) in timers.items()}
    out.update(
        wall_s=wall,
        fps=n_timesteps / out["learn_s"],
        env_calls=timers["env"][1],
        n_envs=hp["n_envs"],
        n_steps=hp["n_steps"],
        n_epochs=hp["n_epochs"],
        batch_size=hp["batch_size"],
    )
    return out


def run(quick: bool = False) -> list[Measure]:
    """All env measures (``quick``: fewer env steps, fewer PPO rollouts)."""
    out: list[Measure] = []
    n_env_steps = 100 if quick else 2000
    load = load_average()[0]
    # best of three runs of the same seeded sequence (the least disturbed: the machine may be shared)
    env = max((env_steps_per_second(n_env_steps) for _ in range(1 if quick else 3)), key=lambda r: r["rate"])
    rate = env["rate"]
    out.append(
        Measure(
            SECTION,
            "env steps per second (default settings)",
            rate,
            "steps/s",
            note=(
                f"gymnasium.make('ECVTGear-v0'), seeded random actions, best of 3 runs of {n_env_steps} "
                f"steps after 20 warm-up steps ({env['resets']} episode resets included); {rate:.0f}x "
                f"faster than real time (a step is 1 s of the cycle); {env['step_us']:.0f} us per step, "
                f"of which {env['kernel_us']:.0f} us in the compiled gear window "
                f"({env['rk4_per_step']:.0f} RK4 steps per env step on average, "
                f"{env['kernel_us'] / max(env['rk4_per_step'], 1.0) * 1e3:.0f} ns each with its tabulation); "
                f"load average {load:.2f}"
            ),
        )
    )
    n_ppo = 2048 if quick else 8192
    load = load_average()[0]
    prof = ppo_training_profile(n_ppo, "batched")  # the default of ecvt_gym_agents.train
    dummy = ppo_training_profile(n_ppo, "dummy")
    learn = prof["learn_s"]
    share = prof["vec_env_s"] / learn
    share_end_to_end = prof["vec_env_s"] / prof["wall_s"]
    d_learn = dummy["learn_s"]
    d_env_share = dummy["env_s"] / d_learn
    d_vec_share = dummy["vec_env_s"] / d_learn
    vec_us = prof["vec_env_s"] / n_ppo * 1e6
    d_env_us = dummy["env_s"] / n_ppo * 1e6
    d_vec_us = dummy["vec_env_s"] / n_ppo * 1e6
    ppo_us = (learn - prof["vec_env_s"]) / n_ppo * 1e6  # PPO's own work per frame (rollout side + updates)
    rollout_us = (prof["rollouts_s"] - prof["vec_env_s"]) / n_ppo * 1e6
    update_us = prof["updates_s"] / n_ppo * 1e6
    why = ""
    if share >= 0.25:
        budget_us = ppo_us / 3.0
        why = (
            f" Missed by {100.0 * share - 25.0:.1f} points: the env side costs {vec_us:.0f} us per frame "
            f"(DummyVecEnv: {d_vec_us:.0f}), PPO's own work {ppo_us:.0f} us ({rollout_us:.0f} us of rollout "
            f"bookkeeping and policy forward passes, {update_us:.0f} us of gradient updates), so a quarter "
            f"would need the env side at {budget_us:.0f} us per frame, less than the "
            f"{env['kernel_us']:.0f} us its gear window takes on one core at the physics' default "
            f"resolution ({env['rk4_per_step']:.0f} RK4 steps per step, each near the latency limit); see "
            "docs/performance.md."
        )
    out.append(
        Measure(
            SECTION,
            "PPO training frames per second",
            prof["fps"],
            "frames/s",
            note=(
                f"ecvt_gym_agents.train.train with agents/hyperparams/ppo.yml (n_envs {prof['n_envs']}, "
                f"n_steps "
                f"{prof['n_steps']}, n_epochs {prof['n_epochs']}, batch {prof['batch_size']}, 1 torch "
                f"thread, vec_env 'batched', the default): {n_ppo} timesteps in {learn:.2f} s of PPO.learn "
                f"(the training loop); the whole train() call, set-up and final save included, "
                f"{prof['wall_s']:.1f} s; with DummyVecEnv {dummy['fps']:.0f} frames/s "
                f"({prof['fps'] / dummy['fps']:.2f}x); load average {load:.2f}"
            ),
        )
    )
    out.append(
        Measure(
            SECTION,
            "share of PPO training time inside the env",
            100.0 * share,
            "%",
            target="< 25 %",
            met=share < 0.25,
            note=(
                f"{prof['vec_env_s']:.2f} s on the env side (the vector env's step_wait/reset: env, "
                f"wrappers, the batched gear windows) of {learn:.2f} s of PPO.learn "
                f"({100.0 * share_end_to_end:.1f} % of the whole train() call, set-up included); with "
                f"DummyVecEnv {100.0 * d_vec_share:.1f} % on the env side, {100.0 * d_env_share:.1f} % "
                f"inside ECVTGearEnv.step/reset alone "
                f"({d_env_us:.0f} us per frame).{why}"
            ),
        )
    )
    return out


if __name__ == "__main__":
    run_script(run, __doc__, "env: steps per second, PPO training")
