"""Stage inputs of the RK4 steps: the speed and torque ramps, the half-step grid, period values, stage blocks.

**Ramps.**  The pinion speed ``n_p`` (rpm, > 0) and the pinion torque ``T`` (N m, any sign) are piecewise
linear in phase, their breakpoints spread uniformly over the whole stretch (transient + recorded);
:func:`ramp_value` reads them at a fraction of the stretch, :func:`constant_over` tells whether a mesh period
sees one constant value.

**The half-step grid.**  At a fixed step ``h = 1/n_steps`` in mesh phase every RK4 stage of an unsplit step
falls on the grid ``phase0 + m h/2``, ``2 n_steps`` points per mesh period.  The excitation (STE e,
de/dphase, half backlash b, db/dphase; :func:`.force_law.excitation_at`) is tabulated there
(:func:`tabulate_ste_grid`) once per stretch when it repeats every mesh cycle, else once per mesh period (the
teeth-driven excitation of tooth-indexed errors spans several cycles); both flanks' stiffness once per run
of mesh periods at one constant torque (:func:`tabulate_stiffness_grid`, on the table row blended once at
that torque).  The values the stages need then come from index loads that do not depend on the state: the
out-of-order core has them ready before the dependency chain of the step needs them, and the flank is
selected after delta (no lookup waits for it).

**The stiffness table** the kernels read is ``(n_torque, 2 n_phase)``: columns ``[0, n_phase)`` the drive
flank at the mesh phase, ``[n_phase, 2 n_phase)`` the coast flank read at the mirrored phase
(:func:`ecvt_gym.gear._mesh_stiffness_kernel.phase_cell` with ``coast=True``).  The slice TVMS stores the same
table twice (one flank mirrors the other); the loaded contact stores the coast flank's own secant
stiffness, pre-mirrored.

**Period values and stage blocks.**  Per mesh period :func:`set_period_values` checks whether the speed and
the torque are constant over it; then dt/dphase, ``dt/dphase / m`` for the three masses and ``T / r_bp`` are
formed once for the period (mass divisions become multiplications) and a step's three stage blocks (start,
middle, end phase; ``STAGE_*`` layout) are filled by grid loads (:func:`stage_inputs_constant`).  A period
where the speed or the torque ramps tabulates its ``2 n_steps + 1`` half-step points once
(:func:`tabulate_period_stages`), off the step loop.  The inner points of an event split, off the grid, are
formed on the fly (:func:`stage_block_at`).
"""

from __future__ import annotations

import math

from numba import njit

from ..._jit import HELPER, KERNEL
from ...gear._mesh_stiffness_kernel import phase_cell, torque_coordinate
from .. import _layout as L
from .force_law import excitation_at


@njit(**KERNEL)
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


@njit(**HELPER)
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


@njit(**HELPER)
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


@njit(**KERNEL, inline="always")
def flank_pair(table, n_phase, i0, ft, phase):
    """Drive and coast stiffness at ``phase`` from table rows ``i0``, ``i0 + 1`` blended by ``ft`` (the
    arithmetic of :func:`mesh_stiffness_interp`, the torque coordinate found once for both flanks);
    ``n_phase`` columns per flank (the module docstring's table layout)."""
    out = 0.0
    coast_value = 0.0
    for flank in range(2):
        j0, j1, fp = phase_cell(phase, n_phase, flank == 1)
        j0 += flank * n_phase
        j1 += flank * n_phase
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


@njit(**HELPER)
def tabulate_ste_grid(phase0, n_steps, p, excitation, grid_ste):
    """Excitation on the half-step grid of the mesh period from ``phase0``: ``grid_ste[:, m]`` = (e,
    de/dphase, b, db/dphase) (m, m per cycle) at phase ``phase0 + m / (2 n_steps)``, ``m = 0 .. 2 n_steps``
    (:func:`.force_law.excitation_at`; ``grid_ste`` is (4, 2 n_steps + 1)).  An excitation that repeats every
    mesh cycle gets its last column copied from the first (the same point one period on)."""
    half = 0.5 / n_steps
    n = 2 * n_steps
    last = n if p[L.P_EXCITATION_CYCLES] > 1.0 else n - 1
    for m in range(last + 1):
        e, e_rate, b, b_rate = excitation_at(phase0 + m * half, p, excitation)
        grid_ste[0, m] = e
        grid_ste[1, m] = e_rate
        grid_ste[2, m] = b
        grid_ste[3, m] = b_rate
    if last < n:
        for r in range(4):
            grid_ste[r, n] = grid_ste[r, 0]


