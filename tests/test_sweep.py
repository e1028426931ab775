"""Tests of the bifurcation sweep: kernel against the single-stretch front end, continuation, branches,
ramps, parameter sweeps, determinism over thread counts, files, plots, bad input.
"""

from __future__ import annotations

import csv
import math
from types import SimpleNamespace

import numba
import numpy as np
import pytest
from _runs import integrate_from_static  # tests/ is on sys.path

from ecvt_gym.analysis.sweep import BifurcationResult, bifurcation_sweep
from ecvt_gym.dynamics import DynamicParameters, GearDynamics, IntegrationError

R_BP = 23.8632e-3
BETA_B = math.radians(29.3294)
GEAR = SimpleNamespace(
    geometry=SimpleNamespace(
        base_radius_pinion_m=R_BP,
        base_radius_gear_m=64.9079e-3,
        base_helix_angle_rad=BETA_B,
        transverse_base_pitch_m=2.0 * math.pi * R_BP / 25,
    )
)


def smooth_table(n_phase: int = 32) -> tuple[np.ndarray, np.ndarray]:
    phase = np.arange(n_phase) / n_phase
    rows = [3.0e8 * lvl * (1.0 + 0.08 * np.cos(2.0 * np.pi * phase)) for lvl in (0.9, 1.0, 1.08)]
    return np.array(rows), np.log([10.0, 60.0, 200.0])


@pytest.fixture(scope="module")
def model() -> GearDynamics:
    return GearDynamics(gear=GEAR, stiffness=smooth_table())


SHORT = dict(n_transient=20, n_record=24, progress=False)


def test_points_without_continuation_equal_single_stretches(model: GearDynamics) -> None:
    speeds = [3000.0, 7000.0, 11000.0]
    res = bifurcation_sweep(speeds, torque_nm=40.0, continuation=False, model=model, **SHORT)
    assert list(res.speeds_rpm) == speeds
    for i, sp in enumerate(speeds):
        ref = integrate_from_static(model, sp, 40.0, n_periods=24, n_transient=20)
        np.testing.assert_allclose(res.poincare_dte_m[i], ref.poincare_dte_m, rtol=1e-12, atol=0)
        assert res.dte_rms_m[i] == pytest.approx(ref.dte_rms_m, rel=1e-9)
        assert res.contact_loss_share[i] == ref.contact_loss_share
        assert res.steps_per_period[i] == ref.steps_per_period


def test_continuation_starts_each_point_from_the_previous_final_state(model: GearDynamics) -> None:
    speeds = [5000.0, 6000.0, 7000.0]
    res = bifurcation_sweep(speeds, torque_nm=20.0, direction="up", n_segments=1, model=model, **SHORT)
    state, phase = model.static_state(20.0), 0.0
    for i, sp in enumerate(speeds):
        ref = model.integrate(state, speed_rpm=sp, torque_nm=20.0, n_periods=24, n_transient=20, phase0=phase)
        np.testing.assert_allclose(res.poincare_dte_m[i], ref.poincare_dte_m, rtol=1e-9, atol=1e-15)
        state, phase = ref.final_state, ref.final_phase


def test_both_directions_and_the_torque_ramp_across_the_sweep(model: GearDynamics) -> None:
    speeds = np.linspace(4000.0, 12000.0, 5)
    res = bifurcation_sweep(speeds, torque_nm=(190.0, 10.0), direction="both", model=model, **SHORT)
    assert list(res.directions) == ["up"] * 5 + ["down"] * 5
    np.testing.assert_array_equal(res.speeds_rpm[:5], speeds)
    np.testing.assert_array_equal(res.speeds_rpm[5:], speeds[::-1])
    expected = 190.0 + (10.0 - 190.0) * (res.speeds_rpm - 4000.0) / 8000.0
    np.testing.assert_allclose(res.torques_nm, expected, rtol=1e-12)
    assert set(res.branches) == {"up", "down"}
    assert res.branch("down").speeds_rpm[0] == 12000.0
    # the mean DTE follows the torque: highest at 190 N m (4000 rpm), lowest at 10 N m
    up = res.branch("up")
    assert np.nanmean(up.poincare_dte_m[0]) > np.nanmean(up.poincare_dte_m[-1])


