"""What a training run keeps on disk so that it can be resumed from any moment, and the exported model layout.

A run directory (``RUN_DIR``) is resumable as long as it holds ``config.yml``, ``run.json`` and one saved
policy: a checkpoint ``checkpoints/<algo>_<steps>_steps.zip`` (``ppo_`` or ``sac_``) or the final
``model.zip``, each with its VecNormalize statistics.  An off-policy run (SAC) also saves its replay buffer
beside the newest policy (``<algo>_replay_buffer_<steps>_steps.pkl``, ``replay_buffer.pkl``; the older
checkpoints' buffers are deleted): a resume continues with the transitions it had, and a policy whose buffer
is missing still resumes, with an empty buffer.  Training writes ``run.json`` when it starts and rewrites it
at every checkpoint, and it writes every file of a saved policy through a temporary file renamed into place
(``os.replace``: atomic on one file system), the statistics before the model.  A process killed at any moment
therefore leaves either a complete checkpoint or none of it, and the newest complete one is where
:func:`resume_point` continues.

``run.json`` (:class:`RunRecord`) holds the run's identity (seed, vector env, cycles, env keywords, versions,
machine) and one entry per session::

    {"command": ..., "started": ISO time, "ended": ISO time or null,
     "status": "running" | "finished" | "interrupted" | "killed" | "failed",
     "started_from_timesteps": S0, "timesteps": T, "wall_time_s": ..., "fps": ...}

``timesteps`` counts the steps of the session that a saved policy keeps (a session killed after its last
checkpoint keeps what that checkpoint holds: the next session marks it ``"killed"`` and starts from there), so
the sessions tile the timestep axis: ``started_from_timesteps`` of each session is the previous one's
``started_from_timesteps + timesteps``.  ``total_timesteps`` is the timestep count of the newest saved policy.
"""

from __future__ import annotations

import contextlib
import json
import os
import platform
import re
import shutil
import signal
import threading
import time
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml

__all__ = [
    "RunRecord",
    "StopRequest",
    "TrainingInterrupted",
    "checkpoint_paths",
    "replay_buffer_path",
    "export_model",
    "model_paths",
    "resume_point",
    "saved_algo",
    "run_keeper",
    "save_policy",
    "saved_timesteps",
    "write_json_atomic",
]

_CHECKPOINT = re.compile(r"([a-z]+)_(\d+)_steps\.zip")
_STATUSES = ("running", "finished", "interrupted", "killed", "failed")


# ----------------------------------------------------------------------------------------------------------
# files written whole or not at all
# ----------------------------------------------------------------------------------------------------------
def _temporary(path: Path) -> Path:
    """A temporary name beside ``path`` (same folder, so that ``os.replace`` is a rename)."""
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


def write_json_atomic(path: str | Path, data: Any) -> None:
    """Write ``data`` as indented JSON to ``path`` through a temporary file and ``os.replace``."""
    path = Path(path)
    tmp = _temporary(path)
    tmp.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, path)


def save_policy(model: Any, zip_path: Path, vecnormalize_path: Path) -> None:
    """Save an SB3 model, its VecNormalize statistics (if any) and an off-policy model's replay buffer
    (:func:`replay_buffer_path`), each atomically, the model last: its presence means the set is complete.
    """
    vecnorm = model.get_vec_normalize_env()
    if vecnorm is not None:
        tmp = _temporary(vecnormalize_path)
        vecnorm.save(str(tmp))
        os.replace(tmp, vecnormalize_path)
    if getattr(model, "replay_buffer", None) is not None:
        buffer_path = replay_buffer_path(zip_path)
        tmp = _temporary(buffer_path)
        with tmp.open("wb") as fh:
            model.save_replay_buffer(fh)
        os.replace(tmp, buffer_path)
    tmp = _temporary(zip_path)
    with tmp.open("wb") as fh:
        model.save(fh)
    os.replace(tmp, zip_path)


def checkpoint_paths(run_dir: Path, timesteps: int, algo: str = "PPO") -> tuple[Path, Path]:
    """``(model, VecNormalize)`` paths of the checkpoint at ``timesteps`` (SB3 CheckpointCallback's names,
    prefixed with the algorithm: ``ppo_<steps>_steps.zip``, ``sac_<steps>_steps.zip``)."""
    ckpt_dir = Path(run_dir) / "checkpoints"
    prefix = algo.lower()
    return (
        ckpt_dir / f"{prefix}_{timesteps}_steps.zip",
        ckpt_dir / f"{prefix}_vecnormalize_{timesteps}_steps.pkl",
    )


