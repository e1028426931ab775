"""Variational Jacobian, the single-DOF oscillator on the core, shooting and Floquet multipliers.

Physics against independent numbers: the map's Jacobian against central differences of the map (in contact
and through impacts with the contact-only damping whose force jumps at the events, so the saltation matrix
matters), the single-DOF mapping against a DOP853 integration of the nondimensional equation, the linear
branch's orbit against the harmonic response of the linear oscillator, its multipliers against
``exp(-zeta omega_n T)`` and the twin-trajectory Lyapunov exponent of ``GearDynamics.integrate``.
"""

from __future__ import annotations

import numpy as np
import pytest
from _runs import integrate_from_static  # tests/ is on sys.path
from scipy.integrate import solve_ivp

from ecvt_gym.analysis.orbits import ShootingError, find_periodic_orbit, map_jacobian_fd
from ecvt_gym.dynamics import GearDynamics
from ecvt_gym.dynamics.single_dof import BACKLASH_M, SingleDofBacklash
from ecvt_gym.dynamics.tangent import state_scales, tangent_map


@pytest.fixture(scope="module")
def gear() -> GearDynamics:
    return GearDynamics()


@pytest.fixture(scope="module")
def oscillator() -> SingleDofBacklash:
    return SingleDofBacklash(damping_ratio=0.05, mean_force=0.1, alternating_force=0.05)


def _scaled(jac: np.ndarray, scale: np.ndarray) -> np.ndarray:
    return jac * scale[None, :] / scale[:, None]


def _on_attractor(model, speed, torque, n_transient=60):
    r = integrate_from_static(model, speed, torque, n_periods=1, n_transient=n_transient)
    return r.final_state, r.final_phase


@pytest.mark.parametrize(("speed", "torque", "impacts"), [(6000.0, 100.0, False), (12000.0, 10.0, True)])
def test_tangent_map_state_path_is_the_stretch_kernel(gear, speed, torque, impacts):
    s, ph = _on_attractor(gear, speed, torque)
    tan = tangent_map(gear, s, speed, torque, n_periods=3, phase0=ph)
    ref = gear.integrate(s, speed_rpm=speed, torque_nm=torque, n_periods=3, n_transient=0, phase0=ph)
    np.testing.assert_array_equal(tan.poincare_states, ref.poincare_states)
    assert (tan.n_events > 0) == impacts


@pytest.mark.parametrize(("speed", "torque", "rtol"), [(6000.0, 100.0, 1e-7), (12000.0, 10.0, 2e-4)])
def test_variational_jacobian_matches_finite_differences(gear, speed, torque, rtol):
    s, ph = _on_attractor(gear, speed, torque)
    tan = tangent_map(gear, s, speed, torque, n_periods=2, phase0=ph)
    fd = map_jacobian_fd(gear, s, speed, torque, n_periods=2, phase0=ph)
    sc = state_scales(gear, speed)
    a, b = _scaled(tan.columns, sc), _scaled(fd, sc)
    assert np.max(np.abs(a - b)) <= rtol * np.max(np.abs(b))
    if torque == 10.0:
        # without the saltation the Jacobian through the impacts is wrong by far more than that
        assert tan.n_events >= 2


def test_single_dof_jacobian_through_impacts(oscillator):
    osc = oscillator.replace(alternating_force=0.3, damping_in_separation=False)
    m = osc.model
    speed, torque = osc.speed_rpm(1.1), osc.torque_nm()
    s = osc.state(0.5, 0.2, 1.1)
    tan = tangent_map(m, s, speed, torque, n_periods=2)
    assert tan.n_events >= 2
    fd = map_jacobian_fd(m, s, speed, torque, n_periods=2)
    sc = state_scales(m, speed)
    sel = [4, 9]  # the mesh coordinate and its rate: the bearing entries are ~1e-20
    a, b = _scaled(tan.columns, sc)[np.ix_(sel, sel)], _scaled(fd, sc)[np.ix_(sel, sel)]
    assert np.max(np.abs(a - b)) <= 1e-4 * np.max(np.abs(b))


