"""Tests of the 6-DOF backlash gear model against independent numbers (numpy/scipy, hand statics, analytics).

The geometry stand-in carries the MODEL.md section 1 derived values (base radii, base helix angle, base
pitch), so these tests do not depend on the gear package; one test checks the default path once it exists.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.linalg
from _runs import integrate_from_static  # tests/ is on sys.path
from scipy.integrate import solve_ivp

from ecvt_gym.dynamics import N_STATE, DynamicParameters, GearDynamics, IntegrationError
from ecvt_gym.dynamics._layout import S_X
from ecvt_gym.dynamics.model import MIN_STEPS_PER_MESH_PERIOD, STEPS_PER_FASTEST_MODE

R_BP = 23.8632e-3
R_BG = 64.9079e-3
BETA_B = math.radians(29.3294)
Z_P = 25
GEAR = SimpleNamespace(
    geometry=SimpleNamespace(
        base_radius_pinion_m=R_BP,
        base_radius_gear_m=R_BG,
        base_helix_angle_rad=BETA_B,
        transverse_base_pitch_m=2.0 * math.pi * R_BP / Z_P,
    )
)
K_MESH = 3.0e8
N_PHASE = 16


def smooth_table(n_phase: int = N_PHASE) -> tuple[np.ndarray, np.ndarray]:
    """Sinusoidal TVMS table rising with torque: rows at 20, 60, 200 N m (layout of the kernel module)."""
    phase = np.arange(n_phase) / n_phase
    lng = np.log([20.0, 60.0, 200.0])
    rows = [
        K_MESH * lvl * (1.0 + 0.08 * np.cos(2.0 * np.pi * phase) + 0.02 * np.sin(4 * np.pi * phase))
        for lvl in (0.9, 1.0, 1.08)
    ]
    return np.array(rows), lng


def masses(p: DynamicParameters) -> np.ndarray:
    m_e = (
        p.pinion_inertia_kg_m2
        * p.gear_inertia_kg_m2
        / (p.pinion_inertia_kg_m2 * R_BG**2 + p.gear_inertia_kg_m2 * R_BP**2)
    )
    return np.array([p.pinion_mass_kg, p.pinion_mass_kg, p.gear_mass_kg, p.gear_mass_kg, m_e])


def mesh_vector() -> np.ndarray:
    """d(delta)/dq for q = (y_p, z_p, y_g, z_g, x), written from MODEL.md section 5 by hand."""
    s, c = math.sin(BETA_B), math.cos(BETA_B)
    return np.array([s, c, -s, -c, c])


def bearing_stiffness(p: DynamicParameters) -> np.ndarray:
    return np.array(
        [
            p.pinion_bearing_axial_stiffness_n_per_m,
            p.pinion_bearing_radial_stiffness_n_per_m,
            p.gear_bearing_axial_stiffness_n_per_m,
            p.gear_bearing_radial_stiffness_n_per_m,
            0.0,
        ]
    )


def linear_matrices(p: DynamicParameters, k: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass, stiffness and damping matrices of the linear (contact kept) model, built here independently."""
    m = masses(p)
    g = mesh_vector()
    kb = bearing_stiffness(p)
    stiffness = np.diag(kb) + k * np.outer(g, g)
    cb = 2.0 * p.bearing_damping_ratio * np.sqrt(kb * m)
    c_mesh = 2.0 * p.mesh_damping_ratio * math.sqrt(k * m[4]) / math.cos(BETA_B)
    damping = np.diag(cb) + c_mesh * np.outer(g, g)
    return np.diag(m), stiffness, damping


def crossing_frequency_hz(t: np.ndarray, y: np.ndarray) -> float:
    """Frequency from linearly interpolated zero crossings of a single-mode signal."""
    idx = np.flatnonzero(np.signbit(y[:-1]) != np.signbit(y[1:]))
    tc = t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])
    return (len(tc) - 1) / (2.0 * (tc[-1] - tc[0]))


@pytest.fixture(scope="module")
def linear_model() -> GearDynamics:
    params = DynamicParameters(
        half_backlash_m=0.0, ste_amplitude_m=0.0, bearing_damping_ratio=0.0, mesh_damping_ratio=0.0
    )
    return GearDynamics(gear=GEAR, params=params, stiffness=K_MESH)


