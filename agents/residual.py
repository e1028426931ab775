"""Residual ratio actions: a learned correction around the efficiency-optimal rule (residual RL).

A policy trained with ``residual_span: S`` in its hyperparameter file
(``agents/hyperparams/ppo_residual.yml``) does not command the ratio itself: its action ``a`` in ``[-1, 1]``
moves the ratio of the efficiency rule (:class:`.baselines.EfficiencyOptimalPolicy`, the benchmark's score
zero) by ``S a``, held inside the variator's range::

    ratio = clip(rule_ratio + S a, ratio_min, ratio_max)

The zero action is the rule exactly, so learning starts from the rule and has only the planning to find
(pre-shifting before an acceleration, smoother ratio paths: what the DP gains over the rule).  This is
residual reinforcement learning (Johannink et al., "Residual Reinforcement Learning for Robot Control",
ICRA 2019; Silver et al., "Residual Policy Learning", 2018).  :class:`ResidualRatioActions` wraps a training
env; :class:`ecvt_gym_agents.evaluate.TrainedPolicy` applies the same mapping (:func:`residual_ratio`) to a
model whose training record names a span.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .baselines import EfficiencyOptimalPolicy
from .config import MAX_RESIDUAL_SPAN, check_residual_span, residual_span_of

__all__ = ["MAX_RESIDUAL_SPAN", "ResidualRatioActions", "residual_ratio", "residual_span_of"]


def residual_ratio(rule_ratio: float, action: Any, span: float, ratio_min: float, ratio_max: float) -> float:
    """The commanded ratio of residual action ``action`` (first entry, clipped into ``[-1, 1]`` as the
    environment clips its own actions) around ``rule_ratio``: ``clip(rule_ratio + span a, min, max)``.

    :raises ValueError: the action is not finite.
    """
    a = float(np.asarray(action, dtype=np.float64).reshape(-1)[0])
    if not math.isfinite(a):
        raise ValueError(f"action must be finite, got {a!r}")
    a = min(max(a, -1.0), 1.0)
    return min(max(rule_ratio + span * a, ratio_min), ratio_max)


class ResidualRatioActions(gym.ActionWrapper):
    """The env with residual actions: ``Box(-1, 1, (1,))`` moving the efficiency rule's ratio by ``span a``.

    :param env: an ``ECVTGear-v0`` env (wrapped or not), in either action convention.
    :param span: the correction at ``a = +-1`` (ratio units), in (0, :data:`MAX_RESIDUAL_SPAN`].
    :param n_candidates: the rule's ratio grid (as :class:`.baselines.EfficiencyOptimalPolicy`).
    """

    def __init__(self, env: gym.Env, span: float, n_candidates: int = 41) -> None:
        super().__init__(env)
        self.span = check_residual_span(span)
        self.rule = EfficiencyOptimalPolicy(n_candidates=n_candidates, env=env)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

    def action(self, action: Any) -> np.ndarray:
        core = self.env.unwrapped
        ratio = residual_ratio(self.rule.optimal_ratio(), action, self.span, core.ratio_min, core.ratio_max)
        return self.rule.action_for_ratio(ratio)
