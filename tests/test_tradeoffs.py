"""The trade-off studies on a 6 s segment: the DP optimal on its grid, finite scores, a monotone front."""

from __future__ import annotations

import math

import pytest

from ecvt_gym_agents.tradeoffs import CycleSegment, main, pareto_study, rate_limit_study, reference_policies

# US06 55-61 s: a deceleration into a stop where the DP beats the rule by about 0.26 and the NVH weight
# changes the optimum
SEGMENT = CycleSegment("us06", 55, 6)
N_RATIOS = 5
# no lag and a rate limit that crosses the range in one interval: every grid node is reachable, so the
# reference policies restricted to the DP's grid drive paths that the DP searches
ON_GRID = {"ratio_time_constant_s": 0.0}


def _on_grid_policies():
    return reference_policies(grid_n=N_RATIOS)


@pytest.fixture(scope="module")
def rate_study() -> dict:
    return rate_limit_study((2.0,), SEGMENT, n_ratios=N_RATIOS, policies=_on_grid_policies, variator=ON_GRID)


@pytest.fixture(scope="module")
def pareto() -> dict:
    return pareto_study((0.0, 1.0, 8.0), SEGMENT, n_ratios=N_RATIOS)


def test_dp_is_best_on_its_grid_and_scores_are_finite(rate_study: dict) -> None:
    point = rate_study["points"][0]
    summary = point["summary"]
    dp = summary["DP"]["return"]
    tol = 1e-4 * abs(summary["efficiency rule"]["return"]) + 1e-3
    for name in ("efficiency rule", "one-step oracle", "jerk-aware rule"):
        assert dp >= summary[name]["return"] - tol, name
    # the replay is the DP's own prediction up to the survivor-state approximation
    assert point["dp_predicted"] == pytest.approx(dp, abs=tol), point["dp_predicted"] - dp
    assert point["gap"] > 10 * tol  # the segment separates the DP from the rule
    for name, score in point["score"].items():
        assert math.isfinite(score), name
    assert point["score"]["efficiency rule"] == 0.0
    assert point["score"]["DP"] == pytest.approx(1.0)
    assert point["score"]["jerk-aware rule"] <= 1.0 + tol / point["gap"]


def test_rate_study_is_deterministic(rate_study: dict) -> None:
    again = rate_limit_study((2.0,), SEGMENT, n_ratios=N_RATIOS, policies=_on_grid_policies, variator=ON_GRID)
    for name, row in rate_study["points"][0]["summary"].items():
        assert again["points"][0]["summary"][name] == row, name


def test_pareto_front_nvh_falls_as_its_weight_grows(pareto: dict) -> None:
    nvh = [p["summary"]["nvh_um_sum"] for p in pareto["points"]]
    loss = [p["summary"]["loss_kj"] for p in pareto["points"]]
    for a, b in zip(nvh, nvh[1:], strict=False):
        assert b <= a + 1e-3 * max(nvh[0], 1e-9)
    assert nvh[-1] < 0.5 * nvh[0]  # the weight moves the optimum on this segment
    assert loss[-1] >= loss[0] - 1e-6  # ... at a price in energy (a front, not a free lunch)
    for p in pareto["points"]:
        assert all(math.isfinite(v) for v in p["summary"].values())
    assert pareto["rule"]["steps"] == SEGMENT.segment_s


def test_command_writes_figures_and_table(tmp_path) -> None:
    assert main(["--out", str(tmp_path / "img"), "--quick"]) == 0
    for name in ("score_vs_rate_limit.png", "pareto_energy_nvh.png"):
        data = (tmp_path / "img" / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 1000
    text = (tmp_path / "img" / "tradeoffs.md").read_text(encoding="utf-8")
    assert "| 0.5 |" in text and "| 1.5 |" in text and "| efficiency rule |" in text


def test_bad_segment_is_refused() -> None:
    with pytest.raises(SystemExit):
        main(["--out", "unused", "--segments", "us06:0"])
    with pytest.raises(TypeError, match="cycle name 'us06'"):
        rate_limit_study((2.0,), "us06")  # the cycle alone, as before CycleSegment