@pytest.fixture(scope="module")
def tvms_model() -> GearDynamics:
    return GearDynamics(gear=GEAR, stiffness=smooth_table())


def test_free_vibration_frequencies_equal_numpy_eigenvalues(linear_model: GearDynamics) -> None:
    p = linear_model.params
    m, k, _ = linear_matrices(p, K_MESH)
    eigval, modes = scipy.linalg.eigh(k, m)
    f_expected = np.sqrt(eigval) / (2.0 * math.pi)
    speed = 1500.0  # mesh period 1.6 ms: several vibration periods of every mode per mesh period
    for i in range(5):
        state = np.zeros(N_STATE)
        state[:5] = 1e-6 * modes[:, i] / np.max(np.abs(modes[:, i]))
        res = linear_model.integrate(
            state, speed_rpm=speed, torque_nm=0.0, n_periods=12, n_transient=0, trajectory_every=1
        )
        modal = res.trajectory[:, :5] @ (m @ modes[:, i])
        f = crossing_frequency_hz(res.trajectory_time_s, modal)
        assert f == pytest.approx(f_expected[i], rel=5e-3), (i, f, f_expected[i])
    # the model's own frequencies agree as well
    assert np.allclose(linear_model.natural_frequencies_hz(K_MESH), f_expected, rtol=1e-9)


def hand_static(p: DynamicParameters, torque_nm: float, k: float) -> dict[str, float]:
    """Hand statics: F_n = T / (r_bp cos b_b); DTE = (b + F_n/k + projected bearing deflections) / cos b_b."""
    s, c = math.sin(BETA_B), math.cos(BETA_B)
    fn = torque_nm / (R_BP * c)
    bearings = fn * c**2 * (
        1 / p.pinion_bearing_radial_stiffness_n_per_m + 1 / p.gear_bearing_radial_stiffness_n_per_m
    ) + fn * s**2 * (
        1 / p.pinion_bearing_axial_stiffness_n_per_m + 1 / p.gear_bearing_axial_stiffness_n_per_m
    )
    dte = (math.copysign(p.half_backlash_m, torque_nm) + fn / k + bearings) / c
    return {"dte": dte, "z_p": -fn * c / p.pinion_bearing_radial_stiffness_n_per_m}


@pytest.mark.parametrize("torque_nm", [150.0, -80.0])
def test_static_dte_equals_hand_statics(torque_nm: float) -> None:
    params = DynamicParameters(ste_amplitude_m=0.0)
    model = GearDynamics(gear=GEAR, params=params, stiffness=K_MESH)
    expected = hand_static(params, torque_nm, K_MESH)
    # from rest at zero deflection the pinion crosses the backlash, impacts and settles on the loaded flank
    res = model.integrate(
        np.zeros(N_STATE), speed_rpm=600.0, torque_nm=torque_nm, n_periods=20, n_transient=200
    )
    assert res.final_state[4] == pytest.approx(expected["dte"], rel=1e-6)
    assert res.final_state[1] == pytest.approx(expected["z_p"], rel=1e-6)
    assert res.dte_rms_m < 1e-9
    assert res.contact_loss_share == 0.0
    assert res.back_contact_share == (1.0 if torque_nm < 0 else 0.0)
    assert model.static_state(torque_nm)[4] == pytest.approx(expected["dte"], rel=1e-12)
    # the hand numbers: 150 N m -> F_n = 7.21 kN; 50 + 24.0 (mesh) + 26.9 (bearings) um along the normal
    if torque_nm == 150.0:
        assert expected["dte"] == pytest.approx(115.8e-6, rel=1e-3)
    # MODEL.md section 5 statics: 190 N m gives a transverse force of 7.96 kN and a normal force of 9.13 kN
    assert 190.0 / R_BP == pytest.approx(7.96e3, rel=1e-3)
    assert 190.0 / (R_BP * math.cos(BETA_B)) == pytest.approx(9.13e3, rel=1e-3)


