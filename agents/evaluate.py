"""Deterministic evaluation of ratio-scheduling policies on held-out drive cycles, with a table and plots.

Command line::

    python -m ecvt_gym_agents.evaluate --model agents/models/ppo_ecvt --cycles udds hwfet us06
        --out docs/results [--policies ppo fixed efficiency lookahead random] [--max-steps N] [--seed 0]

(or ``ecvt-gym evaluate`` with the same options; ``python -m agents.evaluate`` from the repository root).
Every policy drives every cycle once, from the same seeded reset, with deterministic actions; the per-step
``info`` terms of the environment are recorded and reduced to one table row per (policy, cycle):

===================  =======================================================================================
column               meaning
===================  =======================================================================================
total reward         sum of the environment's rewards over the episode
motor loss Wh/km     motor loss energy (integrated by the env along each interval's ratio ramp) per km driven
mean DTE um          mean over steps of the window-mean dynamic transmission error (static + dynamic part)
peak DTE um          largest DTE magnitude over the episode (see :class:`EpisodeRecord`)
DTE ac rms um        mean over steps of the alternating DTE rms (about the window mean: the vibration part)
non-periodic %       share of steps whose gear motion was classified QP, chaotic or unresolved (not nT)
unmet demand %       share of steps with a traction energy deficit (the motor could not deliver the demand)
ratio changes        steps at which the engaged ratio moved by more than 1 % of the variator range
===================  =======================================================================================

Outputs in ``--out``: ``results.md`` (the table), ``results.csv`` and ``results.json`` (every metric, more
digits), ``ratio_<cycle>.png`` (vehicle speed and each policy's ratio against time) and
``operating_points_<cycle>.png`` (each policy's motor operating points on the motor efficiency map).
"""

from __future__ import annotations

import argparse
import csv
import json
import pickle
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from ecvt_gym._validation import check_int_range

from ._cli import check_writable_dir, command_main
from .baselines import BASELINE_NAMES, EfficiencyOptimalPolicy, RatioPolicy, make_baseline, ratio_bounds
from .config import ENV_ID, algo_class, residual_span_of, schedule_objects
from .plots import plot_operating_points, plot_ratio
from .residual import residual_ratio
from .run_record import model_paths, saved_algo

__all__ = [
    "COLUMNS",
    "DEFAULT_MODEL",
    "EpisodeRecord",
    "TrainedPolicy",
    "load_trained_policy",
    "run_episode",
    "summarize",
    "evaluate",
    "evaluate_from_args",
    "write_table",
    "plot_ratio",
    "plot_operating_points",
    "add_arguments",
    "run_from_args",
    "main",
]

DEFAULT_MODEL = Path(__file__).with_name("models") / "ppo_ecvt"
POLICY_NAMES: tuple[str, ...] = ("ppo", *BASELINE_NAMES)
# a "ratio change" is a step at which the ratio moved by more than this share of the variator range
RATIO_CHANGE_SHARE = 0.01

# (key in the table/json, markdown header, format)
COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("policy", "policy", "{}"),
    ("cycle", "cycle", "{}"),
    ("total_reward", "total reward", "{:.2f}"),
    ("motor_loss_wh_per_km", "motor loss Wh/km", "{:.2f}"),
    ("mean_dte_um", "mean DTE um", "{:.2f}"),
    ("peak_dte_um", "peak DTE um", "{:.2f}"),
    ("dte_ac_rms_um", "DTE ac rms um", "{:.2f}"),
    ("non_periodic_pct", "non-periodic %", "{:.1f}"),
    ("unmet_demand_pct", "unmet demand %", "{:.1f}"),
    ("ratio_changes", "ratio changes", "{:d}"),
)


