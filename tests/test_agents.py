"""Agents: tiny-budget PPO training / saving / loading / resuming, every baseline, the evaluation table.

No test depends on training quality: budgets are a few hundred steps.  Physics choices of the baselines are
checked against brute-force references computed here from the drivetrain and the env's own lookahead.
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from _runs import train_tiny, write_zoo_config  # tests/ is on sys.path

import ecvt_gym  # noqa: F401  (registers ECVTGear-v0)
from ecvt_gym_agents import baselines as B
from ecvt_gym_agents import config as C
from ecvt_gym_agents import evaluate as E
from ecvt_gym_agents import train as T

# a short, cheap env for every episode here: 40 s segments of a cycle
SHORT = {"segment_s": 40}


def _tiny_config(path: Path, **overrides: object) -> Path:
    block = {
        "n_envs": 2,
        "n_timesteps": 256,
        "policy": "MlpPolicy",
        "n_steps": 64,
        "batch_size": 64,
        "n_epochs": 2,
        "gamma": 0.9,
        "learning_rate": 3e-4,
        "normalize": "{'norm_obs': True, 'norm_reward': True}",
        "policy_kwargs": "dict(net_arch=[16, 16], activation_fn=nn.Tanh)",
        "env_kwargs": {"segment_s": 60},
        "eval_env_kwargs": {"segment_s": 30},
        "eval_freq": 128,
        "checkpoint_freq": 128,
    }
    block.update(overrides)
    return write_zoo_config(path, block)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("agents")
    return train_tiny(root, _tiny_config(root / "tiny.yml"), seed=3, export_name="ppo_tiny")


def _env(cycle: str = "hwfet", **kwargs: object) -> gym.Env:
    return gym.make("ECVTGear-v0", cycle=cycle, **{**SHORT, **kwargs})


# ----------------------------------------------------------------------------------------------------------
# hyperparameter files
# ----------------------------------------------------------------------------------------------------------
def test_shipped_hyperparams_parse_to_ppo_arguments():
    import torch.nn as nn

    hp = T.load_hyperparams(T.DEFAULT_CONFIG)
    assert hp["normalize"] == {"norm_obs": True, "norm_reward": True}
    assert hp["policy_kwargs"]["activation_fn"] is nn.Tanh
    assert hp["train_cycles"] == ["wltc3b", "nedc"]
    # the test split stays unseen: no US cycle in training or model selection
    assert not {"udds", "hwfet", "us06"} & {*hp["train_cycles"], hp["eval_cycle"]}
    assert hp["batch_size"] <= hp["n_steps"] * hp["n_envs"]


@pytest.mark.parametrize(
    ("override", "match"),
    [
        ({"policy_kwargs": "__import__('os').system('echo hacked')"}, "policy_kwargs"),
        ({"policy_kwargs": "dict(activation_fn=nn.Softmax)"}, "activation"),
        ({"normalize": "{'norm_obs': True, 'bogus': 1}"}, "normalize"),
        ({"learning_rate": "exp_3e-4"}, "learning_rate"),
        ({"gamma": 1.5}, "gamma"),
        ({"batch_size": 1024}, "batch_size"),
        ({"n_epochs_typo": 3}, "n_epochs_typo"),
        ({"env_variants": [{}, 3]}, "env_variants"),
        ({"env_variants": []}, "env_variants"),
    ],
)
def test_bad_hyperparams_are_refused_by_name(tmp_path, override, match):
    cfg = _tiny_config(tmp_path / "bad.yml", **override)
    with pytest.raises(ValueError, match=match):
        T.load_hyperparams(cfg)


def test_missing_env_key_and_missing_file(tmp_path):
    with pytest.raises(ValueError, match="ECVTGear-v0"):
        T.load_hyperparams(_tiny_config(tmp_path / "x.yml"), env_id="Other-v0")
    with pytest.raises(ValueError, match="config"):
        T.load_hyperparams(tmp_path / "nope.yml")


def test_linear_schedule_round_trips(tmp_path):
    hp = T.load_hyperparams(_tiny_config(tmp_path / "lin.yml", learning_rate="lin_1e-3"))
    assert hp["learning_rate"](1.0) == pytest.approx(1e-3)
    assert hp["learning_rate"](0.25) == pytest.approx(2.5e-4)
    assert C.hyperparams_for_yaml(hp)["learning_rate"] == "lin_0.001"


# ----------------------------------------------------------------------------------------------------------
# training, saving, resuming, loading
# ----------------------------------------------------------------------------------------------------------
def test_tiny_training_writes_a_complete_run(tiny_run):
    run_dir = tiny_run["run_dir"]
    for name in ("model.zip", "vecnormalize.pkl", "config.yml", "run.json"):
        assert (run_dir / name).is_file(), name
    ckpts = sorted(p.name for p in (run_dir / "checkpoints").glob("ppo_*_steps.zip"))
    assert ckpts == ["ppo_128_steps.zip", "ppo_256_steps.zip"]
    assert (run_dir / "checkpoints" / "ppo_vecnormalize_256_steps.pkl").is_file()
    assert (run_dir / "eval" / "evaluations.npz").is_file()
    assert list((run_dir / "tb").rglob("events.out.tfevents.*"))
    assert len(list((run_dir / "monitor").glob("*.monitor.csv"))) == 2
    record = json.loads((run_dir / "run.json").read_text())
    assert record["total_timesteps"] == 256
    assert record["seed"] == 3
    session = record["sessions"][0]
    assert session["command"] == "test"
    assert session["wall_time_s"] > 0 and session["fps"] > 0
    # the export holds model, statistics and the record with the hyperparameters
    base = tiny_run["model"]
    assert base.with_suffix(".zip").is_file()
    assert base.with_name("ppo_tiny_vecnormalize.pkl").is_file()
    exported = json.loads(base.with_name("ppo_tiny.json").read_text())
    assert exported["hyperparams"]["ECVTGear-v0"]["n_envs"] == 2


def test_env_variants_reach_their_envs(tiny_run):
    hp = T.load_hyperparams(tiny_run["config"])
    venv = T._vec_env(
        hp, 4, 0, "dummy", hp["train_cycles"], hp["env_kwargs"], None, False, hp["env_variants"]
    )
    masses = [env.unwrapped.vehicle.mass_kg for env in venv.envs]
    segments = [env.unwrapped.segment_s for env in venv.envs]
    venv.close()
    assert masses == [1550.0, 2500.0, 1550.0, 2500.0]
    assert segments == [60] * 4


def test_resume_continues_the_timestep_counter(tiny_run, tmp_path):
    import shutil

    from stable_baselines3 import PPO

    run_dir = tmp_path / "resumed"
    shutil.copytree(tiny_run["run_dir"], run_dir)
    T.train(resume=run_dir, n_timesteps=384, progress_bar=False, command="resume")
    record = json.loads((run_dir / "run.json").read_text())
    assert [s["command"] for s in record["sessions"]] == ["test", "resume"]
    assert record["sessions"][1]["started_from_timesteps"] == 256
    assert record["total_timesteps"] == 384
    # the evaluation log keeps the first session's evaluations and appends the new ones
    with np.load(run_dir / "eval" / "evaluations.npz") as ev:
        assert list(ev["timesteps"]) == [128, 256, 384]
    assert PPO.load(run_dir / "model.zip", device="cpu").num_timesteps == 384
    # the resumed model differs from the checkpoint it started from (it trained on)
    before = PPO.load(run_dir / "checkpoints" / "ppo_256_steps.zip", device="cpu").policy.state_dict()
    after = PPO.load(run_dir / "model.zip", device="cpu").policy.state_dict()
    assert any(not np.array_equal(before[k].numpy(), after[k].numpy()) for k in before)
    with pytest.raises(ValueError, match="n_envs"):
        T.train(resume=run_dir, n_envs=3, progress_bar=False)


def test_resume_of_a_finished_run_starts_from_its_final_model(tmp_path):
    cfg = _tiny_config(tmp_path / "nockpt.yml", n_timesteps=128, checkpoint_freq=0, eval_freq=0)
    run_dir = T.train(cfg, seed=1, log_dir=tmp_path, progress_bar=False, command="first")
    assert not list((run_dir / "checkpoints").glob("*.zip"))
    T.train(resume=run_dir, n_timesteps=256, progress_bar=False, command="second")
    record = json.loads((run_dir / "run.json").read_text())
    assert record["sessions"][1]["started_from_timesteps"] == 128
    assert record["total_timesteps"] == 256


def test_resume_refuses_a_folder_that_is_no_run(tmp_path):
    with pytest.raises(ValueError, match="resume"):
        T.train(resume=tmp_path, progress_bar=False)


def test_training_is_deterministic_for_a_seed(tiny_run, tmp_path):
    from stable_baselines3 import PPO

    again = T.train(tiny_run["config"], seed=3, log_dir=tmp_path, progress_bar=False, command="again")
    a = PPO.load(tiny_run["run_dir"] / "model.zip", device="cpu").policy.state_dict()
    b = PPO.load(again / "model.zip", device="cpu").policy.state_dict()
    assert all(np.array_equal(a[k].numpy(), b[k].numpy()) for k in a)


def test_trained_policy_loads_and_evaluates_deterministically(tiny_run):
    policy = E.TrainedPolicy(tiny_run["model"])
    assert policy.obs_normalizer is not None
    env = _env("udds")
    first = E.run_episode(policy, env, seed=1, max_steps=15)
    second = E.run_episode(E.load_trained_policy(tiny_run["model"]), env, seed=1, max_steps=15)
    assert first.n_steps == 15
    np.testing.assert_array_equal(first.ratio, second.ratio)
    np.testing.assert_array_equal(first.reward, second.reward)
    lo, hi = env.unwrapped.ratio_min, env.unwrapped.ratio_max
    assert np.all((first.ratio >= lo) & (first.ratio <= hi))


def test_trained_policy_refuses_missing_model_and_wrong_env(tiny_run, tmp_path):
    with pytest.raises(ValueError, match="model"):
        E.TrainedPolicy(tmp_path / "none")
    with pytest.raises(ValueError, match="observation shape"):
        E.TrainedPolicy(tiny_run["model"], env=gym.make("ECVTGear-v0", cycle="udds", preview_s=5))


# ----------------------------------------------------------------------------------------------------------
# baselines
# ----------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", B.BASELINE_NAMES)
def test_every_baseline_runs_a_short_episode(name):
    env = _env("us06")
    policy = B.make_baseline(name, env=env)
    obs, _ = env.reset(seed=0)
    action, state = policy.predict(obs)
    assert action.shape == (1,) and action.dtype == np.float32
    assert -1.0 <= float(action[0]) <= 1.0 and state is None
    record = E.run_episode(policy, env, seed=0)
    assert record.n_steps == SHORT["segment_s"]
    row = E.summarize(record)
    assert np.isfinite(row["total_reward"]) and row["motor_loss_wh_per_km"] >= 0.0


def _rule_ratio(policy: B.RatioPolicy, name: str, core: object, draws: np.random.Generator) -> float:
    """The ratio each rule means to command next, from the env's physics and range, not from actions."""
    lo, hi = core.ratio_min, core.ratio_max
    if name == "fixed":
        return 0.5 * (lo + hi)  # the middle of the variator range
    if name == "random":
        return lo + (hi - lo) * float(draws.random())  # uniform over the range, from the policy's seed
    if name == "efficiency":
        return policy.optimal_ratio()
    ratios = policy.candidates()  # lookahead: the best one-step reward, ties to the engaged ratio
    rewards = core.lookahead_rewards(ratios)
    tied = ratios[rewards >= rewards.max() - 1e-9 * max(1.0, abs(rewards.max()))]
    return float(tied[np.argmin(np.abs(tied - core.current_ratio))])