def replay_buffer_path(zip_path: Path) -> Path:
    """The replay buffer saved with a policy: ``<algo>_replay_buffer_<steps>_steps.pkl`` beside a checkpoint
    ``<algo>_<steps>_steps.zip`` (CheckpointCallback's name), ``replay_buffer.pkl`` beside ``model.zip``."""
    zip_path = Path(zip_path)
    match = _CHECKPOINT.fullmatch(zip_path.name)
    if match:
        return zip_path.with_name(f"{match.group(1)}_replay_buffer_{match.group(2)}_steps.pkl")
    return zip_path.with_name("replay_buffer.pkl")


def saved_timesteps(zip_path: Path) -> int:
    """The timestep counter stored in a saved SB3 model (its ``num_timesteps``)."""
    with zipfile.ZipFile(zip_path) as archive:
        return int(json.loads(archive.read("data"))["num_timesteps"])


def saved_algo(zip_path: Path) -> str:
    """The algorithm of a saved SB3 model (``"PPO"`` or ``"SAC"``), from the policy class it stores."""
    with zipfile.ZipFile(zip_path) as archive:
        policy_class = json.loads(archive.read("data")).get("policy_class", {})
    module = policy_class.get("__module__", "") if isinstance(policy_class, dict) else ""
    if module.startswith("stable_baselines3.sac."):
        return "SAC"
    if module in ("stable_baselines3.common.policies", "stable_baselines3.ppo.policies"):
        return "PPO"
    raise ValueError(f"{str(zip_path)!r}: not a saved PPO or SAC model (policy class module {module!r})")


def resume_point(run_dir: Path, needs_vecnormalize: bool, algo: str = "PPO") -> tuple[Path, Path | None, int]:
    """The newest complete saved policy of a run: ``(model path, VecNormalize path or None, timesteps)``.

    Candidates are the checkpoints (timesteps from their names) and the final ``model.zip`` (timesteps read
    from the file).  With ``needs_vecnormalize`` (a run with ``normalize``) a candidate without its statistics
    is incomplete and skipped.
    """
    found: list[tuple[int, Path, Path | None]] = []
    prefix = algo.lower()
    for path in (run_dir / "checkpoints").glob(f"{prefix}_*_steps.zip"):
        match = _CHECKPOINT.fullmatch(path.name)
        if match and match.group(1) == prefix:
            steps = int(match.group(2))
            found.append((steps, path, checkpoint_paths(run_dir, steps, algo)[1]))
    final = run_dir / "model.zip"
    if final.is_file():
        found.append((saved_timesteps(final), final, run_dir / "vecnormalize.pkl"))
    complete = [
        (steps, path, vecnorm if vecnorm.is_file() else None)
        for steps, path, vecnorm in found
        if vecnorm.is_file() or not needs_vecnormalize
    ]
    if not complete:
        what = "with its VecNormalize statistics " if needs_vecnormalize and found else ""
        raise ValueError(
            f"resume: no checkpoint {prefix}_<steps>_steps.zip and no model.zip {what}in {str(run_dir)!r}"
        )
    steps, path, vecnorm = max(complete, key=lambda item: item[0])
    return path, vecnorm, steps


# ----------------------------------------------------------------------------------------------------------
# run.json
# ----------------------------------------------------------------------------------------------------------
def _now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%S%z")