# ----------------------------------------------------------------------------------------------------------
# the trained agent behind the baselines' interface
# ----------------------------------------------------------------------------------------------------------
class TrainedPolicy(RatioPolicy):
    """A saved SB3 model, PPO or SAC (+ its VecNormalize statistics), with the baselines' ``predict``.

    The algorithm is read from the saved file (:func:`.run_record.saved_algo`); ``name`` is ``"ppo"`` or
    ``"sac"`` (``"residual ppo"`` ...: a model whose training record names a ``residual_span`` corrects the
    efficiency rule's ratio, :mod:`.residual`; it then needs the env bound). Observations are normalised with
    the saved running statistics (frozen, as at evaluation time in SB3); actions are the policy mean
    (``deterministic=True``, the default of ``predict``). The model's actions are in the normalised convention
    it was trained in (``Box(-1, 1)``); bound to an env with ``action_type="ratio"`` the policy hands that env
    the same commanded ratio in its own convention. The training schedules saved in the model are not loaded
    (:func:`.config.schedule_objects`): a model loads whatever name its training imported this package under.

    :param model: base path of the model: ``BASE.zip`` and, if present, ``BASE_vecnormalize.pkl``.
    :param env: optional environment to bind (only checked: the policy acts on observations alone).
    """

    name = "ppo"

    def __init__(self, model: str | Path = DEFAULT_MODEL, env: Any | None = None) -> None:
        try:
            import stable_baselines3  # noqa: F401
        except ImportError as exc:  # pragma: no cover - depends on the install
            raise ImportError(
                f"a trained policy needs stable-baselines3: pip install 'ecvt-gym[train]' ({exc})"
            ) from None
        zip_path, vecnorm_path, json_path = model_paths(model)
        if not zip_path.is_file():
            raise ValueError(f"model must name a saved PPO or SAC model; {str(zip_path)!r} does not exist")
        self.model_path = zip_path
        self.algo = saved_algo(zip_path)
        self.name = self.algo.lower()
        self.model = algo_class(self.algo).load(
            str(zip_path), device="cpu", print_system_info=False, custom_objects=schedule_objects(None)
        )
        self._to_ratio = False
        self.obs_normalizer = None
        if vecnorm_path.is_file():
            with vecnorm_path.open("rb") as fh:
                self.obs_normalizer = pickle.load(fh)
            self.obs_normalizer.training = False
        self.record = json.loads(json_path.read_text(encoding="utf-8")) if json_path.is_file() else None
        blocks = (self.record or {}).get("hyperparams") or {}
        #: the residual span of the training (None: the model commands the ratio itself)
        self.residual_span = residual_span_of(blocks.get(self.record.get("env_id"), {})) if blocks else None
        self._rule: EfficiencyOptimalPolicy | None = None
        if self.residual_span is not None:
            self.name = f"residual {self.name}"
            self.needs_env = True
        super().__init__(env)

    def bind(self, env: Any) -> TrainedPolicy:
        core = getattr(env, "unwrapped", env)
        space = getattr(env, "observation_space", None)
        if space is not None and space.shape != self.model.observation_space.shape:
            raise ValueError(
                f"env observation shape {space.shape} does not match the model's "
                f"{self.model.observation_space.shape}"
            )
        self._env = core
        # a model trained on normalised actions driving an env that takes physical ratios
        space = self.model.action_space
        unit_box = bool(np.all(space.low == -1.0) and np.all(space.high == 1.0))
        self._to_ratio = unit_box and getattr(core, "action_type", "normalized") == "ratio"
        if self.residual_span is not None:
            self._rule = EfficiencyOptimalPolicy(env=env)
        return self

    def _act(self, obs: np.ndarray, deterministic: bool) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        if self.obs_normalizer is not None and getattr(self.obs_normalizer, "norm_obs", True):
            obs = self.obs_normalizer.normalize_obs(obs).astype(np.float32)
        action, _ = self.model.predict(obs, deterministic=deterministic)
        action = np.asarray(action, dtype=np.float32)
        if self.residual_span is not None:
            if self._rule is None:
                raise RuntimeError(f"{self!r} corrects the efficiency rule: bind it to an env first")
            env = self.env
            return self.action_for_ratio(
                residual_ratio(
                    self._rule.optimal_ratio(), action, self.residual_span, env.ratio_min, env.ratio_max
                )
            )
        if self._to_ratio:
            a = float(np.clip(action.reshape(-1)[0], -1.0, 1.0))
            env = self.env
            return self.action_for_ratio(env.ratio_min + 0.5 * (a + 1.0) * (env.ratio_max - env.ratio_min))
        return action

    def __repr__(self) -> str:
        return f"TrainedPolicy({str(self.model_path)!r})"


