"""The benchmark table: every reference policy on the held-out US cycles, scored against the DP optimum.

``python -m ecvt_gym_agents.benchmark [--cycles udds hwfet us06] [--draws 5] [--out docs/benchmark.md]``

For each cycle the DP schedule (:mod:`.dp`) is computed once on the nominal gear; then each evaluation draw
``d`` resets every policy's environment with ``seed=d`` and gear-parameter randomisation
(:data:`EVAL_RANDOMIZATION`: bearing stiffness, damping and backlash drawn around the nominal values; the
teeth set the transmission error), so that all policies of a draw meet the same hidden gear.  Reported per
cycle and policy:
the mean return, the paired difference to the efficiency rule with its 95 % confidence interval over the
draws (Student t), the normalised score ``(policy - rule) / (DP - rule)`` per draw (its mean and CI), and the
per-term breakdown (sums of the reward's signed contributions: energy, NVH, chaos, jerk, unmet).

:class:`JerkAwarePolicy` is the drivetrain-only one-step rule with the ratio's dynamics: it minimises the
next interval's loss, unmet and jerk costs over commands, knowing the lag and the rate limit.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ecvt_gym._validation import check_int_range
from ecvt_gym.drivetrain import layout as L
from ecvt_gym.envs import ECVTGearEnv

from .baselines import EfficiencyOptimalPolicy, FixedRatioPolicy, LookaheadPolicy, RandomPolicy, RatioPolicy
from .dp import DPResult, dp_schedule, replay_schedule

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
        return self._action_for_ratio(self._pick(grid, costs, maximise=False))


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


def _ci(values: np.ndarray) -> tuple[float, float]:
    """Mean and the half-width of its 95 % Student-t confidence interval."""
    from scipy import stats

    n = values.size
    mean = float(values.mean())
    if n < 2:
        return mean, math.nan
    return mean, float(stats.t.ppf(0.975, n - 1) * values.std(ddof=1) / math.sqrt(n))


def evaluate_cycle(
    cycle: str,
    draws: int = 5,
    oracle_candidates: int = 11,
    dp_ratios: int = 21,
    dp: DPResult | Callable[[], tuple[DPResult, float]] | None = None,
    skip: Sequence[str] = (),
    log: Any = print,
) -> dict[str, Any]:
    """Every reference policy on one cycle over ``draws`` paired hidden-gear draws (see the module).

    :param dp: the DP schedule of this cycle (on the nominal gear), or a callable returning it and the
        seconds it took (called once the other policies are done); computed here when None.
    :param skip: names of policies to leave out (not the efficiency rule or the DP).
    """
    env = ECVTGearEnv(cycle=cycle, action_type="ratio", gear_randomization=EVAL_RANDOMIZATION)
    policies: dict[str, RatioPolicy | None] = {
        "random": RandomPolicy(seed=0),
        "fixed": FixedRatioPolicy(),
        "efficiency rule": EfficiencyOptimalPolicy(),
        "jerk-aware rule": JerkAwarePolicy(),
        "one-step oracle": LookaheadPolicy(n_candidates=oracle_candidates),
        "DP": None,
    }
    for name in skip:
        if name in ("efficiency rule", "DP") or name not in policies:
            raise ValueError(f"skip must name policies other than the rule and the DP, got {name!r}")
        del policies[name]
    rows: dict[str, list[dict[str, float]]] = {name: [] for name in policies}
    for d in range(draws):
        for name, policy in policies.items():
            if name == "DP":
                continue
            if isinstance(policy, RandomPolicy):
                policy = RandomPolicy(seed=d)
            rows[name].append(_episode(env, policy, d, None))
        log(f"{cycle}: draw {d + 1}/{draws} of the policies done")
    t0 = time.perf_counter()
    if dp is None:
        dp = dp_schedule(ECVTGearEnv(cycle=cycle, action_type="ratio"), n_ratios=dp_ratios, seed=0)
        dp_seconds = time.perf_counter() - t0
    elif callable(dp):
        dp, dp_seconds = dp()
    else:
        dp_seconds = math.nan
    log(f"{cycle}: DP schedule, {dp.n_simulations} interval simulations, {dp_seconds:.0f} s")
    for d in range(draws):
        rows["DP"].append(_episode(env, None, d, dp))
    rule = np.array([r["return"] for r in rows["efficiency rule"]])
    best = np.array([r["return"] for r in rows["DP"]])
    table = {}
    for name, per_draw in rows.items():
        ret = np.array([r["return"] for r in per_draw])
        diff = _ci(ret - rule)
        gap = best - rule
        score = _ci((ret - rule) / np.where(gap != 0.0, gap, np.nan))
        table[name] = {
            "return": float(ret.mean()),
            "vs_rule": diff,
            "score": score,
            **{g: float(np.mean([r[g] for r in per_draw])) for g in TERM_GROUPS},
        }
    return {
        "cycle": cycle,
        "draws": draws,
        "dp_seconds": dp_seconds,
        "dp_predicted": dp.predicted_return,
        "table": table,
        "per_draw": {name: [r["return"] for r in per_draw] for name, per_draw in rows.items()},
    }


def markdown(results: Sequence[dict[str, Any]]) -> str:
    """The results as Markdown tables, one per cycle."""
    lines = []
    for res in results:
        lines += [
            f"### {res['cycle']} ({res['draws']} paired gear draws; DP {res['dp_seconds']:.0f} s)",
            "",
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
    """The README's summary (gap of the DP and of the two one-step rules to the efficiency rule, with the
    scores) from the full tables :func:`markdown` wrote."""
    tables = parse_tables(text)
    lines = [
        "| cycle | DP - rule | one-step oracle - rule (score) | jerk-aware rule - rule (score) |",
        "|---|---|---|---|",
    ]
    for cycle, rows in tables.items():
        cells = [rows["DP"]["vs rule (95 % CI)"]]
        for name in ("one-step oracle", "jerk-aware rule"):
            score = rows[name]["normalised score (95 % CI)"].split(" ", 1)[0]
            cells.append(f"{rows[name]['vs rule (95 % CI)']} ({score})")
        lines.append(f"| {cycle.upper()} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="ECVTGear-v0 benchmark table against the DP optimum")
    parser.add_argument("--cycles", nargs="+", default=["udds", "hwfet", "us06"])
    parser.add_argument("--draws", type=int, default=5)
    parser.add_argument("--oracle-candidates", type=int, default=11)
    parser.add_argument("--dp-ratios", type=int, default=21)
    parser.add_argument(
        "--out", default=None, help="write the Markdown tables here (docs/benchmark.md: the README's source)"
    )
    args = parser.parse_args(argv)
    results = [evaluate_cycle(c, args.draws, args.oracle_candidates, args.dp_ratios) for c in args.cycles]
    text = markdown(results)
    print(text)
    print(summary_markdown(text))
    if args.out:
        with open(args.out, "w", encoding="utf-8") as fh:
            fh.write(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
