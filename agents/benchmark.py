"""The benchmark table: every reference policy on the held-out US cycles, scored against the DP optimum.

``python -m ecvt_gym_agents.benchmark [--cycles udds hwfet us06] [--draws 5] [--out docs/benchmark.md]
[--store docs/benchmark.json] [--models PPO=runs/models/ppo_seed*.zip SAC=...] [--no-dp --reference FILE]``

For each cycle the DP schedule (:mod:`.dp`) is computed once on the nominal gear; then each evaluation draw
``d`` resets every policy's environment with ``seed=d`` and gear-parameter randomisation
(:data:`EVAL_RANDOMIZATION`: bearing stiffness, damping and backlash drawn around the nominal values; the
teeth set the transmission error), so that all policies of a draw meet the same hidden gear.  Reported per
cycle and policy:
the mean return, the paired difference to the efficiency rule with its 95 % confidence interval over the
draws (Student t), the normalised score ``(policy - rule) / (DP - rule)`` per draw (its mean and CI), and the
per-term breakdown (sums of the reward's signed contributions: energy, NVH, chaos, jerk, unmet).

**Learned policies** (``--models LABEL=GLOB``, one saved model per training seed; ``TrainedPolicy`` loads PPO
or SAC): row ``"<LABEL> (<n> seeds)"``, every seed over the same paired draws, the differences and scores per
(seed, draw) with a conservative two-way interval over seeds and draws (:mod:`.benchmark_store`).

**Resumable** (:class:`.benchmark_store.ResultStore`, ``--store``; default: ``--out`` with ``.json``): every
episode's return and per-term sums, and the DP schedule of each cycle, are stored under the physics
fingerprint of the package that computed them; a rerun runs only what is missing, so adding a learned
policy costs its own episodes, and a stored DP schedule is only replayed.  ``--no-dp`` does not compute a DP
missing from the store: the DP row is then the ``--reference`` table's (an earlier ``docs/benchmark.md``,
read before ``--out`` overwrites it) and every score divides by that table's DP-to-rule gap, its interval
propagated (:func:`.benchmark_store.ratio_ci`), as the table's note says.

:class:`JerkAwarePolicy` is the drivetrain-only one-step rule with the ratio's dynamics: it minimises the
next interval's loss, unmet and jerk costs over commands, knowing the lag and the rate limit.
"""

from __future__ import annotations

import argparse
import math
import os
import shlex
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ecvt_gym._validation import check_int_range
from ecvt_gym.drivetrain import layout as L
from ecvt_gym.envs import ECVTGearEnv

from .baselines import EfficiencyOptimalPolicy, FixedRatioPolicy, LookaheadPolicy, RandomPolicy, RatioPolicy
from .benchmark_store import ResultStore, file_hash, mean_ci, ratio_ci, two_way_ci
from .dp import DPResult, dp_schedule, replay_schedule
from .evaluate import _code_version
from .run_record import model_paths

__all__ = ["JerkAwarePolicy", "EVAL_RANDOMIZATION", "TERM_GROUPS", "evaluate_cycle", "main", "rollout_infos"]

#: gear-parameter spreads of the evaluation draws (relative half-widths, ``ECVTGearEnv(gear_randomization=)``)
EVAL_RANDOMIZATION = {"bearing_stiffness": 0.1, "damping": 0.2, "backlash": 0.1}

#: the breakdown columns: name -> cost terms whose signed reward contributions are summed
TERM_GROUPS = {
    "energy": ("motor_loss_kw", "driveline_loss_kw"),
    "NVH": ("dte_excess_rms_um",),
    "chaos": ("poincare_spread", "aperiodic", "contact_loss_share", "lyapunov_per_period"),
    "jerk": ("ratio_jerk_per_s2", "vehicle_jerk_mps3"),
    "unmet": ("unmet_power_kw", "numerical_failure"),
}