def load_trained_policy(model: str | Path = DEFAULT_MODEL) -> TrainedPolicy:
    """Load the shipped (or any exported) PPO or SAC model as a policy."""
    return TrainedPolicy(model)


# ----------------------------------------------------------------------------------------------------------
# running episodes
# ----------------------------------------------------------------------------------------------------------
#: per-step series recorded from the environment's ``info`` (name in the record -> info key)
_SERIES: dict[str, str] = {
    "time_s": "time_s",
    "ratio": "ratio",
    "wheel_speed_rad_s": "wheel_speed_rad_s",
    "motor_speed_rpm": "motor_speed_rpm",
    "motor_torque_nm": "motor_torque_nm",
    "motor_loss_j": "energy_motor_loss_j",
    "unmet_energy_j": "energy_unmet_j",
    "dte_mean_um": "dte_mean_um",
    "dte_ptp_um": "dte_ptp_um",
    "dte_ac_rms_um": "dte_ac_rms_um",
}


@dataclass
class EpisodeRecord:
    """Per-step trace of one deterministic episode (arrays of equal length, one entry per step).

    ``dte_peak_um`` is the largest DTE magnitude of each step's gear window: ``info["dte_max_um"]`` /
    ``info["dte_min_um"]`` when the environment reports them, else ``|mean| + peak-to-peak / 2`` (the window's
    centre plus half its range, exact for a motion symmetric about its mean).
    """

    policy: str
    cycle: str
    dt_s: float
    wheel_radius_m: float
    ratio_min: float
    ratio_max: float
    time_s: np.ndarray
    reward: np.ndarray
    ratio: np.ndarray
    wheel_speed_rad_s: np.ndarray
    motor_speed_rpm: np.ndarray
    motor_torque_nm: np.ndarray
    motor_loss_j: np.ndarray
    unmet_energy_j: np.ndarray
    dte_mean_um: np.ndarray
    dte_ptp_um: np.ndarray
    dte_ac_rms_um: np.ndarray
    dte_peak_um: np.ndarray
    non_periodic: np.ndarray
    unmet: np.ndarray
    gear_integrated: np.ndarray
    wall_time_s: float = 0.0

    @property
    def n_steps(self) -> int:
        return int(self.reward.shape[0])

    @property
    def vehicle_speed_mps(self) -> np.ndarray:
        """Vehicle speed of each interval (interval mean), m/s."""
        return self.wheel_speed_rad_s * self.wheel_radius_m


def _get(info: dict[str, Any], key: str) -> Any:
    if key not in info:
        raise KeyError(f"the environment's info lacks {key!r} (has {sorted(info)})")
    return info[key]


def is_non_periodic(motion_label: str) -> bool:
    """True for a motion label that is not ``nT`` periodic: ``"QP"``, ``"chaos"`` or unresolved ``"?"``."""
    label = str(motion_label)
    return not (label.endswith("T") and label[:-1].isdigit())


def run_episode(
    policy: Any,
    env: gym.Env,
    seed: int = 0,
    max_steps: int | None = None,
    policy_name: str | None = None,
    cycle: str | None = None,
) -> EpisodeRecord:
    """Run one deterministic episode of ``policy`` in ``env`` and record the per-step info terms.

    :param policy: any object with the SB3 ``predict`` interface; bound to ``env`` here if it has ``bind``.
    :param env: the environment (``gym.make("ECVTGear-v0", cycle=...)``).
    :param seed: seed of ``env.reset`` (same seed, same episode for every policy).
    :param max_steps: stop after this many steps (``None``: until the episode ends).
    :param policy_name: name for the record (default: the policy's ``name``).
    :param cycle: cycle name for the record (default: read from the env).
    """
    seed = check_int_range("seed", seed, 0)
    if max_steps is not None:
        max_steps = check_int_range("max_steps", max_steps, 1)
    if hasattr(policy, "bind"):
        policy.bind(env)
    if hasattr(policy, "reset"):
        policy.reset()
    core = env.unwrapped
    ratio_min, ratio_max = ratio_bounds(core)
    obs, _ = env.reset(seed=seed)
    series: dict[str, list[float]] = {k: [] for k in (*_SERIES, "reward", "dte_peak_um", "non_periodic")}
    series.update({"unmet": [], "gear_integrated": []})
    state = None
    episode_start = np.ones((1,), dtype=bool)
    t0 = time.perf_counter()
    steps = 0
    while True:
        action, state = policy.predict(obs, state=state, episode_start=episode_start, deterministic=True)
        episode_start = np.zeros((1,), dtype=bool)
        obs, reward, terminated, truncated, info = env.step(action)
        steps += 1
        _record_step(series, float(reward), info)
        if terminated or truncated or (max_steps is not None and steps >= max_steps):
            break
    wall = time.perf_counter() - t0
    demand = getattr(core, "demand", None)
    return EpisodeRecord(
        policy=policy_name or getattr(policy, "name", type(policy).__name__),
        cycle=cycle or str(getattr(getattr(core, "cycle", None), "name", "?")),
        dt_s=float(getattr(demand, "dt_s", 1.0)),
        wheel_radius_m=float(core.vehicle.wheel_radius_m),
        ratio_min=ratio_min,
        ratio_max=ratio_max,
        wall_time_s=wall,
        **{k: np.asarray(v, dtype=np.float64) for k, v in series.items()},
    )


