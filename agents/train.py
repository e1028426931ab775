"""PPO training on ``ECVTGear-v0`` with Stable-Baselines3 (rl-baselines3-zoo style hyperparameter files).

Command line::

    python -m agents.train --config agents/hyperparams/ppo.yml --seed 0 [--n-timesteps N] [--n-envs K]
        [--log-dir runs/] [--vec-env batched|dummy|subproc] [--export agents/models/ppo_ecvt]
        [--resume RUN_DIR]

(or ``ecvt-gym train`` with the same options).  A run directory holds::

    RUN_DIR/config.yml              the resolved hyperparameters of the run
    RUN_DIR/run.json                command lines, seed, budget, wall time and fps of every session, versions
    RUN_DIR/model.zip               the final model
    RUN_DIR/vecnormalize.pkl        the VecNormalize statistics that go with it
    RUN_DIR/checkpoints/            model + VecNormalize checkpoints (resume: newest of these or model.zip)
    RUN_DIR/eval/                   EvalCallback log (evaluations.npz) and best_model.zip on the eval cycle
    RUN_DIR/monitor/                per-env Monitor CSVs (episode returns and lengths)
    RUN_DIR/tb/                     TensorBoard logs (``tensorboard --logdir RUN_DIR/tb``)

``--export BASE`` copies the final model to ``BASE.zip``, ``BASE_vecnormalize.pkl`` and ``BASE.json`` (the run
record), the layout :func:`agents.evaluate.load_trained_policy` reads.

Stable-Baselines3 and torch are imported inside the functions that need them, so that ``ecvt-gym --help``
stays fast and a missing ``train`` extra gives a clear message instead of an import error at start-up.
"""

from __future__ import annotations

import argparse
import ast
import json
import math
import platform
import re
import shlex
import shutil
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
import yaml

from ecvt_gym._validation import check_choice, check_int_range, check_range

if TYPE_CHECKING:  # pragma: no cover
    from stable_baselines3.common.vec_env import VecEnv

__all__ = [
    "DEFAULT_CONFIG",
    "ENV_ID",
    "load_hyperparams",
    "make_env",
    "train",
    "add_arguments",
    "run_from_args",
    "main",
]

ENV_ID = "ECVTGear-v0"
#: vector env classes of the training env (``batched``: agents.vec_env.BatchedVecEnv)
VEC_ENVS = ("batched", "dummy", "subproc")
DEFAULT_CONFIG = Path(__file__).with_name("hyperparams") / "ppo.yml"

# keys of a hyperparameter block: the PPO constructor arguments we pass through, and our own ones
_PPO_KEYS = {
    "policy",
    "n_steps",
    "batch_size",
    "n_epochs",
    "gamma",
    "gae_lambda",
    "learning_rate",
    "ent_coef",
    "vf_coef",
    "clip_range",
    "clip_range_vf",
    "max_grad_norm",
    "target_kl",
    "normalize_advantage",
    "use_sde",
    "sde_sample_freq",
    "policy_kwargs",
}
_OWN_KEYS = {
    "n_envs",
    "n_timesteps",
    "normalize",
    "env_kwargs",
    "train_cycles",
    "eval_cycle",
    "eval_freq",
    "n_eval_episodes",
    "eval_env_kwargs",
    "env_variants",
    "checkpoint_freq",
}
_NORMALIZE_KEYS = {"norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon"}
_DEFAULTS: dict[str, Any] = {
    "n_envs": 1,
    "policy": "MlpPolicy",
    "normalize": False,
    "env_kwargs": {},
    "train_cycles": None,
    "eval_cycle": None,
    "eval_freq": 10_000,
    "n_eval_episodes": 1,
    "eval_env_kwargs": {},
    "env_variants": None,
    "checkpoint_freq": 10_000,
}


# ----------------------------------------------------------------------------------------------------------
# hyperparameter files
# ----------------------------------------------------------------------------------------------------------
def _activation(name: str) -> Any:
    import torch.nn as nn

    table = {"Tanh": nn.Tanh, "ReLU": nn.ReLU, "ELU": nn.ELU, "LeakyReLU": nn.LeakyReLU, "GELU": nn.GELU}
    if name not in table:
        raise ValueError(f"policy_kwargs: activation must be one of nn.{', nn.'.join(table)}, got nn.{name}")
    return table[name]