class JerkAwarePolicy(RatioPolicy):
    """Per step, the command with the lowest drivetrain cost of the coming interval, jerk included.

    For each of ``n_candidates`` commands over the variator range: the ratio the variator reaches (lag and
    rate limit, :meth:`ecvt_gym.drivetrain.Variator.apply`), the interval's ramp
    (``drivetrain.interval_ramp``) and the reward's weights on motor loss, driveline loss, unmet power and
    ratio jerk (``|rate - previous rate| / dt``).  Gear terms are ignored (no gear window is run: about
    ``n_candidates`` x 10 us per step).  Ties go to the command nearest the engaged ratio.

    :param n_candidates: commands tried, 2 .. 10 000.
    :param env: optional environment to bind at once.
    """

    name = "jerk_aware"
    needs_env = True

    def __init__(self, n_candidates: int = 41, env: Any | None = None) -> None:
        self.n_candidates = check_int_range("n_candidates", n_candidates, 2, 10_000)
        super().__init__(env)

    def _act(self, obs: np.ndarray, deterministic: bool) -> np.ndarray:
        env = self.env
        w = env.reward_function.weights
        grid = np.linspace(env.ratio_min, env.ratio_max, self.n_candidates)
        state = env.interval_state
        demand = env.demand
        dt = float(demand.dt_s)
        index = env.interval_index
        costs = np.empty(grid.size)
        for i, cmd in enumerate(grid):
            end = env.variator.apply(state.ratio, float(cmd), dt)[0]
            e = env.drivetrain.interval_ramp(demand, index, state.ratio, end, env.ramp_points).energy_flows_j
            rate = (end - state.ratio) / dt
            costs[i] = (
                w.motor_loss_kw * e[L.E_MOTOR_LOSS] / dt / 1000.0
                + w.driveline_loss_kw * e[L.E_DRIVELINE_LOSS] / dt / 1000.0
                + w.unmet_power_kw * e[L.E_UNMET] / dt / 1000.0
                + w.ratio_jerk_per_s2 * abs(rate - state.ratio_rate_per_s) / dt
            )
        return self.action_for_ratio(self._pick(grid, costs, maximise=False))


def rollout_infos(
    env: ECVTGearEnv, policy: RatioPolicy, seed: int, options: dict | None = None
) -> list[dict[str, Any]]:
    """The step infos of one episode of ``policy`` from ``env.reset(seed=seed, options=options)``."""
    obs, _ = env.reset(seed=seed, options=options)
    policy.bind(env)
    policy.reset()
    infos = []
    while True:
        action, _ = policy.predict(obs)
        obs, _, term, trunc, info = env.step(action)
        infos.append(info)
        if term or trunc:
            return infos


def _episode(
    env: ECVTGearEnv, policy: RatioPolicy | None, seed: int, dp: DPResult | None
) -> dict[str, float]:
    """One whole-cycle episode; the return and the per-group sums of the signed reward contributions."""
    if dp is not None:
        infos = replay_schedule(env, dp, seed=seed)["infos"]
    else:
        infos = rollout_infos(env, policy, seed)
    out = {"return": float(sum(sum(v for k, v in i.items() if k.startswith("reward_")) for i in infos))}
    for group, terms in TERM_GROUPS.items():
        out[group] = float(sum(i[f"reward_{k}"] for i in infos for k in terms))
    return out


def _dp_result(value: dict[str, Any]) -> DPResult:
    return DPResult(
        ratios=np.asarray(value["ratios"], dtype=float),
        commands=np.asarray(value["commands"], dtype=float),
        predicted_return=float(value["predicted_return"]),
        n_simulations=int(value["n_simulations"]),
        start_ratio=float(value["start_ratio"]),
    )