def _record_step(series: dict[str, list[float]], reward: float, info: dict[str, Any]) -> None:
    """Append one step's terms from the environment's ``info`` (the ECVTGear-v0 info contract)."""
    series["reward"].append(reward)
    for name, key in _SERIES.items():
        series[name].append(float(_get(info, key)))
    if "dte_max_um" in info and "dte_min_um" in info:
        peak = max(abs(float(info["dte_max_um"])), abs(float(info["dte_min_um"])))
    else:
        peak = abs(float(info["dte_mean_um"])) + 0.5 * float(info["dte_ptp_um"])
    series["dte_peak_um"].append(peak)
    series["non_periodic"].append(float(is_non_periodic(_get(info, "motion"))))
    series["unmet"].append(float(bool(_get(info, "unmet_demand"))))
    series["gear_integrated"].append(float(bool(_get(info, "gear_integrated"))))


def summarize(record: EpisodeRecord) -> dict[str, Any]:
    """Reduce an episode to one table row (keys: those of :data:`COLUMNS`, plus extras for the CSV/JSON)."""
    distance_km = float(np.sum(record.vehicle_speed_mps) * record.dt_s / 1000.0)
    loss_wh = float(np.sum(record.motor_loss_j) / 3600.0)
    threshold = RATIO_CHANGE_SHARE * (record.ratio_max - record.ratio_min)
    changes = int(np.count_nonzero(np.abs(np.diff(record.ratio)) > threshold))
    n = record.n_steps
    if n == 0:
        raise ValueError("record has no steps")
    return {
        "policy": record.policy,
        "cycle": record.cycle,
        "total_reward": float(np.sum(record.reward)),
        "motor_loss_wh_per_km": loss_wh / distance_km if distance_km > 0 else float("nan"),
        "mean_dte_um": float(np.mean(record.dte_mean_um)),
        "peak_dte_um": float(np.max(record.dte_peak_um)),
        "dte_ac_rms_um": float(np.mean(record.dte_ac_rms_um)),
        "non_periodic_pct": 100.0 * float(np.sum(record.non_periodic)) / n,
        "unmet_demand_pct": 100.0 * float(np.sum(record.unmet)) / n,
        "ratio_changes": changes,
        "unmet_energy_wh": float(np.sum(record.unmet_energy_j) / 3600.0),
        "gear_integrated_pct": 100.0 * float(np.sum(record.gear_integrated)) / n,
        "mean_ratio": float(np.mean(record.ratio)),
        "steps": n,
        "distance_km": distance_km,
        "motor_loss_wh": loss_wh,
        "wall_time_s": record.wall_time_s,
    }


