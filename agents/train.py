"""PPO or SAC training on ``ECVTGear-v0`` with Stable-Baselines3 (rl-baselines3-zoo style hyperparameters).

Command line::

    python -m ecvt_gym_agents.train [--algo PPO|SAC] [--config agents/hyperparams/ppo.yml] --seed 0
        [--n-timesteps N] [--n-envs K] [--log-dir runs/] [--vec-env batched|dummy|subproc]
        [--export agents/models/ppo_ecvt] [--resume RUN_DIR]

(or ``ecvt-gym train`` with the same options; ``python -m agents.train`` from the repository root).  The
algorithm is the file's ``algo:`` key (PPO when absent); ``--algo`` alone picks the shipped file of that
algorithm (``hyperparams/ppo.yml``, ``hyperparams/sac.yml``) and, with ``--config``, must agree with it.  Both
algorithms take the same path through this module (:func:`.config.algo_class`, :func:`.config.algo_kwargs`).
A run directory holds::

    RUN_DIR/config.yml              the resolved hyperparameters of the run
    RUN_DIR/run.json                seed, budget, versions; per session the command, status, timesteps, fps
    RUN_DIR/model.zip               the final model
    RUN_DIR/vecnormalize.pkl        the VecNormalize statistics that go with it
    RUN_DIR/checkpoints/            model + VecNormalize checkpoints (resume: the newest, or model.zip);
                                    SAC: the replay buffer of the newest one (and replay_buffer.pkl)
    RUN_DIR/eval/                   EvalCallback log (evaluations.npz) and best_model.zip on the eval cycle
    RUN_DIR/monitor/                per-env Monitor CSVs (episode returns and lengths)
    RUN_DIR/tb/                     TensorBoard logs (``tensorboard --logdir RUN_DIR/tb``)

A run can be resumed from any moment (:mod:`.run_record`): ``run.json`` is written when training starts and at
every checkpoint, and every saved policy is written whole or not at all.  A checkpoint is taken after the
update that follows each ``checkpoint_freq`` timesteps, so ``ppo_<S>_steps.zip`` (``sac_<S>_steps.zip``) is
the policy trained on the first ``S`` timesteps.  Ctrl-C (SIGINT) stops training at the next environment step
and saves such a checkpoint of the last completed update (a second Ctrl-C interrupts at once and saves what
there is); the command line then prints one line and exits with 130.

``--export BASE`` copies the final model to ``BASE.zip``, ``BASE_vecnormalize.pkl`` and ``BASE.json`` (the run
record), the layout :func:`ecvt_gym_agents.evaluate.load_trained_policy` reads; the paths are checked before
training starts.

Stable-Baselines3 and torch are imported inside the functions that need them, so that ``ecvt-gym --help``
stays fast and a missing ``train`` extra gives a clear message instead of an import error at start-up.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import yaml

from ecvt_gym._validation import check_choice, check_int_range

from ._cli import check_writable_dir, check_writable_file, command_main
from .callbacks import has_rich, monitoring_callbacks, progress_callback
from .config import (
    ALGOS,
    DEFAULT_CONFIG,
    DEFAULT_CONFIGS,
    ENV_ID,
    algo_class,
    algo_kwargs,
    check_batch_size,
    hyperparams_for_yaml,
    load_hyperparams,
    schedule_objects,
)
from .residual import ResidualRatioActions
from .run_record import (
    RunRecord,
    StopRequest,
    TrainingInterrupted,
    export_model,
    model_paths,
    replay_buffer_path,
    resume_point,
    run_keeper,
    save_policy,
)

if TYPE_CHECKING:  # pragma: no cover
    from stable_baselines3.common.vec_env import VecEnv

__all__ = [
    "DEFAULT_CONFIG",
    "ENV_ID",
    "TrainingInterrupted",
    "add_arguments",
    "export_model",
    "load_hyperparams",
    "main",
    "make_env",
    "run_from_args",
    "train",
]

#: vector env classes of the training env (``batched``: :class:`.vec_env.BatchedVecEnv`)
VEC_ENVS = ("batched", "dummy", "subproc")
#: the command this module runs as (``agents`` in the repository, ``ecvt_gym_agents`` when installed)
PROG = f"python -m {__package__}.train"


# ----------------------------------------------------------------------------------------------------------
# environments
# ----------------------------------------------------------------------------------------------------------
def make_env(
    env_id: str = ENV_ID,
    cycles: Sequence[str] | str | None = None,
    residual_span: float | None = None,
    **env_kwargs: Any,
) -> gym.Env:
    """One training or evaluation env: ``gym.make(env_id, cycle=cycles, **env_kwargs)``.

    ``ECVTGear-v0`` takes a list of cycle names and draws one per episode with its own seeded generator, so
    a mixed-cycle training env needs no wrapper.  A module-level function (not a closure), so that
    ``SubprocVecEnv`` can pickle it.

    :param env_id: registered environment id.
    :param cycles: ``None`` (the env's default cycle, or an env without cycles), one name, or several.
    :param residual_span: None, or the env with residual actions around the efficiency rule
        (:class:`.residual.ResidualRatioActions`, the ``residual_span`` hyperparameter).
    :param env_kwargs: further keywords of the environment.
    """
    import ecvt_gym  # noqa: F401  (registers ECVTGear-v0 in this process, also in subprocess workers)

    if cycles is not None and not isinstance(cycles, str):
        cycles = list(cycles)
        if len(cycles) == 1:
            cycles = cycles[0]
    env = gym.make(env_id, **env_kwargs) if cycles is None else gym.make(env_id, cycle=cycles, **env_kwargs)
    return env if residual_span is None else ResidualRatioActions(env, residual_span)


def _ranked_env(
    rank: int, seed: int, make_env_kwargs: dict[str, Any], monitor_dir: str | None, override_existing: bool
) -> gym.Env:
    """Env ``rank`` of a vector env, built as ``make_vec_env`` builds it (action-space seed, Monitor).

    :param make_env_kwargs: the keywords of :func:`make_env` (``env_id``, ``cycles``, the env's own).
    """
    import os

    from stable_baselines3.common.monitor import Monitor

    env = make_env(**make_env_kwargs)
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

    from .vec_env import BatchedVecEnv

    cls = {"subproc": SubprocVecEnv, "dummy": DummyVecEnv, "batched": BatchedVecEnv}[vec_env]
    vec_kwargs = {"start_method": "spawn"} if vec_env == "subproc" else {}
    monitor = None if monitor_dir is None else str(monitor_dir)
    make_env_kwargs = {
        "env_id": hp["env_id"],
        "cycles": cycles,
        "residual_span": hp["residual_span"],
        **env_kwargs,
    }
    if not variants:
        return make_vec_env(
            make_env,
            n_envs=n_envs,
            seed=seed,
            env_kwargs=make_env_kwargs,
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
            {**make_env_kwargs, **variants[rank % len(variants)]},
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
def _new_run_dir(log_dir: Path, env_id: str, algo: str, seed: int) -> Path:
    log_dir.mkdir(parents=True, exist_ok=True)
    k = 1
    name = f"{env_id}_{algo.lower()}_seed{seed}"
    while (log_dir / f"{name}_{k}").exists():
        k += 1
    run_dir = log_dir / f"{name}_{k}"
    run_dir.mkdir()
    return run_dir


def _check_algo(algo: str | None, hp: dict[str, Any], config: str | Path) -> None:
    if algo is not None and hp["algo"] != algo:
        raise ValueError(f"algo {algo} does not match the algo {hp['algo']} of config {str(config)!r}")


def _end_unfinished(record: RunRecord, keeper: Any, start_steps: int, status: str) -> int:
    """Close a session that did not finish: the last completed update saved as a checkpoint unless one holds
    it already, the record marked ``status``; returns the timestep count a resume continues from."""
    if keeper is None:  # stopped while the envs and the model were being built
        record.end_session(status, start_steps, 0.0)
        saved = start_steps
    else:
        if keeper.trained_at > keeper.saved_at:
            keeper.checkpoint()
        saved = keeper.saved_at
        record.end_session(status, saved, keeper.wall_s())
    record.write()
    return saved


def _close_quietly(*venvs: Any) -> None:
    """Close vector envs on the way out of an interrupted run (a SubprocVecEnv's workers may be gone)."""
    for venv in venvs:
        if venv is not None:
            with contextlib.suppress(Exception):
                venv.close()


# ----------------------------------------------------------------------------------------------------------
# training
# ----------------------------------------------------------------------------------------------------------
def train(
    config: str | Path | None = None,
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
    algo: str | None = None,
) -> Path:
    """Train (or resume) PPO or SAC on ``env_id``; returns the run directory.

    :param config: zoo-style YAML hyperparameter file (see :func:`load_hyperparams`; default: the shipped
        file of ``algo``); ignored on resume, where the run's own ``config.yml`` is used.
    :param algo: ``"PPO"`` or ``"SAC"`` (any case): checked against the file's ``algo`` key; ``None``: the
        file's algorithm.
    :param seed: seed of the algorithm, of the vectorised envs (env ``i`` gets ``seed + i``) and of the eval
        env (``seed + 10_000``).
    :param n_timesteps: total timesteps of the run (overrides the file); on resume, the new total target.
    :param n_envs: number of parallel envs (overrides the file; not changeable on resume).
    :param log_dir: parent folder of new run directories.
    :param resume: a run directory to continue from its newest saved policy (model, VecNormalize statistics
        and timestep counter; ``reset_num_timesteps=False`` keeps the TensorBoard curves continuous), whether
        the run finished, was interrupted or was killed.
    :param vec_env: ``"batched"`` (one process; the envs' gear windows integrated together on all cores,
        :class:`.vec_env.BatchedVecEnv`: the results of ``"dummy"``, bit for bit, faster), ``"dummy"``
        (SB3's ``DummyVecEnv``: one env after the other) or ``"subproc"`` (one process per env).
    :param env_id: environment id and YAML key.
    :param export: optional base path: copy the final model to ``BASE.zip``, ``BASE_vecnormalize.pkl``,
        ``BASE.json`` (checked for writing before training starts).
    :param progress_bar: show a progress bar.
    :param torch_threads: torch CPU threads (1 is fastest for small MLPs on a shared machine).
    :param verbose: SB3 verbosity (0, 1, 2).
    :param command: the command line to record (default: ``sys.argv``).
    :raises TrainingInterrupted: after Ctrl-C, once the run directory is saved for a resume.
    """
    try:
        import stable_baselines3  # noqa: F401  (the 'train' extra is there)
        import torch
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ImportError(
            f"training needs the 'train' extra (stable-baselines3, torch): "
            f"pip install 'ecvt-gym[train]' ({exc})"
        ) from None

    seed = check_int_range("seed", seed, 0, 2**31 - 10_001)
    vec_env = str(check_choice("vec_env", vec_env, VEC_ENVS))
    torch_threads = check_int_range("torch_threads", torch_threads, 1, 256)
    verbose = check_int_range("verbose", verbose, 0, 2)
    if algo is not None:
        algo = str(check_choice("algo", str(algo).upper(), ALGOS))
    if config is None:
        config = DEFAULT_CONFIGS[algo or "PPO"]
    if command is None:
        command = shlex.join([*PROG.split(), *sys.argv[1:]])
    if export is not None:
        for path in model_paths(export):
            check_writable_file("export", path)

    if resume is not None:
        run_dir = Path(resume)
        record = RunRecord.load(run_dir)
        check_writable_dir("resume", run_dir)
        hp = load_hyperparams(run_dir / "config.yml", env_id)
        _check_algo(algo, hp, run_dir / "config.yml")
        seed = int(record.data["seed"])
        vec_env = record.data.get("vec_env", vec_env)
        if n_envs is not None and n_envs != hp["n_envs"]:
            raise ValueError(f"n_envs cannot change on resume (run has {hp['n_envs']}, got {n_envs})")
        resume_from, vecnorm_path, start_steps = resume_point(
            run_dir, hp["normalize"] is not None, hp["algo"]
        )
    else:
        check_writable_dir("log_dir", log_dir)
        hp = load_hyperparams(config, env_id)
        _check_algo(algo, hp, config)
        if n_envs is not None:
            hp["n_envs"] = check_int_range("n_envs", n_envs, 1, 256)
        resume_from, vecnorm_path, start_steps = None, None, 0
    if n_timesteps is not None:
        hp["n_timesteps"] = check_int_range("n_timesteps", n_timesteps, 1)
    check_batch_size(hp)

    torch.set_num_threads(torch_threads)
    if resume is None:
        run_dir = _new_run_dir(Path(log_dir), env_id, hp["algo"], seed)
        record = RunRecord.new(run_dir, hp=hp, seed=seed, vec_env=vec_env, torch_threads=torch_threads)
    for sub in ("checkpoints", "eval", "monitor", "tb"):
        (run_dir / sub).mkdir(exist_ok=True)
    (run_dir / "config.yml").write_text(
        yaml.safe_dump({env_id: hyperparams_for_yaml(hp)}, sort_keys=False), encoding="utf-8"
    )
    record.begin_session(command, start_steps, hp["n_timesteps"])
    record.write()

    stop = StopRequest()
    keeper = train_env = eval_env = None
    try:
        train_env, eval_env, model = _model_and_envs(
            hp, run_dir, seed, vec_env, verbose, resume_from, vecnorm_path, start_steps
        )
        keeper = run_keeper(run_dir, record, hp["checkpoint_freq"], stop)
        callbacks = [keeper, *monitoring_callbacks(hp, run_dir, eval_env, start_steps, verbose)]
        use_rich = progress_bar and has_rich()
        if progress_bar and not use_rich:
            callbacks.append(progress_callback(hp["algo"]))
        remaining = hp["n_timesteps"] - int(model.num_timesteps)
        with stop.on_sigint():
            if remaining > 0:
                from stable_baselines3.common.callbacks import CallbackList

                model.learn(
                    total_timesteps=remaining,
                    callback=CallbackList(callbacks),
                    reset_num_timesteps=resume is None,
                    tb_log_name=hp["algo"],
                    progress_bar=use_rich,
                )
            if not keeper.aborted:
                save_policy(model, run_dir / "model.zip", run_dir / "vecnormalize.pkl")
                record.end_session("finished", int(model.num_timesteps), keeper.wall_s())
                record.write()
    except BaseException as exc:
        interrupted = stop.requested or isinstance(exc, KeyboardInterrupt)
        saved = _end_unfinished(record, keeper, start_steps, "interrupted" if interrupted else "failed")
        _close_quietly(train_env, eval_env)
        if not interrupted:
            raise
        raise TrainingInterrupted(run_dir, saved) from None
    if keeper.aborted:  # the first Ctrl-C stopped training at an environment step
        saved = _end_unfinished(record, keeper, start_steps, "interrupted")
        _close_quietly(train_env, eval_env)
        raise TrainingInterrupted(run_dir, saved)
    train_env.close()
    eval_env.close()
    if export is not None:
        export_model(run_dir, export)
    return run_dir


def _model_and_envs(
    hp: dict[str, Any],
    run_dir: Path,
    seed: int,
    vec_env: str,
    verbose: int,
    resume_from: Path | None,
    vecnorm_path: Path | None,
    start_steps: int,
) -> tuple[VecEnv, VecEnv, Any]:
    """The training and evaluation vector envs and the model: new, or loaded from ``resume_from`` (with an
    off-policy model's replay buffer when it was saved)."""
    from stable_baselines3.common.vec_env import VecNormalize

    cls = algo_class(hp["algo"])
    n = hp["n_envs"]
    resuming = resume_from is not None
    train_env = _vec_env(
        hp,
        n,
        seed,
        vec_env,
        hp["train_cycles"],
        hp["env_kwargs"],
        run_dir / "monitor",
        resuming,
        hp["env_variants"],
    )
    eval_cycles = hp["eval_cycle"] if hp["eval_cycle"] is not None else hp["train_cycles"]
    eval_kwargs = {**hp["env_kwargs"], **hp["eval_env_kwargs"]}
    eval_env = _vec_env(hp, 1, seed + 10_000, "dummy", eval_cycles, eval_kwargs, None, False)
    if resuming:
        if vecnorm_path is not None:
            train_env = VecNormalize.load(str(vecnorm_path), train_env)
            train_env.training = True
        model = cls.load(
            str(resume_from),
            env=train_env,
            device="cpu",
            print_system_info=False,
            custom_objects=schedule_objects(hp),
            tensorboard_log=str(run_dir / "tb"),
            verbose=verbose,
        )
        model.set_random_seed(seed + start_steps)
        buffer = replay_buffer_path(resume_from)
        if hasattr(model, "load_replay_buffer") and buffer.is_file():
            model.load_replay_buffer(str(buffer))
    else:
        if hp["normalize"] is not None:
            train_env = VecNormalize(train_env, gamma=hp.get("gamma", 0.99), **hp["normalize"])
        model = cls(
            hp["policy"],
            train_env,
            seed=seed,
            device="cpu",
            verbose=verbose,
            tensorboard_log=str(run_dir / "tb"),
            **algo_kwargs(hp),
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
    return train_env, eval_env, model


# ----------------------------------------------------------------------------------------------------------
# command line
# ----------------------------------------------------------------------------------------------------------
def add_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Register the training options (``python -m ecvt_gym_agents.train`` and ``ecvt-gym train``)."""
    parser.add_argument(
        "--algo",
        type=str.upper,
        choices=ALGOS,
        default=None,
        help="PPO or SAC (default: the config's; without --config: the shipped file of this algorithm)",
    )
    parser.add_argument(
        "--config", default=None, help=f"zoo-style hyperparameter YAML file (default: {DEFAULT_CONFIG.name})"
    )
    parser.add_argument("--env-id", default=ENV_ID, help="environment id (and YAML key)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (algorithm, envs)")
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
        "--resume",
        default=None,
        metavar="RUN_DIR",
        help="continue a run (finished, interrupted or killed) from its newest saved policy",
    )
    parser.add_argument(
        "--export", default=None, metavar="BASE", help="also copy the model to BASE.zip/.pkl/.json"
    )
    parser.add_argument("--torch-threads", type=int, default=1, help="torch CPU threads")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--verbose", type=int, default=0, help="SB3 verbosity 0-2")
    return parser


def run_from_args(args: argparse.Namespace, command: str | None = None) -> int:
    """Run training from parsed arguments; prints the run directory; returns 0, or 130 after Ctrl-C."""
    try:
        run_dir = train(
            config=args.config,
            algo=args.algo,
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
    except TrainingInterrupted as exc:
        print(
            f"interrupted: {exc.run_dir} saved at {exc.timesteps} timesteps; "
            f"continue with --resume {shlex.quote(str(exc.run_dir))}",
            file=sys.stderr,
        )
        return 130
    except KeyboardInterrupt:
        print("interrupted before training started; nothing written", file=sys.stderr)
        return 130
    record = json.loads((run_dir / "run.json").read_text(encoding="utf-8"))
    last = record["sessions"][-1]
    print(
        f"run: {run_dir}  timesteps {record['total_timesteps']}  "
        f"wall {last['wall_time_s']:.1f} s  fps {last['fps']}"
    )
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m ecvt_gym_agents.train`` (``python -m agents.train`` in the repository)."""
    return command_main(
        PROG,
        __doc__.split("\n")[0],
        add_arguments,
        lambda args, argv: run_from_args(args, command=shlex.join([*PROG.split(), *argv])),
        argv,
    )


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