def reference_dp(text: str) -> dict[str, dict[str, Any]]:
    """The DP rows of an earlier table (:func:`markdown`'s text): per cycle ``{"row": numbers, "draws": its
    draw count, "seconds": its DP seconds}``, the ``reference`` of :func:`evaluate_cycle`."""
    out = {}
    headings = {line[4:].split(" ", 1)[0]: line for line in text.splitlines() if line.startswith("### ")}
    for cycle, rows in parse_tables(text).items():
        cells = rows.get("DP", rows.get("DP (reference table)"))  # a table made with --no-dp passes it on
        if cells is None:
            continue

        def pm(cell: str) -> tuple[float, float]:
            mean, half = cell.split("±")
            return float(mean), float(half)

        head = headings[cycle]
        out[cycle] = {
            "row": {
                "return": float(cells["return"]),
                "vs_rule": pm(cells["vs rule (95 % CI)"]),
                "score": pm(cells["normalised score (95 % CI)"]),
                **{g: float(cells[g]) for g in TERM_GROUPS},
            },
            "draws": int(head.split("(", 1)[1].split(" ", 1)[0]),
            "seconds": float(head.rsplit("DP ", 1)[1].split(" ", 1)[0]),
        }
    return out


def evaluate_cycle(
    cycle: str,
    draws: int = 5,
    oracle_candidates: int = 11,
    dp_ratios: int = 21,
    dp: DPResult | Callable[[], tuple[DPResult, float]] | None = None,
    skip: Sequence[str] = (),
    log: Any = print,
    store: ResultStore | None = None,
    models: dict[str, Sequence[str | Path]] | None = None,
    compute_dp: bool = True,
    reference: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Every reference policy (and the learned ones of ``models``) on one cycle over ``draws`` paired
    hidden-gear draws (see the module); episodes already in ``store`` are not run again.

    :param dp: the DP schedule of this cycle (on the nominal gear), or a callable returning it and the
        seconds it took (called once the other policies are done); else the store's, else computed here.
    :param skip: names of policies to leave out (not the efficiency rule or the DP).
    :param store: the results store (:class:`.benchmark_store.ResultStore`); ``None``: in memory.
    :param models: learned policies, label -> saved model base paths, one per training seed (e.g.
        ``{"PPO": [...]}``): row ``"<label> (<n> seeds)"``, every seed over the same draws.
    :param compute_dp: with ``False`` a DP missing from the store is not computed; the DP row and the
        scores' DP-to-rule gap then come from ``reference`` (the DP row of an earlier table: ``{"row":
        parsed cells, "draws": its draw count, "seconds": its DP seconds}``).
    """
    from .evaluate import TrainedPolicy

    store = ResultStore(None) if store is None else store
    env = ECVTGearEnv(cycle=cycle, action_type="ratio", gear_randomization=EVAL_RANDOMIZATION)
    policies: dict[str, tuple[str, Callable[[int], RatioPolicy]]] = {
        "random": ("seed=draw", lambda d: RandomPolicy(seed=d)),
        "fixed": ("", lambda d: FixedRatioPolicy()),
        "efficiency rule": ("", lambda d: EfficiencyOptimalPolicy()),
        "jerk-aware rule": ("n_candidates=41", lambda d: JerkAwarePolicy()),
        "one-step oracle": (
            f"n_candidates={oracle_candidates}",
            lambda d: LookaheadPolicy(n_candidates=oracle_candidates),
        ),
    }
    for name in skip:
        if name == "efficiency rule" or name not in policies:
            raise ValueError(f"skip must name policies other than the rule and the DP, got {name!r}")
        del policies[name]

    def episode(
        name: str, settings: str, d: int, make: Callable[[], RatioPolicy | DPResult]
    ) -> dict[str, float]:
        """Draw ``d`` of a row: from the store, or run (policy or DP schedule from ``make``) and stored."""
        key = store.key(cycle, name, settings, d)
        value = store.get(key)
        if value is None:
            policy = make()
            if isinstance(policy, DPResult):
                value = _episode(env, None, d, policy)
            else:
                value = _episode(env, policy, d, None)
            store.put(key, value)
        return value

    rows: dict[str, list[dict[str, float]]] = {}
    for name, (settings, factory) in policies.items():
        rows[name] = [episode(name, settings, d, lambda d=d, f=factory: f(d)) for d in range(draws)]
        log(f"{cycle}: {name} done")
    learned: dict[str, list[list[dict[str, float]]]] = {}
    for label, paths in (models or {}).items():
        per_seed = []
        for path in paths:
            zip_path = model_paths(path)[0]
            settings = f"model={file_hash(zip_path)}"
            loaded: list[TrainedPolicy] = []

            def make(path=path, loaded=loaded) -> TrainedPolicy:
                if not loaded:
                    loaded.append(TrainedPolicy(path))
                return loaded[0]

            per_seed.append([episode(label, settings, d, make) for d in range(draws)])
        learned[f"{label} ({len(paths)} seeds)"] = per_seed
        log(f"{cycle}: {label} ({len(paths)} seeds) done")

    dp_settings = f"n_ratios={dp_ratios}"
    schedule_key = store.key(cycle, "DP schedule", dp_settings, "nominal")
    dp_seconds = math.nan
    need_dp = any(store.get(store.key(cycle, "DP", dp_settings, d)) is None for d in range(draws))
    dp_result: DPResult | None = None
    if need_dp:
        stored = store.get(schedule_key)
        if isinstance(dp, DPResult):
            dp_result = dp
        elif callable(dp):
            dp_result, dp_seconds = dp()
        elif stored is not None:
            dp_result, dp_seconds = _dp_result(stored), float(stored["seconds"])
        elif compute_dp:
            t0 = time.perf_counter()
            dp_result = dp_schedule(ECVTGearEnv(cycle=cycle, action_type="ratio"), n_ratios=dp_ratios, seed=0)
            dp_seconds = time.perf_counter() - t0
        if dp_result is not None and stored is None:
            store.put(
                schedule_key,
                {
                    "ratios": dp_result.ratios.tolist(),
                    "commands": dp_result.commands.tolist(),
                    "predicted_return": dp_result.predicted_return,
                    "n_simulations": dp_result.n_simulations,
                    "start_ratio": dp_result.start_ratio,
                    "seconds": dp_seconds,
                },
            )
    stored = store.get(schedule_key)
    if stored is not None:
        dp_seconds = float(stored["seconds"])
        dp_result = dp_result or _dp_result(stored)
    if dp_result is not None:
        rows["DP"] = [episode("DP", dp_settings, d, lambda: dp_result) for d in range(draws)]
        log(f"{cycle}: DP schedule, {dp_result.n_simulations} interval simulations, {dp_seconds:.0f} s")
    elif reference is None:
        raise ValueError(f"{cycle}: the DP is not in the store and compute_dp is off: give a reference table")
    return _cycle_table(cycle, draws, rows, learned, reference, dp_seconds)


def _cycle_table(
    cycle: str,
    draws: int,
    rows: dict[str, list[dict[str, float]]],
    learned: dict[str, list[list[dict[str, float]]]],
    reference: dict[str, Any] | None,
    dp_seconds: float,
) -> dict[str, Any]:
    """The statistics of one cycle's rows (see :mod:`.benchmark_store` for the intervals)."""
    rule = np.array([r["return"] for r in rows["efficiency rule"]])
    if "DP" in rows:
        gap = np.array([r["return"] for r in rows["DP"]]) - rule
        gap = np.where(gap != 0.0, gap, np.nan)
        ref_gap = None
    else:
        ref = reference["row"]
        ref_gap = (*ref["vs_rule"], int(reference["draws"]) - 1)
        dp_seconds = float(reference.get("seconds", math.nan))
    table: dict[str, dict[str, Any]] = {}

    def add(name: str, returns: np.ndarray, per_episode: list[dict[str, float]], ci: Callable) -> None:
        diff = ci(returns - rule)
        score = ci((returns - rule) / gap) if ref_gap is None else ratio_ci(diff, *ref_gap)
        table[name] = {
            "return": float(returns.mean()),
            "vs_rule": diff,
            "score": score,
            **{g: float(np.mean([r[g] for r in per_episode])) for g in TERM_GROUPS},
        }

    for name, per_draw in rows.items():
        add(name, np.array([r["return"] for r in per_draw]), per_draw, mean_ci)
    if ref_gap is not None:
        table["DP (reference table)"] = {k: v for k, v in reference["row"].items() if k != "draws"}
    for name, per_seed in learned.items():
        returns = np.array([[r["return"] for r in seed] for seed in per_seed])
        add(name, returns, [r for seed in per_seed for r in seed], two_way_ci)
    return {
        "cycle": cycle,
        "draws": draws,
        "dp_seconds": dp_seconds,
        "dp_from_reference": ref_gap is not None,
        "table": table,
        "per_draw": {name: [r["return"] for r in per_draw] for name, per_draw in rows.items()},
        "per_seed_draw": {
            name: [[r["return"] for r in s] for s in per_seed] for name, per_seed in learned.items()
        },
    }


