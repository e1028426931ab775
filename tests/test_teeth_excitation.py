"""The teeth drive the gear model: GearDynamics with a LoadedContact (issue: TE from the teeth).

Independent references: the slice TVMS model (zero micro-geometry), the loaded tooth contact solved directly
by ``LoadedContact.evaluate`` (quasi-static limit), the kinematics of run-out (once per pinion revolution)
and the flank separation of drive and coast.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecvt_gym import gear as g
from ecvt_gym.dynamics import DynamicParameters, GearDynamics

GEAR = g.HelicalGearPair()


@pytest.fixture(scope="module")
def ev_model():
    return GearDynamics(GEAR, stiffness=g.LoadedContact(GEAR, g.ev_micro_geometry(GEAR)))


def _alternating_dte_ptp_m(model, torque_nm, speed_rpm=300.0, n_periods=3):
    r = model.integrate(
        model.static_state(torque_nm), speed_rpm, torque_nm, n_periods=n_periods, n_transient=40,
        trajectory_every=1,
    )  # fmt: skip
    return float(np.ptp(r.trajectory[:, 4]))


def test_zero_micro_geometry_is_the_tvms_model():
    params = DynamicParameters(ste_amplitude_m=0.0)
    teeth = GearDynamics(GEAR, params, stiffness=g.LoadedContact(GEAR, g.MeshMicroGeometry()))
    tvms = GearDynamics(GEAR, params, stiffness=g.MeshStiffness(GEAR))
    assert teeth.excitation.kind == "teeth" and tvms.excitation.kind == "sinusoid"
    assert np.abs(teeth.excitation.table[0]).max() == 0.0  # no STE
    for speed, torque in ((6000.0, 150.0), (3000.0, 10.0), (4000.0, -80.0)):
        a = teeth.integrate(teeth.static_state(torque), speed, torque, n_periods=40, n_transient=40)
        b = tvms.integrate(tvms.static_state(torque), speed, torque, n_periods=40, n_transient=40)
        assert a.dte_mean_m == pytest.approx(b.dte_mean_m, rel=1e-6)
        assert a.dte_rms_m == pytest.approx(b.dte_rms_m, rel=1e-4)


@pytest.mark.parametrize("torque_nm", [10.0, 100.0, 190.0, -100.0])
def test_quasi_static_dte_follows_the_loaded_te(ev_model, torque_nm):
    """At 300 rpm (mesh 125 Hz against an 11 kHz fastest mode) the alternating DTE is the transverse LTE."""
    lc = ev_model.stiffness
    lte = lc.evaluate(np.arange(256) / 256.0, torque_nm).lte_transverse_m
    dte = _alternating_dte_ptp_m(ev_model, torque_nm)
    assert dte == pytest.approx(float(np.ptp(lte)), rel=0.2, abs=0.02e-6)


def test_tip_relief_minimum_near_the_design_load_reaches_the_dynamics(ev_model):
    """Harris: the relief sized for 100 N m gives the smallest alternating TE there, in the dynamics too."""
    low, design, high = (_alternating_dte_ptp_m(ev_model, t) for t in (10.0, 100.0, 190.0))
    assert design < 0.3 * low and design < 0.3 * high


def test_the_imposed_sinusoid_dominates_where_the_teeth_give_a_few_tenths(ev_model):
    """The paper-style model: the 5 um STE (2 x 5 um / cos beta_b peak-to-peak) sets the alternating DTE at
    every torque; driven by the teeth it is the torque-dependent loaded TE, an order of magnitude smaller."""
    sinus = GearDynamics(GEAR)
    for torque in (10.0, 190.0):
        imposed = _alternating_dte_ptp_m(sinus, torque)
        assert imposed > 10e-6
        assert _alternating_dte_ptp_m(ev_model, torque) < 0.2 * imposed


def test_runout_gives_the_once_per_revolution_order():
    z1 = GEAR.teeth_pinion
    micro = g.MeshMicroGeometry(pinion=g.GearMicroGeometry(runout_eccentricity_um=5.0))
    model = GearDynamics(GEAR, stiffness=g.LoadedContact(GEAR, micro, n_torque=8))
    assert model.excitation.n_cycles == z1
    every = 8
    r = model.integrate(
        model.static_state(100.0), 1200.0, 100.0, n_periods=4 * z1, n_transient=100, trajectory_every=every
    )
    x = r.trajectory[:, 4] - r.trajectory[:, 4].mean()
    spectrum = np.abs(np.fft.rfft(x))
    orders = np.fft.rfftfreq(x.size, d=every / r.steps_per_period)  # mesh orders
    peak = orders[np.argmax(spectrum)]
    assert peak == pytest.approx(1.0 / z1, rel=1e-3)  # the FFT bin nearest 1/z1 (steps_per_period % 8 != 0)
    # and the mesh order is still there, weaker than the run-out's
    mesh = spectrum[np.argmin(np.abs(orders - 1.0))]
    assert 0.02 * spectrum.max() < mesh < spectrum.max()


def test_coast_flank_has_its_own_micro_geometry():
    """Relief on the coast flanks only: drive-flank motion unchanged, coast-flank motion changed."""
    relief = g.FlankMicroGeometry(tip_relief_um=20.0, tip_relief_start_roll_angle_deg=25.0)
    coast_only = g.MeshMicroGeometry(
        pinion=g.GearMicroGeometry(coast=relief), gear=g.GearMicroGeometry(coast=relief)
    )
    plain = GearDynamics(GEAR, stiffness=g.LoadedContact(GEAR, g.MeshMicroGeometry(), n_torque=8))
    modified = GearDynamics(GEAR, stiffness=g.LoadedContact(GEAR, coast_only, n_torque=8))
    drive = [_alternating_dte_ptp_m(m, 100.0) for m in (plain, modified)]
    coast = [_alternating_dte_ptp_m(m, -100.0) for m in (plain, modified)]
    assert drive[1] == pytest.approx(drive[0], rel=1e-6)
    assert abs(coast[1] - coast[0]) > 0.5 * coast[0]  # the relief changes the coast flank's loaded TE


def test_static_state_uses_the_flank_unloaded_te_and_secant(ev_model):
    """The quasi-static DTE of the model is the loaded TE plus the bearing deflections and the datum."""
    lc = ev_model.stiffness
    phases = np.arange(32) / 32.0
    qs = ev_model.quasi_static_dte_m(100.0, phases)
    lte = lc.evaluate(phases, 100.0).lte_transverse_m
    # the alternating parts agree (the constant parts hold the backlash datum and bearing compliance)
    assert np.max(np.abs((qs - qs.mean()) - (lte - lte.mean()))) < 0.01e-6


def test_a_loaded_contact_without_tables_is_refused():
    with pytest.raises(ValueError, match="build_tables=True"):
        GearDynamics(GEAR, stiffness=g.LoadedContact(GEAR, g.ev_micro_geometry(GEAR), build_tables=False))


def test_env_takes_the_teeth_excitation():
    import gymnasium as gym

    env = gym.make("ECVTGear-v0", cycle="udds", segment_s=20)
    assert env.unwrapped.dynamics.excitation.kind == "teeth"  # the default
    env.reset(seed=0)
    for _ in range(5):
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert np.isfinite(reward)
    with pytest.raises(ValueError, match="micro_geometry acts only"):
        gym.make("ECVTGear-v0", excitation="sinusoid", micro_geometry=g.MeshMicroGeometry())
    with pytest.raises(ValueError, match="dynamics.ste_amplitude_m acts only with excitation='sinusoid'"):
        gym.make("ECVTGear-v0", dynamics={"ste_amplitude_m": 8e-6})
    sinus = gym.make("ECVTGear-v0", excitation="sinusoid", dynamics={"ste_amplitude_m": 8e-6})
    assert sinus.unwrapped.dynamics.params.ste_amplitude_m == 8e-6
    with pytest.raises(ValueError, match="mesh_stiffness needs excitation='sinusoid'"):
        gym.make("ECVTGear-v0", mesh_stiffness=3e8)
    plain = gym.make("ECVTGear-v0", micro_geometry=g.MeshMicroGeometry())
    assert np.abs(plain.unwrapped.dynamics.excitation.table).max() == 0.0  # perfect flanks: no STE


def _dte_spectrum(model, torque_nm, speed_rpm, n_periods, every=8):
    r = model.integrate(
        model.static_state(torque_nm), speed_rpm, torque_nm, n_periods=n_periods, n_transient=100,
        trajectory_every=every,
    )  # fmt: skip
    x = r.trajectory[:, 4] - r.trajectory[:, 4].mean()
    return np.fft.rfftfreq(x.size, d=every / r.steps_per_period), np.abs(np.fft.rfft(x))


def test_pitch_error_pattern_gives_its_order_and_mesh_sidebands():
    """Single pitch deviations varying twice per pinion revolution: the DTE line at order 2/z1 and the
    sidebands 1 +/- 2/z1 of the mesh order, not at 1 +/- 1/z1."""
    z1 = GEAR.teeth_pinion
    i = np.arange(z1)
    pattern = 3.0 * np.sin(2.0 * np.pi * 2.0 * i / z1)
    flank = g.FlankMicroGeometry(single_pitch_deviations_um=tuple(float(v) for v in pattern - pattern.mean()))
    micro = g.MeshMicroGeometry(pinion=g.GearMicroGeometry(drive=flank, coast=flank))
    model = GearDynamics(GEAR, stiffness=g.LoadedContact(GEAR, micro, n_torque=8))
    orders, spectrum = _dte_spectrum(model, 100.0, 1200.0, 4 * z1)

    def at(order):
        return spectrum[np.argmin(np.abs(orders - order))]

    assert orders[np.argmax(spectrum)] == pytest.approx(2.0 / z1, rel=1e-3)
    for side in (1.0 - 2.0 / z1, 1.0 + 2.0 / z1):
        assert at(side) > 10.0 * max(at(1.0 - 1.0 / z1), at(1.0 + 1.0 / z1))


def test_backlash_sweep_shares_the_teeth_tables(ev_model):
    """The excitation table widens the nominal backlash, so one table serves a sweep over it."""
    from ecvt_gym.analysis import bifurcation_sweep

    res = bifurcation_sweep(
        6000.0, 100.0, n_transient=20, n_record=10, progress=False, parameter="half_backlash_m",
        parameter_values=[30e-6, 50e-6, 70e-6], model=ev_model, classify=False,
    )  # fmt: skip
    # in drive contact the mean DTE moves with the backlash datum b / cos(beta_b), one for one
    cb = np.cos(GEAR.geometry.base_helix_angle_rad)
    np.testing.assert_allclose(np.diff(np.ravel(res.dte_mean_m)), 20e-6 / cb, rtol=1e-3)


def test_interfering_backlash_is_refused():
    micro = g.MeshMicroGeometry(pinion=g.GearMicroGeometry(runout_eccentricity_um=5.0))
    lc = g.LoadedContact(GEAR, micro, n_torque=8)
    with pytest.raises(ValueError, match="half_backlash_m must be at least"):
        GearDynamics(GEAR, DynamicParameters(half_backlash_m=0.0), stiffness=lc)


def test_env_info_reports_the_mesh_deflection_and_dynamic_factor():
    import gymnasium as gym

    env = gym.make("ECVTGear-v0", cycle="udds", segment_s=30)
    env.reset(seed=1, options={"start_s": 200})
    seen = False
    for _ in range(30):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        if info["gear_integrated"] and info["motor_torque_nm"] > 20.0:
            seen = True
            model = env.unwrapped.dynamics
            static = model.static_contact_deflection_m(info["motor_torque_nm"]) * 1e6
            # the window's mean approach is the static one (the dynamic part averages out), far below the
            # raw DTE coordinate, which holds the backlash datum and the bearings' share
            assert info["contact_deflection_mean_um"] == pytest.approx(static, rel=0.1)
            assert info["dte_mean_um"] > 2.0 * info["contact_deflection_mean_um"]
            assert 1.0 <= info["dynamic_factor"] < 2.0
        if terminated or truncated:
            break
    assert seen


def test_chained_env_windows_meet_the_next_tooth_pair():
    """With run-out the excitation spans z_1 mesh cycles: two gear windows chained through the carried state
    and phase integrate what one stretch of both windows' periods does (the second window starts on the tooth
    pair the first ended on, not on tooth 0)."""
    from ecvt_gym.envs.gear_window import WindowSettings, prepare_window, read_window

    z1 = GEAR.teeth_pinion
    micro = g.MeshMicroGeometry(pinion=g.GearMicroGeometry(runout_eccentricity_um=5.0))
    model = GearDynamics(GEAR, stiffness=g.LoadedContact(GEAR, micro, n_torque=8))
    assert model.excitation_span == z1 and GearDynamics(GEAR).excitation_span == 1
    settings = WindowSettings(n_transient=7, n_record=8, classify=False, settle_max_periods=0)
    speed, torque = np.full(2, 3000.0), np.full(2, 80.0)

    def next_window(previous):
        return read_window(model, settings, prepare_window(model, settings, previous, speed, torque, False))

    first = next_window(_static(model))
    second = next_window(first)
    assert 1.0 < first.phase < z1  # the tooth index carried (15 periods into a z1-cycle pattern)
    whole = model.integrate(
        model.static_state(80.0), 3000.0, 80.0, n_periods=8, n_transient=22,
        steps_per_period=settings.steps_for(model, 3000.0),
    )  # fmt: skip
    np.testing.assert_allclose(second.state, whole.final_state, rtol=1e-7, atol=1e-13)
    assert second.phase == pytest.approx(whole.final_phase % z1, abs=1e-9)


def _static(model):
    """A quasi-static window at phase 0: what a window chain starts from (the static state is taken there)."""
    from ecvt_gym.envs.gear_window import quasi_static_window

    return quasi_static_window(model, 80.0, 0.0, 0.0)


def test_quasi_static_window_and_floor_hold_the_runout():
    """Below the minimum mesh speed the window is the loaded TE: with run-out over the whole revolution, so
    that it matches a slow dynamic run (300 rpm, far below every mode), and so does the loaded-TE floor the
    NVH cost subtracts (one mesh cycle of tooth 0 alone gives a fifth of it)."""
    from ecvt_gym.envs.gear_window import loaded_te_floor, quasi_static_phases, quasi_static_window

    z1 = GEAR.teeth_pinion
    micro = g.MeshMicroGeometry(pinion=g.GearMicroGeometry(runout_eccentricity_um=5.0))
    model = GearDynamics(GEAR, stiffness=g.LoadedContact(GEAR, micro, n_torque=8))
    slow = model.integrate(model.static_state(80.0), 300.0, 80.0, n_periods=2 * z1, n_transient=z1)
    window = quasi_static_window(model, 80.0, 300.0, 0.0)
    assert window.dte_ac_rms_m == pytest.approx(slow.dte_rms_m, rel=0.01)
    assert window.dte_ptp_m == pytest.approx(slow.dte_ptp_m, rel=0.02)
    torques, ac_rms = loaded_te_floor(model)
    assert np.interp(80.0, torques, ac_rms) == pytest.approx(slow.dte_rms_m, rel=0.01)
    one_cycle = model.quasi_static_dte_m(80.0, np.arange(16) / 16).std()
    assert one_cycle < 0.3 * slow.dte_rms_m
    assert quasi_static_phases(model).size == 16 * z1
    np.testing.assert_array_equal(quasi_static_phases(GearDynamics(GEAR)), np.arange(16) / 16)


def test_runout_locked_motion_reads_as_settled_1t():
    """A motion locked to the run-out moves its once-per-mesh-period section point from tooth to tooth (the
    forcing repeats once a revolution, longer than the record): the indicators read the section relative to
    the loaded static TE of each tooth pair, so a steady window is 1T, settles within a chunk, no spread."""
    from ecvt_gym.envs import indicators
    from ecvt_gym.envs.gear_window import WindowSettings, prepare_window, quasi_static_window, read_window

    micro = g.MeshMicroGeometry(pinion=g.GearMicroGeometry(runout_eccentricity_um=5.0))
    model = GearDynamics(GEAR, stiffness=g.LoadedContact(GEAR, micro, n_torque=8))
    settings = WindowSettings()  # the env's defaults: classify, settle up to 100 periods
    start = quasi_static_window(model, 80.0, 0.0, 0.0)
    for rpm in (3000.0, 9000.0):
        speed, torque = np.full(2, rpm), np.full(2, 80.0)
        window = read_window(model, settings, prepare_window(model, settings, start, speed, torque, False))
        raw_spread = indicators.poincare_spread(window.poincare_dte_m, window.dte_ptp_m)
        assert raw_spread > 0.1  # the raw section follows the run-out
        assert window.motion_code == 1 and window.aperiodic == 0.0
        assert window.poincare_spread < 0.01
        assert window.n_periods <= 30  # from the static state, within one settling chunk (not the 100 cap)


def test_periodic_orbits_with_runout_span_a_revolution():
    """With run-out the forcing's period is z_1 mesh periods: a one-period orbit is refused by name, and the
    revolution orbit found by shooting returns onto itself under an independent integration, stable."""
    from ecvt_gym.analysis import find_periodic_orbit

    micro = g.MeshMicroGeometry(pinion=g.GearMicroGeometry(runout_eccentricity_um=5.0))
    model = GearDynamics(GEAR, stiffness=g.LoadedContact(GEAR, micro, n_torque=8))
    z1 = model.excitation_span
    with pytest.raises(ValueError, match=f"period must be a multiple of {z1} mesh periods"):
        find_periodic_orbit(model, 3000.0, 80.0, period=1)
    orbit = find_periodic_orbit(model, 3000.0, 80.0, period=z1)
    back = model.integrate(
        orbit.state, 3000.0, 80.0, n_periods=z1, n_transient=0, phase0=orbit.phase0,
        steps_per_period=orbit.steps_per_period,
    )  # fmt: skip
    np.testing.assert_allclose(back.final_state, orbit.state, rtol=1e-6, atol=1e-12)
    assert orbit.stable


def test_sweep_reads_a_runout_locked_motion_as_span_periodic():
    """The sweep's section is once per mesh period: with run-out the motion locked to the revolution is z1 T
    (docs/motion_analysis.md section 1), where the perfect pair has its own periods and chaos."""
    from ecvt_gym.analysis import bifurcation_sweep

    micro = g.MeshMicroGeometry(pinion=g.GearMicroGeometry(runout_eccentricity_um=5.0))
    model = GearDynamics(GEAR, stiffness=g.LoadedContact(GEAR, micro, n_torque=8))
    speeds = np.array([2000.0, 8000.0, 14000.0])
    kw = {"torque_nm": 50.0, "n_transient": 100, "n_record": 100, "progress": False}
    locked = bifurcation_sweep(speeds, model=model, **kw)
    assert list(np.ravel(locked.labels)) == [f"{GEAR.teeth_pinion}T"] * 3
    perfect = GearDynamics(GEAR, stiffness=g.LoadedContact(GEAR, g.MeshMicroGeometry(), n_torque=8))
    assert f"{GEAR.teeth_pinion}T" not in set(np.ravel(bifurcation_sweep(speeds, model=perfect, **kw).labels))
