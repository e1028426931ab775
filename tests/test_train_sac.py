"""SAC through the training path of PPO: the hyperparameter file, a tiny run, its checkpoints with the replay
buffer, a resume that continues with that buffer, and the evaluation wrapper that loads either algorithm."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from _runs import train_tiny, write_zoo_config  # tests/ is on sys.path

import ecvt_gym  # noqa: F401  (registers ECVTGear-v0)
from ecvt_gym.envs import ECVTGearEnv
from ecvt_gym_agents import config as C
from ecvt_gym_agents import evaluate as E
from ecvt_gym_agents import train as T
from ecvt_gym_agents.run_record import replay_buffer_path, resume_point, saved_algo


def _sac_config(path: Path, **overrides: object) -> Path:
    block = {
        "algo": "SAC",
        "n_envs": 2,
        "n_timesteps": 128,
        "learning_starts": 32,
        "batch_size": 16,
        "buffer_size": 1000,
        "gamma": 0.9,
        "normalize": "{'norm_obs': True, 'norm_reward': False}",
        "policy_kwargs": "dict(net_arch=[8, 8])",
        "env_kwargs": {"segment_s": 40},
        "eval_env_kwargs": {"segment_s": 20},
        "eval_freq": 64,
        "checkpoint_freq": 64,
    }
    block.update(overrides)
    return write_zoo_config(path, block)


@pytest.fixture(scope="module")
def sac_run(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("sac")
    return train_tiny(root, _sac_config(root / "sac.yml"), seed=5, export_name="sac_tiny")


def test_shipped_sac_file_parses_to_sac_arguments() -> None:
    hp = C.load_hyperparams(C.DEFAULT_CONFIGS["SAC"])
    assert hp["algo"] == "SAC" and hp["ent_coef"] == "auto"
    kwargs = C.algo_kwargs(hp)
    assert set(kwargs) <= C.SAC_KEYS and "n_epochs" not in kwargs
    # the same task as PPO's file: cycles, variants, test split unseen
    ppo = C.load_hyperparams(C.DEFAULT_CONFIGS["PPO"])
    for key in ("train_cycles", "eval_cycle", "env_kwargs", "env_variants", "n_envs"):
        assert hp[key] == ppo[key], key
    assert ppo["algo"] == "PPO"  # a file without the key is PPO


@pytest.mark.parametrize(
    ("override", "match"),
    [
        ({"n_epochs": 3}, "SAC hyperparameter"),  # a PPO key in a SAC block
        ({"algo": "DQN"}, "algo"),
        ({"ent_coef": "automatic"}, "ent_coef"),
        ({"tau": 2.0}, "tau"),
    ],
)
def test_bad_sac_hyperparams_are_refused_by_name(tmp_path, override, match) -> None:
    with pytest.raises(ValueError, match=match):
        C.load_hyperparams(_sac_config(tmp_path / "bad.yml", **override))


def test_algo_must_agree_with_the_file(tmp_path) -> None:
    with pytest.raises(ValueError, match="does not match"):
        T.train(_sac_config(tmp_path / "s.yml"), algo="ppo", log_dir=tmp_path / "runs", progress_bar=False)
    assert not (tmp_path / "runs").exists() or not any((tmp_path / "runs").iterdir())


def test_tiny_sac_run_saves_checkpoints_with_the_replay_buffer(sac_run) -> None:
    run_dir = sac_run["run_dir"]
    assert run_dir.name.startswith("ECVTGear-v0_sac_seed5")
    ckpt = run_dir / "checkpoints"
    assert sorted(p.name for p in ckpt.glob("sac_*_steps.zip")) == ["sac_128_steps.zip", "sac_64_steps.zip"]
    # the newest checkpoint's buffer is kept, the older one deleted; the final model has its own
    assert sorted(p.name for p in ckpt.glob("sac_replay_buffer_*")) == ["sac_replay_buffer_128_steps.pkl"]
    assert (run_dir / "replay_buffer.pkl").is_file()
    assert saved_algo(run_dir / "model.zip") == "SAC"
    record = yaml.safe_load((run_dir / "run.json").read_text())
    assert record["algo"] == "SAC" and record["total_timesteps"] == 128
    assert resume_point(run_dir, True, "SAC")[2] == 128
    with pytest.raises(ValueError, match="ppo_<steps>"):
        resume_point(run_dir / "checkpoints", True, "PPO")


def test_sac_resume_continues_with_the_saved_buffer(sac_run, tmp_path) -> None:
    import shutil

    from stable_baselines3 import SAC

    run_dir = tmp_path / "run"
    shutil.copytree(sac_run["run_dir"], run_dir)
    (run_dir / "replay_buffer.pkl").unlink()  # resume from the newest checkpoint and its buffer
    (run_dir / "model.zip").unlink()
    T.train(resume=run_dir, n_timesteps=192, progress_bar=False, command="t2")
    model = SAC.load(run_dir / "model.zip", device="cpu")
    model.load_replay_buffer(str(run_dir / "replay_buffer.pkl"))
    # 192 timesteps over 2 envs: 96 transitions per env in the buffer, the first 64 from the first session
    assert model.replay_buffer.pos == 96 and model.num_timesteps == 192
    first = SAC.load(run_dir / "checkpoints" / "sac_128_steps.zip", device="cpu")
    first.load_replay_buffer(
        str(replay_buffer_path(sac_run["run_dir"] / "checkpoints" / "sac_128_steps.zip"))
    )
    np.testing.assert_array_equal(
        model.replay_buffer.observations[:64], first.replay_buffer.observations[:64]
    )


def test_trained_policy_loads_sac_and_drives_either_action_convention(sac_run) -> None:
    policy = E.TrainedPolicy(sac_run["model"])
    assert policy.algo == "SAC" and policy.name == "sac"
    normalised = ECVTGearEnv(cycle="us06", segment_s=5)
    physical = ECVTGearEnv(cycle="us06", segment_s=5, action_type="ratio")
    obs_n, _ = normalised.reset(seed=1)
    obs_p, _ = physical.reset(seed=1)
    a_n = policy.bind(normalised).predict(obs_n)[0]
    a_p = policy.bind(physical).predict(obs_p)[0]
    assert -1.0 <= a_n[0] <= 1.0
    assert a_p[0] == pytest.approx(normalised.unwrapped.action_to_ratio(a_n), rel=1e-6)


def test_export_of_a_checkpoint_says_which(sac_run, tmp_path) -> None:
    import json

    from ecvt_gym_agents.run_record import export_model, saved_timesteps

    base = tmp_path / "sac_at_64"
    zip_path = export_model(sac_run["run_dir"], base, timesteps=64, note="the first checkpoint")
    record = json.loads(base.with_name("sac_at_64.json").read_text())
    assert record["exported"] == {
        "source": "checkpoints/sac_64_steps.zip",
        "timesteps": 64,
        "note": "the first checkpoint",
    }
    assert saved_timesteps(zip_path) == 64 and base.with_name("sac_at_64_vecnormalize.pkl").is_file()
    assert E.TrainedPolicy(base).algo == "SAC"
    with pytest.raises(ValueError, match="sac_96_steps"):
        export_model(sac_run["run_dir"], base, timesteps=96)