def markdown(results: Sequence[dict[str, Any]]) -> str:
    """The results as Markdown tables, one per cycle."""
    lines = []
    for res in results:
        lines += [f"### {res['cycle']} ({res['draws']} paired gear draws; DP {res['dp_seconds']:.0f} s)", ""]
        if res.get("dp_from_reference"):
            lines += [
                "The DP was not re-run: its row is the reference table's, and every normalised score here "
                "divides by that table's DP-to-rule gap, its interval propagated "
                "(agents/benchmark_store.py).",
                "",
            ]
        if any(name.endswith(" seeds)") for name in res["table"]):
            lines += [
                "Learned rows: every training seed over the same paired draws; intervals over seeds x draws "
                "(conservative two-way t interval, agents/benchmark_store.py).",
                "",
            ]
        lines += [
            "| policy | return | vs rule (95 % CI) | normalised score (95 % CI) | "
            + " | ".join(TERM_GROUPS)
            + " |",
            "|---|---|---|---|" + "---|" * len(TERM_GROUPS),
        ]
        for name, row in res["table"].items():
            d, dh = row["vs_rule"]
            s, sh = row["score"]
            terms = " | ".join(f"{row[g]:.1f}" for g in TERM_GROUPS)
            lines.append(
                f"| {name} | {row['return']:.1f} | {d:+.2f} ± {dh:.2f} | {s:.2f} ± {sh:.2f} | {terms} |"
            )
        lines.append("")
    return "\n".join(lines)


