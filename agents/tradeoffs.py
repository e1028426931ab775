"""Two trade-off studies over the DP optimum: the score against the variator's rate limit, and the Pareto
front of energy against NVH over the NVH weight.

``python -m ecvt_gym_agents.tradeoffs --out docs/img [--segments us06:0:120] [--n-ratios 11] [--quick]``

Both run on held-out cycle segments (:class:`CycleSegment`, ``cycle:start_s:segment_s`` on the command
line) on the nominal gear (no gear-parameter
randomisation), every episode reset with the same ``seed`` and starting from the DP grid's node nearest the
env's initial ratio, so that every policy of a study point meets the same hidden state.

* :func:`rate_limit_study`: for each ``max_ratio_rate_per_s`` (the push-belt variator's lag kept), the DP
  schedule (:func:`.dp.dp_schedule`, replayed) and the reference policies (efficiency rule, one-step oracle,
  jerk-aware rule); per point the returns, the reward groups of :data:`.benchmark.TERM_GROUPS`, the DP - rule
  gap and the normalised score ``(policy - rule) / (DP - rule)`` of each reference policy.
* :func:`pareto_study`: the NVH weight ``dte_excess_rms_um`` scaled by each factor, the DP schedule of each
  weighting replayed; per point the drivetrain loss energy (motor + driveline, kJ), the net electrical energy
  (kWh) and the NVH cost (``dte_excess_rms_um``: sum over the steps and mean per step, um), beside the
  efficiency rule's point (the rule does not read the weights).

The DP is optimal on its ratio grid only: the reference policies choose from finer grids (the rule from 41
ratios, the oracle from 11 plus the engaged ratio and the rule's), so on a coarse DP grid a score above 1 is
possible; ``policies=`` takes policies restricted to the DP's grid (:func:`reference_policies`).
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ecvt_gym.envs import ECVTGearEnv
from ecvt_gym.envs.reward import RewardWeights

from .baselines import EfficiencyOptimalPolicy, LookaheadPolicy, RatioPolicy
from .benchmark import TERM_GROUPS, JerkAwarePolicy, rollout_infos
from .dp import DPResult, dp_schedule, normalised_score, replay_schedule

__all__ = [
    "CycleSegment",
    "DEFAULT_SEGMENT",
    "RATE_LIMITS_PER_S",
    "NVH_FACTORS",
    "REFERENCE_POLICIES",
    "make_env",
    "reference_policies",
    "episode_summary",
    "rate_limit_study",
    "pareto_study",
    "plot_rate_limit",
    "plot_pareto",
    "markdown",
    "main",
]

#: variator rate limits of the first study, ratio units per second (the push-belt default is 0.5)
RATE_LIMITS_PER_S = (0.25, 0.5, 1.0, 1.5)
#: factors on the default NVH weight of the second study
NVH_FACTORS = (0.0, 0.5, 1.0, 2.0, 4.0, 8.0)
#: the reference policies scored against the DP, in table order
REFERENCE_POLICIES = ("efficiency rule", "one-step oracle", "jerk-aware rule")
#: the NVH cost term whose weight the Pareto study scales
NVH_TERM = "dte_excess_rms_um"

_DEFAULT_WEIGHTS = RewardWeights()


class CycleSegment(NamedTuple):
    """Where a study runs: ``segment_s`` seconds of the drive cycle ``cycle`` from ``start_s`` (s)."""

    cycle: str
    start_s: int
    segment_s: int

    def __str__(self) -> str:
        return f"{self.cycle}@{self.start_s}+{self.segment_s}s"

    @classmethod
    def of(cls, segment: Sequence[Any]) -> CycleSegment:
        """``segment`` (a ``CycleSegment`` or any ``(cycle, start_s, segment_s)`` sequence) as a segment."""
        if isinstance(segment, str):
            raise TypeError(f"segment must be (cycle, start_s, segment_s), not the cycle name {segment!r}")
        return cls(*segment)


#: the studies' default segment: the first 120 s of US06
DEFAULT_SEGMENT = CycleSegment("us06", 0, 120)


def make_env(
    cycle: str,
    segment_s: int,
    rate_limit_per_s: float | None = None,
    nvh_factor: float = 1.0,
    variator: dict[str, float] | None = None,
) -> ECVTGearEnv:
    """An ``action_type="ratio"`` env on ``segment_s`` s segments of ``cycle``, nominal gear.

    :param rate_limit_per_s: the variator's ``max_ratio_rate_per_s`` (None: the push-belt default).
    :param nvh_factor: factor on the default weight of ``dte_excess_rms_um`` (>= 0).
    :param variator: further push-belt fields (e.g. ``ratio_time_constant_s``).
    """
    fields_ = dict(variator or {})
    if rate_limit_per_s is not None:
        fields_["max_ratio_rate_per_s"] = float(rate_limit_per_s)
    weights = {NVH_TERM: float(nvh_factor) * getattr(_DEFAULT_WEIGHTS, NVH_TERM)}
    return ECVTGearEnv(
        cycle=cycle, action_type="ratio", segment_s=segment_s, variator=fields_, reward_weights=weights
    )


def reference_policies(grid_n: int | None = None) -> dict[str, RatioPolicy]:
    """Fresh reference policies by name (:data:`REFERENCE_POLICIES`).

    :param grid_n: None: the benchmark's settings (rule and jerk-aware rule on 41 ratios, the oracle on 11
        plus the engaged ratio and the rule's); an int: each on the uniform grid of ``grid_n`` ratios over the
        variator range (the DP's grid), the oracle without the rule's ratio.
    """
    if grid_n is None:
        return {
            "efficiency rule": EfficiencyOptimalPolicy(),
            "one-step oracle": LookaheadPolicy(n_candidates=11),
            "jerk-aware rule": JerkAwarePolicy(),
        }
    return {
        "efficiency rule": EfficiencyOptimalPolicy(n_candidates=grid_n),
        "one-step oracle": LookaheadPolicy(n_candidates=grid_n, include_efficiency_optimum=False),
        "jerk-aware rule": JerkAwarePolicy(n_candidates=grid_n),
    }


def episode_summary(infos: Sequence[dict[str, Any]], dt_s: float = 1.0) -> dict[str, float]:
    """Totals of one episode from its step infos.

    ``return`` (sum of the signed reward contributions), the groups of :data:`TERM_GROUPS`, ``loss_kj``
    (motor + driveline loss energy, kJ), ``electrical_kwh`` (net electrical energy drawn, kWh), ``nvh_um_sum``
    and ``nvh_um_mean`` (``dte_excess_rms_um`` summed over the steps and per step, um).
    """
    out = {"return": float(sum(v for i in infos for k, v in i.items() if k.startswith("reward_")))}
    for group, terms in TERM_GROUPS.items():
        out[group] = float(sum(i[f"reward_{k}"] for i in infos for k in terms))
    nvh = np.array([i[NVH_TERM] for i in infos], dtype=np.float64)
    out["loss_kj"] = float(sum(i["motor_loss_kw"] + i["driveline_loss_kw"] for i in infos) * dt_s)
    out["electrical_kwh"] = float(sum(i["energy_electrical_j"] for i in infos) / 3.6e6)
    out["nvh_um_sum"] = float(nvh.sum())
    out["nvh_um_mean"] = float(nvh.mean()) if nvh.size else math.nan
    out["steps"] = float(len(infos))
    return out


def _rollout(env: ECVTGearEnv, policy: RatioPolicy, seed: int, options: dict) -> dict[str, float]:
    """One episode of ``policy``; its :func:`episode_summary`."""
    return episode_summary(rollout_infos(env, policy, seed, options), float(env.demand.dt_s))


def _dp(
    env: ECVTGearEnv, n_ratios: int, seed: int, options: dict
) -> tuple[DPResult, dict[str, float], float]:
    """The DP schedule, its replay's summary and the DP's wall seconds."""
    t0 = time.perf_counter()
    result = dp_schedule(env, n_ratios=n_ratios, seed=seed, options=options)
    seconds = time.perf_counter() - t0
    infos = replay_schedule(env, result, seed=seed, options=options)["infos"]
    return result, episode_summary(infos, float(env.demand.dt_s)), seconds


def rate_limit_study(
    rate_limits_per_s: Sequence[float] = RATE_LIMITS_PER_S,
    segment: CycleSegment = DEFAULT_SEGMENT,
    n_ratios: int = 11,
    seed: int = 0,
    policies: Callable[[], dict[str, RatioPolicy]] = reference_policies,
    variator: dict[str, float] | None = None,
    log: Callable[[str], Any] | None = None,
) -> dict[str, Any]:
    """The DP and the reference policies at each variator rate limit (see the module).

    :param segment: the cycle segment every episode runs (a ``(cycle, start_s, segment_s)`` tuple serves).
    :param n_ratios: ratios of the DP grid.
    :param policies: returns fresh policies by name; must include ``"efficiency rule"`` (the score's zero).
    :return: ``{"cycle", "start_s", "segment_s", "n_ratios", "seed", "rate_limits_per_s", "points"}``; each
        point: ``rate_limit_per_s``, ``summary`` (name -> :func:`episode_summary`, the DP under ``"DP"``),
        ``gap`` (DP - rule return), ``score`` (name -> normalised score), ``dp_predicted``,
        ``dp_simulations``, ``dp_seconds``.
    """
    segment = CycleSegment.of(segment)
    points = []
    for rate in rate_limits_per_s:
        env = make_env(segment.cycle, segment.segment_s, rate_limit_per_s=rate, variator=variator)
        result, dp_summary, seconds = _dp(env, n_ratios, seed, {"start_s": segment.start_s})
        options = {"start_s": segment.start_s, "ratio": result.start_ratio}
        summary = {name: _rollout(env, p, seed, options) for name, p in policies().items()}
        summary["DP"] = dp_summary
        rule = summary["efficiency rule"]["return"]
        best = dp_summary["return"]
        points.append(
            {
                "rate_limit_per_s": float(rate),
                "summary": summary,
                "gap": best - rule,
                "score": {n: normalised_score(s["return"], rule, best) for n, s in summary.items()},
                "dp_predicted": result.predicted_return,
                "dp_simulations": result.n_simulations,
                "dp_seconds": seconds,
            }
        )
        if log is not None:
            log(f"{segment} rate {rate:g}/s: DP {seconds:.0f} s, gap {best - rule:+.2f}")
    return {
        **segment._asdict(),
        "n_ratios": n_ratios,
        "seed": seed,
        "rate_limits_per_s": [float(r) for r in rate_limits_per_s],
        "points": points,
    }


def pareto_study(
    nvh_factors: Sequence[float] = NVH_FACTORS,
    segment: CycleSegment = DEFAULT_SEGMENT,
    n_ratios: int = 11,
    seed: int = 0,
    rate_limit_per_s: float | None = None,
    variator: dict[str, float] | None = None,
    log: Callable[[str], Any] | None = None,
) -> dict[str, Any]:
    """The DP schedule of each NVH weighting and the efficiency rule's point (see the module).

    :param segment: as in :func:`rate_limit_study`.
    :return: ``{"cycle", "start_s", "segment_s", "n_ratios", "seed", "rate_limit_per_s",
        "nvh_weight_default", "points", "rule"}``; each point: ``nvh_factor``, ``nvh_weight``, ``summary``
        (:func:`episode_summary` of the replayed DP, its ``return`` under that point's weights),
        ``dp_seconds``; ``rule``: the rule's summary under the default weights.
    """
    segment = CycleSegment.of(segment)
    base = getattr(_DEFAULT_WEIGHTS, NVH_TERM)
    points = []
    start_ratio = None
    for factor in nvh_factors:
        env = make_env(
            segment.cycle, segment.segment_s, rate_limit_per_s, nvh_factor=factor, variator=variator
        )
        result, summary, seconds = _dp(env, n_ratios, seed, {"start_s": segment.start_s})
        start_ratio = result.start_ratio
        points.append(
            {
                "nvh_factor": float(factor),
                "nvh_weight": float(factor) * base,
                "summary": summary,
                "dp_seconds": seconds,
            }
        )
        if log is not None:
            log(
                f"{segment} NVH x{factor:g}: DP {seconds:.0f} s, loss "
                f"{summary['loss_kj']:.1f} kJ, NVH {summary['nvh_um_mean']:.4f} um/step"
            )
    env = make_env(segment.cycle, segment.segment_s, rate_limit_per_s, variator=variator)
    options = {"start_s": segment.start_s}
    if start_ratio is not None:
        options["ratio"] = start_ratio
    rule = _rollout(env, EfficiencyOptimalPolicy(), seed, options)
    return {
        **segment._asdict(),
        "n_ratios": n_ratios,
        "seed": seed,
        "rate_limit_per_s": float(env.max_ratio_rate_per_s),
        "nvh_weight_default": base,
        "points": points,
        "rule": rule,
    }


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _label(study: dict[str, Any]) -> str:
    return f"{study['cycle'].upper()} {study['start_s']}-{study['start_s'] + study['segment_s']} s"


def _scored(study: dict[str, Any]) -> list[str]:
    """The reference policies of a rate-limit study other than the rule (whose score is 0)."""
    return [n for n in study["points"][0]["score"] if n not in ("efficiency rule", "DP")]


def plot_rate_limit(studies: Sequence[dict[str, Any]], path: str | Path) -> Path:
    """Normalised score of each reference policy (left) and the DP - rule gap (right) against the rate
    limit, one line style per study."""
    plt = _pyplot()
    fig, (ax_s, ax_g) = plt.subplots(1, 2, figsize=(10, 4))
    styles = ("-", "--", ":", "-.")
    for i, study in enumerate(studies):
        rates = [p["rate_limit_per_s"] for p in study["points"]]
        ls = styles[i % len(styles)]
        for j, name in enumerate(_scored(study)):
            score = [p["score"][name] for p in study["points"]]
            ax_s.plot(rates, score, ls, marker="o", color=f"C{j}", label=f"{name}, {_label(study)}")
        ax_g.plot(rates, [p["gap"] for p in study["points"]], ls, marker="s", color="k", label=_label(study))
    ax_s.axhline(1.0, color="0.5", lw=0.8)
    ax_s.axhline(0.0, color="0.5", lw=0.8)
    ax_s.set_xlabel("variator rate limit (1/s)")
    ax_s.set_ylabel("(policy - rule) / (DP - rule)")
    ax_s.set_title("normalised score (rule 0, DP 1)")
    ax_s.legend(fontsize=7)
    ax_g.set_xlabel("variator rate limit (1/s)")
    ax_g.set_ylabel("DP - rule return (reward units)")
    ax_g.set_title("what planning is worth")
    ax_g.legend(fontsize=7)
    fig.suptitle(
        f"score against the rate limit (DP on {studies[0]['n_ratios']} ratios, lag kept)", fontsize=10
    )
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_pareto(study: dict[str, Any], path: str | Path) -> Path:
    """Loss energy against mean NVH cost of the DP over the NVH weight, with the rule's point."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    nvh = [p["summary"]["nvh_um_mean"] for p in study["points"]]
    loss = [p["summary"]["loss_kj"] for p in study["points"]]
    ax.plot(nvh, loss, "-o", color="C0", label="DP, NVH weight x factor")
    for p, x, y in zip(study["points"], nvh, loss, strict=True):
        ax.annotate(f"x{p['nvh_factor']:g}", (x, y), textcoords="offset points", xytext=(5, 4), fontsize=8)
    rule = study["rule"]
    ax.plot([rule["nvh_um_mean"]], [rule["loss_kj"]], "s", color="C3", label="efficiency rule")
    ax.set_xlabel("NVH: mean dte_excess_rms_um per step (um)")
    ax.set_ylabel("motor + driveline loss energy (kJ)")
    ax.set_title(f"energy against NVH, {_label(study)} (DP on {study['n_ratios']} ratios)", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def markdown(rate_studies: Sequence[dict[str, Any]], pareto: dict[str, Any] | None) -> str:
    """Both studies as Markdown tables."""
    lines = []
    for study in rate_studies:
        names = _scored(study)
        lines += [
            f"#### Score against the rate limit: {_label(study)} (DP on {study['n_ratios']} ratios, seed "
            f"{study['seed']})",
            "",
            "| rate limit (1/s) | rule return | DP return | DP - rule | "
            + " | ".join(f"{n} score" for n in names)
            + " | DP s |",
            "|---|---|---|---|" + "---|" * len(names) + "---|",
        ]
        for p in study["points"]:
            s = p["summary"]
            scores = " | ".join(f"{p['score'][n]:.2f}" for n in names)
            lines.append(
                f"| {p['rate_limit_per_s']:g} | {s['efficiency rule']['return']:.1f} "
                f"| {s['DP']['return']:.1f} | {p['gap']:+.2f} | {scores} | {p['dp_seconds']:.0f} |"
            )
        lines.append("")
    if pareto is not None:
        lines += [
            f"#### Energy against NVH: {_label(pareto)} (DP on {pareto['n_ratios']} ratios, rate limit "
            f"{pareto['rate_limit_per_s']:g} /s)",
            "",
            "| schedule | NVH weight | loss energy (kJ) | electrical energy (kWh) | NVH sum (um) | NVH mean "
            "(um/step) | energy group | jerk | unmet |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        rows = [(f"DP x{p['nvh_factor']:g}", f"{p['nvh_weight']:g}", p["summary"]) for p in pareto["points"]]
        rows.append(("efficiency rule", "-", pareto["rule"]))
        for name, weight, s in rows:
            lines.append(
                f"| {name} | {weight} | {s['loss_kj']:.1f} | {s['electrical_kwh']:.4f} "
                f"| {s['nvh_um_sum']:.2f} | {s['nvh_um_mean']:.4f} | {s['energy']:.1f} | {s['jerk']:.1f} "
                f"| {s['unmet']:.1f} |"
            )
        lines.append("")
    return "\n".join(lines)


def _segment(text: str) -> CycleSegment:
    """``cycle:start_s:segment_s`` -> the segment."""
    parts = text.split(":")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"a segment is cycle:start_s:segment_s, got {text!r}")
    try:
        return CycleSegment(parts[0], int(parts[1]), int(parts[2]))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"start_s and segment_s must be integers, got {text!r}") from exc


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description="ECVTGear-v0: score against the rate limit, energy-NVH front"
    )
    parser.add_argument("--out", required=True, help="folder for the PNGs and tradeoffs.md")
    parser.add_argument(
        "--segments",
        nargs="+",
        type=_segment,
        default=None,
        help="cycle:start_s:segment_s (default us06:0:120); the Pareto study uses the first",
    )
    parser.add_argument("--rate-limits", nargs="+", type=float, default=None, help="1/s")
    parser.add_argument("--nvh-factors", nargs="+", type=float, default=None)
    parser.add_argument("--n-ratios", type=int, default=None, help="DP grid (default 11)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--skip", choices=("rate", "pareto"), default=None, help="leave one study out")
    parser.add_argument(
        "--quick", action="store_true", help="a tiny grid: US06 55-61 s, 3 ratios, 2 rates, 3 factors"
    )
    args = parser.parse_args(argv)
    quick = args.quick
    segments = args.segments or [CycleSegment("us06", 55, 6) if quick else DEFAULT_SEGMENT]
    rates = args.rate_limits or ((0.5, 1.5) if quick else RATE_LIMITS_PER_S)
    factors = args.nvh_factors or ((0.0, 1.0, 4.0) if quick else NVH_FACTORS)
    n_ratios = args.n_ratios or (3 if quick else 11)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()

    def log(msg: str) -> None:
        print(f"[{time.perf_counter() - t0:6.0f} s] {msg}", flush=True)

    rate_studies = []
    if args.skip != "rate":
        for segment in segments:
            rate_studies.append(rate_limit_study(rates, segment, n_ratios, args.seed, log=log))
        log(f"wrote {plot_rate_limit(rate_studies, out / 'score_vs_rate_limit.png')}")
    pareto = None
    if args.skip != "pareto":
        pareto = pareto_study(factors, segments[0], n_ratios, args.seed, log=log)
        log(f"wrote {plot_pareto(pareto, out / 'pareto_energy_nvh.png')}")
    text = markdown(rate_studies, pareto)
    (out / "tradeoffs.md").write_text(text + "\n", encoding="utf-8")
    print(text)
    log(f"done ({time.perf_counter() - t0:.0f} s wall, {time.process_time():.0f} s CPU)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
