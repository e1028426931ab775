"""The benchmark results the README quotes are the ones the benchmark command wrote, and still come out of
the code (a drift check: physics or policy changes must regenerate docs/benchmark.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ecvt_gym.envs import ECVTGearEnv
from ecvt_gym_agents.baselines import EfficiencyOptimalPolicy, FixedRatioPolicy
from ecvt_gym_agents.benchmark import EVAL_RANDOMIZATION, _episode, parse_tables, summary_markdown

ROOT = Path(__file__).resolve().parents[1]
BENCHMARK = ROOT / "docs" / "benchmark.md"


def test_readme_quotes_the_generated_benchmark():
    summary = summary_markdown(BENCHMARK.read_text(encoding="utf-8"))
    assert summary in (ROOT / "README.md").read_text(encoding="utf-8"), (
        "README's benchmark table differs from docs/benchmark.md: paste ecvt_gym_agents.benchmark's summary"
    )


@pytest.mark.slow
@pytest.mark.parametrize("name", ["fixed", "efficiency rule"])
def test_cheap_rows_of_the_benchmark_still_come_out_of_the_code(name):
    """Re-run the two policies that need no DP on HWFET over the file's 5 paired draws.

    At 5e-4 of the return: the fixed ratio drives the pair through resonant, sensitive windows, where a
    round-off change of the kernels (same physics) moves its cycle total by about 2e-4 (measured: -2274.2
    against -2274.7); a stale table after a physics or policy change is off by far more (0.1's README was
    off by 2.8e-3)."""
    tables = parse_tables(BENCHMARK.read_text(encoding="utf-8"))
    row = tables["hwfet"][name]
    draws = int(BENCHMARK.read_text(encoding="utf-8").split("### hwfet (", 1)[1].split(" ", 1)[0])
    env = ECVTGearEnv(cycle="hwfet", action_type="ratio", gear_randomization=EVAL_RANDOMIZATION)
    policy = FixedRatioPolicy() if name == "fixed" else EfficiencyOptimalPolicy()
    returns = [_episode(env, policy, d, None)["return"] for d in range(draws)]
    assert float(np.mean(returns)) == pytest.approx(float(row["return"]), rel=5e-4), (
        f"{name} on HWFET no longer gives docs/benchmark.md's return: regenerate it with "
        "python -m ecvt_gym_agents.benchmark --out docs/benchmark.md (and the README's summary)"
    )