@pytest.mark.parametrize("kappa", [0.0, 0.2])
def test_single_dof_mapping_matches_the_nondimensional_equation(oscillator, kappa):
    osc = oscillator.replace(alternating_force=0.2, stiffness_variation=kappa)
    omega, n = 0.9, 20
    res = osc.model.integrate(
        osc.state(1.1, 0.0, omega),
        speed_rpm=osc.speed_rpm(omega),
        torque_nm=osc.torque_nm(),
        n_periods=n,
        n_transient=0,
    )
    assert res.contact_loss_share > 0.1  # impacts on the way
    nd = osc.nondimensional(res.poincare_states, np.arange(1, n + 1), omega)
    z, fm, fa = osc.damping_ratio, osc.mean_force, osc.alternating_force

    def rhs(t, y):
        x, v = y
        dead = x - min(max(x, -1.0), 1.0)
        return [
            v,
            -2 * z * v - (1 + kappa * np.cos(omega * t)) * dead + fm + fa * omega**2 * np.cos(omega * t),
        ]

    period = 2 * np.pi / omega
    sol = solve_ivp(
        rhs,
        (0, n * period),
        [1.1, 0.0],
        method="DOP853",
        rtol=1e-11,
        atol=1e-12,
        t_eval=period * np.arange(1, n + 1),
        max_step=period / 400,
    )
    np.testing.assert_allclose(nd[:, 0], sol.y[0], atol=1e-4)
    np.testing.assert_allclose(nd[:, 1], sol.y[1], atol=1e-4)


def test_linear_branch_orbit_and_multipliers(oscillator):
    osc, omega = oscillator, 0.5
    m = osc.model
    orbit = find_periodic_orbit(m, osc.speed_rpm(omega), osc.torque_nm())
    amplitude = float(osc.linear_amplitude(omega))
    # x oscillates about 1 + F_m with the harmonic amplitude; its minimum is F_m - A above the backlash
    assert orbit.contact_loss_margin_m / BACKLASH_M == pytest.approx(osc.mean_force - amplitude, abs=2e-5)
    assert orbit.stable and orbit.contact_pattern["apart_share"] == 0.0
    # a linear damped oscillator: |mu| = exp(-zeta omega_n T) for the complex pair
    period = 2 * np.pi / (omega * osc.natural_frequency_rad_s)
    expected = np.exp(-osc.damping_ratio * osc.natural_frequency_rad_s * period)
    assert np.abs(orbit.multipliers[:2]) == pytest.approx([expected, expected], rel=1e-5)
    assert np.all(np.abs(orbit.multipliers) < 1.0)


@pytest.mark.parametrize(("speed", "torque"), [(6000.0, 100.0), (9000.0, 10.0)])
def test_stable_orbit_multiplier_matches_the_lyapunov_exponent(gear, speed, torque):
    orbit = find_periodic_orbit(gear, speed, torque)
    assert orbit.stable and orbit.residual < 1e-10
    twin = gear.integrate(
        orbit.state, speed_rpm=speed, torque_nm=torque, n_periods=400, n_transient=0, lyapunov=True
    )
    assert orbit.lyapunov_per_s == pytest.approx(twin.lyapunov_per_s, rel=0.05)


def test_finite_difference_newton_finds_the_same_orbit(gear):
    a = find_periodic_orbit(gear, 12000.0, 10.0)
    b = find_periodic_orbit(gear, 12000.0, 10.0, jacobian="finite_difference")
    sc = state_scales(gear, 12000.0)
    assert np.max(np.abs(a.state - b.state) / sc) < 1e-8
    assert not a.stable  # the 1T orbit there is a saddle: the sweep sees another attractor
    assert a.contact_pattern["events_per_orbit"] == 2


def test_bad_inputs_are_refused(gear, oscillator):
    with pytest.raises(ValueError, match="period"):
        find_periodic_orbit(gear, 6000.0, 100.0, period=0)
    with pytest.raises(ValueError, match="jacobian"):
        find_periodic_orbit(gear, 6000.0, 100.0, jacobian="exact")
    with pytest.raises(ValueError, match="damping_ratio"):
        SingleDofBacklash(damping_ratio=2.0)
    with pytest.raises(ValueError, match="stiffness_variation"):
        oscillator.replace(stiffness_variation=0.95)
    with pytest.raises(ValueError, match="speed_rpm"):
        tangent_map(gear, gear.static_state(10.0), -5.0, 10.0)
    with pytest.raises(ShootingError):
        find_periodic_orbit(gear, 12000.0, 10.0, initial_state=gear.static_state(10.0), max_iterations=1)