def test_one_torque_per_speed_follows_the_given_order(model: GearDynamics) -> None:
    res = bifurcation_sweep([9000.0, 3000.0, 6000.0], torque_nm=[30.0, 10.0, 20.0], model=model, **SHORT)
    np.testing.assert_array_equal(res.speeds_rpm, [3000.0, 6000.0, 9000.0])
    np.testing.assert_array_equal(res.torques_nm, [10.0, 20.0, 30.0])


def test_sweep_up_and_down_expose_the_softening_jump() -> None:
    # below the mesh resonance near 11000 rpm (60 N m, 5 um STE) the backlash softens the pair: a
    # non-impacting and an impacting 1T orbit coexist; the up sweep stays on the first, the down sweep on
    # the second, and both directions agree outside that band
    params = DynamicParameters(ste_amplitude_m=5e-6)
    m = GearDynamics(gear=GEAR, params=params, stiffness=smooth_table())
    speeds = np.array([9000.0, 9800.0, 10200.0, 11000.0])
    res = bifurcation_sweep(
        speeds, torque_nm=60.0, direction="both", n_transient=300, n_record=40, progress=False, model=m
    )
    up = res.directions == "up"
    loss_up = res.contact_loss_share[up]
    loss_down = res.contact_loss_share[~up][::-1]
    rms_up, rms_down = res.dte_rms_m[up], res.dte_rms_m[~up][::-1]
    assert loss_up[1] == loss_up[2] == 0.0
    assert loss_down[1] > 0.2 and loss_down[2] > 0.2
    assert np.all(rms_down[1:3] > 1.2 * rms_up[1:3])
    assert (
        loss_up[0] == loss_down[0] == 0.0 and loss_up[3] == pytest.approx(loss_down[3]) and loss_up[3] > 0.2
    )
    if "1T" in set(res.labels):  # with the classifier: both coexisting orbits are period one
        assert list(res.labels[up][1:3]) == ["1T", "1T"] and list(res.labels[~up][::-1][1:3]) == ["1T", "1T"]
    assert res.summary()["hysteresis_axis_values"] == [9800.0, 10200.0]


def test_backlash_sweep_shifts_the_mean_dte_by_the_backlash_over_cos_beta_b(model: GearDynamics) -> None:
    values = [0.0, 20e-6, 60e-6]
    res = bifurcation_sweep(
        6000.0,
        torque_nm=150.0,
        parameter="half_backlash_m",
        parameter_values=values,
        model=model,
        continuation=False,
        **SHORT,
    )
    assert res.axis_name == "half_backlash_m"
    np.testing.assert_array_equal(res.axis_values, values)
    assert np.all(res.contact_loss_share == 0.0)
    shift = np.diff(res.dte_mean_m)
    np.testing.assert_allclose(shift, np.diff(values) / math.cos(BETA_B), rtol=1e-6)
    # and each point is the model with that backlash
    m = GearDynamics(gear=GEAR, params=model.params.replace(half_backlash_m=20e-6), stiffness=model.stiffness)
    ref = integrate_from_static(m, 6000.0, 150.0, n_periods=24, n_transient=20)
    np.testing.assert_allclose(res.poincare_dte_m[1], ref.poincare_dte_m, rtol=1e-12)


def test_torque_sweep(model: GearDynamics) -> None:
    res = bifurcation_sweep(
        8000.0, parameter="torque_nm", parameter_values=[50.0, 100.0, 150.0], model=model, **SHORT
    )
    np.testing.assert_array_equal(res.torques_nm, [50.0, 100.0, 150.0])
    assert np.all(np.diff(res.dte_mean_m) > 0)


def test_lyapunov_matches_the_front_end_and_thread_count_does_not_matter(model: GearDynamics) -> None:
    speeds = [6000.0, 10000.0, 14000.0]
    kw = dict(torque_nm=15.0, direction="both", lyapunov=True, model=model, **SHORT)
    r1 = bifurcation_sweep(speeds, n_threads=1, **kw)
    r2 = bifurcation_sweep(speeds, n_threads=min(2, numba.config.NUMBA_NUM_THREADS), **kw)
    np.testing.assert_array_equal(r1.poincare_dte_m, r2.poincare_dte_m)
    np.testing.assert_array_equal(r1.lyapunov_per_s, r2.lyapunov_per_s)
    ref = integrate_from_static(model, 6000.0, 15.0, n_periods=24, n_transient=20, lyapunov=True)
    assert r1.lyapunov_per_s[0] == pytest.approx(ref.lyapunov_per_s, rel=1e-9)