@pytest.mark.parametrize("action_type", ["normalized", "ratio"])
@pytest.mark.parametrize("name", B.BASELINE_NAMES)
def test_every_baseline_engages_its_ratio_in_either_action_convention(name, action_type):
    env = _env("us06", action_type=action_type)
    core = env.unwrapped
    policy = B.make_baseline(name, env=env, **({"n_candidates": 4} if name == "lookahead" else {}))
    draws = np.random.default_rng(policy.seed if name == "random" else 0)
    obs, _ = env.reset(seed=0, options={"start_s": 20})
    for _ in range(5):
        intended = _rule_ratio(policy, name, core, draws)
        action, _ = policy.predict(obs)
        assert core.action_space.contains(action)
        obs, _, _, _, info = env.step(action)
        assert not info["action_clipped"]
        # float32 actions: the commanded ratio is the rule's to float32 precision
        assert info["ratio_commanded"] == pytest.approx(intended, rel=1e-6)


def test_fixed_ratio_policy_holds_its_ratio_and_checks_the_range():
    env = _env("hwfet")
    record = E.run_episode(B.FixedRatioPolicy(ratio=1.2), env, seed=0)
    # every step commands 1.2: the engaged ratio is the variator's own response to that constant command
    # (rate-limited slew and lag from the initial ratio, tested against its ODE in test_variator.py)
    variator, ratio = env.unwrapped.variator, env.unwrapped.initial_ratio
    expected = []
    for _ in record.ratio:
        ratio, _ = variator.apply(ratio, 1.2, 1.0)
        expected.append(ratio)
    np.testing.assert_allclose(record.ratio, expected, rtol=0, atol=1e-6)
    assert abs(record.ratio[-1] - 1.2) < 1e-3  # it gets there
    with pytest.raises(ValueError, match="ratio"):
        B.FixedRatioPolicy(ratio=10.0, env=env)
    with pytest.raises(RuntimeError, match="bind"):
        B.FixedRatioPolicy().predict(np.zeros(3))