class RunRecord:
    """The run record ``RUN_DIR/run.json``, kept current from the start of a session to its end.

    :param path: the file.
    :param data: its content (see the module docstring).
    """

    def __init__(self, path: Path, data: dict[str, Any]) -> None:
        self.path = Path(path)
        self.data = data

    @classmethod
    def new(
        cls,
        run_dir: Path,
        *,
        hp: dict[str, Any],
        seed: int,
        vec_env: str,
        torch_threads: int,
    ) -> RunRecord:
        """The record of a new run (not written yet)."""
        data = {
            "env_id": hp["env_id"],
            "algo": hp["algo"],
            "seed": seed,
            "vec_env": vec_env,
            "n_envs": hp["n_envs"],
            "train_cycles": hp["train_cycles"],
            "eval_cycle": hp["eval_cycle"],
            "env_kwargs": hp["env_kwargs"],
            "env_variants": hp["env_variants"],
            "sessions": [],
            "versions": _versions(),
            "machine": {"platform": platform.platform(), "cpu_count": os.cpu_count()},
            "torch_threads": torch_threads,
            "n_timesteps_target": hp["n_timesteps"],
            "total_timesteps": 0,
            "total_wall_time_s": 0.0,
        }
        return cls(Path(run_dir) / "run.json", data)

    @classmethod
    def load(cls, run_dir: Path) -> RunRecord:
        """The record of an existing run; ``ValueError`` if the folder is no run directory."""
        run_dir = Path(run_dir)
        if not (run_dir / "config.yml").is_file() or not (run_dir / "run.json").is_file():
            raise ValueError(
                f"resume must be a run directory with config.yml and run.json, got {str(run_dir)!r}"
            )
        try:
            data = json.loads((run_dir / "run.json").read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise ValueError(f"resume: {str(run_dir / 'run.json')!r} is not valid JSON ({exc})") from None
        if not isinstance(data, dict) or "seed" not in data or not isinstance(data.get("sessions"), list):
            raise ValueError(f"resume: {str(run_dir / 'run.json')!r} is not a run record")
        return cls(run_dir / "run.json", data)

    @property
    def sessions(self) -> list[dict[str, Any]]:
        return self.data["sessions"]

    def begin_session(self, command: str, start_timesteps: int, target_timesteps: int) -> None:
        """Open a session continuing from ``start_timesteps``.

        A previous session still marked ``"running"`` ended without a word (killed): it becomes ``"killed"``
        and keeps the timesteps up to ``start_timesteps``, the newest policy it saved.
        """
        if self.sessions and self.sessions[-1]["status"] == "running":
            last = self.sessions[-1]
            last["status"] = "killed"
            last["timesteps"] = max(start_timesteps - int(last["started_from_timesteps"]), 0)
        self.sessions.append(
            {
                "command": command,
                "started": _now(),
                "ended": None,
                "status": "running",
                "started_from_timesteps": int(start_timesteps),
                "timesteps": 0,
                "wall_time_s": 0.0,
                "fps": None,
            }
        )
        self.data["n_timesteps_target"] = int(target_timesteps)
        self.data["total_timesteps"] = int(start_timesteps)
        self._totals()

    def saved(self, timesteps: int, wall_time_s: float, checkpoint: str | None = None) -> None:
        """The session has saved a policy at ``timesteps`` after ``wall_time_s`` of training."""
        session = self.sessions[-1]
        session["timesteps"] = int(timesteps) - int(session["started_from_timesteps"])
        session["wall_time_s"] = round(float(wall_time_s), 2)
        session["fps"] = round(session["timesteps"] / wall_time_s, 2) if wall_time_s > 0 else None
        self.data["total_timesteps"] = int(timesteps)
        if checkpoint is not None:
            self.data["last_checkpoint"] = checkpoint
        self._totals()

    def end_session(self, status: str, timesteps: int, wall_time_s: float) -> None:
        """Close the session with ``status`` and the timestep count of its newest saved policy."""
        if status not in _STATUSES[1:]:
            raise ValueError(f"status must be one of {list(_STATUSES[1:])}, got {status!r}")
        self.saved(timesteps, wall_time_s)
        self.sessions[-1]["status"] = status
        self.sessions[-1]["ended"] = _now()

    def _totals(self) -> None:
        self.data["total_wall_time_s"] = round(sum(float(s["wall_time_s"]) for s in self.sessions), 2)

    def write(self) -> None:
        """Rewrite ``run.json`` atomically."""
        write_json_atomic(self.path, self.data)


def _versions() -> dict[str, str]:
    import gymnasium as gym
    import numpy as np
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
# keeping the run resumable
# ----------------------------------------------------------------------------------------------------------
class TrainingInterrupted(KeyboardInterrupt):
    """Training stopped by Ctrl-C after saving what it could: ``run_dir`` resumes from ``timesteps``.

    A ``KeyboardInterrupt``, so that a caller that does not look for it still stops.
    """

    def __init__(self, run_dir: Path, timesteps: int) -> None:
        super().__init__(f"training interrupted; {run_dir} resumes from {timesteps} timesteps")
        self.run_dir = run_dir
        self.timesteps = timesteps


class StopRequest:
    """Set by the first SIGINT during training (PPO then stops at the next environment step); the handler
    is the default one again after it, so that a second SIGINT raises ``KeyboardInterrupt`` at once."""

    def __init__(self) -> None:
        self.requested = False

    def _handler(self, signum: int, frame: Any) -> None:
        self.requested = True
        signal.signal(signal.SIGINT, signal.default_int_handler)

    @contextlib.contextmanager
    def on_sigint(self) -> Iterator[None]:
        previous = signal.getsignal(signal.SIGINT)
        # handlers belong to the main thread; an ignored SIGINT (a background job) stays ignored
        if threading.current_thread() is not threading.main_thread() or previous is signal.SIG_IGN:
            yield
            return
        signal.signal(signal.SIGINT, self._handler)
        try:
            yield
        finally:
            signal.signal(signal.SIGINT, previous if previous is not None else signal.default_int_handler)


def run_keeper(run_dir: Path, record: RunRecord, checkpoint_freq: int, stop: StopRequest) -> Any:
    """The callback that keeps the run resumable (a class made here: SB3 is imported lazily)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class RunKeeper(BaseCallback):
        """Checkpoints after the update (PPO: of a rollout; SAC: of a ``train_freq`` step) that follows
        each ``checkpoint_freq`` timesteps, the run record
        rewritten with each, and a requested stop honoured at the next environment step.

        ``trained_at`` is the timestep count of the last completed update (the policy has learnt from every
        timestep before it), ``saved_at`` that of the newest checkpoint.
        """

        def __init__(self) -> None:
            super().__init__()
            self.t0 = time.perf_counter()
            self.trained_at = self.saved_at = 0
            self.aborted = False

        def _on_training_start(self) -> None:
            self.t0 = time.perf_counter()
            self.trained_at = self.saved_at = int(self.model.num_timesteps)

        def _on_rollout_start(self) -> None:
            self.trained_at = int(self.model.num_timesteps)  # the previous rollout's update is done
            self._checkpoint_if_due()

        def _on_step(self) -> bool:
            self.aborted = stop.requested
            return not stop.requested

        def _on_training_end(self) -> None:
            if not self.aborted:
                self.trained_at = int(self.model.num_timesteps)
                self._checkpoint_if_due()

        def wall_s(self) -> float:
            """Seconds since training started in this session."""
            return time.perf_counter() - self.t0

        def _checkpoint_if_due(self) -> None:
            if checkpoint_freq > 0 and self.trained_at // checkpoint_freq > self.saved_at // checkpoint_freq:
                self.checkpoint()

        def checkpoint(self) -> None:
            """Save the policy of the last completed update as ``<algo>_<trained_at>_steps`` and record it
            (an off-policy model's replay buffer with it, the previous checkpoint's buffer deleted)."""
            steps = self.trained_at
            previous = self.saved_at
            zip_path, vecnorm_path = checkpoint_paths(run_dir, steps, type(self.model).__name__)
            counter = self.model.num_timesteps
            self.model.num_timesteps = steps  # the steps of an interrupted rollout were not learnt from
            try:
                save_policy(self.model, zip_path, vecnorm_path)
            finally:
                self.model.num_timesteps = counter
            self.saved_at = steps
            if previous != steps:
                old = replay_buffer_path(checkpoint_paths(run_dir, previous, type(self.model).__name__)[0])
                old.unlink(missing_ok=True)
            record.saved(steps, self.wall_s(), checkpoint=str(zip_path.relative_to(run_dir)))
            record.write()

    return RunKeeper()


# ----------------------------------------------------------------------------------------------------------
# exported models
# ----------------------------------------------------------------------------------------------------------
def model_paths(base: str | Path) -> tuple[Path, Path, Path]:
    """``(BASE.zip, BASE_vecnormalize.pkl, BASE.json)``, the exported layout (a ``.zip`` suffix dropped)."""
    base = Path(base)
    if base.suffix == ".zip":
        base = base.with_suffix("")
    return (
        base.with_name(base.name + ".zip"),
        base.with_name(base.name + "_vecnormalize.pkl"),
        base.with_name(base.name + ".json"),
    )


def export_model(
    run_dir: str | Path, base: str | Path, timesteps: int | None = None, note: str | None = None
) -> Path:
    """Copy a run's final model (or, with ``timesteps``, its checkpoint of that many timesteps) to
    ``BASE.zip``, ``BASE_vecnormalize.pkl`` and ``BASE.json`` (the record with the hyperparameters and
    ``"exported": {"source", "timesteps"}``, the file and timestep count the copy holds, and ``note``, e.g.
    why this run was exported, if given); returns the ``.zip`` path."""
    run_dir = Path(run_dir)
    zip_path, vecnorm_path, json_path = model_paths(base)
    record = json.loads((run_dir / "run.json").read_text(encoding="utf-8"))
    if timesteps is None:
        source, source_vecnorm = run_dir / "model.zip", run_dir / "vecnormalize.pkl"
    else:
        source, source_vecnorm = checkpoint_paths(run_dir, timesteps, record.get("algo", "PPO"))
    if not source.is_file():
        raise ValueError(f"run_dir has no {source.relative_to(run_dir)}: {str(run_dir)!r}")
    zip_path.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(source, zip_path)
    if source_vecnorm.is_file():
        shutil.copyfile(source_vecnorm, vecnorm_path)
    record["hyperparams"] = yaml.safe_load((run_dir / "config.yml").read_text(encoding="utf-8"))
    record["exported"] = {
        "source": source.relative_to(run_dir).as_posix(),
        "timesteps": saved_timesteps(source),
    }
    if note is not None:
        record["exported"]["note"] = note
    write_json_atomic(json_path, record)
    return zip_path
