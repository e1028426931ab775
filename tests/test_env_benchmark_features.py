"""ECVTGear-v0 as a sequential benchmark: lagged ratio, rotor inertia, shift-comfort cost, safety layer,
gear-parameter randomisation and observation hygiene (contracts and physics against independent numbers)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ecvt_gym.drivetrain import Variator
from ecvt_gym.envs import ECVTGearEnv
from ecvt_gym.envs._parts import DEFAULT_ROTOR_INERTIA_KG_M2, GEAR_RANDOMIZATION_FIELDS

SHORT = {"n_transient": 8, "n_record": 8}


def test_defaults_are_the_physical_variator_and_a_rotor_inertia() -> None:
    env = ECVTGearEnv(cycle="hwfet", segment_s=5, **SHORT)
    assert env.variator == Variator.push_belt()
    assert env.motor.rotor_inertia_kg_m2 == DEFAULT_ROTOR_INERTIA_KG_M2 > 0.0
    # a dict is applied over the physical defaults, a ready object is used as it is
    env = ECVTGearEnv(cycle="hwfet", segment_s=5, variator={"max_ratio_rate_per_s": 0.3}, **SHORT)
    assert env.variator.max_ratio_rate_per_s == 0.3 and env.variator.drag_torque_nm == 2.0
    assert ECVTGearEnv(cycle="hwfet", variator=Variator(), **SHORT).variator == Variator()


def test_the_engaged_ratio_lags_its_command_and_the_state_carries_it() -> None:
    env = ECVTGearEnv(cycle="hwfet", segment_s=8, **SHORT)
    env.reset(seed=0, options={"start_s": 300, "ratio": 1.0})
    ratios = []
    for _ in range(5):
        info = env.step(env.ratio_to_action(2.0))[4]
        ratios.append(info["ratio"])
    # independent: the rate-saturated first-order lag by fine Euler steps over 5 s (0.5 /s, tau 0.4 s)
    r, h = 1.0, 1e-4
    ref = []
    for k in range(50_000):
        r += h * min(max((2.0 - r) / 0.4, -0.5), 0.5)
        if (k + 1) % 10_000 == 0:
            ref.append(r)
    np.testing.assert_allclose(ratios, ref, atol=1e-4)
    assert ratios[-1] < 2.0  # approached, never reached


def test_vehicle_jerk_is_charged_only_for_what_the_drivetrain_adds() -> None:
    # a weak motor on US06 falls short of the demand: the deficit's changes are jerk; a strong one follows
    weak = ECVTGearEnv(
        cycle="us06", segment_s=30, motor={"peak_torque_nm": 40.0, "peak_power_kw": 15.0}, **SHORT
    )
    strong = ECVTGearEnv(cycle="us06", segment_s=30, **SHORT)
    totals = {}
    for name, env in (("weak", weak), ("strong", strong)):
        env.reset(seed=0, options={"start_s": 0})
        jerk, prev_acc = [], 0.0
        for _ in range(30):
            info = env.step(env.ratio_to_action(1.5))[4]
            jerk.append(info["vehicle_jerk_mps3"])
            acc = env.interval_state.deficit_acceleration_mps2
            # the interval's jerk is at least the change of the end-point deficit deceleration
            assert info["vehicle_jerk_mps3"] >= abs(acc - prev_acc) - 1e-12
            assert info["reward_vehicle_jerk_mps3"] == pytest.approx(-1.0 * info["vehicle_jerk_mps3"])
            prev_acc = acc
        totals[name] = sum(jerk)
    assert totals["strong"] == 0.0 and totals["weak"] > 0.5


def test_safety_layer_moves_an_overspeeding_command_to_the_nearest_safe_one() -> None:
    kwargs = {"cycle": "us06", "segment_s": 6, "action_type": "ratio", **SHORT}
    plain = ECVTGearEnv(**kwargs)
    start = int(np.argmax(plain.demand.wheel_speed_rad_s[:-6]))  # near 129 km/h
    options = {"start_s": start, "ratio": 1.8}
    safe = ECVTGearEnv(safety_layer=True, **kwargs)
    for env in (plain, safe):
        env.reset(seed=0, options=options)
    assert not safe.ratio_command_is_safe(2.5)
    cmd = safe.safe_ratio_command(2.5)
    grid_step = (2.5 - 0.5) / 40
    assert safe.ratio_command_is_safe(cmd) and not safe.ratio_command_is_safe(cmd + grid_step)
    info_plain = plain.step(np.array([2.5], np.float32))[4]
    info_safe = safe.step(np.array([2.5], np.float32))[4]
    assert info_plain["motor_overspeed"] and not info_plain["safety_override"]
    assert info_safe["safety_override"] and info_safe["ratio_commanded"] == cmd
    assert not info_safe["motor_overspeed"] and not info_safe["unmet_demand"]


def test_gear_randomization_draws_from_the_seed_and_keeps_the_nominal_model() -> None:
    spreads = {"bearing_stiffness": 0.2, "damping": 0.3, "backlash": 0.1, "ste_amplitude": 0.2}
    env = ECVTGearEnv(cycle="hwfet", segment_s=5, gear_randomization=spreads, excitation="sinusoid", **SHORT)
    with pytest.raises(ValueError, match="ste_amplitude.*excitation='sinusoid'"):
        ECVTGearEnv(cycle="hwfet", segment_s=5, gear_randomization=spreads, **SHORT)
    nominal = env.nominal_dynamics.params
    _, info_a = env.reset(seed=3)
    drawn_a = env.dynamics.params
    _, info_b = env.reset(seed=3)
    assert env.dynamics.params == drawn_a and info_a["gear_parameters"] == info_b["gear_parameters"]
    env.reset(seed=4)
    assert env.dynamics.params != drawn_a
    for key, names in GEAR_RANDOMIZATION_FIELDS.items():
        factors = [getattr(drawn_a, n) / getattr(nominal, n) for n in names]
        assert np.allclose(factors, factors[0]) and abs(factors[0] - 1.0) <= spreads[key]
    assert env.nominal_dynamics.params == nominal
    with pytest.raises(ValueError, match="unknown keys"):
        ECVTGearEnv(gear_randomization={"mass": 0.1})
    with pytest.raises(ValueError, match=r"gear_randomization\['damping'\] must be in"):
        ECVTGearEnv(gear_randomization={"damping": 0.9})


def test_no_observation_depends_on_the_episode_length() -> None:
    """The same driving gives the same observations in a short segment and in the whole cycle."""
    seg = ECVTGearEnv(cycle="udds", segment_s=20, **SHORT)
    whole = ECVTGearEnv(cycle="udds", **SHORT)
    obs_seg, _ = seg.reset(seed=0, options={"start_s": 100})
    obs_whole, _ = whole.reset(seed=0, options={"start_s": 100})
    for k in range(15):  # before the segment's end (the preview then repeats its last second)
        np.testing.assert_array_equal(obs_seg, obs_whole)
        action = np.array([np.sin(k)], np.float32)
        obs_seg = seg.step(action)[0]
        obs_whole = whole.step(action)[0]
    assert "cycle_progress" not in seg.observation_names


def test_settled_needs_every_sub_orbit_to_stop_drifting() -> None:
    from ecvt_gym.dynamics import Settling

    rule = Settling(max_periods=100, max_period=3)
    ptp = 1e-5
    assert rule.settled(np.full(10, 3e-6), ptp)
    drifting = 3e-6 + np.linspace(0.0, 0.1 * ptp, 10)  # passes a 2 % return test period by period
    assert np.all(np.abs(np.diff(drifting)) < 0.02 * ptp) and not rule.settled(drifting, ptp)
    two = np.tile([1e-6, 6e-6], 5)
    assert rule.settled(two, ptp) and not Settling(max_periods=100, max_period=1).settled(two, ptp)
    scattered = np.random.default_rng(0).uniform(0.0, ptp, 10)  # no period: never settled
    assert not rule.settled(scattered, ptp)
    assert rule.settled(scattered * 1e-6, 0.5e-9)  # below the peak-to-peak floor nothing moves
    assert 0.0 < rule.spread_share < 0.05
    # the threshold on the worst sub-orbit's population std: 2 std just below / above 1 % of ptp
    for share, expected in ((0.99, True), (1.01, False)):
        half = 0.5 * share * rule.spread_share * ptp  # +-half around the mean: population std = half
        orbit = np.ravel(np.column_stack((np.tile([4e-6 - half, 4e-6 + half], 3), np.full(6, 1e-6))))
        assert np.std(orbit[0::2]) == pytest.approx(half, rel=1e-9)
        assert rule.settled(orbit, ptp) is expected


def test_settling_rule_refuses_bad_input_by_name() -> None:
    from ecvt_gym.dynamics import GearDynamics, Settling

    with pytest.raises(ValueError, match="max_period must be"):
        Settling(max_periods=100, max_period=0)
    with pytest.raises(ValueError, match="spread_share must be"):
        Settling(max_periods=100, spread_share=0.0)
    with pytest.raises(ValueError, match="section_dte_m must be"):
        Settling(max_periods=100).settled(np.array([1e-6, np.nan, 1e-6]), 1e-6)
    with pytest.raises(TypeError, match="settle must be a Settling"):
        GearDynamics().job(np.zeros(10), settle=100)


def test_batched_settled_jobs_equal_the_jobs_run_one_by_one() -> None:
    """run_jobs integrates the stretches in one batched call, then each job's settling chunks: the results
    and the chunk counts are those of each job run alone, bit for bit."""
    from ecvt_gym.dynamics import GearDynamics, Settling, run_jobs

    model = GearDynamics()
    rule = Settling(max_periods=200, max_period=3)

    def jobs() -> list:
        cases = ((6000.0, 100.0), (9000.0, 10.0))
        return [
            model.job(model.static_state(t), s, t, n_periods=10, n_transient=10, settle=rule)
            for s, t in cases
        ]

    batched = jobs()
    run_jobs(batched)
    alone = [job.run() for job in jobs()]
    assert [job.n_settling_chunks for job in alone] == [job.n_settling_chunks for job in batched]
    assert 0 < alone[0].n_settling_chunks < alone[1].n_settling_chunks  # both settle, after 1 and 4
    for a, b in zip(batched, alone, strict=True):
        np.testing.assert_array_equal(a.result().final_state, b.result().final_state)
        np.testing.assert_array_equal(a.result().poincare_states, b.result().poincare_states)
        assert a.result().dte_rms_m == b.result().dte_rms_m


def test_settled_job_equals_the_python_loop_of_continued_chunks() -> None:
    """GearDynamics.job(settle=...) runs its chunks in StretchJob.run: the same final state, section
    and statistics as a Python loop of continue_job with the rule's test, and the chunks counted."""
    from ecvt_gym.dynamics import GearDynamics, Settling, StretchResult

    model = GearDynamics()
    rule = Settling(max_periods=200, max_period=3)
    speeds, torques = np.linspace(5200.0, 6800.0, 11), np.linspace(40.0, 90.0, 11)
    s0 = model.static_state(40.0)
    settled_job = model.job(s0, speeds, torques, n_periods=10, n_transient=10, settle=rule).run()
    loop = model.job(s0, speeds, torques, n_periods=10, n_transient=10).run()
    chunks, n_periods = 0, 20
    while n_periods + 10 <= rule.max_periods and not rule.settled(*loop.section_dte()):
        loop = model.continue_job(loop, 6800.0, 90.0).run()
        chunks, n_periods = chunks + 1, n_periods + 10
    assert settled_job.n_settling_chunks == chunks >= 1
    a, b = settled_job.result(), loop.result()
    np.testing.assert_array_equal(a.final_state, b.final_state)
    np.testing.assert_array_equal(a.poincare_dte_m, b.poincare_dte_m)
    assert (a.final_phase, a.dte_rms_m, a.dte_ptp_m) == (b.final_phase, b.dte_rms_m, b.dte_ptp_m)
    # the section the settled job hands on is its last record's, relative to nothing with identical teeth
    section, ptp = settled_job.section_dte()
    np.testing.assert_array_equal(section, a.poincare_states[:, 4])
    assert ptp == a.dte_ptp_m
    # the result is a whole StretchResult: every field set, equal to one built field by field
    fields = {f.name: getattr(a, f.name) for f in dataclasses.fields(a)}
    assert sorted(vars(a)) == sorted(fields)
    assert StretchResult(**fields) == a
    # without a rule, or with no budget beyond the stretch, nothing follows the stretch
    budget = Settling(max_periods=20)
    fixed = model.job(s0, speeds, torques, n_periods=10, n_transient=10, settle=budget).run()
    assert fixed.n_settling_chunks == 0
    np.testing.assert_array_equal(
        fixed.result().final_state,
        model.job(s0, speeds, torques, n_periods=10, n_transient=10).run().result().final_state,
    )