def _safe_eval(node: ast.AST, what: str) -> Any:
    """Evaluate a literal expression, ``dict(...)`` calls and ``nn.<Activation>`` names; nothing else."""
    if isinstance(node, ast.Expression):
        return _safe_eval(node.body, what)
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        value = _safe_eval(node.operand, what)
        if not isinstance(value, (int, float)):
            raise ValueError(f"{what}: unary sign on a non-number")
        return -value if isinstance(node.op, ast.USub) else value
    if isinstance(node, (ast.List, ast.Tuple)):
        items = [_safe_eval(e, what) for e in node.elts]
        return items if isinstance(node, ast.List) else tuple(items)
    if isinstance(node, ast.Dict):
        if any(k is None for k in node.keys):
            raise ValueError(f"{what}: '**' unpacking is not allowed")
        return {_safe_eval(k, what): _safe_eval(v, what) for k, v in zip(node.keys, node.values, strict=True)}
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict":
        if node.args:
            raise ValueError(f"{what}: dict() takes keyword arguments only")
        if any(kw.arg is None for kw in node.keywords):
            raise ValueError(f"{what}: '**' unpacking is not allowed")
        return {kw.arg: _safe_eval(kw.value, what) for kw in node.keywords}
    if (
        isinstance(node, ast.Attribute)
        and isinstance(node.value, ast.Name)
        and node.value.id in ("nn", "th.nn")
    ):
        return _activation(node.attr)
    if (
        isinstance(node, ast.Attribute)
        and isinstance(node.value, ast.Attribute)
        and isinstance(node.value.value, ast.Name)
        and node.value.value.id in ("th", "torch")
        and node.value.attr == "nn"
    ):
        return _activation(node.attr)
    if isinstance(node, ast.Name) and node.id in ("True", "False", "None"):
        return {"True": True, "False": False, "None": None}[node.id]
    raise ValueError(
        f"{what}: only literals, dict(...) and nn.<Activation> are allowed, got {ast.dump(node)[:80]}"
    )


def _parse_option(value: Any, what: str) -> Any:
    """A zoo-style option: a YAML mapping/bool as is, or a string parsed by :func:`_safe_eval`."""
    if isinstance(value, str):
        try:
            tree = ast.parse(value.strip(), mode="eval")
        except SyntaxError as exc:
            raise ValueError(f"{what}: cannot parse {value!r}: {exc.msg}") from None
        return _safe_eval(tree, what)
    return value


class _LinearSchedule:
    """Picklable linear decay from ``initial`` to 0 over training (the zoo's ``lin_<value>``)."""

    def __init__(self, initial: float) -> None:
        self.initial = float(initial)

    def __call__(self, progress_remaining: float) -> float:
        return progress_remaining * self.initial

    def __repr__(self) -> str:
        return f"lin_{self.initial:g}"


def _number_or_schedule(name: str, value: Any) -> float | _LinearSchedule:
    if isinstance(value, str):
        match = re.fullmatch(r"lin_([0-9.eE+-]+)", value.strip())
        if not match:
            raise ValueError(f"{name} must be a number or 'lin_<number>', got {value!r}")
        return _LinearSchedule(check_range(name, float(match.group(1)), 0.0, math.inf, low_inclusive=False))
    return check_range(name, value, 0.0, math.inf)


