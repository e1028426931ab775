"""Numba kernels of the 6-DOF backlash gear model: right-hand side, RK4 stretch, Lyapunov twin, batch.

Independent variable: the mesh phase ``phi`` in mesh cycles (one cycle = one transverse base pitch of pinion
rotation).  Each mesh period is covered by ``n_steps`` fixed RK4 steps of ``h = 1 / n_steps`` cycles, so the
Poincare section (once per mesh period) falls exactly on a step boundary, and the TVMS and the STE are read
at the integrated mesh angle even when the speed varies.  Time is carried beside the state:
``dt/dphi = 1 / f_mesh(phi)`` with ``f_mesh = z_p n_p / 60``.  The pinion speed ``n_p`` (rpm, > 0) and the
pinion torque ``T`` (N m, any sign) are piecewise linear in phase, breakpoints spread uniformly over the
whole stretch (transient + recorded).

Equations (MODEL.md section 5, reduced to the DTE coordinate; ``'`` is d/dt, ``s_b, c_b`` = sin, cos beta_b)::

    m_p y_p'' + c_py y_p' + k_py y_p = -F_n s_b       m_g y_g'' + c_gy y_g' + k_gy y_g = +F_n s_b
    m_p z_p'' + c_pz z_p' + k_pz z_p = -F_n c_b       m_g z_g'' + c_gz z_g' + k_gz z_g = +F_n c_b
    m_e x'' + F_n c_b = T / r_bp
    delta = (x + z_p - z_g) c_b + (y_p - y_g) s_b - e(phi),   e = e_a sin(2 pi phi + phi_e)
    F_n = k_m(phi, |T|, delta < 0) f(delta) + c_m delta' [|delta| > b],   f(d) = d - clip(d, -b, b)

Kernels take plain float64 arrays (layout in :mod:`ecvt_gym.dynamics._layout`), allocate nothing inside
their step loops and return a status code instead of raising: the front end turns it into an exception.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..gear._mesh_stiffness_kernel import mesh_stiffness_interp, phase_cell, torque_coordinate
from ._layout import (
    N_STAT,
    N_STATE,
    P_BASE_RADIUS_P,
    P_C_MESH,
    P_C_Y_G,
    P_C_Y_P,
    P_C_Z_G,
    P_C_Z_P,
    P_COS_BETA_B,
    P_DIVERGENCE_BOUND,
    P_GAP_DAMPING,
    P_HALF_BACKLASH,
    P_K_Y_G,
    P_K_Y_P,
    P_K_Z_G,
    P_K_Z_P,
    P_LYAP_LENGTH,
    P_MASS_E,
    P_MASS_G,
    P_MASS_P,
    P_SIN_BETA_B,
    P_STE_AMPLITUDE,
    P_STE_PHASE,
    P_TEETH_P,
    S_V_X,
    S_V_Y_G,
    S_V_Y_P,
    S_V_Z_G,
    S_V_Z_P,
    S_X,
    S_Y_G,
    S_Y_P,
    S_Z_G,
    S_Z_P,
    ST_DTE_MAX,
    ST_DTE_MIN,
    ST_DTE_SHIFT,
    ST_DTE_SQSUM,
    ST_DTE_SUM,
    ST_FINAL_PHASE,
    ST_FINAL_TIME,
    ST_LYAP_LOG_SUM,
    ST_LYAP_TIME,
    ST_N_BACK,
    ST_N_SAMPLES,
    ST_N_SEPARATED,
    ST_N_TOTAL_STEPS,
    STATUS_BAD_SPEED,
    STATUS_DIVERGED,
    STATUS_NONFINITE,
    STATUS_OK,
)

TWO_PI = 2.0 * math.pi
#: zone_lock value of :func:`rhs_phase` meaning: follow delta (no lock)
ZONE_AUTO = 2


@njit(cache=True, nogil=True)
def ramp_value(breakpoints, fraction):
    """Piecewise-linear value at ``fraction`` in [0, 1] of breakpoints spread uniformly over [0, 1].

    :param breakpoints: float64 (n,) values; n = 1 means constant.
    :param fraction: position in the stretch, clamped to [0, 1].
    """
    n = breakpoints.shape[0]
    if n == 1:
        return breakpoints[0]
    u = fraction
    if u < 0.0:
        u = 0.0
    elif u > 1.0:
        u = 1.0
    pos = u * (n - 1)
    i = int(pos)
    if i > n - 2:
        i = n - 2
    w = pos - i
    return breakpoints[i] * (1.0 - w) + breakpoints[i + 1] * w


@njit(cache=True, nogil=True)
def mesh_deflection(s, phase, p):
    """Mesh deflection delta along the tooth normal (m), STE included, at state ``s`` and mesh phase."""
    e = p[P_STE_AMPLITUDE] * math.sin(TWO_PI * phase + p[P_STE_PHASE])
    return (s[S_X] + s[S_Z_P] - s[S_Z_G]) * p[P_COS_BETA_B] + (s[S_Y_P] - s[S_Y_G]) * p[P_SIN_BETA_B] - e


@njit(cache=True, nogil=True)
def contact_zone(delta, half_backlash):
    """Contact zone of a mesh deflection: 1 drive flank (delta > b), -1 back flank (delta < -b), 0 apart."""
    if delta > half_backlash:
        return 1
    if delta < -half_backlash:
        return -1
    return 0


@njit(cache=True, nogil=True, inline="always")
def rhs_phase(
    s, phase, fraction, p, table, ln_torque_grid, speed_bp_rpm, torque_bp_nm, zone_lock, ste_m, ste_rate, ds
):
    """Right-hand side d(state)/d(phase) of the reduced 6-DOF model; returns dt/dphase (s per mesh cycle).

    :param s: float64 (N_STATE,) state (m, m/s).
    :param phase: mesh phase (mesh cycles).
    :param fraction: position of ``phase`` in the stretch, in [0, 1], for the speed and torque ramps.
    :param p: float64 (N_PARAM,) packed parameters.
    :param table: TVMS table (n_torque, n_phase) in N/m along the tooth normal.
    :param ln_torque_grid: ln of the table's torque grid (N m).
    :param speed_bp_rpm: pinion speed breakpoints (rpm, > 0).
    :param torque_bp_nm: pinion torque breakpoints (N m).
    :param zone_lock: ``ZONE_AUTO``: the contact law follows delta (backlash dead zone, branch-free);
        1, 0 or -1: the force law of that zone is used whatever delta is (the sub-steps of an event step).
    :param ste_m: static transmission error e at ``phase`` (m).
    :param ste_rate: its derivative de/dphase (m per mesh cycle).
    :param ds: float64 (N_STATE,) output, derivatives per mesh cycle.
    """
    speed_rpm = ramp_value(speed_bp_rpm, fraction)
    torque_nm = ramp_value(torque_bp_nm, fraction)
    f_mesh = p[P_TEETH_P] * speed_rpm / 60.0
    dt_dphase = 1.0 / f_mesh
    cb = p[P_COS_BETA_B]
    sb = p[P_SIN_BETA_B]
    b = p[P_HALF_BACKLASH]
    e_rate = ste_rate * f_mesh
    delta = (s[S_X] + s[S_Z_P] - s[S_Z_G]) * cb + (s[S_Y_P] - s[S_Y_G]) * sb - ste_m
    delta_rate = (s[S_V_X] + s[S_V_Z_P] - s[S_V_Z_G]) * cb + (s[S_V_Y_P] - s[S_V_Y_G]) * sb - e_rate
    if zone_lock == ZONE_AUTO:
        # backlash dead zone, branch-free: f(d) = d - clip(d, -b, b)
        f_delta = delta - min(max(delta, -b), b)
        damping_share = 1.0 if f_delta != 0.0 else p[P_GAP_DAMPING]
        coast = delta < 0.0
    elif zone_lock == 1:
        f_delta = delta - b
        damping_share = 1.0
        coast = False
    elif zone_lock == -1:
        f_delta = delta + b
        damping_share = 1.0
        coast = True
    else:
        f_delta = 0.0
        damping_share = p[P_GAP_DAMPING]
        coast = False
    k_mesh = mesh_stiffness_interp(table, ln_torque_grid, phase, abs(torque_nm), coast)
    f_normal = k_mesh * f_delta + p[P_C_MESH] * delta_rate * damping_share
    f_axial = f_normal * sb
    f_loa = f_normal * cb
    m_p = p[P_MASS_P]
    m_g = p[P_MASS_G]
    a_y_p = (-f_axial - p[P_C_Y_P] * s[S_V_Y_P] - p[P_K_Y_P] * s[S_Y_P]) / m_p
    a_z_p = (-f_loa - p[P_C_Z_P] * s[S_V_Z_P] - p[P_K_Z_P] * s[S_Z_P]) / m_p
    a_y_g = (f_axial - p[P_C_Y_G] * s[S_V_Y_G] - p[P_K_Y_G] * s[S_Y_G]) / m_g
    a_z_g = (f_loa - p[P_C_Z_G] * s[S_V_Z_G] - p[P_K_Z_G] * s[S_Z_G]) / m_g
    a_x = (torque_nm / p[P_BASE_RADIUS_P] - f_loa) / p[P_MASS_E]
    ds[S_Y_P] = s[S_V_Y_P] * dt_dphase
    ds[S_Z_P] = s[S_V_Z_P] * dt_dphase
    ds[S_Y_G] = s[S_V_Y_G] * dt_dphase
    ds[S_Z_G] = s[S_V_Z_G] * dt_dphase
    ds[S_X] = s[S_V_X] * dt_dphase
    ds[S_V_Y_P] = a_y_p * dt_dphase
    ds[S_V_Z_P] = a_z_p * dt_dphase
    ds[S_V_Y_G] = a_y_g * dt_dphase
    ds[S_V_Z_G] = a_z_g * dt_dphase
    ds[S_V_X] = a_x * dt_dphase
    return dt_dphase


@njit(cache=True, nogil=True)
def _state_status(s, bound):
    total = 0.0
    for i in range(N_STATE):
        total += s[i]
    if not math.isfinite(total):
        return STATUS_NONFINITE
    if abs(s[S_X]) > bound:
        return STATUS_DIVERGED
    return STATUS_OK


@njit(cache=True, nogil=True)
def _lyapunov_distance(s, twin, length_m, velocity_m_s):
    d2 = 0.0
    for i in range(5):
        d = (twin[i] - s[i]) / length_m
        d2 += d * d
    for i in range(5, N_STATE):
        d = (twin[i] - s[i]) / velocity_m_s
        d2 += d * d
    return math.sqrt(d2)


@njit(cache=True, nogil=True)
def blend_torque_row(table, ln_torque_grid, torque_abs_nm, out_row):
    """Row of the TVMS table at |torque| (linear in ln|T|, clamped as in ``mesh_stiffness_interp``).

    :param out_row: float64 (1, n_phase) output.
    """
    n_torque = table.shape[0]
    n_phase = table.shape[1]
    if n_torque == 1:
        for j in range(n_phase):
            out_row[0, j] = table[0, j]
        return
    i0, ft = torque_coordinate(ln_torque_grid, torque_abs_nm)
    for j in range(n_phase):
        out_row[0, j] = (1.0 - ft) * table[i0, j] + ft * table[i0 + 1, j]


# --- the RK4 half-step grid: tabulated stage inputs (the hot path of a stretch) -----------------------------
#
# At a fixed step h = 1/n_steps in mesh phase every RK4 stage of an unsplit step falls on the grid
# phase0 + m h/2, periodic with 2 n_steps points per mesh period.  The STE (e, de/dphase) is tabulated there
# once per stretch, and both flanks' TVMS once per run of mesh periods at one constant torque.  The values the
# stages need then come from index loads that do not depend on the state: the out-of-order core has them ready
# before the dependency chain of the step needs them, and the flank is selected after delta (no lookup waits
# for it).  Mass divisions become multiplications by dt/dphase / m, formed once per period at constant speed.
# The sub-steps of a contact-event split take the grid's values at the step ends and form their three inner
# points on the fly (_split_event_step_grid).

#: layout of the per-period stage constants ``period_values`` (float64 (N_PERIOD_VALUES,))
PV_SPEED_CONSTANT = 0  # 1.0: the speed is constant over the period (the values below hold), 0.0: ramp
PV_F_MESH = 1  # mesh frequency (Hz) at constant speed
PV_DT_DPHASE = 2  # dt/dphase = 1 / f_mesh (s per mesh cycle) at constant speed
PV_Q_P = 3  # dt/dphase / m_p (s per cycle per kg)
PV_Q_G = 4  # dt/dphase / m_g
PV_Q_E = 5  # dt/dphase / m_e
PV_TORQUE_CONSTANT = 6  # 1.0: the torque is constant over the period and the stiffness grid holds it
PV_FORCE_X = 7  # T / r_bp (N) at constant torque
PV_INV_M_P = 8  # 1 / m_p (1/kg), for the ramp path
PV_INV_M_G = 9  # 1 / m_g
PV_INV_M_E = 10  # 1 / m_e
N_PERIOD_VALUES = 11


@njit(cache=True, nogil=True, inline="always")
def _rhs_grid(s, e, e_rate, k_drive, k_coast, dt_dphase, q_p, q_g, q_e, force_x, p, zone_lock, ds):
    """:func:`rhs_phase` (``ZONE_AUTO``) with every phase- and ramp-dependent input given.

    :param e: STE (m); ``e_rate``: de/dt (m/s); ``k_drive``, ``k_coast``: both flanks' TVMS at the stage phase
        (N/m); ``dt_dphase``: s per mesh cycle; ``q_p, q_g, q_e``: ``dt_dphase`` over the masses; ``force_x``:
        ``T / r_bp`` (N); ``zone_lock``: as in :func:`rhs_phase` (a compile-time constant ``ZONE_AUTO`` in
        the unsplit step, so that its branches fold away).  Same force law as :func:`rhs_phase`; under
        ``ZONE_AUTO`` the flank is selected after ``delta``.
    """
    cb = p[P_COS_BETA_B]
    sb = p[P_SIN_BETA_B]
    b = p[P_HALF_BACKLASH]
    delta = (s[S_X] + s[S_Z_P] - s[S_Z_G]) * cb + (s[S_Y_P] - s[S_Y_G]) * sb - e
    delta_rate = (s[S_V_X] + s[S_V_Z_P] - s[S_V_Z_G]) * cb + (s[S_V_Y_P] - s[S_V_Y_G]) * sb - e_rate
    if zone_lock == ZONE_AUTO:
        f_delta = delta - min(max(delta, -b), b)
        damping_share = 1.0 if f_delta != 0.0 else p[P_GAP_DAMPING]
        k_mesh = k_coast if delta < 0.0 else k_drive
    elif zone_lock == 1:
        f_delta = delta - b
        damping_share = 1.0
        k_mesh = k_drive
    elif zone_lock == -1:
        f_delta = delta + b
        damping_share = 1.0
        k_mesh = k_coast
    else:
        f_delta = 0.0
        damping_share = p[P_GAP_DAMPING]
        k_mesh = k_drive
    f_normal = k_mesh * f_delta + p[P_C_MESH] * delta_rate * damping_share
    f_axial = f_normal * sb
    f_loa = f_normal * cb
    ds[S_Y_P] = s[S_V_Y_P] * dt_dphase
    ds[S_Z_P] = s[S_V_Z_P] * dt_dphase
    ds[S_Y_G] = s[S_V_Y_G] * dt_dphase
    ds[S_Z_G] = s[S_V_Z_G] * dt_dphase
    ds[S_X] = s[S_V_X] * dt_dphase
    ds[S_V_Y_P] = (-f_axial - p[P_C_Y_P] * s[S_V_Y_P] - p[P_K_Y_P] * s[S_Y_P]) * q_p
    ds[S_V_Z_P] = (-f_loa - p[P_C_Z_P] * s[S_V_Z_P] - p[P_K_Z_P] * s[S_Z_P]) * q_p
    ds[S_V_Y_G] = (f_axial - p[P_C_Y_G] * s[S_V_Y_G] - p[P_K_Y_G] * s[S_Y_G]) * q_g
    ds[S_V_Z_G] = (f_loa - p[P_C_Z_G] * s[S_V_Z_G] - p[P_K_Z_G] * s[S_Z_G]) * q_g
    ds[S_V_X] = (force_x - f_loa) * q_e


@njit(cache=True, nogil=True)
def constant_over(breakpoints, fraction_a, fraction_b):
    """True when the piecewise-linear ramp is constant over stretch fractions [a, b] (all breakpoints equal).

    :param breakpoints: float64 (n,) values spread uniformly over [0, 1]; n = 1 is constant.
    """
    n = breakpoints.shape[0]
    if n == 1:
        return True
    i0 = int(min(max(fraction_a, 0.0), 1.0) * (n - 1))
    i1 = int(math.ceil(min(max(fraction_b, 0.0), 1.0) * (n - 1)))
    if i0 > n - 1:
        i0 = n - 1
    if i1 > n - 1:
        i1 = n - 1
    v = breakpoints[i0]
    for i in range(i0 + 1, i1 + 1):
        if breakpoints[i] != v:
            return False
    return True


@njit(cache=True, nogil=True)
def tabulate_ste_grid(phase0, n_steps, p, grid_ste):
    """STE on the half-step grid: ``grid_ste[0, m] = e``, ``grid_ste[1, m] = de/dphase`` (m per cycle) at
    phase ``phase0 + m / (2 n_steps)``, ``m = 0 .. 2 n_steps - 1``."""
    amp = p[P_STE_AMPLITUDE]
    amp_rate = amp * TWO_PI
    half = 0.5 / n_steps
    for m in range(2 * n_steps):
        angle = TWO_PI * (phase0 + m * half) + p[P_STE_PHASE]
        grid_ste[0, m] = amp * math.sin(angle)
        grid_ste[1, m] = amp_rate * math.cos(angle)


@njit(cache=True, nogil=True, inline="always")
def _flank_pair(table, n_phase, i0, ft, phase):
    """Drive and coast TVMS at ``phase`` from table rows ``i0``, ``i0 + 1`` blended by ``ft`` (the arithmetic
    of :func:`mesh_stiffness_interp`, the torque coordinate found once for both flanks)."""
    out = 0.0
    coast_value = 0.0
    for flank in range(2):
        j0, j1, fp = phase_cell(phase, n_phase, flank == 1)
        if table.shape[0] == 1:
            k = table[0, j0] * (1.0 - fp) + table[0, j1] * fp
        else:
            k00 = table[i0, j0]
            k01 = table[i0, j1]
            k10 = table[i0 + 1, j0]
            k11 = table[i0 + 1, j1]
            k = (1.0 - ft) * ((1.0 - fp) * k00 + fp * k01) + ft * ((1.0 - fp) * k10 + fp * k11)
        if flank == 0:
            out = k
        else:
            coast_value = k
    return out, coast_value


@njit(cache=True, nogil=True)
def tabulate_stiffness_grid(
    table, ln_torque_grid, torque_abs_nm, phase0, n_steps, row_table, row_grid, grid_k
):
    """Both flanks' TVMS at |torque| on the half-step grid: ``grid_k[0, m]`` drive, ``grid_k[1, m]`` coast.

    The table row at the torque is blended once into ``row_table`` (1, n_phase) (``row_grid`` (1,)), then read
    at each grid phase by the one-row branch of :func:`_flank_pair` (the arithmetic of
    :func:`mesh_stiffness_interp` on a one-row table, the same bilinear value as the full table; written out
    here because the general lookup, with its torque search and ``math.log`` in the loop, is 6x slower).
    """
    tab = table
    if table.shape[0] > 1:
        blend_torque_row(table, ln_torque_grid, torque_abs_nm, row_table)
        row_grid[0] = 0.0
        tab = row_table
    n_phase = tab.shape[1]
    half = 0.5 / n_steps
    for m in range(2 * n_steps):
        ph = phase0 + m * half
        k_drive, k_coast = _flank_pair(tab, n_phase, 0, 0.0, ph)
        grid_k[0, m] = k_drive
        grid_k[1, m] = k_coast


#: layout of the stage inputs ``stage`` (float64 (3 * N_STAGE_VALUES,)): three blocks, for the step start,
#: middle and end phase, each with these entries
SV_STE = 0  # e (m)
SV_STE_RATE = 1  # de/dt (m/s)
SV_K_DRIVE = 2  # drive-flank TVMS (N/m)
SV_K_COAST = 3  # coast-flank TVMS (N/m)
SV_DT_DPHASE = 4  # dt/dphase (s per mesh cycle)
SV_Q_P = 5  # dt/dphase / m_p
SV_Q_G = 6  # dt/dphase / m_g
SV_Q_E = 7  # dt/dphase / m_e
SV_FORCE_X = 8  # T / r_bp (N)
N_STAGE_VALUES = 9


@njit(cache=True, nogil=True)
def stage_constants(stage, period_values):
    """The speed and torque entries of the three stage blocks, for a period at constant speed and torque."""
    for k in range(3):
        o = k * N_STAGE_VALUES
        stage[o + SV_DT_DPHASE] = period_values[PV_DT_DPHASE]
        stage[o + SV_Q_P] = period_values[PV_Q_P]
        stage[o + SV_Q_G] = period_values[PV_Q_G]
        stage[o + SV_Q_E] = period_values[PV_Q_E]
        stage[o + SV_FORCE_X] = period_values[PV_FORCE_X]


@njit(cache=True, nogil=True, inline="always")
def stage_inputs_constant(stage, j, n_steps, f_mesh, grid_ste, grid_k):
    """Phase entries of the stage inputs of step ``j`` at constant speed and torque (grid loads only; the
    other entries were set once for the period by :func:`stage_constants`)."""
    m0 = 2 * j
    m2 = m0 + 2
    if m2 >= 2 * n_steps:
        m2 = 0
    stage[SV_STE] = grid_ste[0, m0]
    stage[SV_STE_RATE] = grid_ste[1, m0] * f_mesh
    stage[SV_K_DRIVE] = grid_k[0, m0]
    stage[SV_K_COAST] = grid_k[1, m0]
    o = N_STAGE_VALUES
    stage[o + SV_STE] = grid_ste[0, m0 + 1]
    stage[o + SV_STE_RATE] = grid_ste[1, m0 + 1] * f_mesh
    stage[o + SV_K_DRIVE] = grid_k[0, m0 + 1]
    stage[o + SV_K_COAST] = grid_k[1, m0 + 1]
    o = 2 * N_STAGE_VALUES
    stage[o + SV_STE] = grid_ste[0, m2]
    stage[o + SV_STE_RATE] = grid_ste[1, m2] * f_mesh
    stage[o + SV_K_DRIVE] = grid_k[0, m2]
    stage[o + SV_K_COAST] = grid_k[1, m2]


@njit(cache=True, nogil=True)
def tabulate_period_stages(
    period_stage,
    n_steps,
    step_a,
    phase0,
    inv_span,
    p,
    table,
    ln_torque_grid,
    speed_bp_rpm,
    torque_bp_nm,
    grid_ste,
    period_values,
):
    """Stage inputs of a period where the speed or the torque ramps, at its ``2 n_steps + 1`` half-step
    points: block ``q`` of ``period_stage`` (``q N_STAGE_VALUES`` on) is point ``q``, so step ``j`` reads
    the three consecutive blocks from ``2 j``.

    The STE comes from ``grid_ste``; at a ramped speed dt/dphase and its mass factors are formed per point
    (``rhs_phase``'s ramp), else taken from ``period_values``; both flanks' TVMS are looked up at the point's
    torque (one torque coordinate for both).  Done once per period, off the step loop (which then makes no
    call: ``math.log`` is one).
    :param step_a: global index of the period's first step.
    """
    h = 1.0 / n_steps
    for q in range(2 * n_steps + 1):
        j = q // 2
        k = q - 2 * j
        m = q if q < 2 * n_steps else 0
        fraction = (step_a + j) * inv_span + 0.5 * k * inv_span
        ph = phase0 + (step_a + j) * h + 0.5 * k * h
        o = q * N_STAGE_VALUES
        period_stage[o + SV_STE] = grid_ste[0, m]
        if period_values[PV_SPEED_CONSTANT] != 0.0:
            f_mesh = period_values[PV_F_MESH]
            dt_dphase = period_values[PV_DT_DPHASE]
        else:
            f_mesh = p[P_TEETH_P] * ramp_value(speed_bp_rpm, fraction) / 60.0
            dt_dphase = 1.0 / f_mesh
        period_stage[o + SV_STE_RATE] = grid_ste[1, m] * f_mesh
        period_stage[o + SV_DT_DPHASE] = dt_dphase
        period_stage[o + SV_Q_P] = dt_dphase * period_values[PV_INV_M_P]
        period_stage[o + SV_Q_G] = dt_dphase * period_values[PV_INV_M_G]
        period_stage[o + SV_Q_E] = dt_dphase * period_values[PV_INV_M_E]
        torque_nm = ramp_value(torque_bp_nm, fraction)
        i0, ft = torque_coordinate(ln_torque_grid, abs(torque_nm))
        k_drive, k_coast = _flank_pair(table, table.shape[1], i0, ft, ph)
        period_stage[o + SV_K_DRIVE] = k_drive
        period_stage[o + SV_K_COAST] = k_coast
        period_stage[o + SV_FORCE_X] = torque_nm / p[P_BASE_RADIUS_P]


@njit(cache=True, nogil=True, inline="always")
def rk4_step_stages(s, h, stage, o0, p, zone_lock, k1, k2, k3, k4, tmp):
    """One RK4 step of ``h`` mesh cycles with the force law of ``zone_lock`` (see :func:`rhs_phase`), in place
    on ``s``, the stage inputs given as three consecutive blocks of ``stage`` from index ``o0`` (see
    ``SV_*``); returns the time increment (s) (Simpson's rule on dt/dphase)."""
    half = 0.5 * h
    _rhs_grid(
        s,
        stage[o0 + SV_STE],
        stage[o0 + SV_STE_RATE],
        stage[o0 + SV_K_DRIVE],
        stage[o0 + SV_K_COAST],
        stage[o0 + SV_DT_DPHASE],
        stage[o0 + SV_Q_P],
        stage[o0 + SV_Q_G],
        stage[o0 + SV_Q_E],
        stage[o0 + SV_FORCE_X],
        p,
        zone_lock,
        k1,
    )
    for i in range(N_STATE):
        tmp[i] = s[i] + half * k1[i]
    o = o0 + N_STAGE_VALUES
    _rhs_grid(
        tmp,
        stage[o + SV_STE],
        stage[o + SV_STE_RATE],
        stage[o + SV_K_DRIVE],
        stage[o + SV_K_COAST],
        stage[o + SV_DT_DPHASE],
        stage[o + SV_Q_P],
        stage[o + SV_Q_G],
        stage[o + SV_Q_E],
        stage[o + SV_FORCE_X],
        p,
        zone_lock,
        k2,
    )
    for i in range(N_STATE):
        tmp[i] = s[i] + half * k2[i]
    _rhs_grid(
        tmp,
        stage[o + SV_STE],
        stage[o + SV_STE_RATE],
        stage[o + SV_K_DRIVE],
        stage[o + SV_K_COAST],
        stage[o + SV_DT_DPHASE],
        stage[o + SV_Q_P],
        stage[o + SV_Q_G],
        stage[o + SV_Q_E],
        stage[o + SV_FORCE_X],
        p,
        zone_lock,
        k3,
    )
    for i in range(N_STATE):
        tmp[i] = s[i] + h * k3[i]
    o = o0 + 2 * N_STAGE_VALUES
    _rhs_grid(
        tmp,
        stage[o + SV_STE],
        stage[o + SV_STE_RATE],
        stage[o + SV_K_DRIVE],
        stage[o + SV_K_COAST],
        stage[o + SV_DT_DPHASE],
        stage[o + SV_Q_P],
        stage[o + SV_Q_G],
        stage[o + SV_Q_E],
        stage[o + SV_FORCE_X],
        p,
        zone_lock,
        k4,
    )
    sixth = h / 6.0
    for i in range(N_STATE):
        s[i] += sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return sixth * (
        stage[o0 + SV_DT_DPHASE] + 4.0 * stage[o0 + N_STAGE_VALUES + SV_DT_DPHASE] + stage[o + SV_DT_DPHASE]
    )


#: stage blocks of an event split: step start, middle of sub-step a, the event, middle of sub-step b, step end
N_SPLIT_BLOCKS = 5


@njit(cache=True, nogil=True)
def stage_work_length(n_steps):
    """Length of the ``stage_work`` array of :func:`integrate_stretch_core` for ``n_steps`` steps per period:
    the current step's 3 stage blocks, a ramped period's ``2 n_steps + 1`` and an event split's
    ``N_SPLIT_BLOCKS``."""
    return (2 * n_steps + 4 + N_SPLIT_BLOCKS) * N_STAGE_VALUES


@njit(cache=True, nogil=True, inline="always")
def _stage_block_at(
    out, o, phase, fraction, p, table, ln_torque_grid, speed_bp_rpm, torque_bp_nm, inv_masses
):
    """Stage inputs at an off-grid phase (an inner point of an event split), into block ``o`` of ``out``.

    The arithmetic of :func:`rhs_phase`: the STE from its sinusoid, the speed and the torque from the ramps
    at ``fraction``, both flanks' TVMS from ``table`` at the phase (one torque coordinate for both).
    :func:`tabulate_period_stages` writes the same block with the STE from the grid; the two stay written
    out: a shared inlined helper made that tabulation loop 2x slower (measured, 37 -> 74 ns per point).
    :param inv_masses: the ``period_values`` array (``PV_INV_M_*`` entries used).
    """
    angle = TWO_PI * phase + p[P_STE_PHASE]
    amp = p[P_STE_AMPLITUDE]
    f_mesh = p[P_TEETH_P] * ramp_value(speed_bp_rpm, fraction) / 60.0
    dt_dphase = 1.0 / f_mesh
    torque_nm = ramp_value(torque_bp_nm, fraction)
    i0 = 0
    ft = 0.0
    if table.shape[0] > 1:
        i0, ft = torque_coordinate(ln_torque_grid, abs(torque_nm))
    k_drive, k_coast = _flank_pair(table, table.shape[1], i0, ft, phase)
    out[o + SV_STE] = amp * math.sin(angle)
    out[o + SV_STE_RATE] = amp * TWO_PI * math.cos(angle) * f_mesh
    out[o + SV_K_DRIVE] = k_drive
    out[o + SV_K_COAST] = k_coast
    out[o + SV_DT_DPHASE] = dt_dphase
    out[o + SV_Q_P] = dt_dphase * inv_masses[PV_INV_M_P]
    out[o + SV_Q_G] = dt_dphase * inv_masses[PV_INV_M_G]
    out[o + SV_Q_E] = dt_dphase * inv_masses[PV_INV_M_E]
    out[o + SV_FORCE_X] = torque_nm / p[P_BASE_RADIUS_P]


@njit(cache=True, nogil=True)
def hermite_crossing(g0, g1, m0, m1):
    """Fraction theta in [0, 1] where the cubic Hermite interpolant crosses zero, given a sign change.

    The interpolant has the values ``g0`` at 0 and ``g1`` at 1 (opposite signs or zero) and the end slopes
    ``m0``, ``m1`` (per unit theta).  Newton's method from the secant point, kept inside a shrinking sign
    bracket (a bisection step whenever Newton would leave it), to a step below 1e-15: quadratic convergence,
    typically 3-5 iterations, where plain bisection needs 48 for the same resolution.
    """
    c0 = g0
    c1 = m0
    c2 = 3.0 * (g1 - g0) - 2.0 * m0 - m1
    c3 = 2.0 * (g0 - g1) + m0 + m1
    lo = 0.0
    hi = 1.0
    positive_lo = g0 > 0.0
    if g0 == g1:
        return 0.5
    theta = g0 / (g0 - g1)
    if not (theta >= 0.0 and theta <= 1.0):
        theta = 0.5
    for _ in range(64):
        g = ((c3 * theta + c2) * theta + c1) * theta + c0
        if g == 0.0:
            return theta
        if (g > 0.0) == positive_lo:
            lo = theta
        else:
            hi = theta
        slope = (3.0 * c3 * theta + 2.0 * c2) * theta + c1
        nxt = theta - g / slope
        if not (nxt > lo and nxt < hi):  # also catches a zero slope (inf, nan)
            nxt = 0.5 * (lo + hi)
        if abs(nxt - theta) <= 1e-15 or hi - lo <= 1e-15:
            return nxt
        theta = nxt
    return theta


@njit(cache=True, nogil=True)
def _split_event_step_grid(
    s,
    start,
    h,
    stage,
    o0,
    phase,
    fraction0,
    dfraction,
    p,
    split_table,
    split_grid,
    speed_bp_rpm,
    torque_bp_nm,
    period_values,
    split_stage,
    zone0,
    delta0,
    k1,
    k2,
    k3,
    k4,
    tmp,
):
    """Redo a grid step whose contact zone changed as two zone-locked sub-steps split at the located event.

    The step is first redone on the grid's stage inputs with the start zone's force law locked (its smooth
    extension past the boundary), so that the cubic Hermite interpolant of delta over it is accurate up to
    the crossing; if that trajectory does not leave the zone after all, it is the step.  Otherwise the
    crossing of the zone boundary is located on the interpolant (:func:`hermite_crossing`) and the step is
    taken as two RK4 sub-steps, each with its own zone's force law locked.  Their stage inputs at the step's
    ends are the grid's; the three inner points (the sub-steps' middles and the event) are formed on the fly
    (:func:`_stage_block_at`) into ``split_stage`` (``N_SPLIT_BLOCKS`` blocks).  ``s`` holds the trial end
    state (overwritten), ``start`` the step start.  Returns the time increment (s) and the mesh deflection
    at the step end.
    """
    b = p[P_HALF_BACKLASH]
    cb = p[P_COS_BETA_B]
    sb = p[P_SIN_BETA_B]
    o2 = o0 + 2 * N_STAGE_VALUES
    e1 = stage[o2 + SV_STE]
    for i in range(N_STATE):
        s[i] = start[i]
    dt_locked = rk4_step_stages(s, h, stage, o0, p, zone0, k1, k2, k3, k4, tmp)
    delta1 = (s[S_X] + s[S_Z_P] - s[S_Z_G]) * cb + (s[S_Y_P] - s[S_Y_G]) * sb - e1
    zone1 = contact_zone(delta1, b)
    if zone1 == zone0 or not math.isfinite(delta1):
        return dt_locked, delta1
    # boundary crossed first, and the zone on its far side
    if zone0 == 1:
        level = b
    elif zone0 == -1:
        level = -b
    else:
        level = b if zone1 == 1 else -b
    if zone0 == 0 or b == 0.0:
        zone_after = zone1
    else:
        zone_after = 0
    # Hermite data: delta and d(delta)/d(phase) at both ends (k1 holds the start derivative per cycle; the
    # STE rate per cycle is de/dt x dt/dphase)
    rate0 = (
        (k1[S_X] + k1[S_Z_P] - k1[S_Z_G]) * cb
        + (k1[S_Y_P] - k1[S_Y_G]) * sb
        - stage[o0 + SV_STE_RATE] * stage[o0 + SV_DT_DPHASE]
    )
    dt_dphase1 = stage[o2 + SV_DT_DPHASE]
    rate1 = (
        (s[S_V_X] + s[S_V_Z_P] - s[S_V_Z_G]) * cb * dt_dphase1
        + (s[S_V_Y_P] - s[S_V_Y_G]) * sb * dt_dphase1
        - stage[o2 + SV_STE_RATE] * dt_dphase1
    )
    theta = hermite_crossing(delta0 - level, delta1 - level, rate0 * h, rate1 * h)
    h_a = theta * h
    h_b = h - h_a
    # stage blocks: start and end from the grid, the inner three on the fly
    for i in range(N_STAGE_VALUES):
        split_stage[i] = stage[o0 + i]
        split_stage[4 * N_STAGE_VALUES + i] = stage[o2 + i]
    _stage_block_at(
        split_stage,
        N_STAGE_VALUES,
        phase + 0.5 * h_a,
        fraction0 + 0.5 * theta * dfraction,
        p,
        split_table,
        split_grid,
        speed_bp_rpm,
        torque_bp_nm,
        period_values,
    )
    _stage_block_at(
        split_stage,
        2 * N_STAGE_VALUES,
        phase + h_a,
        fraction0 + theta * dfraction,
        p,
        split_table,
        split_grid,
        speed_bp_rpm,
        torque_bp_nm,
        period_values,
    )
    _stage_block_at(
        split_stage,
        3 * N_STAGE_VALUES,
        phase + h_a + 0.5 * h_b,
        fraction0 + (theta + 0.5 * (1.0 - theta)) * dfraction,
        p,
        split_table,
        split_grid,
        speed_bp_rpm,
        torque_bp_nm,
        period_values,
    )
    for i in range(N_STATE):
        s[i] = start[i]
    dt_a = rk4_step_stages(s, h_a, split_stage, 0, p, zone0, k1, k2, k3, k4, tmp)
    dt_b = rk4_step_stages(s, h_b, split_stage, 2 * N_STAGE_VALUES, p, zone_after, k1, k2, k3, k4, tmp)
    delta_end = (s[S_X] + s[S_Z_P] - s[S_Z_G]) * cb + (s[S_Y_P] - s[S_Y_G]) * sb - e1
    return dt_a + dt_b, delta_end


@njit(cache=True, nogil=True, inline="always")
def rk4_step_grid_events(
    s,
    h,
    stage,
    o0,
    phase,
    fraction0,
    dfraction,
    p,
    split_table,
    split_grid,
    speed_bp_rpm,
    torque_bp_nm,
    period_values,
    split_stage,
    k1,
    k2,
    k3,
    k4,
    tmp,
    start,
    delta0,
):
    """RK4 step split at a contact event, on the grid's stage inputs (from ``stage[o0]``): the trial step by
    :func:`rk4_step_stages`; a step whose contact zone changed is redone by :func:`_split_event_step_grid`
    (the grid's stage inputs at the step ends, the inner points on the fly from ``split_table``).  Returns
    the time increment (s) and the end deflection."""
    b = p[P_HALF_BACKLASH]
    zone0 = contact_zone(delta0, b)
    for i in range(N_STATE):
        start[i] = s[i]
    dt = rk4_step_stages(s, h, stage, o0, p, ZONE_AUTO, k1, k2, k3, k4, tmp)
    delta1 = (
        (s[S_X] + s[S_Z_P] - s[S_Z_G]) * p[P_COS_BETA_B]
        + (s[S_Y_P] - s[S_Y_G]) * p[P_SIN_BETA_B]
        - stage[o0 + 2 * N_STAGE_VALUES + SV_STE]
    )
    zone1 = contact_zone(delta1, b)
    if zone1 == zone0 or not math.isfinite(delta1):
        return dt, delta1
    return _split_event_step_grid(
        s,
        start,
        h,
        stage,
        o0,
        phase,
        fraction0,
        dfraction,
        p,
        split_table,
        split_grid,
        speed_bp_rpm,
        torque_bp_nm,
        period_values,
        split_stage,
        zone0,
        delta0,
        k1,
        k2,
        k3,
        k4,
        tmp,
    )


@njit(cache=True, nogil=True)
def _write_stats(out_stats, dte_shift, dte_sum, dte_sqsum, dte_min, dte_max, n_separated, n_back, n_samples):
    out_stats[ST_DTE_SHIFT] = dte_shift
    out_stats[ST_DTE_SUM] = dte_sum
    out_stats[ST_DTE_SQSUM] = dte_sqsum
    out_stats[ST_DTE_MIN] = dte_min
    out_stats[ST_DTE_MAX] = dte_max
    out_stats[ST_N_SEPARATED] = n_separated
    out_stats[ST_N_BACK] = n_back
    out_stats[ST_N_SAMPLES] = n_samples


@njit(cache=True, nogil=True)
def _set_period_values(period_values, p, speed_bp_rpm, torque_bp_nm, fraction_a, fraction_b):
    """Fill the speed/torque entries of ``period_values`` for one mesh period at stretch fractions [a, b].

    Returns the |torque| the stiffness grid must hold (or -1.0 when the torque ramps over the period).
    """
    if constant_over(speed_bp_rpm, fraction_a, fraction_b):
        f_mesh = p[P_TEETH_P] * ramp_value(speed_bp_rpm, fraction_a) / 60.0
        dt_dphase = 1.0 / f_mesh
        period_values[PV_SPEED_CONSTANT] = 1.0
        period_values[PV_F_MESH] = f_mesh
        period_values[PV_DT_DPHASE] = dt_dphase
        period_values[PV_Q_P] = dt_dphase * period_values[PV_INV_M_P]
        period_values[PV_Q_G] = dt_dphase * period_values[PV_INV_M_G]
        period_values[PV_Q_E] = dt_dphase * period_values[PV_INV_M_E]
    else:
        period_values[PV_SPEED_CONSTANT] = 0.0
    if constant_over(torque_bp_nm, fraction_a, fraction_b):
        torque_nm = ramp_value(torque_bp_nm, fraction_a)
        period_values[PV_TORQUE_CONSTANT] = 1.0
        period_values[PV_FORCE_X] = torque_nm / p[P_BASE_RADIUS_P]
        return abs(torque_nm)
    period_values[PV_TORQUE_CONSTANT] = 0.0
    return -1.0


@njit(cache=True, nogil=True)
def integrate_stretch_core(
    state,
    phase0,
    time0,
    n_transient,
    n_record,
    n_steps,
    p,
    table,
    ln_torque_grid,
    speed_bp_rpm,
    torque_bp_nm,
    trajectory_every,
    lyapunov,
    lyapunov_d0,
    out_poincare,
    out_trajectory,
    out_trajectory_time,
    out_stats,
    k1,
    k2,
    k3,
    k4,
    tmp,
    twin,
    start,
    row_table,
    row_grid,
    grid_ste,
    grid_k,
    period_values,
    stage_work,
    twin_start,
):
    """Integrate ``n_transient + n_record`` mesh periods in place on ``state``; returns a status code.

    :param state: float64 (N_STATE,) initial state, overwritten by the final (or last finite) state.
    :param phase0: mesh phase at the start (mesh cycles).
    :param time0: time at the start (s).
    :param n_transient: discarded mesh periods.
    :param n_record: recorded mesh periods.
    :param n_steps: RK4 steps per mesh period.
    :param trajectory_every: > 0: store every k-th step of the recorded part in ``out_trajectory``.
    :param lyapunov: True: integrate a twin trajectory during the recorded part, renormalised once per period.
    :param lyapunov_d0: initial and renormalised twin distance (scaled, dimensionless).
    :param out_poincare: float64 (n_record, N_STATE), state at the end of each recorded period.
    :param out_trajectory: float64 (n_record * n_steps // trajectory_every, N_STATE) or (0, N_STATE).
    :param out_trajectory_time: float64 matching ``out_trajectory`` rows (s).
    :param out_stats: float64 (N_STAT,) statistics, see ``_layout``.
    :param k1: work array (N_STATE,); so are ``k2``, ``k3``, ``k4``, ``tmp``, ``twin`` and ``start``.
    :param row_table: work array (1, n_phase): the TVMS table row at a constant torque is blended into it
        (one-row table: the same bilinear value as the full table, without the per-call torque search).
    :param row_grid: work array (1,) for the one-row table's torque grid.
    :param grid_ste: work array (2, >= 2 n_steps): STE and its rate on the half-step grid (once per stretch).
    :param grid_k: work array (2, >= 2 n_steps): drive/coast TVMS on the half-step grid (per constant torque).
    :param period_values: work array (N_PERIOD_VALUES,): per-period speed and torque constants.
    :param stage_work: work array (>= :func:`stage_work_length` (n_steps),): the stage inputs of the current
        step (first 3 blocks), those of a ramped period at every half-step point (the next 2 n_steps + 1)
        and those of an event split (the last ``N_SPLIT_BLOCKS``).
    :param twin_start: work array (N_STATE,): the twin's state at the start of a step.
    """
    for i in range(N_STAT):
        out_stats[i] = 0.0
    out_stats[ST_DTE_MIN] = np.inf
    out_stats[ST_DTE_MAX] = -np.inf
    n_total = n_transient + n_record
    h = 1.0 / n_steps
    inv_span = 1.0 / (n_total * n_steps)
    bound = p[P_DIVERGENCE_BOUND]
    b = p[P_HALF_BACKLASH]
    time = time0
    out_stats[ST_FINAL_PHASE] = phase0
    out_stats[ST_FINAL_TIME] = time0
    # the speed must stay positive over the whole stretch (piecewise linear: breakpoints suffice)
    for i in range(speed_bp_rpm.shape[0]):
        if not speed_bp_rpm[i] > 0.0:
            return STATUS_BAD_SPEED
    status = _state_status(state, bound)
    if status != STATUS_OK:
        return status
    length_m = p[P_LYAP_LENGTH]
    n_traj = out_trajectory.shape[0]
    i_traj = 0
    step_global = 0
    time_record0 = time0
    # the table the off-grid (event split) sub-steps read: the one-row table at a torque constant over the
    # whole stretch (a ramp between +T and -T passes through 0: not constant in |T|), else the full table
    split_tab = table
    split_grid = ln_torque_grid
    if table.shape[0] > 1 and row_table.shape[1] == table.shape[1]:
        constant = True
        for i in range(1, torque_bp_nm.shape[0]):
            if torque_bp_nm[i] != torque_bp_nm[0]:
                constant = False
        if constant:
            blend_torque_row(table, ln_torque_grid, abs(torque_bp_nm[0]), row_table)
            row_grid[0] = 0.0
            split_tab = row_table
            split_grid = row_grid
    tabulate_ste_grid(phase0, n_steps, p, grid_ste)
    stage = stage_work[: 3 * N_STAGE_VALUES]
    period_stage = stage_work[3 * N_STAGE_VALUES : (2 * n_steps + 4) * N_STAGE_VALUES]
    split_stage = stage_work[(2 * n_steps + 4) * N_STAGE_VALUES : stage_work_length(n_steps)]
    period_values[PV_INV_M_P] = 1.0 / p[P_MASS_P]
    period_values[PV_INV_M_G] = 1.0 / p[P_MASS_G]
    period_values[PV_INV_M_E] = 1.0 / p[P_MASS_E]
    tab_torque_abs = -1.0  # |torque| held by grid_k (-1: none yet)
    # running statistics in registers, written to out_stats at the end (or at a failure)
    dte_shift = 0.0
    dte_sum = 0.0
    dte_sqsum = 0.0
    dte_min = np.inf
    dte_max = -np.inf
    n_separated = 0.0
    n_back = 0.0
    n_samples = 0.0
    delta_now = mesh_deflection(state, phase0, p)
    delta_twin = 0.0
    for period in range(n_total):
        recording = period >= n_transient
        if recording and lyapunov and period == n_transient:
            # seed the twin along a fixed direction (deterministic), at scaled distance d0
            f_mesh0 = p[P_TEETH_P] * ramp_value(speed_bp_rpm, step_global * inv_span) / 60.0
            vel_scale = length_m * TWO_PI * f_mesh0
            w = lyapunov_d0 / math.sqrt(N_STATE)
            for i in range(5):
                twin[i] = state[i] + w * length_m
            for i in range(5, N_STATE):
                twin[i] = state[i] + w * vel_scale
            delta_twin = mesh_deflection(twin, phase0 + step_global * h, p)
        if recording and period == n_transient:
            dte_shift = state[S_X]
            time_record0 = time
        torque_abs = _set_period_values(
            period_values,
            p,
            speed_bp_rpm,
            torque_bp_nm,
            step_global * inv_span,
            (step_global + n_steps) * inv_span,
        )
        if torque_abs >= 0.0 and torque_abs != tab_torque_abs:
            tabulate_stiffness_grid(
                table, ln_torque_grid, torque_abs, phase0, n_steps, row_table, row_grid, grid_k
            )
            tab_torque_abs = torque_abs
        period_constant = period_values[PV_SPEED_CONSTANT] != 0.0 and period_values[PV_TORQUE_CONSTANT] != 0.0
        f_mesh_period = period_values[PV_F_MESH]
        if period_constant:
            stage_constants(stage, period_values)
            stage_src = stage
        else:
            tabulate_period_stages(
                period_stage,
                n_steps,
                step_global,
                phase0,
                inv_span,
                p,
                table,
                ln_torque_grid,
                speed_bp_rpm,
                torque_bp_nm,
                grid_ste,
                period_values,
            )
            stage_src = period_stage
        twin_on = recording and lyapunov
        zone_changed = False
        j = 0
        while j < n_steps:
            # unsplit steps: this loop makes no call (a call in the loop would cost the step loop about
            # half its speed: every float live across it is spilled); a step whose contact zone changes
            # is left, undone, to the general step below
            while j < n_steps:
                if period_constant:
                    stage_inputs_constant(stage, j, n_steps, f_mesh_period, grid_ste, grid_k)
                    o0 = 0
                else:
                    o0 = 2 * j * N_STAGE_VALUES
                zone0 = contact_zone(delta_now, b)
                for i in range(N_STATE):
                    start[i] = state[i]
                dt = rk4_step_stages(state, h, stage_src, o0, p, ZONE_AUTO, k1, k2, k3, k4, tmp)
                delta1 = (
                    (state[S_X] + state[S_Z_P] - state[S_Z_G]) * p[P_COS_BETA_B]
                    + (state[S_Y_P] - state[S_Y_G]) * p[P_SIN_BETA_B]
                    - stage_src[o0 + 2 * N_STAGE_VALUES + SV_STE]
                )
                total = 0.0
                for i in range(N_STATE):
                    total += state[i]
                zone_changed = contact_zone(delta1, b) != zone0 and math.isfinite(delta1)
                undo = zone_changed or not (math.isfinite(total) and abs(state[S_X]) <= bound)
                delta1_twin = 0.0
                if twin_on and not undo:
                    zone0_twin = contact_zone(delta_twin, b)
                    for i in range(N_STATE):
                        twin_start[i] = twin[i]
                    rk4_step_stages(twin, h, stage_src, o0, p, ZONE_AUTO, k1, k2, k3, k4, tmp)
                    delta1_twin = (
                        (twin[S_X] + twin[S_Z_P] - twin[S_Z_G]) * p[P_COS_BETA_B]
                        + (twin[S_Y_P] - twin[S_Y_G]) * p[P_SIN_BETA_B]
                        - stage_src[o0 + 2 * N_STAGE_VALUES + SV_STE]
                    )
                    if contact_zone(delta1_twin, b) != zone0_twin and math.isfinite(delta1_twin):
                        undo = True
                        for i in range(N_STATE):
                            twin[i] = twin_start[i]
                if undo:
                    # undone: the general step below redoes it (split, or reports the status)
                    for i in range(N_STATE):
                        state[i] = start[i]
                    break
                delta_now = delta1
                if twin_on:
                    delta_twin = delta1_twin
                step_global += 1
                time += dt
                if recording:
                    x = state[S_X]
                    dx = x - dte_shift
                    dte_sum += dx
                    dte_sqsum += dx * dx
                    dte_min = min(dte_min, x)
                    dte_max = max(dte_max, x)
                    if abs(delta_now) <= b:
                        n_separated += 1.0
                    elif delta_now < 0.0:
                        n_back += 1.0
                    n_samples += 1.0
                    if trajectory_every > 0:
                        k_rec = (period - n_transient) * n_steps + j + 1
                        if k_rec % trajectory_every == 0 and i_traj < n_traj:
                            for i in range(N_STATE):
                                out_trajectory[i_traj, i] = state[i]
                            out_trajectory_time[i_traj] = time
                            i_traj += 1
                j += 1
            if j >= n_steps:
                break
            phase = phase0 + step_global * h
            fraction = step_global * inv_span
            if period_constant:
                stage_inputs_constant(stage, j, n_steps, f_mesh_period, grid_ste, grid_k)
                o0 = 0
            else:
                o0 = 2 * j * N_STAGE_VALUES
            if zone_changed:
                # the undone trial step left the zone (``start`` still holds the step start): split it
                # (what rk4_step_grid_events would do after repeating the same trial step)
                dt, delta_now = _split_event_step_grid(
                    state,
                    start,
                    h,
                    stage_src,
                    o0,
                    phase,
                    fraction,
                    inv_span,
                    p,
                    split_tab,
                    split_grid,
                    speed_bp_rpm,
                    torque_bp_nm,
                    period_values,
                    split_stage,
                    contact_zone(delta_now, b),
                    delta_now,
                    k1,
                    k2,
                    k3,
                    k4,
                    tmp,
                )
            else:
                dt, delta_now = rk4_step_grid_events(
                    state,
                    h,
                    stage_src,
                    o0,
                    phase,
                    fraction,
                    inv_span,
                    p,
                    split_tab,
                    split_grid,
                    speed_bp_rpm,
                    torque_bp_nm,
                    period_values,
                    split_stage,
                    k1,
                    k2,
                    k3,
                    k4,
                    tmp,
                    start,
                    delta_now,
                )
            if recording and lyapunov:
                _, delta_twin = rk4_step_grid_events(
                    twin,
                    h,
                    stage_src,
                    o0,
                    phase,
                    fraction,
                    inv_span,
                    p,
                    split_tab,
                    split_grid,
                    speed_bp_rpm,
                    torque_bp_nm,
                    period_values,
                    split_stage,
                    k1,
                    k2,
                    k3,
                    k4,
                    tmp,
                    start,
                    delta_twin,
                )
            step_global += 1
            status = _state_status(state, bound)
            if status != STATUS_OK:
                _write_stats(
                    out_stats,
                    dte_shift,
                    dte_sum,
                    dte_sqsum,
                    dte_min,
                    dte_max,
                    n_separated,
                    n_back,
                    n_samples,
                )
                out_stats[ST_FINAL_PHASE] = phase0 + step_global * h
                out_stats[ST_FINAL_TIME] = time + dt
                out_stats[ST_N_TOTAL_STEPS] = step_global
                return status
            time += dt
            if recording:
                x = state[S_X]
                dx = x - dte_shift
                dte_sum += dx
                dte_sqsum += dx * dx
                dte_min = min(dte_min, x)  # branch-free (x is finite: checked above)
                dte_max = max(dte_max, x)
                if abs(delta_now) <= b:
                    n_separated += 1.0
                elif delta_now < 0.0:
                    n_back += 1.0
                n_samples += 1.0
                if trajectory_every > 0:
                    k_rec = (period - n_transient) * n_steps + j + 1
                    if k_rec % trajectory_every == 0 and i_traj < n_traj:
                        for i in range(N_STATE):
                            out_trajectory[i_traj, i] = state[i]
                        out_trajectory_time[i_traj] = time
                        i_traj += 1
            j += 1
        if recording:
            r = period - n_transient
            for i in range(N_STATE):
                out_poincare[r, i] = state[i]
            if lyapunov:
                f_mesh = p[P_TEETH_P] * ramp_value(speed_bp_rpm, step_global * inv_span) / 60.0
                vel_scale = length_m * TWO_PI * f_mesh
                d = _lyapunov_distance(state, twin, length_m, vel_scale)
                if d > 0.0 and math.isfinite(d):
                    out_stats[ST_LYAP_LOG_SUM] += math.log(d / lyapunov_d0)
                    ratio = lyapunov_d0 / d
                    for i in range(N_STATE):
                        twin[i] = state[i] + ratio * (twin[i] - state[i])
                else:
                    # coincident or lost twin: reseed along the fixed direction
                    w = lyapunov_d0 / math.sqrt(N_STATE)
                    for i in range(5):
                        twin[i] = state[i] + w * length_m
                    for i in range(5, N_STATE):
                        twin[i] = state[i] + w * vel_scale
                delta_twin = mesh_deflection(twin, phase0 + step_global * h, p)
    _write_stats(out_stats, dte_shift, dte_sum, dte_sqsum, dte_min, dte_max, n_separated, n_back, n_samples)
    out_stats[ST_LYAP_TIME] = time - time_record0
    out_stats[ST_FINAL_PHASE] = phase0 + step_global * h
    out_stats[ST_FINAL_TIME] = time
    out_stats[ST_N_TOTAL_STEPS] = step_global
    return STATUS_OK


@njit(cache=True, nogil=True)
def integrate_stretch(
    state,
    phase0,
    time0,
    n_transient,
    n_record,
    n_steps,
    p,
    table,
    ln_torque_grid,
    speed_bp_rpm,
    torque_bp_nm,
    trajectory_every,
    lyapunov,
    lyapunov_d0,
    out_poincare,
    out_trajectory,
    out_trajectory_time,
    out_stats,
):
    """One compiled call for a whole stretch: allocates its work arrays once, then
    :func:`integrate_stretch_core`.

    ``out_stats[ST_LYAP_TIME]`` is the duration of the recorded part (s), over which the Lyapunov sum runs.
    """
    k1 = np.empty(N_STATE)
    k2 = np.empty(N_STATE)
    k3 = np.empty(N_STATE)
    k4 = np.empty(N_STATE)
    tmp = np.empty(N_STATE)
    twin = np.empty(N_STATE)
    start = np.empty(N_STATE)
    row_table = np.empty((1, table.shape[1]))
    row_grid = np.zeros(1)
    grid_ste = np.empty((2, 2 * n_steps))
    grid_k = np.empty((2, 2 * n_steps))
    period_values = np.zeros(N_PERIOD_VALUES)
    stage_work = np.zeros(stage_work_length(n_steps))
    twin_start = np.empty(N_STATE)
    status = integrate_stretch_core(
        state,
        phase0,
        time0,
        n_transient,
        n_record,
        n_steps,
        p,
        table,
        ln_torque_grid,
        speed_bp_rpm,
        torque_bp_nm,
        trajectory_every,
        lyapunov,
        lyapunov_d0,
        out_poincare,
        out_trajectory,
        out_trajectory_time,
        out_stats,
        k1,
        k2,
        k3,
        k4,
        tmp,
        twin,
        start,
        row_table,
        row_grid,
        grid_ste,
        grid_k,
        period_values,
        stage_work,
        twin_start,
    )
    return status


@njit(cache=True, parallel=True)
def sweep_branches(
    branch_points,
    col_start,
    col_end,
    branch_states,
    branch_phases,
    branch_valid,
    initial_states,
    initial_phase,
    params,
    speeds_rpm,
    torques_nm,
    n_steps,
    n_transient,
    n_record,
    continuation,
    table,
    ln_torque_grid,
    lyapunov,
    lyapunov_d0,
    out_poincare,
    out_stats,
    out_status,
):
    """Integrate sweep points branch by branch, branches in parallel (``prange``), points in order inside one.

    Along a branch the state and the mesh phase are carried from each point to the next (continuation)
    unless ``continuation`` is False or the previous point failed; then the point starts from its
    ``initial_states`` row at ``initial_phase``.  Only columns ``col_start[j] .. col_end[j] - 1`` of branch
    ``j`` are processed, so the caller can advance a progress bar between calls; the carried state lives in
    ``branch_states``, ``branch_phases`` and ``branch_valid`` between calls.  Each point writes its own rows
    of the outputs, so the results do not depend on the number of threads.

    :param branch_points: int64 (n_branches, n_columns) point index per branch position, -1 for none.
    :param col_start: int64 (n_branches,) first column to process in each branch.
    :param col_end: int64 (n_branches,) one past the last column to process.
    :param branch_states: float64 (n_branches, N_STATE) carried states (in/out).
    :param branch_phases: float64 (n_branches,) carried mesh phases (in/out).
    :param branch_valid: int64 (n_branches,) 1 when the carried state may be continued (in/out).
    :param initial_states: float64 (n_points, N_STATE) start states of points that are not continued.
    :param initial_phase: mesh phase of those starts (mesh cycles).
    :param params: float64 (n_points, N_PARAM) packed parameters per point.
    :param speeds_rpm: float64 (n_points, n_speed_breakpoints) pinion speed per point.
    :param torques_nm: float64 (n_points, n_torque_breakpoints) pinion torque per point.
    :param n_steps: int64 (n_points,) RK4 steps per mesh period.
    :param n_transient: int64 (n_points,) discarded periods per point.
    :param n_record: recorded periods (all points).
    :param out_poincare: float64 (n_points, n_record, N_STATE).
    :param out_stats: float64 (n_points, N_STAT).
    :param out_status: int64 (n_points,) kernel status per point (STATUS_NOT_RUN until integrated).
    """
    n_branches = branch_points.shape[0]
    n_steps_max = 1
    for i in range(n_steps.shape[0]):
        n_steps_max = max(n_steps_max, n_steps[i])
    for j in prange(n_branches):
        # the small vectors written at every RK4 stage share one thread-private block, padded by a cache line
        # at both ends, so two threads never write the same cache line (no false sharing)
        pad = 8
        vectors = np.empty(2 * pad + 9 * N_STATE + N_PERIOD_VALUES)
        state = vectors[pad : pad + N_STATE]
        k1 = vectors[pad + N_STATE : pad + 2 * N_STATE]
        k2 = vectors[pad + 2 * N_STATE : pad + 3 * N_STATE]
        k3 = vectors[pad + 3 * N_STATE : pad + 4 * N_STATE]
        k4 = vectors[pad + 4 * N_STATE : pad + 5 * N_STATE]
        tmp = vectors[pad + 5 * N_STATE : pad + 6 * N_STATE]
        twin = vectors[pad + 6 * N_STATE : pad + 7 * N_STATE]
        start = vectors[pad + 7 * N_STATE : pad + 8 * N_STATE]
        twin_start = vectors[pad + 8 * N_STATE : pad + 9 * N_STATE]
        period_values = vectors[pad + 9 * N_STATE : pad + 9 * N_STATE + N_PERIOD_VALUES]
        stage_block = np.empty(2 * pad + stage_work_length(n_steps_max))
        stage_work = stage_block[pad : stage_block.shape[0] - pad]
        row_table = np.empty((1, table.shape[1]))
        row_grid = np.zeros(1)
        grid_ste = np.empty((2, 2 * n_steps_max))
        grid_k = np.empty((2, 2 * n_steps_max))
        no_trajectory = np.empty((0, N_STATE))
        no_trajectory_time = np.empty(0)
        for c in range(col_start[j], col_end[j]):
            point = branch_points[j, c]
            if point < 0:
                continue
            if continuation and branch_valid[j] == 1:
                for i in range(N_STATE):
                    state[i] = branch_states[j, i]
                phase = branch_phases[j]
            else:
                for i in range(N_STATE):
                    state[i] = initial_states[point, i]
                phase = initial_phase
            status = integrate_stretch_core(
                state,
                phase,
                0.0,
                n_transient[point],
                n_record,
                n_steps[point],
                params[point],
                table,
                ln_torque_grid,
                speeds_rpm[point],
                torques_nm[point],
                0,
                lyapunov,
                lyapunov_d0,
                out_poincare[point],
                no_trajectory,
                no_trajectory_time,
                out_stats[point],
                k1,
                k2,
                k3,
                k4,
                tmp,
                twin,
                start,
                row_table,
                row_grid,
                grid_ste,
                grid_k,
                period_values,
                stage_work,
                twin_start,
            )
            out_status[point] = status
            if status == STATUS_OK:
                for i in range(N_STATE):
                    branch_states[j, i] = state[i]
                final_phase = out_stats[point, ST_FINAL_PHASE]
                # keep the carried phase small (only its fractional part matters) without moving the section
                branch_phases[j] = final_phase - math.floor(final_phase - initial_phase)
                branch_valid[j] = 1
            else:
                branch_valid[j] = 0


@njit(cache=True, parallel=True)
def integrate_stretches(
    active,
    states,
    phase0s,
    time0s,
    n_transients,
    n_records,
    n_steps,
    params,
    tables,
    ln_torque_grids,
    speeds_bp_rpm,
    torques_bp_nm,
    trajectory_every,
    lyapunov,
    lyapunov_d0,
    out_poincare,
    out_trajectory,
    out_trajectory_time,
    out_stats,
    out_status,
):
    """Several independent stretches at once (``prange`` over them): stretch ``j`` is
    ``integrate_stretch`` on entry ``j`` of every argument, skipped where ``active[j]`` is False.

    The array arguments are tuples of arrays (one per stretch, each as for :func:`integrate_stretch`), the
    scalar ones arrays (float64: ``phase0s``, ``time0s``, ``lyapunov_d0``; int64: ``n_transients``,
    ``n_records``, ``n_steps``, ``trajectory_every``; bool: ``lyapunov``, ``active``).  Each stretch writes
    only into its own arrays, and ``out_status[j]`` receives its status: the results are those of the
    sequential calls, bit for bit, whatever the number of threads.
    """
    for j in prange(active.shape[0]):
        if active[j]:
            out_status[j] = integrate_stretch(
                states[j],
                phase0s[j],
                time0s[j],
                n_transients[j],
                n_records[j],
                n_steps[j],
                params[j],
                tables[j],
                ln_torque_grids[j],
                speeds_bp_rpm[j],
                torques_bp_nm[j],
                trajectory_every[j],
                lyapunov[j],
                lyapunov_d0[j],
                out_poincare[j],
                out_trajectory[j],
                out_trajectory_time[j],
                out_stats[j],
            )
