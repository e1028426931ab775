"""The state and its Jacobian through the RK4 steps: variational equations with saltation at contact events.

For shooting, Floquet stability, continuation and the Lyapunov spectrum (MODEL.md section 9) the kernel
below integrates, beside the state ``s``, the fundamental matrix ``Phi = ds(phase)/ds(phase0)`` over whole
mesh periods at a constant speed and torque (the stroboscopic map and its Jacobian).

**Inside a contact zone the flow is linear** (the force law of :mod:`.force_law` is affine in the state for
a fixed zone), so its Jacobian ``A`` depends only on the zone and on the stage inputs.  :func:`tangent_rhs`
applies ``A`` to one column; the RK4 stages of the columns use the zones of the state's own stages, so on an
unsplit step the column update is the exact derivative of the discrete RK4 map.

**At a contact event** (a step split by :func:`.step.split_event_step`: ``delta`` crosses ``+-b``) the
columns are carried by the two zone-locked sub-steps and, between them, multiplied by the saltation matrix
``S = I + (f+ - f-) g^T / (g . f- - de/dphase)`` with ``f-`` and ``f+`` the two zones' vector fields at the
event state, ``g`` the gradient of ``delta`` (``d delta / ds``) and ``-de/dphase`` the explicit phase
dependence of the switching surface (the STE).  ``det S`` is the ratio of the crossing rates of ``delta``
after and before the event, summed as ``ln|det S|`` for the Lyapunov sum rule.  The event fraction comes
from the same Hermite crossing as the state path; the state path of this kernel is the arithmetic of
:func:`.stretch.integrate_stretch` (the stretch kernel's Poincare states are reproduced to rounding).

**Re-orthonormalisation** (``orthonormalise``): at the end of every mesh period the columns are
QR-factorised by modified Gram-Schmidt in the scaled coordinates the caller chooses (``scale``), ``ln|R_ii|``
summed, and ``Q`` kept: the Lyapunov spectrum.  Without it ``Phi`` is the plain Jacobian of the map.

Only constant speed and torque (a periodic forcing) are handled here: the map is then exactly periodic.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..._jit import HELPER, KERNEL
from .. import _layout as L
from .force_law import contact_zone, mesh_deflection, rhs_stage
from .stages import (
    blend_torque_row,
    set_period_values,
    stage_constants,
    stage_inputs_constant,
    tabulate_ste_grid,
    tabulate_stiffness_grid,
)
from .step import event_crossing, split_stage_blocks


@njit(**HELPER)
def zone_mesh_terms(stage, o, p, zone):
    """Mesh stiffness and damping (N/m, N s/m) that act in ``zone`` at stage block ``stage[o]``."""
    if zone == L.ZONE_DRIVE:
        return stage[o + L.STAGE_K_DRIVE], p[L.P_C_MESH]
    if zone == L.ZONE_BACK:
        return stage[o + L.STAGE_K_COAST], p[L.P_C_MESH]
    return 0.0, p[L.P_C_MESH] * p[L.P_GAP_DAMPING]


@njit(**HELPER)
def tangent_rhs(u, stage, o, p, zone, du):
    """The linearised right-hand side ``du = A u`` (per mesh cycle) in ``zone`` at stage block ``stage[o]``.

    ``A`` is the Jacobian of :func:`.force_law.rhs_stage` with the force law of ``zone`` (``ZONE_DRIVE``,
    ``ZONE_APART`` or ``ZONE_BACK``): the mesh force varies by ``k g.u_q + c g.u_v`` (``g`` the mesh
    direction, ``k`` the zone's stiffness, ``c`` its damping).
    """
    k_mesh, c_mesh = zone_mesh_terms(stage, o, p, zone)
    cb = p[L.P_COS_BETA_B]
    sb = p[L.P_SIN_BETA_B]
    dt_dphase = stage[o + L.STAGE_DT_DPHASE]
    q_p = stage[o + L.STAGE_Q_P]
    q_g = stage[o + L.STAGE_Q_G]
    q_e = stage[o + L.STAGE_Q_E]
    g_q = (u[L.S_X] + u[L.S_Z_P] - u[L.S_Z_G]) * cb + (u[L.S_Y_P] - u[L.S_Y_G]) * sb
    g_v = (u[L.S_V_X] + u[L.S_V_Z_P] - u[L.S_V_Z_G]) * cb + (u[L.S_V_Y_P] - u[L.S_V_Y_G]) * sb
    f = k_mesh * g_q + c_mesh * g_v
    du[L.S_Y_P] = u[L.S_V_Y_P] * dt_dphase
    du[L.S_Z_P] = u[L.S_V_Z_P] * dt_dphase
    du[L.S_Y_G] = u[L.S_V_Y_G] * dt_dphase
    du[L.S_Z_G] = u[L.S_V_Z_G] * dt_dphase
    du[L.S_X] = u[L.S_V_X] * dt_dphase
    du[L.S_V_Y_P] = (-f * sb - p[L.P_C_Y_P] * u[L.S_V_Y_P] - p[L.P_K_Y_P] * u[L.S_Y_P]) * q_p
    du[L.S_V_Z_P] = (-f * cb - p[L.P_C_Z_P] * u[L.S_V_Z_P] - p[L.P_K_Z_P] * u[L.S_Z_P]) * q_p
    du[L.S_V_Y_G] = (f * sb - p[L.P_C_Y_G] * u[L.S_V_Y_G] - p[L.P_K_Y_G] * u[L.S_Y_G]) * q_g
    du[L.S_V_Z_G] = (f * cb - p[L.P_C_Z_G] * u[L.S_V_Z_G] - p[L.P_K_Z_G] * u[L.S_Z_G]) * q_g
    du[L.S_V_X] = -f * cb * q_e


@njit(**HELPER)
def tangent_trace(stage, o, p, zone):
    """Trace of the Jacobian ``A`` (per mesh cycle) in ``zone`` at stage block ``stage[o]``."""
    _, c_mesh = zone_mesh_terms(stage, o, p, zone)
    cb = p[L.P_COS_BETA_B]
    sb = p[L.P_SIN_BETA_B]
    q_p = stage[o + L.STAGE_Q_P]
    q_g = stage[o + L.STAGE_Q_G]
    q_e = stage[o + L.STAGE_Q_E]
    return -(
        (p[L.P_C_Y_P] + c_mesh * sb * sb) * q_p
        + (p[L.P_C_Z_P] + c_mesh * cb * cb) * q_p
        + (p[L.P_C_Y_G] + c_mesh * sb * sb) * q_g
        + (p[L.P_C_Z_G] + c_mesh * cb * cb) * q_g
        + c_mesh * cb * cb * q_e
    )


@njit(**HELPER)
def rk4_tangent_step(s, phi, h, stage, o0, p, zone_lock, work):
    """One RK4 step of the state (the arithmetic of :func:`.step.rk4_step_stages`) and of the columns of
    ``phi`` (N_STATE, N_STATE), each stage's tangent in the zone of that stage's state (or ``zone_lock``).

    :return: the integral of the Jacobian's trace over the step (Simpson's rule on the stage traces,
        dimensionless: a phase integral of a rate per cycle).
    """
    k1, k2, k3, k4, tmp, z1, z2, z3, z4, ut, zones = work
    cb = p[L.P_COS_BETA_B]
    sb = p[L.P_SIN_BETA_B]
    half = 0.5 * h
    o1 = o0 + L.N_STAGE_VALUES
    o2 = o0 + 2 * L.N_STAGE_VALUES
    # state stages exactly as rk4_step_stages, recording each stage state's zone
    auto = zone_lock == L.ZONE_AUTO
    b0 = stage[o0 + L.STAGE_HALF_BACKLASH]
    b1 = stage[o1 + L.STAGE_HALF_BACKLASH]
    b2 = stage[o2 + L.STAGE_HALF_BACKLASH]
    zones[0] = contact_zone(mesh_deflection(s, stage[o0 + L.STAGE_STE], cb, sb), b0) if auto else zone_lock
    rhs_stage(s, stage, o0, p, zone_lock, k1)
    for i in range(L.N_STATE):
        tmp[i] = s[i] + half * k1[i]
    zones[1] = contact_zone(mesh_deflection(tmp, stage[o1 + L.STAGE_STE], cb, sb), b1) if auto else zone_lock
    rhs_stage(tmp, stage, o1, p, zone_lock, k2)
    for i in range(L.N_STATE):
        tmp[i] = s[i] + half * k2[i]
    zones[2] = contact_zone(mesh_deflection(tmp, stage[o1 + L.STAGE_STE], cb, sb), b1) if auto else zone_lock
    rhs_stage(tmp, stage, o1, p, zone_lock, k3)
    for i in range(L.N_STATE):
        tmp[i] = s[i] + h * k3[i]
    zones[3] = contact_zone(mesh_deflection(tmp, stage[o2 + L.STAGE_STE], cb, sb), b2) if auto else zone_lock
    rhs_stage(tmp, stage, o2, p, zone_lock, k4)
    sixth = h / 6.0
    for i in range(L.N_STATE):
        s[i] += sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    # the columns, stage by stage in the same zones
    for c in range(L.N_STATE):
        for i in range(L.N_STATE):
            ut[i] = phi[i, c]
        tangent_rhs(ut, stage, o0, p, zones[0], z1)
        for i in range(L.N_STATE):
            tmp[i] = ut[i] + half * z1[i]
        tangent_rhs(tmp, stage, o1, p, zones[1], z2)
        for i in range(L.N_STATE):
            tmp[i] = ut[i] + half * z2[i]
        tangent_rhs(tmp, stage, o1, p, zones[2], z3)
        for i in range(L.N_STATE):
            tmp[i] = ut[i] + h * z3[i]
        tangent_rhs(tmp, stage, o2, p, zones[3], z4)
        for i in range(L.N_STATE):
            phi[i, c] = ut[i] + sixth * (z1[i] + 2.0 * z2[i] + 2.0 * z3[i] + z4[i])
    return sixth * (
        tangent_trace(stage, o0, p, zones[0])
        + 2.0 * tangent_trace(stage, o1, p, zones[1])
        + 2.0 * tangent_trace(stage, o1, p, zones[2])
        + tangent_trace(stage, o2, p, zones[3])
    )


@njit(**HELPER)
def apply_saltation(s, phi, stage, o, p, zone_before, zone_after, work):
    """Multiply ``phi`` by the saltation matrix of a crossing from ``zone_before`` to ``zone_after`` at the
    event state ``s`` (stage block ``stage[o]`` at the event phase); returns ``ln|det S|``.

    ``S = I + (f+ - f-) g^T / (g . f- - de/dphase -/+ db/dphase)`` for the event surface ``delta = +/- b``
    (the drive flank's or the coast flank's); ``f+ - f-`` is nonzero only in the velocity rows (the mesh
    force jumps, the positions do not), so ``S`` changes only those rows of ``phi``.
    """
    k1, k2, k3, k4, tmp, z1, z2, z3, z4, ut, zones = work
    cb = p[L.P_COS_BETA_B]
    sb = p[L.P_SIN_BETA_B]
    rhs_stage(s, stage, o, p, zone_before, z1)
    rhs_stage(s, stage, o, p, zone_after, z2)
    side = 1.0 if (zone_before == L.ZONE_DRIVE or zone_after == L.ZONE_DRIVE) else -1.0
    surface_rate_cycle = (stage[o + L.STAGE_STE_RATE] + side * stage[o + L.STAGE_HALF_BACKLASH_RATE]) * stage[
        o + L.STAGE_DT_DPHASE
    ]
    rate_before = mesh_deflection(z1, surface_rate_cycle, cb, sb)
    rate_after = mesh_deflection(z2, surface_rate_cycle, cb, sb)
    if rate_before == 0.0 or not math.isfinite(rate_before):
        return 0.0  # tangential (grazing) crossing: S is singular there, left as the identity
    for c in range(L.N_STATE):
        g_phi = (phi[L.S_X, c] + phi[L.S_Z_P, c] - phi[L.S_Z_G, c]) * cb + (
            phi[L.S_Y_P, c] - phi[L.S_Y_G, c]
        ) * sb
        w = g_phi / rate_before
        for i in range(L.N_DOF, L.N_STATE):
            phi[i, c] += (z2[i] - z1[i]) * w
    return math.log(abs(rate_after / rate_before)) if rate_after != 0.0 else -np.inf


@njit(**HELPER)
def tangent_event_step(s, phi, start, phi_start, h, stage, o0, phase, p, split_args, delta0, work, out_event):
    """A grid step whose contact zone changed, with its columns: the arithmetic of
    :func:`.step.split_event_step` for the state, the columns through the two zone-locked sub-steps and the
    saltation matrix at the event.

    :param out_event: float64 (3,) work: on return ``[trace integral, ln|det S|, 1.0 if split]``.
    :return: the mesh deflection at the step end.
    """
    split_stage = split_args[6]
    cb = p[L.P_COS_BETA_B]
    sb = p[L.P_SIN_BETA_B]
    o2 = o0 + 2 * L.N_STAGE_VALUES
    zone0 = contact_zone(delta0, stage[o0 + L.STAGE_HALF_BACKLASH])
    e1 = stage[o2 + L.STAGE_STE]
    for i in range(L.N_STATE):
        s[i] = start[i]
        for c in range(L.N_STATE):
            phi[i, c] = phi_start[i, c]
    trace = rk4_tangent_step(s, phi, h, stage, o0, p, zone0, work)
    k1 = work[0]
    delta1 = mesh_deflection(s, e1, cb, sb)
    zone1 = contact_zone(delta1, stage[o2 + L.STAGE_HALF_BACKLASH])
    out_event[0] = trace
    out_event[1] = 0.0
    out_event[2] = 0.0
    if zone1 == zone0 or not math.isfinite(delta1):
        return delta1
    # k1 holds the derivative at the step start (as in split_event_step)
    theta, zone_after = event_crossing(s, k1, delta0, delta1, zone0, zone1, stage, o0, h, p)
    h_a = theta * h
    h_b = h - h_a
    split_stage_blocks(stage, o0, phase, theta, h_a, h_b, 0.0, 0.0, p, split_args)
    for i in range(L.N_STATE):
        s[i] = start[i]
        for c in range(L.N_STATE):
            phi[i, c] = phi_start[i, c]
    trace = rk4_tangent_step(s, phi, h_a, split_stage, 0, p, zone0, work)
    log_det = apply_saltation(s, phi, split_stage, 2 * L.N_STAGE_VALUES, p, zone0, zone_after, work)
    trace += rk4_tangent_step(s, phi, h_b, split_stage, 2 * L.N_STAGE_VALUES, p, zone_after, work)
    out_event[0] = trace
    out_event[1] = log_det
    out_event[2] = 1.0
    return mesh_deflection(s, e1, cb, sb)


@njit(**HELPER)
def _orthonormalise(phi, scale, log_r):
    """Modified Gram-Schmidt on the columns of ``phi`` in the coordinates ``phi / scale`` (row-wise);
    ``ln R_ii`` added to ``log_r``, the orthonormal columns (scaled back) left in ``phi``."""
    n = phi.shape[0]
    for c in range(n):
        for i in range(n):
            phi[i, c] /= scale[i]
    for c in range(n):
        for d in range(c):
            dot = 0.0
            for i in range(n):
                dot += phi[i, d] * phi[i, c]
            for i in range(n):
                phi[i, c] -= dot * phi[i, d]
        norm = 0.0
        for i in range(n):
            norm += phi[i, c] * phi[i, c]
        # a column that decayed below the floating-point range (a mode damped by more than 1e-300 per period,
        # e.g. a critically damped stiff bearing) keeps the floor: its exponent reads as very negative
        norm = max(math.sqrt(norm), 1e-300)
        log_r[c] += math.log(norm)
        for i in range(n):
            phi[i, c] /= norm
    for c in range(n):
        for i in range(n):
            phi[i, c] *= scale[i]


@njit(**KERNEL)
def integrate_tangent(
    state,
    phi,
    phase0,
    n_periods,
    n_steps,
    p,
    table,
    ln_torque_grid,
    excitation,
    speed_rpm,
    torque_nm,
    orthonormalise,
    scale,
    out_poincare,
    out_trace,
    out_sums,
):
    """Integrate ``n_periods`` mesh periods of the state and of ``phi`` in place at constant speed and torque.

    :param state: float64 (N_STATE,) start, overwritten by the end state.
    :param phi: float64 (N_STATE, N_STATE) start columns (the identity for the map's Jacobian), overwritten.
    :param phase0: mesh phase at the start (cycles); the stage grid is that of ``integrate_stretch`` from it.
    :param speed_rpm: constant pinion speed (rpm, > 0); ``torque_nm``: constant pinion torque (N m).
    :param orthonormalise: True: QR (modified Gram-Schmidt) of ``phi / scale`` at the end of every period,
        ``ln R_ii`` summed into ``out_sums[3:]``.
    :param scale: float64 (N_STATE,) row scales of the orthonormalisation.
    :param out_poincare: float64 (n_periods, N_STATE): the state at the end of each period.
    :param out_trace: float64 (n_periods * n_steps + 1, 2): the mesh deflection delta and the DTE at every
        step (m), the start first.
    :param out_sums: float64 (3 + N_STATE,): ``[trace integral (phase integral of tr A), sum of ln|det S|,
        number of contact events, ln R_ii ...]``.
    :return: ``(status, time_s)``: ``STATUS_OK`` or ``STATUS_NONFINITE``, and the time integrated (s).
    """
    k1 = np.empty(L.N_STATE)
    k2 = np.empty(L.N_STATE)
    k3 = np.empty(L.N_STATE)
    k4 = np.empty(L.N_STATE)
    tmp = np.empty(L.N_STATE)
    z1 = np.empty(L.N_STATE)
    z2 = np.empty(L.N_STATE)
    z3 = np.empty(L.N_STATE)
    z4 = np.empty(L.N_STATE)
    ut = np.empty(L.N_STATE)
    zones = np.zeros(4, dtype=np.int64)
    work = (k1, k2, k3, k4, tmp, z1, z2, z3, z4, ut, zones)
    start = np.empty(L.N_STATE)
    phi_start = np.empty((L.N_STATE, L.N_STATE))
    event = np.zeros(3)
    speed_bp = np.full(1, speed_rpm)
    torque_bp = np.full(1, torque_nm)
    row_table = np.empty((1, table.shape[1]))
    row_grid = np.zeros(1)
    split_table = table
    split_grid = ln_torque_grid
    if table.shape[0] > 1:
        blend_torque_row(table, ln_torque_grid, abs(torque_nm), row_table)
        split_table = row_table.copy()
        split_grid = np.zeros(1)
    grid_ste = np.empty((4, 2 * n_steps + 1))
    grid_k = np.empty((2, 2 * n_steps))
    period_values = np.zeros(L.N_PERIOD_VALUES)
    stage = np.zeros(3 * L.N_STAGE_VALUES)
    split_stage = np.zeros(L.N_SPLIT_BLOCKS * L.N_STAGE_VALUES)
    period_values[L.PERIOD_INV_M_P] = 1.0 / p[L.P_MASS_P]
    period_values[L.PERIOD_INV_M_G] = 1.0 / p[L.P_MASS_G]
    period_values[L.PERIOD_INV_M_E] = 1.0 / p[L.P_MASS_E]
    split_args = (split_table, split_grid, excitation, speed_bp, torque_bp, period_values, split_stage)
    tabulate_ste_grid(phase0, n_steps, p, excitation, grid_ste)
    torque_abs = set_period_values(period_values, p, speed_bp, torque_bp, 0.0, 1.0)
    tabulate_stiffness_grid(table, ln_torque_grid, torque_abs, phase0, n_steps, row_table, row_grid, grid_k)
    stage_constants(stage, period_values)
    f_mesh = period_values[L.PERIOD_F_MESH]
    h = 1.0 / n_steps
    cb = p[L.P_COS_BETA_B]
    sb = p[L.P_SIN_BETA_B]
    for i in range(3 + L.N_STATE):
        out_sums[i] = 0.0
    stage_inputs_constant(stage, 0, n_steps, f_mesh, grid_ste, grid_k)
    delta = mesh_deflection(state, stage[L.STAGE_STE], cb, sb)
    out_trace[0, 0] = delta
    out_trace[0, 1] = state[L.S_X]
    step_global = 0
    for period in range(n_periods):
        if p[L.P_EXCITATION_CYCLES] > 1.0 and period > 0:
            tabulate_ste_grid(phase0 + period, n_steps, p, excitation, grid_ste)
        for j in range(n_steps):
            stage_inputs_constant(stage, j, n_steps, f_mesh, grid_ste, grid_k)
            zone0 = contact_zone(delta, stage[L.STAGE_HALF_BACKLASH])
            for i in range(L.N_STATE):
                start[i] = state[i]
                for c in range(L.N_STATE):
                    phi_start[i, c] = phi[i, c]
            trace = rk4_tangent_step(state, phi, h, stage, 0, p, L.ZONE_AUTO, work)
            delta1 = mesh_deflection(state, stage[2 * L.N_STAGE_VALUES + L.STAGE_STE], cb, sb)
            if contact_zone(
                delta1, stage[2 * L.N_STAGE_VALUES + L.STAGE_HALF_BACKLASH]
            ) != zone0 and math.isfinite(delta1):
                phase = phase0 + step_global * h
                delta1 = tangent_event_step(
                    state, phi, start, phi_start, h, stage, 0, phase, p, split_args, delta, work, event
                )
                trace = event[0]
                out_sums[1] += event[1]
                out_sums[2] += event[2]
            out_sums[0] += trace
            delta = delta1
            step_global += 1
            out_trace[step_global, 0] = delta
            out_trace[step_global, 1] = state[L.S_X]
        total = 0.0
        for i in range(L.N_STATE):
            total += state[i]
            out_poincare[period, i] = state[i]
        if not math.isfinite(total):
            return L.STATUS_NONFINITE, step_global * h / f_mesh
        if orthonormalise:
            _orthonormalise(phi, scale, out_sums[3:])
    return L.STATUS_OK, n_periods / f_mesh