@njit(**HELPER)
def tabulate_stiffness_grid(
    table, ln_torque_grid, torque_abs_nm, phase0, n_steps, row_table, row_grid, grid_k
):
    """Both flanks' TVMS at |torque| on the half-step grid: ``grid_k[0, m]`` drive, ``grid_k[1, m]`` coast.

    The table row at the torque is blended once into ``row_table`` (1, n_phase) (``row_grid`` (1,)), then read
    at each grid phase by the one-row branch of :func:`flank_pair` (the arithmetic of
    :func:`mesh_stiffness_interp` on a one-row table, the same bilinear value as the full table; written out
    here because the general lookup, with its torque search and ``math.log`` in the loop, is 6x slower).
    """
    tab = table
    if table.shape[0] > 1:
        blend_torque_row(table, ln_torque_grid, torque_abs_nm, row_table)
        row_grid[0] = 0.0
        tab = row_table
    n_phase = tab.shape[1] // 2
    half = 0.5 / n_steps
    for m in range(2 * n_steps):
        ph = phase0 + m * half
        k_drive, k_coast = flank_pair(tab, n_phase, 0, 0.0, ph)
        grid_k[0, m] = k_drive
        grid_k[1, m] = k_coast


@njit(**HELPER)
def set_period_values(period_values, p, speed_bp_rpm, torque_bp_nm, fraction_a, fraction_b):
    """Fill the speed/torque entries of ``period_values`` for one mesh period at stretch fractions [a, b].

    Returns the |torque| the stiffness grid must hold (or -1.0 when the torque ramps over the period).
    """
    if constant_over(speed_bp_rpm, fraction_a, fraction_b):
        f_mesh = p[L.P_TEETH_P] * ramp_value(speed_bp_rpm, fraction_a) / 60.0
        dt_dphase = 1.0 / f_mesh
        period_values[L.PERIOD_SPEED_CONSTANT] = 1.0
        period_values[L.PERIOD_F_MESH] = f_mesh
        period_values[L.PERIOD_DT_DPHASE] = dt_dphase
        period_values[L.PERIOD_Q_P] = dt_dphase * period_values[L.PERIOD_INV_M_P]
        period_values[L.PERIOD_Q_G] = dt_dphase * period_values[L.PERIOD_INV_M_G]
        period_values[L.PERIOD_Q_E] = dt_dphase * period_values[L.PERIOD_INV_M_E]
    else:
        period_values[L.PERIOD_SPEED_CONSTANT] = 0.0
    if constant_over(torque_bp_nm, fraction_a, fraction_b):
        torque_nm = ramp_value(torque_bp_nm, fraction_a)
        period_values[L.PERIOD_TORQUE_CONSTANT] = 1.0
        period_values[L.PERIOD_FORCE_X] = torque_nm / p[L.P_BASE_RADIUS_P]
        return abs(torque_nm)
    period_values[L.PERIOD_TORQUE_CONSTANT] = 0.0
    return -1.0


@njit(**HELPER)
def stage_constants(stage, period_values):
    """The speed and torque entries of the three stage blocks, for a period at constant speed and torque."""
    for k in range(3):
        o = k * L.N_STAGE_VALUES
        stage[o + L.STAGE_DT_DPHASE] = period_values[L.PERIOD_DT_DPHASE]
        stage[o + L.STAGE_Q_P] = period_values[L.PERIOD_Q_P]
        stage[o + L.STAGE_Q_G] = period_values[L.PERIOD_Q_G]
        stage[o + L.STAGE_Q_E] = period_values[L.PERIOD_Q_E]
        stage[o + L.STAGE_FORCE_X] = period_values[L.PERIOD_FORCE_X]


@njit(**KERNEL, inline="always")
def _grid_stage(stage, o, m, mk, f_mesh, grid_ste, grid_k):
    """Phase entries of stage block ``o`` from excitation column ``m`` and stiffness column ``mk``."""
    stage[o + L.STAGE_STE] = grid_ste[0, m]
    stage[o + L.STAGE_STE_RATE] = grid_ste[1, m] * f_mesh
    stage[o + L.STAGE_HALF_BACKLASH] = grid_ste[2, m]
    stage[o + L.STAGE_HALF_BACKLASH_RATE] = grid_ste[3, m] * f_mesh
    stage[o + L.STAGE_K_DRIVE] = grid_k[0, mk]
    stage[o + L.STAGE_K_COAST] = grid_k[1, mk]


@njit(**KERNEL, inline="always")
def stage_inputs_constant(stage, j, n_steps, f_mesh, grid_ste, grid_k):
    """Phase entries of the stage inputs of step ``j`` at constant speed and torque (grid loads only; the
    other entries were set once for the period by :func:`stage_constants`).

    The excitation grid has ``2 n_steps + 1`` columns (its last one is the next period's start); the
    stiffness grid repeats every mesh cycle (``2 n_steps`` columns, periodic).
    """
    m0 = 2 * j
    m2 = m0 + 2
    mk2 = m2 if m2 < 2 * n_steps else 0
    _grid_stage(stage, 0, m0, m0, f_mesh, grid_ste, grid_k)
    _grid_stage(stage, L.N_STAGE_VALUES, m0 + 1, m0 + 1, f_mesh, grid_ste, grid_k)
    _grid_stage(stage, 2 * L.N_STAGE_VALUES, m2, mk2, f_mesh, grid_ste, grid_k)