def parse_tables(text: str) -> dict[str, dict[str, dict[str, str]]]:
    """The per-cycle tables of :func:`markdown` read back: ``{cycle: {policy: {column: cell}}}``."""
    out: dict[str, dict[str, dict[str, str]]] = {}
    cycle = None
    header: list[str] = []
    for line in text.splitlines():
        if line.startswith("### "):
            cycle = line[4:].split(" ", 1)[0]
            out[cycle] = {}
        elif line.startswith("| policy |"):
            header = [c.strip() for c in line.strip("|").split("|")]
        elif cycle is not None and line.startswith("| ") and not line.startswith("|---"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            out[cycle][cells[0]] = dict(zip(header, cells, strict=True))
    return out


def summary_markdown(text: str) -> str:
    """The README's summary from the full tables :func:`markdown` wrote: the gap of the DP and of the two
    one-step rules to the efficiency rule with their scores, and each learned row's score with its
    interval."""
    tables = parse_tables(text)
    learned = [name for name in next(iter(tables.values()), {}) if name.endswith(" seeds)")]
    header = "| cycle | DP - rule | one-step oracle - rule (score) | jerk-aware rule - rule (score) |"
    header += "".join(f" {name}: score (95 % CI) |" for name in learned)
    lines = [header, "|---|---|---|---|" + "---|" * len(learned)]
    for cycle, rows in tables.items():
        dp = rows["DP"] if "DP" in rows else rows["DP (reference table)"]
        cells = [dp["vs rule (95 % CI)"]]
        for name in ("one-step oracle", "jerk-aware rule"):
            if name not in rows:  # left out of this table (evaluate_cycle's skip)
                cells.append("-")
                continue
            score = rows[name]["normalised score (95 % CI)"].split(" ", 1)[0]
            cells.append(f"{rows[name]['vs rule (95 % CI)']} ({score})")
        cells += [rows[name]["normalised score (95 % CI)"] for name in learned]
        lines.append(f"| {cycle.upper()} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _models_arg(items: Sequence[str]) -> dict[str, list[str]]:
    """``LABEL=GLOB`` items (``PPO=/runs/models/ppo_seed*.zip``) as ``{label: sorted .zip files}``."""
    import glob

    models: dict[str, list[str]] = {}
    for item in items:
        label, sep, pattern = item.partition("=")
        if not sep or not label:
            raise SystemExit(f"--models: expected LABEL=GLOB, got {item!r}")
        paths = sorted(p for p in glob.glob(pattern) if p.endswith(".zip"))
        if not paths:
            raise SystemExit(f"--models: no saved model (.zip) matches {pattern!r}")
        models.setdefault(label, []).extend(paths)
    return models


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="ECVTGear-v0 benchmark table against the DP optimum")
    parser.add_argument("--cycles", nargs="+", default=["udds", "hwfet", "us06"])
    parser.add_argument("--draws", type=int, default=5)
    parser.add_argument("--oracle-candidates", type=int, default=11)
    parser.add_argument("--dp-ratios", type=int, default=21)
    parser.add_argument(
        "--out", default=None, help="write the Markdown tables here (docs/benchmark.md: the README's source)"
    )
    parser.add_argument(
        "--store",
        default=None,
        help="results store: episodes in it are not run again (default: --out with .json, if --out is given)",
    )
    parser.add_argument(
        "--models",
        nargs="+",
        default=[],
        metavar="LABEL=GLOB",
        help="learned policies, one saved model per seed: PPO=/runs/models/ppo_seed*.zip SAC=...",
    )
    parser.add_argument(
        "--no-dp",
        action="store_true",
        help="do not compute a DP missing from the store: take its row and gap from --reference",
    )
    parser.add_argument(
        "--reference",
        default=None,
        help="an earlier table (docs/benchmark.md) whose DP rows stand in for a DP not re-run (--no-dp)",
    )
    args = parser.parse_args(argv)
    store_path = args.store or (str(Path(args.out).with_suffix(".json")) if args.out else None)
    store = ResultStore(store_path)
    models = _models_arg(args.models)
    references = {}
    if args.reference:
        references = reference_dp(Path(args.reference).read_text(encoding="utf-8"))
    results = [
        evaluate_cycle(
            c,
            args.draws,
            args.oracle_candidates,
            args.dp_ratios,
            store=store,
            models=models,
            compute_dp=not args.no_dp,
            reference=references.get(c),
        )
        for c in args.cycles
    ]
    text = markdown(results)
    print(text)
    print(summary_markdown(text))
    if args.out:
        command = shlex.join(sys.argv[1:] if argv is None else list(argv))
        provenance = (
            f"Written by `python -m ecvt_gym_agents.benchmark {command}` with ecvt_gym {_code_version()}; "
            f"physics fingerprint `{store.physics}` (agents/benchmark_store.py).\n\n"
        )
        out = Path(args.out)
        staged = out.with_name(f".{out.name}.tmp")
        staged.write_text(provenance + text + "\n", encoding="utf-8")
        os.replace(staged, out)  # never half-written
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