def test_rk4_converges_at_fourth_order_in_contact(tvms_model: GearDynamics) -> None:
    x0 = tvms_model.static_state(120.0)
    kwargs = dict(speed_rpm=[7000.0, 9000.0], torque_nm=[90.0, 150.0], n_periods=10, n_transient=0)
    ref = tvms_model.integrate(x0, steps_per_period=1536, **kwargs)
    assert ref.contact_loss_share == 0.0
    errors = []
    for n in (48, 96, 192):
        res = tvms_model.integrate(x0, steps_per_period=n, **kwargs)
        errors.append(np.max(np.abs(res.poincare_dte_m - ref.poincare_dte_m)))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 3.7) and np.all(orders < 4.3), orders


@pytest.mark.parametrize(("damping_in_gap", "min_order"), [(True, 3.3), (False, 3.3)])
def test_rk4_event_steps_keep_the_order_through_impacts(damping_in_gap: bool, min_order: float) -> None:
    # light load: the teeth separate every mesh cycle; each impact or separation splits its RK4 step
    params = DynamicParameters(mesh_damping_in_separation=damping_in_gap)
    model = GearDynamics(gear=GEAR, params=params, stiffness=smooth_table())
    x0 = model.static_state(25.0)
    kwargs = dict(speed_rpm=9000.0, torque_nm=25.0, n_periods=8, n_transient=0)
    ref = model.integrate(x0, steps_per_period=8192, **kwargs)
    assert ref.contact_loss_share > 0.3
    errors = []
    for n in (64, 128, 256, 512):
        res = model.integrate(x0, steps_per_period=n, **kwargs)
        errors.append(np.max(np.abs(res.poincare_dte_m - ref.poincare_dte_m)))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > min_order), orders
    assert errors[-1] < 1e-6 * np.ptp(ref.poincare_dte_m)


def scipy_rhs(model: GearDynamics, speed_rpm: float, torque_nm: float):
    """Time-domain right-hand side written independently of the kernel (numpy, periodic np.interp)."""
    p = model.params
    table, lng = model.table_n_per_m, model.ln_torque_grid
    row = np.array([np.interp(math.log(abs(torque_nm)), lng, table[:, j]) for j in range(table.shape[1])])
    n_phase = row.size
    grid = np.arange(n_phase + 1) / n_phase
    row_p = np.append(row, row[0])
    f_mesh = Z_P * speed_rpm / 60.0
    m = masses(p)
    g = mesh_vector()
    kb = bearing_stiffness(p)
    cb = 2.0 * p.bearing_damping_ratio * np.sqrt(kb * m)
    c_mesh = 2 * p.mesh_damping_ratio * math.sqrt(model.mean_mesh_stiffness_n_per_m(torque_nm) * m[4]) / g[4]
    b = p.half_backlash_m
    force = np.array([0, 0, 0, 0, torque_nm / R_BP])

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        q, v = y[:5], y[5:]
        phase = f_mesh * t
        ang = 2 * np.pi * phase + p.ste_phase_rad
        delta = g @ q - p.ste_amplitude_m * math.sin(ang)
        ddelta = g @ v - p.ste_amplitude_m * 2 * np.pi * f_mesh * math.cos(ang)
        ph = phase % 1.0 if delta >= 0 else (-phase) % 1.0
        k = np.interp(ph, grid, row_p)
        if delta > b:
            fn = k * (delta - b) + c_mesh * ddelta
        elif delta < -b:
            fn = k * (delta + b) + c_mesh * ddelta
        else:
            fn = 0.0
        acc = (force - fn * g - cb * v - kb * q) / m
        return np.concatenate([v, acc])

    return rhs, f_mesh


@pytest.mark.parametrize(("torque_nm", "steps", "rel_tol"), [(100.0, 512, 1e-5), (25.0, 512, 1e-5)])
def test_matches_solve_ivp_at_tight_tolerance(
    tvms_model: GearDynamics, torque_nm: float, steps: int, rel_tol: float
) -> None:
    # 100 N m: contact kept; 25 N m: the teeth separate and strike again every mesh cycle (event steps)
    speed = 9000.0
    x0 = tvms_model.static_state(torque_nm)
    n_per = 6
    res = tvms_model.integrate(
        x0, speed_rpm=speed, torque_nm=torque_nm, n_periods=n_per, n_transient=0, steps_per_period=steps
    )
    assert (res.contact_loss_share > 0.1) == (torque_nm < 50)
    rhs, f_mesh = scipy_rhs(tvms_model, speed, torque_nm)
    t_eval = np.arange(1, n_per + 1) / f_mesh
    sol = solve_ivp(rhs, (0.0, t_eval[-1]), x0, method="DOP853", rtol=1e-11, atol=1e-15, t_eval=t_eval)
    assert sol.success
    scale = np.ptp(np.concatenate([sol.y[4], [x0[4]]]))
    assert scale > 1e-7  # the response does move
    np.testing.assert_allclose(res.poincare_dte_m, sol.y[4], rtol=0, atol=rel_tol * scale)
    assert res.final_time_s == pytest.approx(n_per / f_mesh, rel=1e-12)