def test_efficiency_policy_matches_a_brute_force_loss_search():
    """Brute force with scalar drivetrain calls: least electrical power among ratios meeting the demand."""
    env = _env("us06")
    core = env.unwrapped
    policy = B.EfficiencyOptimalPolicy(n_candidates=201, env=env)
    obs, _ = env.reset(seed=0, options={"start_s": 0})
    rng = np.random.default_rng(5)
    checked_drive = checked_brake = 0
    for _ in range(SHORT["segment_s"] - 1):
        ws, wt = core.current_wheel_demand()
        chosen = float(core.action_to_ratio(policy.predict(obs)[0]))
        chosen = min(max(chosen, core.ratio_min), core.ratio_max)
        if ws > 1.0:
            grid = np.linspace(core.ratio_min, core.ratio_max, 201)
            pts = [core.drivetrain.operating_point(ws, wt, r) for r in grid]
            ok = [p for p in pts if not p.overspeed and p.traction_deficit_nm <= 1e-6]
            if ok:
                best = min(ok, key=lambda p: p.electrical_power_w)
                at_chosen = core.drivetrain.operating_point(ws, wt, chosen)
                assert at_chosen.electrical_power_w <= best.electrical_power_w + 1e-6 * abs(
                    best.electrical_power_w
                )
                if wt > 0:
                    # driving: least electrical power is least motor + driveline loss of the feasible ratios
                    # (the variator's loss depends on the ratio: the motor's alone is not the criterion)
                    def loss(p):
                        return p.motor_loss_w + p.driveline_loss_w

                    assert loss(at_chosen) <= min(loss(p) for p in ok) * (1 + 1e-6) + 1e-6
                    checked_drive += 1
                else:
                    checked_brake += 1
        obs, *_ = env.step(rng.uniform(-1, 1, 1).astype(np.float32))
    assert checked_drive >= 5 and checked_brake >= 1