def test_settling_integrates_more_periods_only_while_unsettled() -> None:
    kwargs = {"cycle": "us06", "segment_s": 40, "action_type": "ratio"}
    fixed = ECVTGearEnv(settle_max_periods=0, **kwargs)
    settling = ECVTGearEnv(**kwargs)
    assert settling.settle_max_periods == 100
    for env in (fixed, settling):
        env.reset(seed=0, options={"start_s": 200})
    extended = 0
    for _ in range(40):
        a = fixed.step(np.array([1.0], np.float32))[4]
        b = settling.step(np.array([1.0], np.float32))[4]
        if not a["gear_integrated"]:
            continue
        assert a["gear_window_periods"] == 20
        assert 20 <= b["gear_window_periods"] <= 100 and (b["gear_window_periods"] - 20) % 10 == 0
        if b["gear_window_periods"] > 20:
            extended += 1
            assert b["gear_window_periods"] == 100 or b["motion"] != "?"
    assert extended > 0


def test_dte_cost_is_charged_above_the_loaded_te_floor() -> None:
    from ecvt_gym.envs.gear_window import quasi_static_window

    env = ECVTGearEnv(cycle="hwfet", segment_s=10, **SHORT)
    torques, floor = env.interval_model.loaded_te_floor
    for t in (torques[30], -torques[30]):  # a grid torque: the quasi-static window's own alternating rms
        direct = quasi_static_window(env.dynamics, float(t), 500.0, 0.0).dte_ac_rms_m
        assert float(np.interp(t, torques, floor)) == pytest.approx(direct, rel=1e-12)
    env.reset(seed=0, options={"start_s": 300})
    for _ in range(5):
        info = env.step(np.array([0.2], np.float32))[4]
        assert info["gear_integrated"] and info["loaded_te_ac_rms_um"] > 0.0
        excess = max(info["dte_ac_rms_um"] - info["loaded_te_ac_rms_um"], 0.0)
        assert info["dte_excess_rms_um"] == pytest.approx(excess, rel=1e-12, abs=1e-12)
        assert info["dte_excess_rms_um"] < info["dte_ac_rms_um"]
