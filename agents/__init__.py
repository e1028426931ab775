"""Ratio-scheduling agents for ``ECVTGear-v0``: PPO/SAC training, baselines, evaluation, shipped model.

The repository's ``agents/`` folder, installed as ``ecvt_gym_agents`` (``python -m agents.train`` from the
repository root runs the same code):

* :mod:`.train` - Stable-Baselines3 PPO or SAC from a zoo-style YAML file (``python -m
  ecvt_gym_agents.train``), resumable from any moment; :mod:`.config` reads the YAML files, :mod:`.run_record`
  keeps the run directory, :mod:`.callbacks` holds the evaluation callback and progress bar;
* :mod:`.baselines` - fixed, efficiency-optimal, lookahead-oracle and random policies with the SB3
  ``predict`` interface; :mod:`.residual` - residual actions around the efficiency rule (``residual_span``);
* :mod:`.evaluate` - deterministic evaluation on held-out cycles -> markdown table and plots
  (``python -m ecvt_gym_agents.evaluate``);
* :mod:`.vec_env` - ``BatchedVecEnv``, the training envs' gear windows integrated together;
* :mod:`.dp`, :mod:`.benchmark` - the DP optimum over a known cycle and the benchmark table scored against
  it, resumable through :mod:`.benchmark_store` (per-episode results, the intervals of its rows);
  :mod:`.tradeoffs` - the score against the variator's rate limit and the energy-NVH front (``python -m
  ecvt_gym_agents.tradeoffs``);
* ``models/ppo_ecvt.zip`` - a small trained PPO model (+ VecNormalize statistics, training record).
"""

from __future__ import annotations

from .baselines import (
    BASELINE_NAMES,
    EfficiencyOptimalPolicy,
    FixedRatioPolicy,
    LookaheadPolicy,
    RandomPolicy,
    RatioPolicy,
    make_baseline,
    ratio_bounds,
)

__all__ = [
    "BASELINE_NAMES",
    "EfficiencyOptimalPolicy",
    "FixedRatioPolicy",
    "LookaheadPolicy",
    "RandomPolicy",
    "RatioPolicy",
    "make_baseline",
    "ratio_bounds",
]