def test_speed_ramp_time_is_the_integral_of_the_inverse_mesh_frequency(tvms_model: GearDynamics) -> None:
    n0, n1, periods = 3000.0, 9000.0, 40
    res = tvms_model.integrate(
        tvms_model.static_state(100.0), speed_rpm=[n0, n1], torque_nm=100.0, n_periods=periods, n_transient=0
    )
    # speed linear in mesh phase over `periods` cycles: t = periods * 60 / z_p * ln(n1/n0) / (n1 - n0)
    expected = periods * 60.0 / Z_P * math.log(n1 / n0) / (n1 - n0)
    assert res.final_time_s == pytest.approx(expected, rel=1e-9)
    assert res.final_phase == pytest.approx(periods, abs=1e-12)


def test_lyapunov_of_the_linear_model_is_the_slowest_decay_rate() -> None:
    params = DynamicParameters(half_backlash_m=0.0, ste_amplitude_m=0.0)
    model = GearDynamics(gear=GEAR, params=params, stiffness=K_MESH)
    m, k, c = linear_matrices(params, K_MESH)
    minv = np.linalg.inv(m)
    a = np.block([[np.zeros((5, 5)), np.eye(5)], [-minv @ k, -minv @ c]])
    expected = np.max(np.linalg.eigvals(a).real)
    res = integrate_from_static(model, 6000.0, 100.0, n_periods=400, n_transient=10, lyapunov=True)
    assert expected < 0
    assert res.lyapunov_per_s == pytest.approx(expected, rel=0.03)


def test_backlash_impacts_reach_the_back_flank_and_lose_contact() -> None:
    # light load, large STE: the teeth separate once per mesh cycle and strike the back flank
    params = DynamicParameters(ste_amplitude_m=30e-6, half_backlash_m=20e-6)
    model = GearDynamics(gear=GEAR, params=params, stiffness=smooth_table())
    res = integrate_from_static(model, 9000.0, 5.0, n_periods=100, n_transient=200)
    assert res.contact_loss_share > 0.0
    assert res.back_contact_share > 0.0
    assert res.dte_min_m < res.dte_mean_m < res.dte_max_m