def test_high_torque_low_speed_is_period_one(model: GearDynamics) -> None:
    pytest.importorskip("ecvt_gym.analysis.classify")
    res = bifurcation_sweep(
        [2500.0, 3000.0], torque_nm=190.0, n_transient=200, n_record=40, model=model, progress=False
    )
    assert list(res.labels) == ["1T", "1T"]
    assert list(res.codes) == [1, 1]


def test_files_and_plots(model: GearDynamics, tmp_path) -> None:
    res = bifurcation_sweep(
        [5000.0, 9000.0, 13000.0], torque_nm=20.0, direction="both", lyapunov=True, model=model, **SHORT
    )
    path = res.save_npz(tmp_path / "sweep.npz")
    back = BifurcationResult.load_npz(path)
    for name in ("speeds_rpm", "torques_nm", "poincare_dte_m", "codes", "dte_rms_m", "lyapunov_per_s"):
        np.testing.assert_array_equal(getattr(back, name), getattr(res, name))
    assert list(back.labels) == list(res.labels) and list(back.directions) == list(res.directions)
    assert back.settings == res.settings
    res.save_csv(tmp_path / "sweep.csv")
    with (tmp_path / "sweep.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 6
    assert [float(r["speed_rpm"]) for r in rows] == list(res.speeds_rpm)
    assert float(rows[2]["dte_rms_m"]) == res.dte_rms_m[2]
    res.save_csv(tmp_path / "poincare.csv", poincare=True)
    with (tmp_path / "poincare.csv").open() as fh:
        assert sum(1 for _ in fh) == 1 + 6 * 24
    pytest.importorskip("ecvt_gym.analysis.plots")
    ax = res.plot()
    assert ax.get_xlabel() == "pinion speed (rpm)"
    assert len(ax.collections) > 0
    ax = res.plot_lyapunov()
    assert len(ax.lines) > 0
    summary = res.summary()
    assert sum(summary["labels_up"].values()) == 3 and summary["n_failed"] == 0


def test_failed_points_are_flagged_or_raised(model: GearDynamics) -> None:
    kw = dict(torque_nm=100.0, steps_per_period=6, model=model, **SHORT)
    with pytest.warns(UserWarning, match="failed"):
        res = bifurcation_sweep([2000.0, 3000.0], **kw)
    assert np.all(res.status != 0)
    assert np.all(np.isnan(res.poincare_dte_m)) and np.all(np.isnan(res.dte_rms_m))
    assert list(res.labels) == ["?", "?"]
    with pytest.raises(IntegrationError, match="sweep point"):
        bifurcation_sweep([2000.0, 3000.0], on_failure="raise", **kw)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"direction": "sideways"}, "direction"),
        ({"speeds_rpm": [-100.0, 2000.0]}, "speeds_rpm"),
        ({"speeds_rpm": [2000.0, 2000.0]}, "distinct"),
        ({"torque_nm": [10.0, 20.0, 30.0]}, "torque_nm"),
        ({"torque_nm": float("nan")}, "torque_nm"),
        ({"parameter": "pinion_mass", "parameter_values": [1.0]}, "parameter"),
        ({"parameter": "half_backlash_m"}, "parameter_values"),
        (
            {"parameter": "half_backlash_m", "parameter_values": [-1e-6, 1e-6], "speeds_rpm": 5000.0},
            "half_backlash_m",
        ),
        ({"parameter_values": [1.0, 2.0]}, "parameter"),
        ({"n_record": 4}, "n_record"),
        ({"n_transient": -1}, "n_transient"),
        ({"n_segments": 9}, "n_segments"),
        ({"n_threads": 0}, "n_threads"),
        ({"on_failure": "shrug"}, "on_failure"),
        ({"lyapunov": "yes"}, "lyapunov"),
        ({"model": "gear"}, "model"),
    ],
)
def test_bad_sweep_input_is_refused(model: GearDynamics, kwargs: dict, match: str) -> None:
    args = {
        "speeds_rpm": [3000.0, 4000.0, 5000.0, 6000.0],
        "model": model,
        "n_transient": 2,
        "n_record": 8,
        "progress": False,
    }
    args.update(kwargs)
    with pytest.raises((ValueError, TypeError), match=match):
        bifurcation_sweep(**args)


