"""The benchmark's results store and its intervals: episodes are computed once and reused, a physics change
invalidates them, learned rows are scored over seeds x draws, and a DP not re-run comes from a reference."""

from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest
from scipy import stats

from ecvt_gym.envs import ECVTGearEnv
from ecvt_gym_agents import benchmark as B
from ecvt_gym_agents.benchmark_store import ResultStore, mean_ci, physics_fingerprint, ratio_ci, two_way_ci

# short episodes: 6 s segments of US06 (the segment start is drawn from the reset seed)
SEGMENT = {"segment_s": 6}
SMALL = {
    "draws": 2,
    "oracle_candidates": 3,
    "dp_ratios": 5,
    "skip": ("jerk-aware rule",),
    "log": lambda *a: None,
}


# ----------------------------------------------------------------------------------------------------------
# intervals
# ----------------------------------------------------------------------------------------------------------
def test_mean_ci_is_the_student_t_half_width() -> None:
    est = mean_ci(np.array([1.0, 2.0, 3.0]))
    assert est[0] == 2.0 and est[1] == pytest.approx(
        4.302653 / np.sqrt(3.0), rel=1e-6
    )  # t(0.975, 2) s/sqrt(n)
    assert est.df == 2 and est.se == pytest.approx(1.0 / np.sqrt(3.0))
    assert np.isnan(mean_ci(np.array([1.0]))[1])


def test_two_way_ci_adds_the_seed_and_draw_spreads() -> None:
    seed_effect = np.array([0.0, 1.0, -1.0])[:, None]
    draw_effect = np.array([2.0, -2.0, 0.0, 0.5])[None, :]
    values = 10.0 + seed_effect + draw_effect
    est = two_way_ci(values)
    var = np.var([0.0, 1.0, -1.0], ddof=1) / 3 + np.var([2.0, -2.0, 0.0, 0.5], ddof=1) / 4
    assert est[0] == pytest.approx(values.mean())
    assert est[1] == pytest.approx(stats.t.ppf(0.975, 2) * math.sqrt(var))  # df = min(S, D) - 1
    # a seed-only spread gives a seed-only interval; identical cells give none
    assert two_way_ci(10.0 + seed_effect + 0 * draw_effect)[1] == pytest.approx(
        stats.t.ppf(0.975, 2) * math.sqrt(1.0 / 3)
    )
    assert two_way_ci(np.full((3, 4), 5.0))[1] == 0.0


def test_ratio_ci_propagates_the_gap_interval() -> None:
    x = mean_ci(np.array([1.0, 2.0, 3.0, 4.0, 5.0]))
    exact = ratio_ci(x, 10.0, 0.0, 4)
    assert exact[0] == pytest.approx(0.3) and exact[1] == pytest.approx(x[1] / 10.0)
    wider = ratio_ci(x, 10.0, 2.0, 4)
    se_gap = 2.0 / stats.t.ppf(0.975, 4)
    assert wider[1] == pytest.approx(stats.t.ppf(0.975, 4) * math.hypot(x.se / 10, 3.0 * se_gap / 100))
    assert math.isnan(ratio_ci(x, 0.0, 0.0, 4)[0])


# ----------------------------------------------------------------------------------------------------------
# the store
# ----------------------------------------------------------------------------------------------------------
def test_store_round_trips_and_ignores_other_physics(tmp_path) -> None:
    path = tmp_path / "store.json"
    store = ResultStore(path, physics="p1")
    key = store.key("udds", "fixed", "", 0)
    store.put(key, {"return": -1.5})
    assert json.loads(path.read_text())["entries"][key] == {"physics": "p1", "value": {"return": -1.5}}
    assert ResultStore(path, physics="p1").get(key) == {"return": -1.5}
    assert ResultStore(path, physics="p2").get(key) is None  # computed on other physics: not used
    assert not list(tmp_path.glob(".*tmp"))  # written through a renamed temporary file


def test_physics_fingerprint_follows_the_computation_not_the_source(monkeypatch) -> None:
    """The fingerprint is a hash of what the probe computes: the same twice, and another computation (here the
    probe's ratio commands changed, as a physics change would change its numbers) gives another one."""
    import ecvt_gym_agents.benchmark_store as store_module

    first = physics_fingerprint()
    assert first.startswith("0.") and first == physics_fingerprint()
    monkeypatch.setattr(store_module, "PROBE_RATIOS", (1.0, 1.8, 2.4, 0.7, 1.31))
    assert physics_fingerprint() != first


@pytest.fixture(scope="module")
def short_benchmark(tmp_path_factory, monkeypatch_module):
    from stable_baselines3 import PPO

    root = tmp_path_factory.mktemp("bench")
    monkeypatch_module.setattr(B, "ECVTGearEnv", functools.partial(ECVTGearEnv, **SEGMENT))
    env = ECVTGearEnv(cycle="us06", **SEGMENT)
    models = []
    for seed in (0, 1):  # untrained policies: the statistics, not the learning, are under test
        PPO("MlpPolicy", env, seed=seed, n_steps=8, batch_size=8).save(root / f"ppo_seed{seed}")
        models.append(root / f"ppo_seed{seed}")
    store = ResultStore(root / "store.json")
    result = B.evaluate_cycle("us06", store=store, models={"PPO": models}, **SMALL)
    return {"root": root, "models": models, "result": result, "store_path": root / "store.json"}


