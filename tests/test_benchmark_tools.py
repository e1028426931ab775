"""The measuring tools of ``benchmarks/`` measure what they name (behaviour only, never timed)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # benchmarks/ is not an installed package

from benchmarks import env_step_profile, speed_history, tooth_error_indicators  # noqa: E402


def test_step_profile_counts_every_part_of_the_default_step() -> None:
    # every wrapped part is reached (a renamed function would leave its row at zero calls), each step once,
    # the compiled window once per integrated window and once per settling chunk, and the wrappers are
    # removed afterwards
    originals = [getattr(owner, name) for _, owner, name in env_step_profile.PARTS]
    step_us, parts = env_step_profile.profile(n_steps=60, seed=1)
    assert [getattr(owner, name) for _, owner, name in env_step_profile.PARTS] == originals
    assert parts["env.step"][1] == 1.0
    assert step_us >= parts["env.step"][0] > parts["end_interval"][0] > parts["  read_window"][0]
    window_calls = parts["    compiled gear window"][1]
    assert window_calls > parts["    GearDynamics.job"][1] == parts["    StretchJob.section_dte"][1] > 0.0
    assert all(calls > 0.0 for _, calls in parts.values())


def test_history_tool_refuses_no_rounds(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        speed_history.main(["HEAD", "--rounds", "0"])
    assert "--rounds must be >= 1, got 0" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        speed_history.main(["HEAD", "--measure", "env", "--env-kwargs", "[1]"])
    assert "--env-kwargs must be a JSON object, got '[1]'" in capsys.readouterr().err


def test_history_rows_come_whole_from_one_round() -> None:
    # ranked by the first figure (more is better for steps/s): the best round and the lower median, each
    # with its own other figures, never a mix of rounds
    rounds = [{"steps/s": v, "us": 1e6 / v} for v in (2000.0, 2600.0, 2400.0, 1800.0)]
    best, median = speed_history.best_and_median(rounds, "steps/s", more_is_better=True)
    assert best == {"steps/s": 2600.0, "us": 1e6 / 2600.0}
    assert median == {"steps/s": 2400.0, "us": 1e6 / 2400.0}
    best, median = speed_history.best_and_median(rounds, "us", more_is_better=False)
    assert best["steps/s"] == 2600.0 and median["steps/s"] == 2400.0


def test_history_ratios_pair_each_round_with_the_reference_round() -> None:
    # a host twice as slow in round 2 slows both commits alike: the paired ratio stays 0.9
    ref = [{"steps/s": 2000.0}, {"steps/s": 1000.0}, {"steps/s": 2000.0}]
    new = [{"steps/s": 1800.0}, {"steps/s": 900.0}, {"steps/s": 1800.0}]
    assert speed_history.paired_ratios(new, ref, "steps/s") == pytest.approx([0.9, 0.9, 0.9])
    # quartiles by linear interpolation between order statistics (numpy's default)
    values = [0.7, 1.0, 0.8, 0.95, 0.9]
    assert speed_history.quartiles(values) == pytest.approx(tuple(np.percentile(values, [25, 50, 75])))
    assert speed_history.quartiles([1.2]) == (1.2, 1.2, 1.2)


def test_tooth_error_tool_reads_the_env_and_the_raw_section() -> None:
    # with run-out the env's indicators read the locked motion as 1T where the raw section is unresolved
    from ecvt_gym import gear as g

    micro = tooth_error_indicators.variants(g.HelicalGearPair().teeth_pinion)["run-out 5 um"]
    r = tooth_error_indicators.read(micro, steps=60, seed=1)
    assert r["windows"] > 10
    assert r["1T"] >= 0.9 and r["raw unresolved"] >= 0.9
    assert r["spread"] < 0.05 < r["raw spread"]