# ----------------------------------------------------------------------------------------------------------
# outputs
# ----------------------------------------------------------------------------------------------------------
def write_table(rows: Sequence[dict[str, Any]], out_dir: str | Path, note: str = "") -> Path:
    """Write ``results.md`` (markdown table), ``results.csv`` and ``results.json``; returns the .md path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    header = "| " + " | ".join(h for _, h, _ in COLUMNS) + " |"
    sep = "|" + "|".join("---" for _ in COLUMNS) + "|"
    lines = [header, sep]
    for row in rows:
        cells = []
        for key, _, fmt in COLUMNS:
            value = row[key]
            cells.append("nan" if isinstance(value, float) and not np.isfinite(value) else fmt.format(value))
        lines.append("| " + " | ".join(cells) + " |")
    text = "# Evaluation on held-out cycles\n\n"
    if note:
        text += note.rstrip() + "\n\n"
    text += "\n".join(lines) + "\n"
    md = out / "results.md"
    md.write_text(text, encoding="utf-8")
    keys = list(rows[0]) if rows else [k for k, _, _ in COLUMNS]
    with (out / "results.csv").open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)
    (out / "results.json").write_text(json.dumps(list(rows), indent=2) + "\n", encoding="utf-8")
    return md


# ----------------------------------------------------------------------------------------------------------
# the whole evaluation
# ----------------------------------------------------------------------------------------------------------
def _make_policy(name: str, model: str | Path, seed: int, lookahead_candidates: int) -> RatioPolicy:
    if name == "ppo":
        return TrainedPolicy(model)
    if name == "random":
        return make_baseline("random", seed=seed)
    if name == "lookahead":
        return make_baseline("lookahead", n_candidates=lookahead_candidates)
    return make_baseline(name)


def evaluate(
    model: str | Path | None = DEFAULT_MODEL,
    cycles: Sequence[str] = ("udds", "hwfet", "us06"),
    out_dir: str | Path = "results",
    policies: Sequence[str] | None = None,
    max_steps: int | None = None,
    seed: int = 0,
    env_id: str = ENV_ID,
    env_kwargs: dict[str, Any] | None = None,
    lookahead_candidates: int = 11,
    plots: bool = True,
    progress: bool = True,
) -> list[dict[str, Any]]:
    """Run every policy on every cycle deterministically and write the table and plots into ``out_dir``.

    :param model: base path of the PPO model (``None`` leaves PPO out).
    :param cycles: held-out cycle names.
    :param out_dir: output folder (created; checked for writing before any episode runs).
    :param policies: subset of ``("ppo", "fixed", "efficiency", "lookahead", "random")``; default all
        (``ppo`` only when a model is given).
    :param max_steps: evaluate only the first ``max_steps`` steps of each cycle (``None``: whole cycles).
    :param seed: reset seed of every episode and seed of the random policy.
    :param env_id: environment id.
    :param env_kwargs: further environment keywords (the same for every policy).
    :param lookahead_candidates: candidate ratios of the lookahead oracle.
    :param plots: write the PNGs.
    :param progress: print one line per episode.
    :returns: the table rows.
    """
    import ecvt_gym  # noqa: F401  (registers ECVTGear-v0)

    if policies is None:
        policies = POLICY_NAMES if model is not None else BASELINE_NAMES
    policies = list(policies)
    for name in policies:
        if name not in POLICY_NAMES:
            raise ValueError(f"policies must be chosen from {list(POLICY_NAMES)}, got {name!r}")
    if "ppo" in policies and model is None:
        raise ValueError("policy 'ppo' needs a model path")
    if not cycles:
        raise ValueError("cycles must name at least one drive cycle")
    env_kwargs = dict(env_kwargs or {})
    out = check_writable_dir("out_dir", out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []
    for cycle in cycles:
        records = []
        env = gym.make(env_id, cycle=cycle, **env_kwargs)
        try:
            for name in policies:
                policy = _make_policy(name, model, seed, lookahead_candidates)
                record = run_episode(
                    policy, env, seed=seed, max_steps=max_steps, policy_name=name, cycle=cycle
                )
                records.append(record)
                row = summarize(record)
                rows.append(row)
                if progress:
                    print(
                        f"{cycle:>7s} {name:>10s}: reward {row['total_reward']:10.2f}  "
                        f"loss {row['motor_loss_wh_per_km']:7.2f} Wh/km  steps {row['steps']}  "
                        f"({record.wall_time_s:.1f} s)",
                        flush=True,
                    )
            if plots:
                plot_ratio(records, out / f"ratio_{cycle}.png")
                motor = getattr(getattr(env.unwrapped, "drivetrain", None), "motor", None)
                plot_operating_points(records, out / f"operating_points_{cycle}.png", motor=motor)
        finally:
            env.close()
    window = "whole cycles" if max_steps is None else f"the first {max_steps} steps of each cycle"
    note = (
        f"Deterministic evaluation on {window} (reset seed {seed}); "
        f"lookahead oracle with {lookahead_candidates} candidate ratios."
    )
    if "ppo" in policies:
        note += f" PPO model: `{model_paths(model)[0]}`."
        note += _training_note(model_paths(model)[2])
    note += f" ecvt-gym {_code_version()}."
    write_table(rows, out, note=note)
    return rows


def _training_note(json_path: Path) -> str:
    """One sentence on the PPO model's training budget from its exported record (empty if there is none)."""
    if not json_path.is_file():
        return ""
    record = json.loads(json_path.read_text(encoding="utf-8"))
    sessions = record.get("sessions", [])
    commands = "; then ".join(f"`{s['command']}`" for s in sessions)
    steps = record.get("total_timesteps", "?")
    wall = record.get("total_wall_time_s", "?")
    note = (
        f" Trained for {steps} timesteps in {wall} s of wall time ({len(sessions)} session(s): {commands})."
    )
    exported = record.get("exported")
    if exported and exported.get("timesteps") != steps:
        note += f" The model is the run's `{exported['source']}` ({exported['timesteps']} timesteps)."
    if exported and exported.get("note"):
        note += f" {exported['note']}"
    return note


