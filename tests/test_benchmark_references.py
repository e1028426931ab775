"""The benchmark references integrate the same model as the Numba kernel (correctness only, never timed).

A speed ratio means something only if both sides compute the same thing: the plain-Python RK4, the scipy
right-hand side and the latency-floor kernels of ``benchmarks/`` are checked here against the production
kernel on short stretches, the specification right-hand side against the kernels' force law point by
point, and the linear floor against the exact solution of its linear ODE (matrix exponential).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm, solve

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # benchmarks/ is not an installed package

from benchmarks.latency_floor import (  # noqa: E402
    blended_row,
    linear_floor_stretch,
    needed_work_stretch,
)
from benchmarks.reference_models import (  # noqa: E402
    PythonGearModel,
    ScipyGearRHS,
    kernel_dte_samples,
    rhs_phase,
    solve_ivp_stretch,
)
from ecvt_gym.dynamics import GearDynamics  # noqa: E402
from ecvt_gym.dynamics import _layout as L  # noqa: E402
from ecvt_gym.dynamics.kernels.force_law import rhs_stage  # noqa: E402
from ecvt_gym.gear._mesh_stiffness_kernel import mesh_stiffness_interp  # noqa: E402

CONTACT = (6000.0, 100.0)  # permanent drive-flank contact
IMPACTS = (12000.0, 10.0)  # light load: the teeth separate and impact


@pytest.fixture(scope="module")
def model() -> GearDynamics:
    return GearDynamics()


def test_python_tvms_lookup_equals_kernel_lookup(model: GearDynamics) -> None:
    ref = PythonGearModel(model, 6000.0, 100.0)
    rng = np.random.default_rng(1)
    phases = np.concatenate([rng.uniform(-3.0, 3.0, 200), [0.0, 1.0, -1.0, 0.999999999]])
    grid_t = np.exp(model.ln_torque_grid)
    torques = np.concatenate([rng.uniform(0.0, 1.2 * grid_t[-1], 200), [0.0, grid_t[0], grid_t[-1], 1e6]])
    for phase, torque in zip(phases, torques[: phases.size], strict=True):
        for coast in (False, True):
            expected = mesh_stiffness_interp(model.table_n_per_m, model.ln_torque_grid, phase, torque, coast)
            got = ref.stiffness_n_per_m(float(phase), float(torque), coast)
            assert got == pytest.approx(expected, rel=1e-13)


@pytest.mark.parametrize("speed_torque", [CONTACT, IMPACTS])
def test_python_and_compiled_rhs_agree(model: GearDynamics, speed_torque: tuple[float, float]) -> None:
    speed, torque = speed_torque
    numba_rhs = ScipyGearRHS(model, speed, torque, n_periods=10, rhs="numba")
    python_rhs = ScipyGearRHS(model, speed, torque, n_periods=10, rhs="python")
    x_static = model.static_state(torque)
    rng = np.random.default_rng(2)
    for _ in range(50):
        y = np.append(x_static * (1.0 + 0.5 * rng.standard_normal(L.N_STATE)), 0.0)
        y[5 : L.N_STATE] = rng.standard_normal(5) * 0.05  # velocities (m/s)
        y[L.S_X] += rng.uniform(-2.0, 2.0) * model.params.half_backlash_m  # every contact zone
        phase = rng.uniform(0.0, 10.0)
        a = numba_rhs(phase, y)
        b = python_rhs(phase, y)
        scale = np.maximum(np.abs(a), 1e-12 * np.max(np.abs(a[5 : L.N_STATE])))
        assert np.all(np.abs(a - b) <= 1e-11 * scale + 1e-300)


@pytest.mark.parametrize("zone_lock", [L.ZONE_AUTO, L.ZONE_DRIVE, L.ZONE_APART, L.ZONE_BACK])
def test_specification_rhs_equals_the_kernels_force_law(model: GearDynamics, zone_lock: int) -> None:
    """The benchmarks' right-hand side (every input evaluated at the phase) and the kernels' one force law
    (inputs given as a stage block) give the same derivatives, in every contact zone and zone lock."""
    speeds = np.array([5000.0, 11000.0])
    torques = np.array([80.0, -40.0])  # the ramp crosses zero: both flanks, the whole torque grid
    p = model.packed_parameters(torques)
    table, grid = model.table_n_per_m, model.ln_torque_grid
    rng = np.random.default_rng(3)
    x_static = model.static_state(80.0)
    for _ in range(60):
        s = x_static * (1.0 + 0.5 * rng.standard_normal(L.N_STATE))
        s[5 : L.N_STATE] = rng.standard_normal(5) * 0.05  # velocities (m/s)
        s[L.S_X] += rng.uniform(-2.0, 2.0) * model.params.half_backlash_m  # every contact zone
        phase = rng.uniform(0.0, 10.0)
        fraction = rng.uniform(0.0, 1.0)
        ste_m = rng.uniform(-1.0, 1.0) * 2e-6
        ste_rate = rng.uniform(-1.0, 1.0) * 1e-5  # de/dphase (m per cycle)
        spec = np.empty(L.N_STATE)
        dt_dphase_spec = rhs_phase(
            s, phase, fraction, p, table, grid, speeds, torques, zone_lock, ste_m, ste_rate, spec
        )
        # the stage block of the same point, formed here from the ramps and the table
        speed = speeds[0] + fraction * (speeds[1] - speeds[0])
        torque = torques[0] + fraction * (torques[1] - torques[0])
        f_mesh = p[L.P_TEETH_P] * speed / 60.0
        dt_dphase = 1.0 / f_mesh
        k_drive = mesh_stiffness_interp(table, grid, phase, abs(torque), False)
        k_coast = mesh_stiffness_interp(table, grid, phase, abs(torque), True)
        q_p, q_g, q_e = (dt_dphase / p[i] for i in (L.P_MASS_P, L.P_MASS_G, L.P_MASS_E))
        force_x = torque / p[L.P_BASE_RADIUS_P]
        stage = np.full(2 * L.N_STAGE_VALUES, np.nan)  # the block at offset N_STAGE_VALUES, NaN around it
        block = {
            L.STAGE_STE: ste_m,
            L.STAGE_STE_RATE: ste_rate * f_mesh,
            L.STAGE_K_DRIVE: k_drive,
            L.STAGE_K_COAST: k_coast,
            L.STAGE_DT_DPHASE: dt_dphase,
            L.STAGE_Q_P: q_p,
            L.STAGE_Q_G: q_g,
            L.STAGE_Q_E: q_e,
            L.STAGE_FORCE_X: force_x,
            L.STAGE_HALF_BACKLASH: p[L.P_HALF_BACKLASH],
            L.STAGE_HALF_BACKLASH_RATE: 0.0,
        }
        for index, value in block.items():
            stage[L.N_STAGE_VALUES + index] = value
        kernel = np.empty(L.N_STATE)
        rhs_stage(s, stage, L.N_STAGE_VALUES, p, zone_lock, kernel)
        assert dt_dphase_spec == pytest.approx(dt_dphase, rel=1e-13)
        scale = np.max(np.abs(spec[5 : L.N_STATE]))
        assert np.max(np.abs(kernel[5 : L.N_STATE] - spec[5 : L.N_STATE])) <= 1e-12 * scale
        assert np.allclose(kernel[:5], spec[:5], rtol=1e-13, atol=0.0)


@pytest.mark.parametrize(("speed_torque", "n_periods"), [(CONTACT, 3), (IMPACTS, 20)])
def test_python_rk4_follows_kernel(
    model: GearDynamics, speed_torque: tuple[float, float], n_periods: int
) -> None:
    speed, torque = speed_torque
    x0 = model.static_state(torque)
    n_steps = model.steps_for_speed(speed)
    _, dte_kernel = kernel_dte_samples(model, x0, speed, torque, n_periods, n_steps)
    ref = PythonGearModel(model, speed, torque).integrate(x0, n_periods, n_steps)
    assert ref.n_rk4_steps == n_periods * n_steps
    if speed_torque == IMPACTS:
        assert ref.n_event_splits > 0  # the stretch exercises the contact-event split
    # same arithmetic up to the order of a few operations: round-off level
    assert np.max(np.abs(ref.dte_m - dte_kernel)) <= 1e-9 * np.ptp(dte_kernel)
    final = model.integrate(x0, speed, torque, n_periods=n_periods, n_transient=0, steps_per_period=n_steps)
    assert ref.final_time_s == pytest.approx(final.final_time_s, rel=1e-12)
    assert ref.final_time_s == pytest.approx(n_periods * 60.0 / (model.pinion_teeth * speed), rel=1e-12)


def test_solve_ivp_converges_to_kernel(model: GearDynamics) -> None:
    """An independent integrator (adaptive DOP853) on the same RHS lands on the refined RK4 solution."""
    speed, torque = CONTACT
    x0 = model.static_state(torque)
    n_steps = model.steps_for_speed(speed)
    n_periods = 2
    phases, dte_fine = kernel_dte_samples(model, x0, speed, torque, n_periods, 8 * n_steps, 8)
    sol = solve_ivp_stretch(model, x0, speed, torque, n_periods, phases, "DOP853", 1e-10, 1e-16)
    assert sol.success
    assert sol.dte_m.shape == dte_fine.shape
    assert np.max(np.abs(sol.dte_m - dte_fine)) <= 1e-5 * np.ptp(dte_fine)
    assert sol.final_time_s == pytest.approx(n_periods * 60.0 / (model.pinion_teeth * speed), rel=1e-9)


def test_linear_floor_matches_matrix_exponential(model: GearDynamics) -> None:
    """The floor kernel is RK4 of M q'' + C q' + K q = f: compare with the exact solution via expm."""
    speed, torque = CONTACT
    k_mesh = model.mean_mesh_stiffness_n_per_m(torque)
    p = model.packed_parameters(torque)
    g = model.mesh_direction()
    m = np.diag(model.mass_matrix())
    k = model.stiffness_matrix(k_mesh)
    c = np.diag([p[L.P_C_Y_P], p[L.P_C_Z_P], p[L.P_C_Y_G], p[L.P_C_Z_G], 0.0]) + p[L.P_C_MESH] * np.outer(
        g, g
    )
    f = k_mesh * p[L.P_HALF_BACKLASH] * g
    f[4] += torque / p[L.P_BASE_RADIUS_P]
    a = np.zeros((2 * 5, 2 * 5))
    a[:5, 5:] = np.eye(5)
    a[5:, :5] = -k / m[:, None]
    a[5:, 5:] = -c / m[:, None]
    forcing = np.concatenate([np.zeros(5), f / m])
    z_ss = -solve(a, forcing)
    z0 = model.static_state(torque) * 1.5  # away from equilibrium: a free vibration to follow
    n_periods = 3
    t_end = n_periods * 60.0 / (p[L.P_TEETH_P] * speed)
    exact = z_ss + expm(a * t_end) @ (z0 - z_ss)
    n_steps = model.steps_for_speed(speed)
    errors = []
    for refine in (1, 2):
        got = linear_floor_stretch(model, z0, speed, torque, k_mesh, n_periods, refine * n_steps)
        errors.append(np.max(np.abs(got[:5] - exact[:5])))
    scale = np.max(np.abs(z0[:5]))
    assert errors[0] <= 1e-5 * scale
    # classical RK4 on a smooth linear ODE: halving the step divides the error by 2^4
    assert 12.0 <= errors[0] / errors[1] <= 20.0