@pytest.fixture(scope="module")
def monkeypatch_module():
    with pytest.MonkeyPatch.context() as mp:
        yield mp


def test_learned_rows_cover_every_seed_and_draw(short_benchmark) -> None:
    res = short_benchmark["result"]
    assert "PPO (2 seeds)" in res["table"] and "DP" in res["table"]
    grid = np.array(res["per_seed_draw"]["PPO (2 seeds)"])
    assert grid.shape == (2, 2)
    rule = np.array(res["per_draw"]["efficiency rule"])
    gap = np.array(res["per_draw"]["DP"]) - rule
    row = res["table"]["PPO (2 seeds)"]
    assert row["vs_rule"][0] == pytest.approx((grid - rule).mean())
    assert row["score"][0] == pytest.approx(((grid - rule) / gap).mean())
    assert row["return"] == pytest.approx(grid.mean())


def test_a_rerun_takes_every_episode_from_the_store(short_benchmark, monkeypatch) -> None:
    def no_episode(*args, **kwargs):
        raise AssertionError("an episode was run again")

    monkeypatch.setattr(B, "_episode", no_episode)
    monkeypatch.setattr(B, "dp_schedule", no_episode)
    again = B.evaluate_cycle(
        "us06",
        store=ResultStore(short_benchmark["store_path"]),
        models={"PPO": short_benchmark["models"]},
        **SMALL,
    )
    assert B.markdown([again]) == B.markdown([short_benchmark["result"]])


def test_a_new_model_runs_only_its_own_episodes(short_benchmark, monkeypatch) -> None:
    import shutil

    calls = []
    real = B._episode
    monkeypatch.setattr(B, "_episode", lambda *a: calls.append(a[1]) or real(*a))
    store_path = short_benchmark["root"] / "store_copy.json"
    shutil.copyfile(short_benchmark["store_path"], store_path)
    models = [*short_benchmark["models"], short_benchmark["models"][0]]  # a third "seed" (same file: cached)
    extra = {"SAC": [short_benchmark["models"][1]]}
    B.evaluate_cycle("us06", store=ResultStore(store_path), models={"PPO": models, **extra}, **SMALL)
    assert len(calls) == 2  # the SAC label's two draws; the file hash already known under PPO is not reused
    assert all(type(c).__name__ == "TrainedPolicy" for c in calls)


def test_dp_from_a_reference_table_when_not_rerun(short_benchmark) -> None:
    text = B.markdown([short_benchmark["result"]])
    reference = B.reference_dp(text)["us06"]
    assert reference["draws"] == 2
    store = ResultStore(None)
    res = B.evaluate_cycle(
        "us06",
        store=store,
        models={"PPO": short_benchmark["models"]},
        compute_dp=False,
        reference=reference,
        **SMALL,
    )
    assert "DP" not in res["table"] and res["dp_from_reference"]
    assert res["table"]["DP (reference table)"]["return"] == pytest.approx(reference["row"]["return"])
    gap, gap_half = reference["row"]["vs_rule"]
    ppo = res["table"]["PPO (2 seeds)"]
    assert ppo["score"][0] == pytest.approx(ppo["vs_rule"][0] / gap)
    out = B.markdown([res])
    assert "DP was not re-run" in out
    summary = B.summary_markdown(out)
    assert "PPO (2 seeds): score (95 % CI)" in summary.splitlines()[0]
    assert B.parse_tables(out)["us06"]["PPO (2 seeds)"]["normalised score (95 % CI)"] in summary
    assert B.reference_dp(out)["us06"] == reference  # a --no-dp table is itself a reference for the next run
    with pytest.raises(ValueError, match="reference"):
        B.evaluate_cycle("us06", store=ResultStore(None), compute_dp=False, **SMALL)


def test_models_argument_globs_saved_models(tmp_path) -> None:
    for name in ("ppo_seed1.zip", "ppo_seed0.zip", "ppo_seed0.json", "ppo_seed0_vecnormalize.pkl"):
        (tmp_path / name).write_bytes(b"")
    models = B._models_arg([f"PPO={tmp_path}/ppo_seed*"])
    assert models == {"PPO": [str(tmp_path / "ppo_seed0.zip"), str(tmp_path / "ppo_seed1.zip")]}
    with pytest.raises(SystemExit, match="LABEL=GLOB"):
        B._models_arg([str(tmp_path / "ppo_seed0.zip")])
    with pytest.raises(SystemExit, match="no saved model"):
        B._models_arg([f"SAC={tmp_path}/sac_*"])