def load_hyperparams(path: str | Path = DEFAULT_CONFIG, env_id: str = ENV_ID) -> dict[str, Any]:
    """Read and check the hyperparameter block of ``env_id`` from a zoo-style YAML file.

    The file is read with ``yaml.safe_load``; string options (``normalize``, ``policy_kwargs``) are parsed
    with a restricted AST evaluator (literals, ``dict(...)``, ``nn.Tanh``-style activation names), never
    with ``eval``.

    :param path: the YAML file.
    :param env_id: the top-level key to read (default ``ECVTGear-v0``).
    :returns: a dict with every key filled in (defaults for the optional ones), ``normalize`` as a dict of
        VecNormalize keywords or ``None``, ``policy_kwargs`` as a dict.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"config must be an existing YAML file, got {str(path)!r}")
    with path.open(encoding="utf-8") as fh:
        data = yaml.safe_load(fh)
    if not isinstance(data, dict) or env_id not in data:
        keys = list(data) if isinstance(data, dict) else []
        raise ValueError(f"config {str(path)!r} must have a top-level key {env_id!r}; found {keys}")
    block = data[env_id]
    if not isinstance(block, dict):
        raise ValueError(f"config {str(path)!r}: {env_id} must be a mapping of hyperparameters")
    unknown = set(block) - _PPO_KEYS - _OWN_KEYS
    if unknown:
        raise ValueError(
            f"config {str(path)!r}: unknown hyperparameter(s) {sorted(unknown)}; "
            f"allowed: {sorted(_PPO_KEYS | _OWN_KEYS)}"
        )
    if "n_timesteps" not in block:
        raise ValueError(f"config {str(path)!r}: n_timesteps is required")
    hp = {**_DEFAULTS, **block}
    hp["n_timesteps"] = check_int_range("n_timesteps", hp["n_timesteps"], 1)
    hp["n_envs"] = check_int_range("n_envs", hp["n_envs"], 1, 256)
    for key in ("n_steps", "batch_size", "n_epochs"):
        if key in hp:
            hp[key] = check_int_range(key, hp[key], 1)
    for key in ("eval_freq", "checkpoint_freq"):
        hp[key] = check_int_range(key, hp[key], 0)
    hp["n_eval_episodes"] = check_int_range("n_eval_episodes", hp["n_eval_episodes"], 1, 1000)
    for key in ("gamma", "gae_lambda"):
        if key in hp:
            hp[key] = check_range(key, hp[key], 0.0, 1.0)
    for key in ("learning_rate", "clip_range"):
        if key in hp:
            hp[key] = _number_or_schedule(key, hp[key])
    for key in ("ent_coef", "vf_coef", "max_grad_norm"):
        if key in hp:
            hp[key] = check_range(key, hp[key], 0.0, math.inf)
    normalize = _parse_option(hp["normalize"], "normalize")
    if normalize is True:
        normalize = {}
    if normalize is False or normalize is None:
        normalize = None
    elif not isinstance(normalize, dict) or set(normalize) - _NORMALIZE_KEYS:
        raise ValueError(f"normalize must be a bool or a dict with keys in {sorted(_NORMALIZE_KEYS)}")
    hp["normalize"] = normalize
    policy_kwargs = _parse_option(hp.get("policy_kwargs", {}) or {}, "policy_kwargs")
    if not isinstance(policy_kwargs, dict):
        raise ValueError('policy_kwargs must be a mapping, e.g. "dict(net_arch=[64, 64])"')
    hp["policy_kwargs"] = policy_kwargs
    for key in ("env_kwargs", "eval_env_kwargs"):
        if not isinstance(hp[key] or {}, dict):
            raise ValueError(f"{key} must be a mapping of environment keywords")
        hp[key] = dict(hp[key] or {})
    if hp["env_variants"] is not None:
        variants = hp["env_variants"]
        if not isinstance(variants, list) or not variants or not all(isinstance(v, dict) for v in variants):
            raise ValueError(
                "env_variants must be a non-empty list of mappings (env keywords per training env)"
            )
        hp["env_variants"] = [dict(v) for v in variants]
    if hp["train_cycles"] is not None:
        cycles = hp["train_cycles"]
        if isinstance(cycles, str):
            cycles = [cycles]
        if not isinstance(cycles, list) or not cycles or not all(isinstance(c, str) for c in cycles):
            raise ValueError("train_cycles must be a non-empty list of cycle names")
        hp["train_cycles"] = list(cycles)
    if "n_steps" in hp and "batch_size" in hp and hp["batch_size"] > hp["n_steps"] * hp["n_envs"]:
        raise ValueError(
            f"batch_size must be <= n_steps * n_envs = {hp['n_steps'] * hp['n_envs']}, got {hp['batch_size']}"
        )
    hp["env_id"] = env_id
    return hp


def _hyperparams_for_yaml(hp: dict[str, Any]) -> dict[str, Any]:
    """The resolved hyperparameters in a form ``yaml.safe_dump`` and :func:`load_hyperparams` both accept."""
    out: dict[str, Any] = {}
    for key, value in hp.items():
        if key == "env_id":
            continue
        if isinstance(value, _LinearSchedule):
            value = repr(value)
        elif key == "policy_kwargs":
            value = _policy_kwargs_repr(value)
        elif key == "normalize":
            value = repr(value) if value is not None else False
        out[key] = value
    return out


def _policy_kwargs_repr(kwargs: dict[str, Any]) -> str:
    def fmt(v: Any) -> str:
        if isinstance(v, type):
            return f"nn.{v.__name__}"
        if isinstance(v, dict):
            return "dict(" + ", ".join(f"{k}={fmt(x)}" for k, x in v.items()) + ")"
        if isinstance(v, (list, tuple)):
            inner = ", ".join(fmt(x) for x in v)
            return f"[{inner}]" if isinstance(v, list) else f"({inner},)"
        return repr(v)

    return fmt(kwargs)


# ----------------------------------------------------------------------------------------------------------
# environments
# ----------------------------------------------------------------------------------------------------------
def make_env(env_id: str = ENV_ID, cycles: Sequence[str] | str | None = None, **env_kwargs: Any) -> gym.Env:
    """One training or evaluation env: ``gym.make(env_id, cycle=cycles, **env_kwargs)``.

    ``ECVTGear-v0`` takes a list of cycle names and draws one per episode with its own seeded generator, so
    a mixed-cycle training env needs no wrapper.  A module-level function (not a closure), so that
    ``SubprocVecEnv`` can pickle it.

    :param env_id: registered environment id.
    :param cycles: ``None`` (the env's default cycle, or an env without cycles), one name, or several.
    :param env_kwargs: further keywords of the environment.
    """
    import ecvt_gym  # noqa: F401  (registers ECVTGear-v0 in this process, also in subprocess workers)

    if cycles is None:
        return gym.make(env_id, **env_kwargs)
    if not isinstance(cycles, str):
        cycles = list(cycles)
        if len(cycles) == 1:
            cycles = cycles[0]
    return gym.make(env_id, cycle=cycles, **env_kwargs)


def _ranked_env(
    rank: int,
    seed: int,
    env_id: str,
    cycles: Sequence[str] | None,
    env_kwargs: dict[str, Any],
    monitor_dir: str | None,
    override_existing: bool,
) -> gym.Env:
    """Env ``rank`` of a vector env, built as ``make_vec_env`` builds it (action-space seed, Monitor)."""
    import os

    from stable_baselines3.common.monitor import Monitor

    env = make_env(env_id, cycles, **env_kwargs)
    env.action_space.seed(seed + rank)
    path = None if monitor_dir is None else os.path.join(monitor_dir, str(rank))
    return Monitor(env, filename=path, override_existing=override_existing)


def _vec_env(
    hp: dict[str, Any],
    n_envs: int,
    seed: int,
    vec_env: str,
    cycles: Sequence[str] | None,
    env_kwargs: dict[str, Any],
    monitor_dir: Path | None,
    resume: bool,
    variants: Sequence[dict[str, Any]] | None = None,
) -> VecEnv:
    """The vector env: ``make_vec_env``, or with ``variants`` env ``i`` built with ``variants[i % len]``.

    Variants (the ``env_variants`` key: domain randomisation, e.g. vehicle masses) are merged over
    ``env_kwargs`` key by key; the per-rank construction mirrors ``make_vec_env`` (action space seeded with
    ``seed + rank``, a ``Monitor`` per env, ``vec_env.seed(seed)`` before the first reset).
    """
    import functools

    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from agents.vec_env import BatchedVecEnv

    cls = {"subproc": SubprocVecEnv, "dummy": DummyVecEnv, "batched": BatchedVecEnv}[vec_env]
    vec_kwargs = {"start_method": "spawn"} if vec_env == "subproc" else {}
    monitor = None if monitor_dir is None else str(monitor_dir)
    if not variants:
        return make_vec_env(
            make_env,
            n_envs=n_envs,
            seed=seed,
            env_kwargs={"env_id": hp["env_id"], "cycles": cycles, **env_kwargs},
            vec_env_cls=cls,
            vec_env_kwargs=vec_kwargs,
            monitor_dir=monitor,
            monitor_kwargs={"override_existing": not resume} if monitor_dir is not None else None,
        )
    if monitor is not None:
        Path(monitor).mkdir(parents=True, exist_ok=True)
    fns = [
        functools.partial(
            _ranked_env,
            rank,
            seed,
            hp["env_id"],
            cycles,
            {**env_kwargs, **variants[rank % len(variants)]},
            monitor,
            not resume,
        )
        for rank in range(n_envs)
    ]
    venv = cls(fns, **vec_kwargs)
    venv.seed(seed)
    return venv


# ----------------------------------------------------------------------------------------------------------
# callbacks
# ----------------------------------------------------------------------------------------------------------
def _progress_callback():
    """SB3's rich progress bar when ``rich`` is installed, else an equivalent plain-tqdm callback."""
    from stable_baselines3.common.callbacks import BaseCallback

    class TqdmProgressCallback(BaseCallback):
        """Progress bar over the timesteps of this ``learn`` call, with plain ``tqdm``."""

        def _on_training_start(self) -> None:
            from tqdm.auto import tqdm

            total = self.locals["total_timesteps"] - self.model.num_timesteps
            self.pbar = tqdm(total=total, unit="step", desc="PPO", dynamic_ncols=True)

        def _on_step(self) -> bool:
            self.pbar.update(self.training_env.num_envs)
            return True

        def _on_training_end(self) -> None:
            self.pbar.close()

    return TqdmProgressCallback()


def _has_rich() -> bool:
    try:
        import rich  # noqa: F401
    except ImportError:
        return False
    return True


def _resume_point(run_dir: Path, record: dict[str, Any]) -> tuple[Path, Path | None, int]:
    """Model, VecNormalize statistics and timestep count to resume from: the newest of the last periodic
    checkpoint and the run's final ``model.zip`` (a finished run resumes from where it ended)."""
    ckpt_dir = run_dir / "checkpoints"
    found: list[tuple[int, Path, Path | None]] = []
    for path in ckpt_dir.glob("ppo_*_steps.zip"):
        match = re.fullmatch(r"ppo_(\d+)_steps\.zip", path.name)
        if match:
            steps = int(match.group(1))
            vecnorm = ckpt_dir / f"ppo_vecnormalize_{steps}_steps.pkl"
            found.append((steps, path, vecnorm if vecnorm.is_file() else None))
    final = run_dir / "model.zip"
    if final.is_file() and "total_timesteps" in record:
        vecnorm = run_dir / "vecnormalize.pkl"
        found.append((int(record["total_timesteps"]), final, vecnorm if vecnorm.is_file() else None))
    if not found:
        raise ValueError(f"resume: no checkpoint ppo_<steps>_steps.zip and no model.zip in {str(run_dir)!r}")
    steps, path, vecnorm = max(found, key=lambda item: item[0])
    return path, vecnorm, steps


def _new_run_dir(log_dir: Path, env_id: str, seed: int) -> Path:
    log_dir.mkdir(parents=True, exist_ok=True)
    k = 1
    while (log_dir / f"{env_id}_ppo_seed{seed}_{k}").exists():
        k += 1
    run_dir = log_dir / f"{env_id}_ppo_seed{seed}_{k}"
    run_dir.mkdir()
    return run_dir


# ----------------------------------------------------------------------------------------------------------
# training
# ----------------------------------------------------------------------------------------------------------
def train(
    config: str | Path = DEFAULT_CONFIG,
    seed: int = 0,
    n_timesteps: int | None = None,
    n_envs: int | None = None,
    log_dir: str | Path = "runs",
    resume: str | Path | None = None,
    vec_env: str = "batched",
    env_id: str = ENV_ID,
    export: str | Path | None = None,
    progress_bar: bool = True,
    torch_threads: int = 1,
    verbose: int = 0,
    command: str | None = None,
) -> Path:
    """Train (or resume) PPO on ``env_id``; returns the run directory.

    :param config: zoo-style YAML hyperparameter file (see :func:`load_hyperparams`); ignored on resume,
        where the run's own ``config.yml`` is used.
    :param seed: seed of PPO, of the vectorised envs (env ``i`` gets ``seed + i``) and of the eval env
        (``seed + 10_000``).
    :param n_timesteps: total timesteps of the run (overrides the file); on resume, the new total target.
    :param n_envs: number of parallel envs (overrides the file; not changeable on resume).
    :param log_dir: parent folder of new run directories.
    :param resume: a run directory to continue from its last checkpoint (model, VecNormalize statistics and
        timestep counter; ``reset_num_timesteps=False`` keeps the TensorBoard curves continuous).
    :param vec_env: ``"batched"`` (one process; the envs' gear windows integrated together on all cores,
        :class:`agents.vec_env.BatchedVecEnv`: the results of ``"dummy"``, bit for bit, faster), ``"dummy"``
        (SB3's ``DummyVecEnv``: one env after the other) or ``"subproc"`` (one process per env).
    :param env_id: environment id and YAML key.
    :param export: optional base path: copy the final model to ``BASE.zip``, ``BASE_vecnormalize.pkl``,
        ``BASE.json``.
    :param progress_bar: show a progress bar.
    :param torch_threads: torch CPU threads (1 is fastest for small MLPs on a shared machine).
    :param verbose: SB3 verbosity (0, 1, 2).
    :param command: the command line to record (default: ``sys.argv``).
    """
    try:
        import torch
        from stable_baselines3 import PPO
        from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback, EvalCallback
        from stable_baselines3.common.vec_env import VecNormalize
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ImportError(
            f"training needs the 'train' extra (stable-baselines3, torch): "
            f"pip install 'ecvt-gym[train]' ({exc})"
        ) from None

    seed = check_int_range("seed", seed, 0, 2**31 - 10_001)
    vec_env = str(check_choice("vec_env", vec_env, VEC_ENVS))
    torch_threads = check_int_range("torch_threads", torch_threads, 1, 256)
    verbose = check_int_range("verbose", verbose, 0, 2)
    if command is None:
        command = " ".join(shlex.quote(a) for a in ["python", "-m", "agents.train", *sys.argv[1:]])

    if resume is not None:
        run_dir = Path(resume)
        if not (run_dir / "config.yml").is_file() or not (run_dir / "run.json").is_file():
            raise ValueError(
                f"resume must be a run directory with config.yml and run.json, got {str(run_dir)!r}"
            )
        hp = load_hyperparams(run_dir / "config.yml", env_id)
        record = json.loads((run_dir / "run.json").read_text(encoding="utf-8"))
        seed = int(record["seed"])
        vec_env = record.get("vec_env", vec_env)
        if n_envs is not None and n_envs != hp["n_envs"]:
            raise ValueError(f"n_envs cannot change on resume (run has {hp['n_envs']}, got {n_envs})")
    else:
        hp = load_hyperparams(config, env_id)
        if n_envs is not None:
            hp["n_envs"] = check_int_range("n_envs", n_envs, 1, 256)
        record = None
    if n_timesteps is not None:
        hp["n_timesteps"] = check_int_range("n_timesteps", n_timesteps, 1)
    if "n_steps" in hp and "batch_size" in hp and hp["batch_size"] > hp["n_steps"] * hp["n_envs"]:
        raise ValueError(
            f"batch_size must be <= n_steps * n_envs = {hp['n_steps'] * hp['n_envs']}, got {hp['batch_size']}"
        )

    torch.set_num_threads(torch_threads)
    if resume is None:
        run_dir = _new_run_dir(Path(log_dir), env_id, seed)
    for sub in ("checkpoints", "eval", "monitor", "tb"):
        (run_dir / sub).mkdir(exist_ok=True)
    with (run_dir / "config.yml").open("w", encoding="utf-8") as fh:
        yaml.safe_dump({env_id: _hyperparams_for_yaml(hp)}, fh, sort_keys=False)

    n = hp["n_envs"]
    train_env = _vec_env(
        hp,
        n,
        seed,
        vec_env,
        hp["train_cycles"],
        hp["env_kwargs"],
        run_dir / "monitor",
        resume is not None,
        hp["env_variants"],
    )
    eval_cycles = hp["eval_cycle"] if hp["eval_cycle"] is not None else hp["train_cycles"]
    eval_kwargs = {**hp["env_kwargs"], **hp["eval_env_kwargs"]}
    eval_env = _vec_env(hp, 1, seed + 10_000, "dummy", eval_cycles, eval_kwargs, None, False)

    start_steps = 0
    if resume is not None:
        ckpt, vecnorm_path, start_steps = _resume_point(run_dir, record)
        if hp["normalize"] is not None:
            if vecnorm_path is None:
                raise ValueError(f"resume: VecNormalize statistics for {ckpt.name} are missing")
            train_env = VecNormalize.load(str(vecnorm_path), train_env)
            train_env.training = True
        model = PPO.load(str(ckpt), env=train_env, device="cpu", print_system_info=False)
        model.set_random_seed(seed + start_steps)
    else:
        if hp["normalize"] is not None:
            train_env = VecNormalize(train_env, gamma=hp.get("gamma", 0.99), **hp["normalize"])
        ppo_kwargs = {k: v for k, v in hp.items() if k in _PPO_KEYS and k != "policy"}
        model = PPO(
            hp["policy"],
            train_env,
            seed=seed,
            device="cpu",
            verbose=verbose,
            tensorboard_log=str(run_dir / "tb"),
            **ppo_kwargs,
        )
    if hp["normalize"] is not None:
        norm = hp["normalize"]
        eval_env = VecNormalize(
            eval_env,
            training=False,
            norm_obs=norm.get("norm_obs", True),
            norm_reward=False,
            clip_obs=norm.get("clip_obs", 10.0),
        )

    callbacks = []
    if hp["checkpoint_freq"] > 0:
        callbacks.append(
            CheckpointCallback(
                save_freq=max(hp["checkpoint_freq"] // n, 1),
                save_path=str(run_dir / "checkpoints"),
                name_prefix="ppo",
                save_vecnormalize=True,
            )
        )
    if hp["eval_freq"] > 0:
        eval_cb = EvalCallback(
            eval_env,
            n_eval_episodes=hp["n_eval_episodes"],
            eval_freq=max(hp["eval_freq"] // n, 1),
            log_path=str(run_dir / "eval"),
            best_model_save_path=str(run_dir / "eval"),
            deterministic=True,
            verbose=verbose,
        )
        previous = run_dir / "eval" / "evaluations.npz"
        if resume is not None and previous.is_file():
            # keep the earlier sessions' evaluations in evaluations.npz (EvalCallback starts empty)
            with np.load(previous) as old:
                kept = old["timesteps"] <= start_steps
                eval_cb.evaluations_timesteps = [int(s) for s in old["timesteps"][kept]]
                eval_cb.evaluations_results = [list(r) for r in old["results"][kept]]
                eval_cb.evaluations_length = [list(r) for r in old["ep_lengths"][kept]]
            if eval_cb.evaluations_results:
                eval_cb.best_mean_reward = float(max(np.mean(r) for r in eval_cb.evaluations_results))
        callbacks.append(eval_cb)
    use_rich = progress_bar and _has_rich()
    if progress_bar and not use_rich:
        callbacks.append(_progress_callback())

    remaining = hp["n_timesteps"] - int(model.num_timesteps)
    t0 = time.perf_counter()
    if remaining > 0:
        model.learn(
            total_timesteps=remaining,
            callback=CallbackList(callbacks),
            reset_num_timesteps=resume is None,
            tb_log_name="PPO",
            progress_bar=use_rich,
        )
    wall_s = time.perf_counter() - t0
    steps_done = int(model.num_timesteps) - start_steps

    model.save(run_dir / "model.zip")
    vecnorm = model.get_vec_normalize_env()
    if vecnorm is not None:
        vecnorm.save(str(run_dir / "vecnormalize.pkl"))
    session = {
        "command": command,
        "started_from_timesteps": start_steps,
        "timesteps": steps_done,
        "wall_time_s": round(wall_s, 2),
        "fps": round(steps_done / wall_s, 2) if wall_s > 0 else None,
        "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    if record is None:
        record = {
            "env_id": env_id,
            "algo": "PPO",
            "seed": seed,
            "vec_env": vec_env,
            "n_envs": n,
            "train_cycles": hp["train_cycles"],
            "eval_cycle": hp["eval_cycle"],
            "env_kwargs": hp["env_kwargs"],
            "env_variants": hp["env_variants"],
            "sessions": [],
            "versions": _versions(),
            "machine": {"platform": platform.platform(), "cpu_count": _cpu_count()},
            "torch_threads": torch_threads,
        }
    record["sessions"].append(session)
    record["n_timesteps_target"] = hp["n_timesteps"]
    record["total_timesteps"] = int(model.num_timesteps)
    record["total_wall_time_s"] = round(sum(s["wall_time_s"] for s in record["sessions"]), 2)
    (run_dir / "run.json").write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    train_env.close()
    eval_env.close()

    if export is not None:
        export_model(run_dir, export)
    return run_dir


def export_model(run_dir: str | Path, base: str | Path) -> Path:
    """Copy a run's final model to ``BASE.zip``, ``BASE_vecnormalize.pkl``, ``BASE.json``."""
    run_dir = Path(run_dir)
    base = Path(base)
    if base.suffix == ".zip":
        base = base.with_suffix("")
    if not (run_dir / "model.zip").is_file():
        raise ValueError(f"run_dir has no model.zip: {str(run_dir)!r}")
    base.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(run_dir / "model.zip", base.with_name(base.name + ".zip"))
    if (run_dir / "vecnormalize.pkl").is_file():
        shutil.copyfile(run_dir / "vecnormalize.pkl", base.with_name(base.name + "_vecnormalize.pkl"))
    record = json.loads((run_dir / "run.json").read_text(encoding="utf-8"))
    hp = yaml.safe_load((run_dir / "config.yml").read_text(encoding="utf-8"))
    record["hyperparams"] = hp
    base.with_name(base.name + ".json").write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    return base.with_name(base.name + ".zip")


def _cpu_count() -> int | None:
    import os

    return os.cpu_count()


def _versions() -> dict[str, str]:
    import stable_baselines3
    import torch

    import ecvt_gym

    return {
        "python": platform.python_version(),
        "ecvt_gym": ecvt_gym.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "gymnasium": gym.__version__,
        "numpy": np.__version__,
    }


# ----------------------------------------------------------------------------------------------------------
# command line
# ----------------------------------------------------------------------------------------------------------
def add_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Register the training options (shared by ``python -m agents.train`` and ``ecvt-gym train``)."""
    parser.add_argument("--config", default=str(DEFAULT_CONFIG), help="zoo-style hyperparameter YAML file")
    parser.add_argument("--env-id", default=ENV_ID, help="environment id (and YAML key)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (PPO, envs)")
    parser.add_argument("--n-timesteps", type=int, default=None, help="total timesteps (overrides the file)")
    parser.add_argument("--n-envs", type=int, default=None, help="parallel envs (overrides the file)")
    parser.add_argument("--log-dir", default="runs", help="parent folder of run directories")
    parser.add_argument(
        "--vec-env",
        choices=VEC_ENVS,
        default="batched",
        help="vector env class: batched (gear windows of all envs on all cores), dummy, subproc",
    )
    parser.add_argument(
        "--resume", default=None, metavar="RUN_DIR", help="continue a run from its last checkpoint"
    )
    parser.add_argument(
        "--export", default=None, metavar="BASE", help="also copy the model to BASE.zip/.pkl/.json"
    )
    parser.add_argument("--torch-threads", type=int, default=1, help="torch CPU threads")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--verbose", type=int, default=0, help="SB3 verbosity 0-2")
    return parser


def run_from_args(args: argparse.Namespace, command: str | None = None) -> int:
    """Run training from parsed arguments; prints the run directory; returns 0."""
    run_dir = train(
        config=args.config,
        seed=args.seed,
        n_timesteps=args.n_timesteps,
        n_envs=args.n_envs,
        log_dir=args.log_dir,
        resume=args.resume,
        vec_env=args.vec_env,
        env_id=args.env_id,
        export=args.export,
        progress_bar=not args.no_progress,
        torch_threads=args.torch_threads,
        verbose=args.verbose,
        command=command,
    )
    record = json.loads((run_dir / "run.json").read_text(encoding="utf-8"))
    last = record["sessions"][-1]
    print(
        f"run: {run_dir}  timesteps {record['total_timesteps']}  "
        f"wall {last['wall_time_s']:.1f} s  fps {last['fps']}"
    )
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m agents.train``."""
    parser = add_arguments(
        argparse.ArgumentParser(prog="python -m agents.train", description=__doc__.split("\n")[0])
    )
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    command = " ".join(shlex.quote(a) for a in ["python", "-m", "agents.train", *argv])
    try:
        return run_from_args(args, command=command)
    except (ValueError, TypeError) as exc:
        print(f"agents.train: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