def test_lookahead_picks_the_best_candidate_of_the_gear_core():
    env = _env("udds", initial_ratio=1.0)
    core = env.unwrapped
    policy = B.LookaheadPolicy(n_candidates=5, env=env)
    obs, _ = env.reset(seed=0, options={"start_s": 60})
    for _ in range(6):
        cand = policy.candidates()
        assert core.current_ratio in cand
        eff = B.EfficiencyOptimalPolicy(env=env).optimal_ratio()
        assert np.any(np.isclose(cand, eff))
        rewards = core.lookahead_rewards(cand)
        action, _ = policy.predict(obs)
        chosen = min(max(float(core.action_to_ratio(action)), core.ratio_min), core.ratio_max)
        # the oracle's pick is the best candidate (up to the float32 rounding of the action)
        at_chosen = core.lookahead_rewards([chosen])[0]
        assert at_chosen >= rewards.max() - 1e-3 * max(1.0, abs(rewards.max()))
        obs, reward, *_ = env.step(action)
        assert reward == pytest.approx(at_chosen, rel=1e-9, abs=1e-9)


def test_random_policy_is_seeded():
    obs = np.zeros(3, dtype=np.float32)
    p1, p2, p3 = B.RandomPolicy(seed=7), B.RandomPolicy(seed=7), B.RandomPolicy(seed=8)
    s1 = np.array([p1.predict(obs)[0] for _ in range(200)])
    s2 = np.array([p2.predict(obs)[0] for _ in range(200)])
    s3 = np.array([p3.predict(obs)[0] for _ in range(200)])
    np.testing.assert_array_equal(s1, s2)
    assert not np.array_equal(s1, s3)
    # uniform on [-1, 1]: std 1/sqrt(3) = 0.577; 200 draws give it within about +-0.03
    assert np.all(np.abs(s1) <= 1.0) and abs(float(s1.std()) - 3**-0.5) < 0.06


