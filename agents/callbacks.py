"""The monitoring callbacks of a training run (:mod:`.train`): the evaluation on the held-out-from-training
eval cycle and a progress bar.

Stable-Baselines3 is imported inside the functions, as in :mod:`.train`, so that importing this module is
cheap.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from stable_baselines3.common.vec_env import VecEnv

__all__ = ["has_rich", "monitoring_callbacks", "progress_callback"]


def progress_callback(desc: str = "training"):
    """SB3's rich progress bar when ``rich`` is installed, else an equivalent plain-tqdm callback."""
    from stable_baselines3.common.callbacks import BaseCallback

    class TqdmProgressCallback(BaseCallback):
        """Progress bar over the timesteps of this ``learn`` call, with plain ``tqdm``."""

        def _on_training_start(self) -> None:
            from tqdm.auto import tqdm

            total = self.locals["total_timesteps"] - self.model.num_timesteps
            self.pbar = tqdm(total=total, unit="step", desc=desc, dynamic_ncols=True)

        def _on_step(self) -> bool:
            self.pbar.update(self.training_env.num_envs)
            return True

        def _on_training_end(self) -> None:
            self.pbar.close()

    return TqdmProgressCallback()


def has_rich() -> bool:
    try:
        import rich  # noqa: F401
    except ImportError:
        return False
    return True


def monitoring_callbacks(
    hp: dict[str, Any], run_dir: Path, eval_env: VecEnv, start_steps: int, verbose: int
) -> list[Any]:
    """The EvalCallback on the eval cycle (continuing a resumed run's ``evaluations.npz``), if enabled."""
    from stable_baselines3.common.callbacks import EvalCallback

    if hp["eval_freq"] <= 0:
        return []
    eval_cb = EvalCallback(
        eval_env,
        n_eval_episodes=hp["n_eval_episodes"],
        eval_freq=max(hp["eval_freq"] // hp["n_envs"], 1),
        log_path=str(run_dir / "eval"),
        best_model_save_path=str(run_dir / "eval"),
        deterministic=True,
        verbose=verbose,
    )
    previous = run_dir / "eval" / "evaluations.npz"
    if start_steps > 0 and previous.is_file():
        # keep the earlier sessions' evaluations in evaluations.npz (EvalCallback starts empty)
        with np.load(previous) as old:
            kept = old["timesteps"] <= start_steps
            eval_cb.evaluations_timesteps = [int(s) for s in old["timesteps"][kept]]
            eval_cb.evaluations_results = [list(r) for r in old["results"][kept]]
            eval_cb.evaluations_length = [list(r) for r in old["ep_lengths"][kept]]
        if eval_cb.evaluations_results:
            eval_cb.best_mean_reward = float(max(np.mean(r) for r in eval_cb.evaluations_results))
    return [eval_cb]