def test_tabulated_stiffness_is_read_as_documented():
    from ecvt_gym.dynamics.stiffness_table import tabulated_stiffness

    k0 = 3.0e8
    pair = tabulated_stiffness(
        lambda ph, t: k0 * (1.0 + 0.1 * np.cos(2 * np.pi * ph)) * (t / 10.0) ** 0.1,
        n_phase=64,
        torques_nm=[10.0, 100.0],
    )
    model = GearDynamics(stiffness=pair)
    # phase mean of each row, and linear in ln|T| between the rows
    assert model.mean_mesh_stiffness_n_per_m(10.0) == pytest.approx(k0, rel=1e-12)
    assert model.mean_mesh_stiffness_n_per_m(100.0) == pytest.approx(k0 * 10**0.1, rel=1e-12)
    assert model.mean_mesh_stiffness_n_per_m(np.sqrt(1000.0)) == pytest.approx(
        k0 * (1 + 10**0.1) / 2, rel=1e-12
    )
    # the quasi-static DTE follows 1/k(phase): the stiffest phase (0) has the smallest deflection at 10 N m
    dte = model.quasi_static_dte_m(10.0, [0.0, 0.25, 0.5])
    f_n = 10.0 / (model.base_radius_pinion_m * np.cos(model.base_helix_angle_rad))
    e = model.params.ste_amplitude_m * np.sin(2 * np.pi * np.array([0.0, 0.25, 0.5]))
    k = k0 * (1 + 0.1 * np.cos(2 * np.pi * np.array([0.0, 0.25, 0.5])))
    np.testing.assert_allclose(
        np.diff(dte), np.diff((f_n / k + e) / np.cos(model.base_helix_angle_rad)), rtol=1e-9
    )
    with pytest.raises(ValueError, match="stiffness must be finite and > 0"):
        tabulated_stiffness(np.array([1e8, -1.0]))
    with pytest.raises(ValueError, match="row"):
        tabulated_stiffness(np.ones((2, 4)) * 1e8)
    with pytest.raises(ValueError, match="torques_nm"):
        tabulated_stiffness(lambda ph, t: 1e8, torques_nm=[10.0, 5.0])


def test_packed_parameters_follow_the_documented_formulas():
    """The packed vector's torque-dependent entries, recomputed with numpy from public quantities: the mesh
    damping at the mean |torque| of the breakpoints, the divergence bound at the largest |torque| on the
    smallest tabulated stiffness; and the phase-mean stiffness against numpy.interp on the table's rows."""
    from ecvt_gym.dynamics._layout import P_C_MESH, P_DIVERGENCE_BOUND
    from ecvt_gym.dynamics.stiffness_table import tabulated_stiffness

    k0 = 3.0e8
    pair = tabulated_stiffness(
        lambda ph, t: k0 * (1.0 + 0.2 * np.cos(2 * np.pi * ph)) * (t / 10.0) ** 0.1,
        n_phase=64,
        torques_nm=[10.0, 40.0, 100.0, 400.0],
    )
    model = GearDynamics(stiffness=pair)
    p = model.params
    rows = model.table_n_per_m.mean(axis=1)
    for t in (0.0, 3.0, 10.0, 25.0, 40.0, 99.0, 400.0, -170.0):
        lt = np.log(abs(t)) if t != 0.0 else model.ln_torque_grid[0]
        assert model.mean_mesh_stiffness_n_per_m(t) == np.interp(lt, model.ln_torque_grid, rows)
    torques = np.array([-30.0, 20.0, 250.0, 120.0])
    v = model.packed_parameters(torques)
    mean_abs = np.abs(torques).mean()
    k_mean = np.interp(np.log(mean_abs), model.ln_torque_grid, rows)
    cos_b = np.cos(model.base_helix_angle_rad)
    c_mesh = 2 * p.mesh_damping_ratio * np.sqrt(k_mean * model.equivalent_mass_kg) / cos_b
    assert v[P_C_MESH] == pytest.approx(c_mesh, rel=1e-13)
    assert model.mesh_damping_n_s_per_m(mean_abs) == pytest.approx(c_mesh, rel=1e-13)
    # hand statics at 250 N m on the softest tabulated stiffness (the softest phase of the lowest row)
    k_min = float(model.excitation.flank_table_n_per_m.min())
    assert k_min == pytest.approx(0.8 * k0, rel=1e-3)
    sin_b = np.sin(model.base_helix_angle_rad)
    f_n = 250.0 / (model.base_radius_pinion_m * cos_b)
    bearings = f_n * cos_b**2 * (
        1 / p.pinion_bearing_radial_stiffness_n_per_m + 1 / p.gear_bearing_radial_stiffness_n_per_m
    ) + f_n * sin_b**2 * (
        1 / p.pinion_bearing_axial_stiffness_n_per_m + 1 / p.gear_bearing_axial_stiffness_n_per_m
    )
    x_static = (p.half_backlash_m + f_n / k_min + bearings) / cos_b
    bound = 1e3 * (p.half_backlash_m + p.ste_amplitude_m + x_static + 1e-6)
    assert v[P_DIVERGENCE_BOUND] == pytest.approx(bound, rel=1e-12)
    # every other entry is the fixed vector's
    others = np.ones(v.size, dtype=bool)
    others[[P_C_MESH, P_DIVERGENCE_BOUND]] = False
    np.testing.assert_array_equal(v[others], model.packed_parameters(5.0)[others])