def test_segments_split_the_branch_into_contiguous_pieces_of_equal_work(model: GearDynamics) -> None:
    from ecvt_gym.analysis.sweep import _split_by_work

    speeds = np.linspace(2000.0, 16000.0, 200)
    work = np.array([float(model.steps_for_speed(s)) for s in speeds])
    for n in (2, 3, 7):
        pieces = _split_by_work(np.arange(200), work, n)
        assert len(pieces) == n
        np.testing.assert_array_equal(np.concatenate(pieces), np.arange(200))
        shares = np.array([work[p].sum() for p in pieces]) / work.sum()
        assert np.all(np.abs(shares - 1.0 / n) <= work.max() / work.sum() + 1e-12), shares
    # the low-speed piece holds far fewer points: the step count falls with speed
    low, high = _split_by_work(np.arange(200), work, 2)
    assert low.size < high.size


def test_segmented_sweep_restarts_each_piece_from_its_static_state(model: GearDynamics) -> None:
    speeds = [3000.0, 4000.0, 5000.0, 6000.0]
    seg = bifurcation_sweep(speeds, torque_nm=150.0, n_segments=4, model=model, **SHORT)
    free = bifurcation_sweep(speeds, torque_nm=150.0, continuation=False, model=model, **SHORT)
    np.testing.assert_array_equal(seg.poincare_dte_m, free.poincare_dte_m)
    assert seg.settings["n_segments"] == 4


def test_progress_chunks_do_not_change_the_result(model: GearDynamics) -> None:
    # with a progress bar the kernel runs in chunks of branch columns (state and phase carried between the
    # calls), without one in a single call: the carried continuation must make them bit-identical
    speeds = np.linspace(5000.0, 9000.0, 5)
    kw = dict(torque_nm=20.0, direction="both", n_transient=20, n_record=24, model=model)
    chunked = bifurcation_sweep(speeds, progress=True, **kw)
    single = bifurcation_sweep(speeds, progress=False, **kw)
    np.testing.assert_array_equal(chunked.poincare_dte_m, single.poincare_dte_m)
    np.testing.assert_array_equal(chunked.dte_rms_m, single.dte_rms_m)


def test_default_model_and_progress_bar(capsys) -> None:
    pytest.importorskip("ecvt_gym.gear.tvms")
    res = bifurcation_sweep([6000.0, 9000.0], torque_nm=100.0, n_transient=5, n_record=8, progress=True)
    assert res.status.tolist() == [0, 0]
    assert res.steps_per_period[0] > res.steps_per_period[1]  # fewer steps per mesh period at higher speed
    assert "sweep speed_rpm" in capsys.readouterr().err


def test_lyapunov_sign_agrees_with_the_zero_one_test(model: GearDynamics) -> None:
    # light load (10 N m): 10000 rpm impacts chaotically, 14000 rpm settles on a 1T orbit; the 0-1 test
    # (classify_motion without the exponent) and the twin-trajectory exponent are independent verdicts
    classify = pytest.importorskip("ecvt_gym.analysis.classify")
    res = bifurcation_sweep(
        [10000.0, 14000.0],
        torque_nm=10.0,
        n_transient=200,
        n_record=200,
        lyapunov=True,
        continuation=False,
        model=model,
        progress=False,
    )
    per_period = res.lyapunov_per_s / res.mesh_frequency_hz
    points = np.column_stack([res.poincare_dte_m[0], res.poincare_dte_velocity_m_s[0]])
    assert classify.classify_motion(points).label == "chaos"
    assert per_period[0] > 0.05
    assert res.labels[1] == "1T" and per_period[1] < -0.02