def test_baseline_arguments_are_checked():
    with pytest.raises(ValueError, match="n_candidates"):
        B.EfficiencyOptimalPolicy(n_candidates=1)
    with pytest.raises(TypeError, match="n_candidates"):
        B.LookaheadPolicy(n_candidates=2.5)
    with pytest.raises(TypeError, match="include_current"):
        B.LookaheadPolicy(include_current="yes")
    with pytest.raises(ValueError, match="seed"):
        B.RandomPolicy(seed=-1)
    with pytest.raises(ValueError, match="baseline name"):
        B.make_baseline("greedy")
    with pytest.raises(TypeError, match="action_to_ratio"):
        B.EfficiencyOptimalPolicy(env=gym.make("Pendulum-v1"))


# ----------------------------------------------------------------------------------------------------------
# evaluation table and plots
# ----------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("label", "expected"), [("1T", False), ("3T", False), ("QP", True), ("chaos", True), ("?", True)]
)
def test_non_periodic_labels(label, expected):
    assert E.is_non_periodic(label) is expected


def test_summary_metrics_against_hand_computation():
    env = _env("hwfet")
    record = E.run_episode(B.EfficiencyOptimalPolicy(env=env), env, seed=0, max_steps=25)
    row = E.summarize(record)
    radius = env.unwrapped.vehicle.wheel_radius_m
    # distance from the cycle's own speed trace (trapezoidal rule = interval means) over the driven window
    cyc = env.unwrapped.cycle
    start = int(record.time_s[0])
    v = np.asarray(cyc.speed_mps)[start : start + 26]
    km = float(np.sum(0.5 * (v[1:] + v[:-1]))) / 1000.0
    assert row["distance_km"] == pytest.approx(km, rel=1e-9)
    assert radius > 0
    loss_wh = float(np.sum(record.motor_loss_j)) / 3600.0
    assert row["motor_loss_wh_per_km"] == pytest.approx(loss_wh / km)
    assert row["steps"] == 25 and row["total_reward"] == pytest.approx(float(np.sum(record.reward)))


