"""The Gymnasium environment ``ECVTGear-v0`` and its parts (reward, observation layout, motion indicators).

``import ecvt_gym`` registers the environment; ``gymnasium.make("ecvt_gym:ECVTGear-v0")`` works without it.
"""

from __future__ import annotations

from ecvt_gym.envs.ecvt_gear import ACTION_TYPES, ENERGY_KEYS, ECVTGearEnv
from ecvt_gym.envs.observation import observation_names, observation_table
from ecvt_gym.envs.reward import COST_TERMS, GearReward, RewardWeights
from ecvt_gym.envs.window_jobs import WindowJob, run_window_jobs

__all__ = [
    "ECVTGearEnv",
    "ACTION_TYPES",
    "ENERGY_KEYS",
    "GearReward",
    "RewardWeights",
    "COST_TERMS",
    "observation_names",
    "observation_table",
    "WindowJob",
    "run_window_jobs",
]