@njit(**HELPER)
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
    from the speed ramp, else taken from ``period_values``; both flanks' TVMS are looked up at the point's
    torque (one torque coordinate for both).  Done once per period, off the step loop (which then makes no
    call: ``math.log`` is one).
    :param step_a: global index of the period's first step.
    """
    h = 1.0 / n_steps
    for q in range(2 * n_steps + 1):
        j = q // 2
        k = q - 2 * j
        fraction = (step_a + j) * inv_span + 0.5 * k * inv_span
        ph = phase0 + (step_a + j) * h + 0.5 * k * h
        o = q * L.N_STAGE_VALUES
        period_stage[o + L.STAGE_STE] = grid_ste[0, q]
        if period_values[L.PERIOD_SPEED_CONSTANT] != 0.0:
            f_mesh = period_values[L.PERIOD_F_MESH]
            dt_dphase = period_values[L.PERIOD_DT_DPHASE]
        else:
            f_mesh = p[L.P_TEETH_P] * ramp_value(speed_bp_rpm, fraction) / 60.0
            dt_dphase = 1.0 / f_mesh
        period_stage[o + L.STAGE_STE_RATE] = grid_ste[1, q] * f_mesh
        period_stage[o + L.STAGE_HALF_BACKLASH] = grid_ste[2, q]
        period_stage[o + L.STAGE_HALF_BACKLASH_RATE] = grid_ste[3, q] * f_mesh
        period_stage[o + L.STAGE_DT_DPHASE] = dt_dphase
        period_stage[o + L.STAGE_Q_P] = dt_dphase * period_values[L.PERIOD_INV_M_P]
        period_stage[o + L.STAGE_Q_G] = dt_dphase * period_values[L.PERIOD_INV_M_G]
        period_stage[o + L.STAGE_Q_E] = dt_dphase * period_values[L.PERIOD_INV_M_E]
        torque_nm = ramp_value(torque_bp_nm, fraction)
        i0, ft = torque_coordinate(ln_torque_grid, abs(torque_nm))
        k_drive, k_coast = flank_pair(table, table.shape[1] // 2, i0, ft, ph)
        period_stage[o + L.STAGE_K_DRIVE] = k_drive
        period_stage[o + L.STAGE_K_COAST] = k_coast
        period_stage[o + L.STAGE_FORCE_X] = torque_nm / p[L.P_BASE_RADIUS_P]


# a call, not inlined: only the rare split step forms blocks on the fly (compile time, not speed)
@njit(**HELPER)
def stage_block_at(
    out, o, phase, fraction, p, table, ln_torque_grid, excitation, speed_bp_rpm, torque_bp_nm, inv_masses
):
    """Stage inputs at an off-grid phase (an inner point of an event split), into block ``o`` of ``out``.

    The excitation from :func:`.force_law.excitation_at`, the speed and the torque from the ramps at
    ``fraction``, both flanks' TVMS
    from ``table`` at the phase (one torque coordinate for both).  :func:`tabulate_period_stages` writes the
    same block with the STE from the grid; the two stay written out: a shared inlined helper made that
    tabulation loop 2x slower (measured, 37 -> 74 ns per point).
    :param inv_masses: the ``period_values`` array (``PERIOD_INV_M_*`` entries used).
    """
    e, e_rate, b, b_rate = excitation_at(phase, p, excitation)
    f_mesh = p[L.P_TEETH_P] * ramp_value(speed_bp_rpm, fraction) / 60.0
    dt_dphase = 1.0 / f_mesh
    torque_nm = ramp_value(torque_bp_nm, fraction)
    i0 = 0
    ft = 0.0
    if table.shape[0] > 1:
        i0, ft = torque_coordinate(ln_torque_grid, abs(torque_nm))
    k_drive, k_coast = flank_pair(table, table.shape[1] // 2, i0, ft, phase)
    out[o + L.STAGE_STE] = e
    out[o + L.STAGE_STE_RATE] = e_rate * f_mesh
    out[o + L.STAGE_HALF_BACKLASH] = b
    out[o + L.STAGE_HALF_BACKLASH_RATE] = b_rate * f_mesh
    out[o + L.STAGE_K_DRIVE] = k_drive
    out[o + L.STAGE_K_COAST] = k_coast
    out[o + L.STAGE_DT_DPHASE] = dt_dphase
    out[o + L.STAGE_Q_P] = dt_dphase * inv_masses[L.PERIOD_INV_M_P]
    out[o + L.STAGE_Q_G] = dt_dphase * inv_masses[L.PERIOD_INV_M_G]
    out[o + L.STAGE_Q_E] = dt_dphase * inv_masses[L.PERIOD_INV_M_E]
    out[o + L.STAGE_FORCE_X] = torque_nm / p[L.P_BASE_RADIUS_P]


@njit(**HELPER)
def stage_work_length(n_steps):
    """Length of the ``stage_work`` array of ``integrate_stretch`` for ``n_steps`` steps per period:
    the current step's 3 stage blocks, a ramped period's ``2 n_steps + 1`` and an event split's
    ``N_SPLIT_BLOCKS``."""
    return (2 * n_steps + 4 + L.N_SPLIT_BLOCKS) * L.N_STAGE_VALUES
