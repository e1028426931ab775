"""Residual ratio actions around the efficiency rule: the mapping, the wrapper, training, the saved policy."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from _runs import train_tiny, write_zoo_config  # tests/ is on sys.path

from ecvt_gym_agents import config as C
from ecvt_gym_agents.baselines import EfficiencyOptimalPolicy
from ecvt_gym_agents.evaluate import TrainedPolicy
from ecvt_gym_agents.residual import ResidualRatioActions, residual_ratio


def _env(**kwargs: object) -> gym.Env:
    return gym.make("ECVTGear-v0", cycle="udds", segment_s=40, **kwargs)


def test_residual_ratio_moves_the_rule_and_stays_in_the_range() -> None:
    assert residual_ratio(1.2, [0.0], 0.5, 0.5, 2.5) == 1.2
    assert residual_ratio(1.2, np.array([0.5]), 0.5, 0.5, 2.5) == pytest.approx(1.45, abs=1e-15)
    assert residual_ratio(1.2, [-1.0], 0.5, 0.5, 2.5) == pytest.approx(0.7, abs=1e-15)
    assert residual_ratio(2.3, [1.0], 0.5, 0.5, 2.5) == 2.5  # held inside the variator range
    assert residual_ratio(1.2, [7.0], 0.5, 0.5, 2.5) == pytest.approx(
        1.7, abs=1e-15
    )  # action clipped as the env's
    with pytest.raises(ValueError, match="action must be finite"):
        residual_ratio(1.2, [math.nan], 0.5, 0.5, 2.5)


@pytest.mark.parametrize("action_type", ["normalized", "ratio"])
def test_zero_residual_is_the_efficiency_rule_step_for_step(action_type: str) -> None:
    residual = ResidualRatioActions(_env(action_type=action_type), span=0.5)
    plain = _env(action_type=action_type)
    rule = EfficiencyOptimalPolicy(env=plain)
    obs_r, _ = residual.reset(seed=4)
    obs_p, _ = plain.reset(seed=4)
    assert residual.action_space.shape == (1,) and residual.action_space.high[0] == 1.0
    for _ in range(25):
        obs_r, rew_r, *_ = residual.step(np.zeros(1, dtype=np.float32))
        obs_p, rew_p, *_ = plain.step(rule.predict(obs_p)[0])
        np.testing.assert_array_equal(obs_r, obs_p)
        assert rew_r == rew_p


def test_a_positive_residual_raises_the_commanded_ratio() -> None:
    residual = ResidualRatioActions(_env(), span=0.5)
    residual.reset(seed=4)
    rule_ratio = residual.rule.optimal_ratio()
    _, _, _, _, info = residual.step(np.array([0.4], dtype=np.float32))
    core = residual.unwrapped
    assert info["ratio_commanded"] == pytest.approx(min(rule_ratio + 0.2, core.ratio_max), abs=1e-6)


@pytest.mark.parametrize("span", [0.0, -0.1, 2.5, math.inf])
def test_bad_span_is_refused_by_name(span: float, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="residual_span"):
        ResidualRatioActions(_env(), span=span)
    cfg = write_zoo_config(tmp_path / "bad.yml", {"n_timesteps": 64, "residual_span": span})
    with pytest.raises(ValueError, match="residual_span"):
        C.load_hyperparams(cfg)


def test_a_residual_model_acts_around_the_rule(tmp_path: Path) -> None:
    # trained with residual actions, saved and loaded: TrainedPolicy reads the span from the record and
    # commands rule + span * (the model's own action), not the model's action as a ratio
    block = {
        "n_envs": 2, "n_timesteps": 128, "n_steps": 64, "batch_size": 64, "n_epochs": 1,
        "policy_kwargs": "dict(net_arch=[8, 8])", "env_kwargs": {"segment_s": 30},
        "eval_env_kwargs": {"segment_s": 20}, "eval_freq": 0, "checkpoint_freq": 0, "residual_span": 0.3,
    }  # fmt: skip
    run = train_tiny(tmp_path, write_zoo_config(tmp_path / "res.yml", block), seed=1, export_name="res")
    policy = TrainedPolicy(run["model"])
    assert policy.residual_span == 0.3 and policy.name == "residual ppo"
    env = _env()
    obs, _ = env.reset(seed=2)
    with pytest.raises(RuntimeError, match="bind it to an env"):
        policy.predict(obs)
    policy.bind(env)
    assert policy.obs_normalizer is None  # the block trains without VecNormalize
    raw, _ = policy.model.predict(obs.astype(np.float32), deterministic=True)
    core = env.unwrapped
    expected = residual_ratio(policy._rule.optimal_ratio(), raw, 0.3, core.ratio_min, core.ratio_max)
    action, _ = policy.predict(obs)
    assert core.action_to_ratio(action) == pytest.approx(expected, abs=1e-6)
