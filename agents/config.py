"""Hyperparameter files of :mod:`ecvt_gym_agents.train`: the rl-baselines3-zoo YAML layout, read safely.

A file holds one top-level key per environment id; its block names the algorithm (``algo: PPO`` or
``algo: SAC``, :data:`ALGOS`; PPO when absent) and mixes that algorithm's constructor arguments
(:data:`ALGO_KEYS`) with the keys of this package (:data:`OWN_KEYS`: vector env size, budget, cycles, env
keywords and per-env variants, evaluation and checkpoint periods).  :func:`load_hyperparams` checks every
value by name and fills in the defaults; :func:`hyperparams_for_yaml` turns the resolved block back into a
file that :func:`load_hyperparams` reads to the same values (a run directory's ``config.yml``).
"""

from __future__ import annotations

import ast
import math
import re
from pathlib import Path
from typing import Any

import yaml

from ecvt_gym._validation import check_int_range, check_range

__all__ = [
    "ALGOS",
    "ALGO_KEYS",
    "DEFAULT_CONFIG",
    "DEFAULT_CONFIGS",
    "ENV_ID",
    "OWN_KEYS",
    "PPO_KEYS",
    "SAC_KEYS",
    "algo_class",
    "algo_kwargs",
    "check_batch_size",
    "hyperparams_for_yaml",
    "load_hyperparams",
    "schedule_objects",
]

ENV_ID = "ECVTGear-v0"
#: the algorithms a hyperparameter file can name (``algo:``), as Stable-Baselines3 spells them
ALGOS = ("PPO", "SAC")
#: the shipped hyperparameter file of each algorithm
DEFAULT_CONFIGS = {algo: Path(__file__).with_name("hyperparams") / f"{algo.lower()}.yml" for algo in ALGOS}
DEFAULT_CONFIG = DEFAULT_CONFIGS["PPO"]