def test_evaluate_writes_every_column_and_the_plots(tiny_run, tmp_path):
    out = tmp_path / "results"
    rows = E.evaluate(
        model=tiny_run["model"],
        cycles=["hwfet"],
        out_dir=out,
        max_steps=12,
        env_kwargs=SHORT,
        lookahead_candidates=3,
        progress=False,
    )
    assert [r["policy"] for r in rows] == list(E.POLICY_NAMES)
    md = (out / "results.md").read_text()
    header = next(line for line in md.splitlines() if line.startswith("| policy"))
    cells = [c.strip() for c in header.strip("|").split("|")]
    assert cells == [h for _, h, _ in E.COLUMNS]
    for needed in (
        "total reward",
        "motor loss Wh/km",
        "mean DTE um",
        "peak DTE um",
        "non-periodic %",
        "unmet demand %",
        "ratio changes",
    ):
        assert needed in cells
    body = [line for line in md.splitlines() if line.startswith("| ") and "---" not in line][1:]
    assert len(body) == len(E.POLICY_NAMES)
    assert all(len(line.strip("|").split("|")) == len(E.COLUMNS) for line in body)
    assert json.loads((out / "results.json").read_text())[0]["steps"] == 12
    assert (out / "results.csv").read_text().startswith("policy,cycle,total_reward")
    for png in ("ratio_hwfet.png", "operating_points_hwfet.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_evaluate_refuses_bad_arguments(tmp_path):
    with pytest.raises(ValueError, match="policies"):
        E.evaluate(model=None, cycles=["udds"], out_dir=tmp_path, policies=["greedy"])
    with pytest.raises(ValueError, match="model"):
        E.evaluate(model=None, cycles=["udds"], out_dir=tmp_path, policies=["ppo"])
    with pytest.raises(ValueError, match="max_steps"):
        E.evaluate(model=None, cycles=["udds"], out_dir=tmp_path, policies=["fixed"], max_steps=0)


def test_cli_subcommands(tiny_run, tmp_path, capsys):
    from ecvt_gym.cli.main import main

    out = tmp_path / "cli"
    code = main(
        [
            "evaluate",
            "--model",
            str(tiny_run["model"]),
            "--cycles",
            "us06",
            "--policies",
            "ppo",
            "fixed",
            "--max-steps",
            "5",
            "--out",
            str(out),
            "--no-plots",
        ]
    )
    assert code == 0
    assert "| ppo | us06 |" in capsys.readouterr().out
    assert main(["train", "--config", str(tmp_path / "missing.yml")]) == 2
    assert "config" in capsys.readouterr().err


def test_shipped_model_matches_the_environment():
    base = E.DEFAULT_MODEL
    if not base.with_suffix(".zip").is_file():
        pytest.skip("no shipped model yet")
    policy = E.TrainedPolicy(base, env=_env("udds"))
    record = json.loads(base.with_name(base.name + ".json").read_text())
    assert record["train_cycles"] == ["wltc3b", "nedc"] and record["sessions"][0]["command"]
    rec = E.run_episode(policy, _env("udds"), seed=0, max_steps=5)
    assert rec.n_steps == 5


# ----------------------------------------------------------------------------------------------------------
# the batched vector env
# ----------------------------------------------------------------------------------------------------------
def _vec_fns(n: int, wrap=None):
    import functools

    def build(rank: int):
        env = T._ranked_env(rank, 7, {"env_id": T.ENV_ID, "segment_s": 6, "cycle": "udds"}, None, True)
        return wrap(env) if wrap is not None else env

    return [functools.partial(build, rank) for rank in range(n)]


def _vec_rollout(venv, n_steps: int) -> list:
    venv.seed(11)
    out = [venv.reset()]
    rng = np.random.default_rng(12)
    for _ in range(n_steps):
        obs, rew, done, infos = venv.step(rng.uniform(-1.0, 1.0, (venv.num_envs, 1)).astype(np.float32))
        # Monitor's episode record holds the wall time ("t"): everything else must match
        infos = [{k: ({**v, "t": 0.0} if k == "episode" else v) for k, v in info.items()} for info in infos]
        out.append((obs, rew, done, infos))
    venv.close()
    return out


def _assert_same_rollouts(a: list, b: list) -> None:
    assert np.array_equal(a[0], b[0])
    for (obs_a, rew_a, done_a, infos_a), (obs_b, rew_b, done_b, infos_b) in zip(a[1:], b[1:], strict=True):
        assert np.array_equal(obs_a, obs_b) and np.array_equal(rew_a, rew_b)
        assert np.array_equal(done_a, done_b)
        for info_a, info_b in zip(infos_a, infos_b, strict=True):
            assert info_a.keys() == info_b.keys()
            for key, value in info_a.items():
                if isinstance(value, np.ndarray):
                    assert np.array_equal(value, info_b[key]), key
                else:
                    assert value == info_b[key], key


@pytest.mark.parametrize("parallel", ["threads", "sequential", "auto"])
def test_batched_vec_env_gives_the_dummy_vec_env_results_bit_for_bit(parallel):
    from stable_baselines3.common.vec_env import DummyVecEnv

    from ecvt_gym_agents.vec_env import BatchedVecEnv

    batched = BatchedVecEnv(_vec_fns(2), parallel=parallel)
    assert batched.batched_envs == 2  # Monitor and gymnasium's wrappers pass the action through
    got = _vec_rollout(batched, 14)  # segments of 6 s: two auto-resets per env, terminal observations
    assert batched.windows.steps_by_mode[parallel if parallel != "auto" else "threads"] > 0
    if parallel == "auto":  # the measured choice tried both ways
        assert batched.windows.steps_by_mode["sequential"] > 0
    want = _vec_rollout(DummyVecEnv(_vec_fns(2)), 14)
    assert sum(bool(np.any(step[2])) for step in want[1:]) >= 2
    _assert_same_rollouts(got, want)


def test_batched_vec_env_steps_unknown_wrappers_whole_and_recovers_from_a_bad_action():
    from stable_baselines3.common.vec_env import DummyVecEnv

    from ecvt_gym_agents.vec_env import BatchedVecEnv

    wrap = gym.wrappers.ClipAction  # transforms the action: not known to pass it through
    batched = BatchedVecEnv(_vec_fns(2, wrap))
    assert batched.batched_envs == 0
    _assert_same_rollouts(_vec_rollout(batched, 8), _vec_rollout(DummyVecEnv(_vec_fns(2, wrap)), 8))

    venv = BatchedVecEnv(_vec_fns(2))
    venv.seed(1)
    venv.reset()
    with pytest.raises(ValueError, match="action must be finite"):
        venv.step(np.array([[0.1], [np.nan]], dtype=np.float32))
    obs, _, _, _ = venv.step(np.array([[0.1], [0.2]], dtype=np.float32))  # no half-done step is left
    assert obs.shape == (2, *venv.observation_space.shape)
    venv.close()