def test_poincare_trajectory_and_final_state_are_consistent(tvms_model: GearDynamics) -> None:
    res = integrate_from_static(
        tvms_model, 8000.0, 60.0, n_periods=5, n_transient=3, trajectory_every=4, steps_per_period=64
    )
    assert res.poincare_states.shape == (5, N_STATE)
    assert res.trajectory.shape == (5 * 64 // 4, N_STATE)
    np.testing.assert_array_equal(res.poincare_states[-1], res.final_state)
    np.testing.assert_array_equal(res.trajectory[-1], res.final_state)
    np.testing.assert_array_equal(res.poincare_dte_m, res.poincare_states[:, 4])
    np.testing.assert_array_equal(res.trajectory[15], res.poincare_states[0])  # 16 samples a period
    assert np.all(np.diff(res.trajectory_time_s) > 0)
    assert res.final_phase == pytest.approx(8.0)
    t = res.trajectory[:, 4]
    assert res.dte_min_m <= t.min() and res.dte_max_m >= t.max()


def test_stretches_chain_into_one(tvms_model: GearDynamics) -> None:
    x0 = tvms_model.static_state(40.0)
    whole = tvms_model.integrate(x0, speed_rpm=7000.0, torque_nm=-40.0, n_periods=30, n_transient=0)
    a = tvms_model.integrate(x0, speed_rpm=7000.0, torque_nm=-40.0, n_periods=12, n_transient=0)
    b = tvms_model.integrate(
        a.final_state,
        speed_rpm=7000.0,
        torque_nm=-40.0,
        n_periods=18,
        n_transient=0,
        phase0=a.final_phase,
        time0_s=a.final_time_s,
    )
    np.testing.assert_allclose(b.final_state, whole.final_state, rtol=1e-9, atol=1e-15)
    assert b.final_time_s == pytest.approx(whole.final_time_s, rel=1e-12)


def test_continued_job_integrates_what_a_new_job_from_its_end_would(tvms_model: GearDynamics) -> None:
    # a ramp, then continued at a new constant point: the same as a fresh job from the ramp's final state,
    # phase and time (the job's arrays reused, its parameters packed for the new torque)
    x0 = tvms_model.static_state(30.0)
    speeds, torques = np.array([5000.0, 6500.0]), np.array([30.0, 90.0])
    kw = {"n_periods": 8, "steps_per_period": 96, "trajectory_every": 5, "lyapunov": True}
    job = tvms_model.job(x0, speed_rpm=speeds, torque_nm=torques, n_transient=4, **kw).run()
    first = job.result()
    end_state, end_phase, end_time = first.final_state.copy(), first.final_phase, first.final_time_s
    again = tvms_model.continue_job(job, 6000.0, -70.0).run().result()
    fresh = tvms_model.job(
        end_state, 6000.0, -70.0, n_transient=0, phase0=end_phase, time0_s=end_time, **kw
    ).result()
    for name in ("final_state", "poincare_states", "trajectory", "trajectory_time_s"):
        np.testing.assert_array_equal(getattr(again, name), getattr(fresh, name), err_msg=name)
    assert (again.dte_rms_m, again.lyapunov_per_s) == (fresh.dte_rms_m, fresh.lyapunov_per_s)
    assert again.final_phase == pytest.approx(end_phase + 8.0, abs=1e-9)


def test_section_dte_reads_what_the_result_gives(tvms_model: GearDynamics) -> None:
    # impacts at 12000 rpm and 10 N m: the DTE range is the motion's, the section varies
    job = tvms_model.job(tvms_model.static_state(10.0), 12000.0, 10.0, n_periods=12, n_transient=20)
    with pytest.raises(RuntimeError, match="ran without a failure"):
        job.section_dte()
    section, ptp = job.run().section_dte()
    res = job.result()
    np.testing.assert_array_equal(section, res.poincare_states[:, S_X])
    assert ptp == res.dte_max_m - res.dte_min_m > 0.0
    section[:] = 0.0  # a copy: the job's own record is untouched
    assert np.all(job.result().poincare_dte_m == res.poincare_dte_m)


def test_only_a_job_that_ran_can_be_continued(tvms_model: GearDynamics) -> None:
    job = tvms_model.job(tvms_model.static_state(30.0), 5000.0, 30.0, n_periods=2, n_transient=0)
    with pytest.raises(RuntimeError, match="ran without a failure"):
        tvms_model.continue_job(job, 5000.0, 30.0)
    job.run()
    with pytest.raises(ValueError, match="torque_nm"):
        tvms_model.continue_job(job, 5000.0, 1e7)


def test_deterministic_and_input_not_modified(tvms_model: GearDynamics) -> None:
    x0 = tvms_model.static_state(50.0)
    copy = x0.copy()
    r1 = tvms_model.integrate(
        x0, speed_rpm=11000.0, torque_nm=50.0, n_periods=20, n_transient=20, lyapunov=True
    )
    r2 = tvms_model.integrate(
        x0, speed_rpm=11000.0, torque_nm=50.0, n_periods=20, n_transient=20, lyapunov=True
    )
    np.testing.assert_array_equal(x0, copy)
    np.testing.assert_array_equal(r1.poincare_states, r2.poincare_states)
    assert r1.lyapunov_per_s == r2.lyapunov_per_s


def test_divergence_raises_integration_error(tvms_model: GearDynamics) -> None:
    with pytest.raises(IntegrationError, match="steps_per_period") as info:
        integrate_from_static(tvms_model, 3000.0, 100.0, n_periods=50, n_transient=0, steps_per_period=6)
    assert isinstance(info.value, RuntimeError)
    assert info.value.phase_cycles > 0 and info.value.time_s > 0


def test_default_steps_follow_the_fastest_mode(tvms_model: GearDynamics) -> None:
    f_max = tvms_model.natural_frequencies_hz(float(tvms_model.table_n_per_m.max()))[-1]
    for speed in (2000.0, 16000.0):
        n = tvms_model.steps_for_speed(speed)
        assert n >= MIN_STEPS_PER_MESH_PERIOD
        assert n * Z_P * speed / 60.0 / f_max >= STEPS_PER_FASTEST_MODE - 1e-9
    assert tvms_model.steps_for_speed(2000.0) > MIN_STEPS_PER_MESH_PERIOD


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"speed_rpm": -100.0}, "speed_rpm"),
        ({"speed_rpm": [3000.0, 0.0]}, "speed_rpm"),
        ({"torque_nm": float("nan")}, "torque_nm"),
        ({"n_periods": 0}, "n_periods"),
        ({"n_transient": -1}, "n_transient"),
        ({"trajectory_every": -2}, "trajectory_every"),
        ({"steps_per_period": 2}, "steps_per_period"),
        ({"state": np.zeros(7)}, "state"),
        ({"state": np.full(N_STATE, np.nan)}, "state"),
    ],
)
def test_bad_integrate_input_is_refused(tvms_model: GearDynamics, kwargs: dict, match: str) -> None:
    args = {"state": np.zeros(N_STATE), "n_periods": 2, "n_transient": 0}
    args.update(kwargs)
    with pytest.raises((ValueError, TypeError), match=match):
        tvms_model.integrate(**args)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("pinion_mass_kg", 0.0),
        ("gear_inertia_kg_m2", -1.0),
        ("mesh_damping_ratio", 1.5),
        ("bearing_damping_ratio", -0.1),
        ("half_backlash_m", -1e-6),
        ("ste_amplitude_m", float("inf")),
        ("pinion_bearing_radial_stiffness_n_per_m", 0.0),
    ],
)
def test_bad_parameters_are_refused(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        DynamicParameters(**{field: value})


def test_bad_model_arguments_are_refused() -> None:
    with pytest.raises(TypeError, match="stiffness"):
        GearDynamics(gear=GEAR, stiffness="stiff")
    with pytest.raises(ValueError, match="stiffness"):
        GearDynamics(gear=GEAR, stiffness=-3e8)
    with pytest.raises(TypeError, match="params"):
        GearDynamics(gear=GEAR, stiffness=K_MESH, params={"pinion_mass_kg": 1.0})
    with pytest.raises(TypeError, match="geometry"):
        GearDynamics(gear=object(), stiffness=K_MESH)
    with pytest.raises(ValueError, match="unknown"):
        DynamicParameters().replace(pinion_mass=1.0)


def test_default_model_uses_the_gear_package_tvms() -> None:
    tvms = pytest.importorskip("ecvt_gym.gear.tvms")
    model = GearDynamics()
    assert isinstance(model.stiffness, tvms.MeshStiffness)
    assert model.pinion_teeth == 25
    res = integrate_from_static(model, 6000.0, 190.0, n_periods=20, n_transient=20)
    assert res.dte_mean_m > DynamicParameters().half_backlash_m / math.cos(BETA_B)


def test_torque_reversal_inside_a_stretch_matches_solve_ivp(tvms_model: GearDynamics) -> None:
    # pinion torque ramps from +60 to -60 N m (drive -> coast) over 6 mesh periods at constant speed: the load
    # changes flank inside one compiled call; reference: solve_ivp on a time-domain RHS written here
    speed, n_per, t0, t1 = 9000.0, 6, 60.0, -60.0
    p = tvms_model.params
    table, lng = tvms_model.table_n_per_m, tvms_model.ln_torque_grid
    grid = np.arange(table.shape[1] + 1) / table.shape[1]
    rows = np.hstack([table, table[:, :1]])
    f_mesh = Z_P * speed / 60.0
    m, g, kb = masses(p), mesh_vector(), bearing_stiffness(p)
    cb = 2.0 * p.bearing_damping_ratio * np.sqrt(kb * m)
    c_mesh = 2 * p.mesh_damping_ratio * math.sqrt(tvms_model.mean_mesh_stiffness_n_per_m(60.0) * m[4]) / g[4]
    b = p.half_backlash_m

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        q, v = y[:5], y[5:]
        phase = f_mesh * t
        torque = t0 + (t1 - t0) * min(phase / n_per, 1.0)
        ang = 2 * np.pi * phase + p.ste_phase_rad
        delta = g @ q - p.ste_amplitude_m * math.sin(ang)
        ddelta = g @ v - p.ste_amplitude_m * 2 * np.pi * f_mesh * math.cos(ang)
        ph = phase % 1.0 if delta >= 0 else (-phase) % 1.0
        k_rows = [np.interp(ph, grid, r) for r in rows]
        k = np.interp(math.log(max(abs(torque), math.exp(lng[0]))), lng, k_rows)
        fn = 0.0
        if delta > b:
            fn = k * (delta - b) + c_mesh * ddelta
        elif delta < -b:
            fn = k * (delta + b) + c_mesh * ddelta
        force = np.array([0.0, 0.0, 0.0, 0.0, torque / R_BP])
        return np.concatenate([v, (force - fn * g - cb * v - kb * q) / m])

    x0 = tvms_model.static_state(t0)
    res = tvms_model.integrate(
        x0, speed_rpm=speed, torque_nm=[t0, t1], n_periods=n_per, n_transient=0, steps_per_period=512
    )
    t_eval = np.arange(1, n_per + 1) / f_mesh
    sol = solve_ivp(rhs, (0.0, t_eval[-1]), x0, method="DOP853", rtol=1e-11, atol=1e-15, t_eval=t_eval)
    assert sol.success
    assert res.back_contact_share > 0.0 and res.final_state[4] < 0.0  # ends on the coast flank
    scale = np.ptp(np.concatenate([sol.y[4], [x0[4]]]))
    np.testing.assert_allclose(res.poincare_dte_m, sol.y[4], rtol=0, atol=1e-5 * scale)


def test_constant_torque_shortcut_equals_the_full_table_lookup(tvms_model: GearDynamics) -> None:
    # a constant torque reads one pre-blended table row; a (tiny) ramp reads the full table every call
    x0 = tvms_model.static_state(80.0)
    kw = dict(speed_rpm=7000.0, n_periods=20, n_transient=0)
    blended = tvms_model.integrate(x0, torque_nm=80.0, **kw)
    full = tvms_model.integrate(x0, torque_nm=[80.0, 80.0 * (1 + 1e-14)], **kw)
    np.testing.assert_allclose(blended.poincare_dte_m, full.poincare_dte_m, rtol=1e-11)


def test_grid_stages_equal_the_on_the_fly_ramp_path_through_impacts(tvms_model: GearDynamics) -> None:
    # constant speed and torque read the STE and both flanks' TVMS from the half-step grid with per-period
    # mass factors; a (tiny) speed and torque ramp forms them per stage on the fly: same motion, impacts and
    # contact-event splits included (12000 rpm, 10 N m: the teeth separate)
    x0 = tvms_model.static_state(10.0)
    kw = dict(n_periods=12, n_transient=0, phase0=0.3, trajectory_every=1)
    grid = tvms_model.integrate(x0, speed_rpm=12000.0, torque_nm=10.0, **kw)
    ramp = tvms_model.integrate(
        x0, speed_rpm=[12000.0, 12000.0 * (1 + 1e-14)], torque_nm=[10.0, 10.0 * (1 + 1e-14)], **kw
    )
    assert grid.contact_loss_share > 0.05  # the event path is exercised
    scale = np.ptp(grid.trajectory[:, 4])
    np.testing.assert_allclose(grid.trajectory[:, 4], ramp.trajectory[:, 4], rtol=0, atol=1e-10 * scale)
    assert grid.final_time_s == pytest.approx(ramp.final_time_s, rel=1e-12)


def test_report_lists_the_derived_quantities(tvms_model: GearDynamics) -> None:
    rep = tvms_model.report(100.0)
    p = tvms_model.params
    assert rep["pinion_teeth"] == 25
    assert rep["equivalent_mass_kg"] == pytest.approx(masses(p)[4], rel=1e-12)
    m, k, _ = linear_matrices(p, rep["mean_mesh_stiffness_n_per_m"])
    expected = np.sqrt(scipy.linalg.eigh(k, m, eigvals_only=True)) / (2 * math.pi)
    np.testing.assert_allclose(rep["natural_frequencies_hz"], expected, rtol=1e-9)
    assert rep["static_dte_m"] == pytest.approx(tvms_model.static_state(100.0)[4])
    assert "GearDynamics(z_p=25" in repr(tvms_model)


def test_hermite_crossing_is_a_root_of_the_cubic_in_its_bracket() -> None:
    """The event locator returns a real root in [0, 1] of the cubic Hermite interpolant (roots by numpy's
    companion-matrix eigenvalues), for random data with a sign change, flat ends and a root at an end."""
    from ecvt_gym.dynamics.kernels import hermite_crossing

    rng = np.random.default_rng(7)
    cases = [(1.0, -1.0, 0.0, 0.0), (0.0, -2.0, 1.0, 1.0), (3e-7, -1e-7, -4e-7, 9e-7)]
    cases.append((-1.0, 1e-300, 5.0, -5.0))
    for _ in range(300):
        g0, g1 = rng.uniform(1e-9, 1e-5, 2) * np.array([1.0, -1.0]) * rng.choice([-1.0, 1.0])
        m0, m1 = rng.normal(0.0, 3e-5, 2)
        cases.append((float(g0), float(g1), float(m0), float(m1)))
    for g0, g1, m0, m1 in cases:
        coeffs = [2.0 * (g0 - g1) + m0 + m1, 3.0 * (g1 - g0) - 2.0 * m0 - m1, m0, g0]  # highest power first
        theta = hermite_crossing(g0, g1, m0, m1)
        assert 0.0 <= theta <= 1.0
        value = np.polyval(coeffs, theta)
        scale = max(abs(g0), abs(g1), abs(m0), abs(m1))
        assert abs(value) <= 1e-12 * scale
        roots = np.roots(np.trim_zeros(coeffs, "f")) if any(coeffs) else np.array([])
        real = roots[np.abs(roots.imag) <= 1e-9].real
        if real.size and g0 != 0.0:
            assert np.min(np.abs(real - theta)) <= 1e-6


def test_kernel_helpers_without_a_python_entry_are_called_only_from_kernels() -> None:
    """A ``HELPER`` kernel (ecvt_gym/_jit.py: no CPython wrapper) would crash the interpreter if Python called
    it: every one is found, and no Python source outside the kernel files calls it."""
    import importlib
    import re
    from pathlib import Path

    from numba.core.registry import CPUDispatcher

    kernel_modules = [
        "ecvt_gym.dynamics.kernels.force_law",
        "ecvt_gym.dynamics.kernels.stages",
        "ecvt_gym.dynamics.kernels.step",
        "ecvt_gym.dynamics.kernels.stretch",
        "ecvt_gym.dynamics.kernels.variational",
        "ecvt_gym.dynamics.kernels.batch",
        "ecvt_gym.dynamics.kernels.reduce",
        "ecvt_gym.dynamics.kernels.period",
        "ecvt_gym.envs._window_kernel",
        "ecvt_gym.drivetrain._kernels",
    ]
    helpers: set[str] = set()
    kernel_files = set()
    for name in kernel_modules:
        module = importlib.import_module(name)
        kernel_files.add(Path(module.__file__).resolve())
        for attr, obj in vars(module).items():
            if isinstance(obj, CPUDispatcher) and obj.targetoptions.get("no_cpython_wrapper"):
                helpers.add(attr)
    assert {"split_event_step", "tabulate_period_stages", "_state_status"} <= helpers
    assert not helpers & {
        "mesh_force",
        "contact_force",
        "integrate_stretch",
        "hermite_crossing",
        "ramp_value",
    }
    repo = Path(__file__).resolve().parents[1]
    calls = re.compile(r"\b(" + "|".join(sorted(helpers)) + r")\s*\(")
    for folder in ("ecvt_gym", "agents", "benchmarks", "examples", "tests"):
        for path in (repo / folder).rglob("*.py"):
            if path.resolve() in kernel_files or path.resolve() == Path(__file__).resolve():
                continue
            text = path.read_text(encoding="utf-8")
            found = [m.group(1) for m in calls.finditer(text) if not text[: m.start()].endswith("def ")]
            assert not found, f"{path}: calls the kernel-only helper(s) {sorted(set(found))} from Python"