#: keys of a hyperparameter block passed through to the ``PPO`` constructor
PPO_KEYS = {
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
#: keys of a hyperparameter block passed through to the ``SAC`` constructor
SAC_KEYS = {
    "policy",
    "learning_rate",
    "buffer_size",
    "learning_starts",
    "batch_size",
    "tau",
    "gamma",
    "train_freq",
    "gradient_steps",
    "ent_coef",
    "target_update_interval",
    "target_entropy",
    "use_sde",
    "sde_sample_freq",
    "use_sde_at_warmup",
    "policy_kwargs",
}
#: constructor keys of each algorithm
ALGO_KEYS = {"PPO": PPO_KEYS, "SAC": SAC_KEYS}
#: keys of a hyperparameter block read by this package
OWN_KEYS = {
    "algo",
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
    "residual_span",
}
#: largest ``residual_span`` (ratio units per unit action, :mod:`.residual`); the default variator range is 2
MAX_RESIDUAL_SPAN = 2.0
_NORMALIZE_KEYS = {"norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon"}
_DEFAULTS: dict[str, Any] = {
    "algo": "PPO",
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
    "residual_span": None,
}


# ----------------------------------------------------------------------------------------------------------
# hyperparameter files
# ----------------------------------------------------------------------------------------------------------
def check_residual_span(span: Any) -> float:
    """``span`` as a float in (0, :data:`MAX_RESIDUAL_SPAN`], or a ``ValueError`` naming ``residual_span``."""
    return check_range("residual_span", span, 0.0, MAX_RESIDUAL_SPAN, low_inclusive=False)


def residual_span_of(hyperparams: dict[str, Any]) -> float | None:
    """The validated ``residual_span`` of a hyperparameter block (None: the policy commands the ratio itself;
    else its actions correct the efficiency rule's ratio by up to that much, :mod:`.residual`)."""
    span = hyperparams.get("residual_span")
    return None if span is None else check_residual_span(span)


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
    algo = block.get("algo", _DEFAULTS["algo"])
    if not isinstance(algo, str) or algo.upper() not in ALGOS:
        raise ValueError(f"config {str(path)!r}: algo must be one of {', '.join(ALGOS)}, got {algo!r}")
    algo = algo.upper()
    unknown = set(block) - ALGO_KEYS[algo] - OWN_KEYS
    if unknown:
        raise ValueError(
            f"config {str(path)!r}: unknown {algo} hyperparameter(s) {sorted(unknown)}; "
            f"allowed: {sorted(ALGO_KEYS[algo] | OWN_KEYS)}"
        )
    if "n_timesteps" not in block:
        raise ValueError(f"config {str(path)!r}: n_timesteps is required")
    hp = {**_DEFAULTS, **block, "algo": algo}
    hp["n_timesteps"] = check_int_range("n_timesteps", hp["n_timesteps"], 1)
    hp["n_envs"] = check_int_range("n_envs", hp["n_envs"], 1, 256)
    for key in ("n_steps", "batch_size", "n_epochs", "buffer_size", "train_freq", "target_update_interval"):
        if key in hp:
            hp[key] = check_int_range(key, hp[key], 1)
    for key in ("learning_starts", "gradient_steps"):
        if key in hp:
            hp[key] = check_int_range(key, hp[key], 0 if key == "learning_starts" else -1)
    for key in ("eval_freq", "checkpoint_freq"):
        hp[key] = check_int_range(key, hp[key], 0)
    hp["n_eval_episodes"] = check_int_range("n_eval_episodes", hp["n_eval_episodes"], 1, 1000)
    for key in ("gamma", "gae_lambda", "tau"):
        if key in hp:
            hp[key] = check_range(key, hp[key], 0.0, 1.0)
    for key in ("learning_rate", "clip_range"):
        if key in hp:
            hp[key] = _number_or_schedule(key, hp[key])
    if isinstance(hp.get("ent_coef"), str):  # SAC's learned temperature: "auto" or "auto_<initial>"
        if algo != "SAC" or not re.fullmatch(r"auto(_[0-9.eE+-]+)?", hp["ent_coef"]):
            raise ValueError(
                f"ent_coef must be a number (or, for SAC, 'auto[_<initial>]'), got {hp['ent_coef']!r}"
            )
    for key in ("ent_coef", "vf_coef", "max_grad_norm"):
        if key in hp and not isinstance(hp[key], str):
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
    hp["residual_span"] = residual_span_of(hp)
    check_batch_size(hp)
    hp["env_id"] = env_id
    return hp


def check_batch_size(hp: dict[str, Any]) -> None:
    """A minibatch cannot be larger than a rollout: ``batch_size <= n_steps * n_envs`` (when both are set)."""
    if "n_steps" in hp and "batch_size" in hp and hp["batch_size"] > hp["n_steps"] * hp["n_envs"]:
        raise ValueError(
            f"batch_size must be <= n_steps * n_envs = {hp['n_steps'] * hp['n_envs']}, got {hp['batch_size']}"
        )


def algo_kwargs(hp: dict[str, Any]) -> dict[str, Any]:
    """The constructor keywords of the block's algorithm (``policy`` apart: it is positional)."""
    keys = ALGO_KEYS[hp["algo"]]
    return {k: v for k, v in hp.items() if k in keys and k != "policy"}


def algo_class(algo: str) -> Any:
    """The Stable-Baselines3 class of ``algo`` (``"PPO"`` or ``"SAC"``), imported on demand."""
    import stable_baselines3

    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {', '.join(ALGOS)}, got {algo!r}")
    return getattr(stable_baselines3, algo)


def schedule_objects(hp: dict[str, Any] | None) -> dict[str, Any]:
    """``custom_objects`` for ``PPO.load``/``SAC.load``: the schedules of ``hp``, not the pickled ones.

    A saved model holds its learning-rate and clip-range schedules pickled, by reference to the module that
    defined them (this one, under the name it was imported as: ``agents`` in the repository,
    ``ecvt_gym_agents`` when installed).  Loading with these objects instead never imports that name: a resume
    takes the schedules of the run's ``config.yml`` (the same values), an evaluation (``hp=None``) constants
    it never uses.
    """
    if hp is None:
        return {"learning_rate": 0.0, "lr_schedule": _constant_zero, "clip_range": _constant_zero}
    objects = {key: hp[key] for key in ("learning_rate", "clip_range") if key in hp}
    if "learning_rate" in objects:
        objects["lr_schedule"] = objects["learning_rate"]  # rebuilt from learning_rate by _setup_model
    return objects


def _constant_zero(progress_remaining: float) -> float:
    return 0.0


def hyperparams_for_yaml(hp: dict[str, Any]) -> dict[str, Any]:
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
