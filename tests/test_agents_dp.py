"""The DP optimum against brute force, its replay, the normalised score and the jerk-aware rule."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from ecvt_gym.envs import ECVTGearEnv
from ecvt_gym_agents.benchmark import JerkAwarePolicy
from ecvt_gym_agents.dp import dp_schedule, normalised_score, replay_schedule

# a quasi-static mesh everywhere (no gear state carried between intervals): the DP is then exact
EXACT = {"cycle": "udds", "segment_s": 4, "action_type": "ratio", "min_mesh_speed_rpm": 20000.0}
OPTIONS = {"start_s": 60}


def _brute_force(env: ECVTGearEnv, grid: np.ndarray, start: float, n_steps: int) -> float:
    """Best total reward over every sequence of reachable grid nodes (within half a grid step, the command
    then at the reachable end), each replayed in the env."""
    dt = 1.0
    half = 0.5 * (grid[1] - grid[0])
    best = -np.inf
    for path in itertools.product(range(grid.size), repeat=n_steps):
        env.reset(seed=0, options={**OPTIONS, "ratio": start})
        total, ok = 0.0, True
        for k in path:
            lo, hi = env.variator.reachable_range(env.ratio, dt)
            if not lo - half <= grid[k] <= hi + half:
                ok = False
                break
            cmd = env.variator.command_for(env.ratio, float(min(max(grid[k], lo), hi)), dt)
            total += env.step(np.array([cmd], np.float32))[1]
        if ok:
            best = max(best, total)
    return best


def test_dp_equals_brute_force_when_no_gear_state_carries() -> None:
    env = ECVTGearEnv(variator={"max_ratio_rate_per_s": 1.0}, **EXACT)
    res = dp_schedule(env, n_ratios=5, seed=0, options=OPTIONS)
    grid = np.linspace(env.ratio_min, env.ratio_max, 5)
    assert res.start_ratio in grid and res.ratios.shape == (4,) and np.all(np.isin(res.ratios, grid))
    replayed = replay_schedule(env, res, seed=0, options=OPTIONS)["return"]
    # the DP's ratio jerk is on grid values; near the range's ends the engaged ratio is within half a step
    assert replayed == pytest.approx(res.predicted_return, rel=1e-3)
    assert replayed == pytest.approx(_brute_force(env, grid, res.start_ratio, 4), rel=1e-6)


def test_dp_is_at_least_the_rule_on_a_short_integrated_segment() -> None:
    from ecvt_gym_agents.baselines import EfficiencyOptimalPolicy

    # the rule restricted to the DP's grid, on a variator without lag that reaches any node in one interval:
    # every command sequence of the rule is a path the DP searches, so the DP cannot lose (a DP on 11
    # nodes can lose to the rule's finer grid when the gear costs are small, as with the teeth-driven mesh)
    env = ECVTGearEnv(
        cycle="udds", segment_s=12, action_type="ratio", n_transient=4, n_record=8,
        variator={"ratio_time_constant_s": 0.0, "max_ratio_rate_per_s": 2.0},
    )  # fmt: skip
    res = dp_schedule(env, n_ratios=11, seed=0, options={"start_s": 190})
    dp_return = replay_schedule(env, res, seed=0, options={"start_s": 190})["return"]
    obs, _ = env.reset(seed=0, options={"start_s": 190, "ratio": res.start_ratio})
    rule, total = EfficiencyOptimalPolicy(env=env, n_candidates=11), 0.0
    while True:
        obs, reward, term, trunc, _ = env.step(rule.predict(obs)[0])
        total += reward
        if term or trunc:
            break
    assert dp_return > total


def test_normalised_score() -> None:
    assert normalised_score(-90.0, -100.0, -80.0) == pytest.approx(0.5)
    assert normalised_score(-100.0, -100.0, -80.0) == 0.0 and normalised_score(-80.0, -100.0, -80.0) == 1.0
    assert np.isnan(normalised_score(-1.0, -2.0, -2.0))


def test_jerk_aware_rule_holds_the_ratio_when_jerk_dominates() -> None:
    kwargs = {"cycle": "udds", "segment_s": 6, "n_transient": 4, "n_record": 8}
    heavy = ECVTGearEnv(reward_weights={"ratio_jerk_per_s2": 1e4}, **kwargs)
    obs, _ = heavy.reset(seed=0, options={"start_s": 200})
    policy = JerkAwarePolicy(env=heavy)
    r0 = heavy.ratio
    info = heavy.step(policy.predict(obs)[0])[4]
    assert info["ratio"] == pytest.approx(r0, abs=1e-9)  # rate stays 0: hold
    light = ECVTGearEnv(reward_weights={"ratio_jerk_per_s2": 0.0}, **kwargs)
    obs, _ = light.reset(seed=0, options={"start_s": 200})
    info = light.step(JerkAwarePolicy(env=light).predict(obs)[0])[4]
    assert info["ratio"] != pytest.approx(r0, abs=1e-3)  # free to move toward the lower loss