@pytest.mark.parametrize("tabulated", [False, True])
def test_floor_kernels_follow_production_in_contact(model: GearDynamics, tabulated: bool) -> None:
    speed, torque = CONTACT
    x0 = model.static_state(torque)
    n_steps = model.steps_for_speed(speed)
    n_periods = 5
    _, dte_kernel = kernel_dte_samples(model, x0, speed, torque, n_periods, n_steps)
    _, dte, zone_changes = needed_work_stretch(
        model, x0, speed, torque, n_periods, n_steps, tabulated=tabulated
    )
    assert zone_changes == 0
    assert np.max(np.abs(dte - dte_kernel)) <= 1e-9 * np.ptp(dte_kernel)


def test_blended_row_is_the_kernel_lookup(model: GearDynamics) -> None:
    torque = 37.0
    row = blended_row(model, torque)
    n_phase = model.table_n_per_m.shape[1]
    assert row.shape == (n_phase + 1,) and row[-1] == row[0]
    for j in (0, 7, n_phase - 1):
        expected = mesh_stiffness_interp(
            model.table_n_per_m, model.ln_torque_grid, j / n_phase, torque, False
        )
        assert row[j] == pytest.approx(expected, rel=1e-13)


def test_reference_inputs_are_validated(model: GearDynamics) -> None:
    x0 = model.static_state(100.0)
    with pytest.raises(ValueError, match="method"):
        solve_ivp_stretch(model, x0, 6000.0, 100.0, 1, np.array([0.5]), method="Euler")
    with pytest.raises(ValueError, match="steps_per_period"):
        PythonGearModel(model, 6000.0, 100.0).integrate(x0, 1, 2)
    with pytest.raises(ValueError, match="speed_rpm"):
        PythonGearModel(model, -1.0, 100.0)
    with pytest.raises(ValueError, match="rhs"):
        ScipyGearRHS(model, 6000.0, 100.0, 1, rhs="fortran")
    with pytest.raises(ValueError, match="state"):
        solve_ivp_stretch(model, x0[:5], 6000.0, 100.0, 1, np.array([0.5]))
    assert math.isfinite(PythonGearModel(model, 6000.0, 100.0).integrate(x0, 1, 8).final_time_s)