def _code_version() -> str:
    """The package version and, inside a git checkout, the commit (results belong to one physics version)."""
    import subprocess

    import ecvt_gym

    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no", "--", "ecvt_gym"],
            cwd=Path(__file__).resolve().parents[1],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
        if dirty:
            commit += " with uncommitted changes in ecvt_gym/"
    except (OSError, subprocess.SubprocessError):
        commit = ""
    return ecvt_gym.__version__ + (f", commit {commit}" if commit else "")


def add_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Register the evaluation options (``python -m ecvt_gym_agents.evaluate`` and ``ecvt-gym evaluate``)."""
    parser.add_argument(
        "--model", default=str(DEFAULT_MODEL), help="PPO model base path ('none' to skip PPO)"
    )
    parser.add_argument("--cycles", nargs="+", default=["udds", "hwfet", "us06"], help="held-out cycles")
    parser.add_argument("--out", default="results", help="output folder")
    parser.add_argument("--policies", nargs="+", default=None, choices=POLICY_NAMES, help="policies to run")
    parser.add_argument("--max-steps", type=int, default=None, help="evaluate only the first N steps")
    parser.add_argument("--seed", type=int, default=0, help="reset seed and random-policy seed")
    parser.add_argument("--env-id", default=ENV_ID, help="environment id")
    parser.add_argument("--lookahead-candidates", type=int, default=11, help="candidate ratios of the oracle")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNGs")
    return parser


def evaluate_from_args(args: argparse.Namespace, out_dir: str | Path | None = None) -> list[dict[str, Any]]:
    """:func:`evaluate` with the options of :func:`add_arguments` (``--model none`` leaves PPO out).

    :param args: the parsed options.
    :param out_dir: output folder instead of ``args.out`` (a staging folder, for example).
    :returns: the table rows.
    """
    return evaluate(
        model=None if str(args.model).lower() == "none" else args.model,
        cycles=args.cycles,
        out_dir=args.out if out_dir is None else out_dir,
        policies=args.policies,
        max_steps=args.max_steps,
        seed=args.seed,
        env_id=args.env_id,
        lookahead_candidates=args.lookahead_candidates,
        plots=not args.no_plots,
    )


def run_from_args(args: argparse.Namespace) -> int:
    """Run the evaluation from parsed arguments; prints the markdown table; returns 0, or 130 after Ctrl-C."""
    try:
        evaluate_from_args(args)
    except KeyboardInterrupt:
        print(
            f"interrupted: no table written to {args.out} (figures of finished cycles may be there)",
            file=sys.stderr,
        )
        return 130
    print((Path(args.out) / "results.md").read_text(encoding="utf-8"))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m ecvt_gym_agents.evaluate`` (``python -m agents.evaluate`` in the repository)."""
    return command_main(
        f"python -m {__package__}.evaluate",
        __doc__.split("\n")[0],
        add_arguments,
        lambda args, argv: run_from_args(args),
        argv,
    )


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
