"""One stretch of the gear model in one compiled call: the step loop, its statistics and the Lyapunov twin.

**Mesh phase as the clock.**  The independent variable is the mesh phase ``phi`` in mesh cycles (one cycle =
one transverse base pitch of pinion rotation).  Each mesh period is covered by ``n_steps`` fixed RK4 steps of
``h = 1 / n_steps`` cycles, so the Poincare section (once per mesh period) falls exactly on a step boundary,
and the TVMS and the STE are read at the integrated mesh angle even when the speed varies.  Time is carried
beside the state: ``dt/dphi = 1 / f_mesh(phi)`` with ``f_mesh = z_p n_p / 60``.  A stretch is ``n_transient``
discarded mesh periods followed by ``n_record`` recorded ones; the speed and torque ramps span both.

**The step loop.**  Per mesh period the stage inputs are prepared (:mod:`.stages`); the unsplit steps then
run in an inner loop that makes no call: a call anywhere in it (the event split, ``math.log`` of a torque
lookup, a helper that is not inlined) makes LLVM keep the loop's floating-point values in memory and costs
about half the speed.  A step whose contact zone changes, or that fails the finiteness and divergence check,
is undone there and redone by the general step, which calls the event split (:mod:`.step`) and reports a
failure.

**Statistics** of the recorded part (``ST_*`` layout) are running sums over every recorded RK4 step.  Those
of the DTE coordinate, taken about its value at the start of the recorded part (less cancellation), stay in
registers and are written out at the end or at a failure.  The contact deflection, the normal mesh force
(both from the force law at the step end) and ``T / r_bp`` are stored per step into a one-period buffer and
summed once per period (and at a failure): more running sums in the step loop would spill its registers.

**Lyapunov twin.**  With a ``lyapunov_d0`` a twin trajectory, seeded at that scaled distance along a fixed
direction (deterministic), is integrated beside the state through the recorded part, on the same stage
inputs.  Once per mesh period the distance ``d`` (displacements over ``P_LYAP_LENGTH``, velocities over that
length times the mesh angular frequency) is taken, ``ln(d / d0)`` summed and the twin pulled back to ``d0``
along its direction; the largest Lyapunov exponent is the sum over the recorded time.  ``lyapunov_d0=None``
compiles a specialisation without the twin: every twin branch tests ``lyapunov_d0 is not None`` first, which
Numba prunes before typing when the argument is None, so the plain integration neither types, inlines nor
lowers the twin's second RK4 step (7 s of the 41 s first compilation, as measured).

Kernels take plain float64 arrays (layout in :mod:`ecvt_gym.dynamics._layout`), allocate nothing inside
their step loops and return a status code instead of raising: the front end turns it into an exception.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..._jit import HELPER, KERNEL
from .. import _layout as L
from .force_law import (
    TWO_PI,
    contact_zone,
    mesh_deflection,
    mesh_deflection_at_phase,
    mesh_force,
)
from .stages import (
    blend_torque_row,
    ramp_value,
    set_period_values,
    stage_constants,
    stage_inputs_constant,
    stage_work_length,
    tabulate_period_stages,
    tabulate_ste_grid,
    tabulate_stiffness_grid,
)
from .step import SPLIT_FROM_START, SPLIT_FROM_TRIAL, rk4_step_stages, split_event_step


@njit(**HELPER)
def _state_status(s, bound):
    total = 0.0
    for i in range(L.N_STATE):
        total += s[i]
    if not math.isfinite(total):
        return L.STATUS_NONFINITE
    if abs(s[L.S_X]) > bound:
        return L.STATUS_DIVERGED
    return L.STATUS_OK


@njit(**HELPER)
def _lyapunov_distance(s, twin, length_m, velocity_m_s):
    d2 = 0.0
    for i in range(L.N_DOF):
        d = (twin[i] - s[i]) / length_m
        d2 += d * d
    for i in range(L.N_DOF, L.N_STATE):
        d = (twin[i] - s[i]) / velocity_m_s
        d2 += d * d
    return math.sqrt(d2)


@njit(**HELPER)
def _twin_velocity_scale(p, speed_bp_rpm, fraction, length_m):
    """Velocity scale of the Lyapunov distance (m/s): the length scale times the mesh angular frequency at
    stretch ``fraction``."""
    f_mesh = p[L.P_TEETH_P] * ramp_value(speed_bp_rpm, fraction) / 60.0
    return length_m * TWO_PI * f_mesh


@njit(**HELPER)
def _seed_twin(twin, state, lyapunov_d0, length_m, velocity_m_s):
    """Twin of ``state`` at scaled distance ``lyapunov_d0`` along the fixed direction (1, ..., 1) / sqrt(n).

    :param velocity_m_s: velocity scale of the distance (:func:`_twin_velocity_scale`).
    """
    w = lyapunov_d0 / math.sqrt(L.N_STATE)
    for i in range(L.N_DOF):
        twin[i] = state[i] + w * length_m
    for i in range(L.N_DOF, L.N_STATE):
        twin[i] = state[i] + w * velocity_m_s


@njit(**KERNEL, inline="always")
def _record_step(sums, x, delta, half_backlash, dte_shift):
    """The running statistics ``sums`` = (dte_sum, dte_sqsum, dte_min, dte_max, n_separated, n_back,
    n_samples) after one recorded step with the DTE ``x`` (m, finite: min and max are branch-free) and the
    mesh deflection ``delta`` (m); the sums are taken about ``dte_shift`` (m)."""
    dte_sum, dte_sqsum, dte_min, dte_max, n_separated, n_back, n_samples = sums
    dx = x - dte_shift
    if abs(delta) <= half_backlash:
        n_separated += 1.0
    elif delta < 0.0:
        n_back += 1.0
    return (
        dte_sum + dx,
        dte_sqsum + dx * dx,
        min(dte_min, x),
        max(dte_max, x),
        n_separated,
        n_back,
        n_samples + 1.0,
    )


@njit(**KERNEL, inline="always")
def _store_mesh_step(mesh_steps, j, state, stages, o_end, p):
    """Column ``j`` of ``mesh_steps`` (3, n_steps): the contact deflection f(delta) (m), the normal mesh force
    F_n (N) and T / r_bp (N) at the end of a recorded step, from the force law with the step end's stage
    block ``stages[o_end]``.  Stores, not running sums: the step loop keeps no more values live (a period's
    sums are formed after it by :func:`_add_mesh_period`)."""
    force, deflection = mesh_force(state, stages, o_end, p, int(L.ZONE_AUTO))
    mesh_steps[0, j] = deflection
    mesh_steps[1, j] = force
    mesh_steps[2, j] = stages[o_end + L.STAGE_FORCE_X]


@njit(**KERNEL, inline="always")
def _record_step_end(
    sums, state, delta, half_backlash, dte_shift, mesh_steps, j, stages, o0, p, trajectory, k_rec
):
    """Record the end of step ``j`` (stage blocks from ``stages[o0]``) of a recorded period: the running
    statistics (:func:`_record_step`), the mesh column (:func:`_store_mesh_step`) and, every k-th recorded
    step ``k_rec``, the trajectory sample (:func:`_store_sample`; ``trajectory`` = ``(out_trajectory,
    out_trajectory_time, trajectory_every, i_traj, time)``).  Returns ``(sums, i_traj)``."""
    out_trajectory, out_trajectory_time, trajectory_every, i_traj, time = trajectory
    sums = _record_step(sums, state[L.S_X], delta, half_backlash, dte_shift)
    _store_mesh_step(mesh_steps, j, state, stages, o0 + 2 * L.N_STAGE_VALUES, p)
    i_traj = _store_sample(out_trajectory, out_trajectory_time, i_traj, state, time, k_rec, trajectory_every)
    return sums, i_traj


@njit(**HELPER)
def _add_mesh_period(out_stats, mesh_steps, n, inv_cos_beta_b):
    """Add the first ``n`` columns of ``mesh_steps`` (see :func:`_store_mesh_step`) to the mesh statistics
    of ``out_stats``: sums and extremes of the contact deflection and the mesh force, the sum of the static
    force ``T / (r_bp cos beta_b)`` (``inv_cos_beta_b`` = 1 / cos beta_b)."""
    defl_sum = 0.0
    defl_sqsum = 0.0
    defl_min = out_stats[L.ST_CONTACT_DEFLECTION_MIN]
    defl_max = out_stats[L.ST_CONTACT_DEFLECTION_MAX]
    force_sum = 0.0
    force_min = out_stats[L.ST_MESH_FORCE_MIN]
    force_max = out_stats[L.ST_MESH_FORCE_MAX]
    force_x_sum = 0.0
    for j in range(n):
        d = mesh_steps[0, j]
        f = mesh_steps[1, j]
        defl_sum += d
        defl_sqsum += d * d
        defl_min = min(defl_min, d)
        defl_max = max(defl_max, d)
        force_sum += f
        force_min = min(force_min, f)
        force_max = max(force_max, f)
        force_x_sum += mesh_steps[2, j]
    out_stats[L.ST_CONTACT_DEFLECTION_SUM] += defl_sum
    out_stats[L.ST_CONTACT_DEFLECTION_SQSUM] += defl_sqsum
    out_stats[L.ST_CONTACT_DEFLECTION_MIN] = defl_min
    out_stats[L.ST_CONTACT_DEFLECTION_MAX] = defl_max
    out_stats[L.ST_MESH_FORCE_SUM] += force_sum
    out_stats[L.ST_MESH_FORCE_MIN] = force_min
    out_stats[L.ST_MESH_FORCE_MAX] = force_max
    out_stats[L.ST_STATIC_FORCE_SUM] += force_x_sum * inv_cos_beta_b


@njit(**KERNEL, inline="always")
def _store_sample(out_trajectory, out_trajectory_time, i_traj, state, time, k_rec, trajectory_every):
    """Store ``state`` and ``time`` as trajectory row ``i_traj`` when ``k_rec`` (the recorded step's number
    from 1) is a multiple of ``trajectory_every`` > 0 and a row is left; returns the next row."""
    if trajectory_every > 0 and k_rec % trajectory_every == 0 and i_traj < out_trajectory.shape[0]:
        for i in range(L.N_STATE):
            out_trajectory[i_traj, i] = state[i]
        out_trajectory_time[i_traj] = time
        return i_traj + 1
    return i_traj


@njit(**HELPER)
def _write_stats(out_stats, dte_shift, sums):
    dte_sum, dte_sqsum, dte_min, dte_max, n_separated, n_back, n_samples = sums
    out_stats[L.ST_DTE_SHIFT] = dte_shift
    out_stats[L.ST_DTE_SUM] = dte_sum
    out_stats[L.ST_DTE_SQSUM] = dte_sqsum
    out_stats[L.ST_DTE_MIN] = dte_min
    out_stats[L.ST_DTE_MAX] = dte_max
    out_stats[L.ST_N_SEPARATED] = n_separated
    out_stats[L.ST_N_BACK] = n_back
    out_stats[L.ST_N_SAMPLES] = n_samples


# KERNEL's error_model="numpy": a division by zero gives inf or nan, reported by the status code; without the
# exception path of every division the first compilation is about 5 s shorter, the results the same
@njit(**KERNEL)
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
    excitation,
    speed_bp_rpm,
    torque_bp_nm,
    trajectory_every,
    lyapunov_d0,
    out_poincare,
    out_trajectory,
    out_trajectory_time,
    out_stats,
):
    """Integrate ``n_transient + n_record`` mesh periods in place on ``state``; returns a status code.

    :param state: float64 (N_STATE,) initial state, overwritten by the final (or last finite) state.
    :param phase0: mesh phase at the start (mesh cycles).
    :param time0: time at the start (s).
    :param n_transient: discarded mesh periods.
    :param n_record: recorded mesh periods.
    :param n_steps: RK4 steps per mesh period.
    :param table: float64 (n_torque, 2 n_phase) both flanks' mesh stiffness (N/m; :mod:`.stages` layout).
    :param ln_torque_grid: float64 (n_torque,) ln of the table rows' torques (N m).
    :param excitation: float64 (N_EXC_ROWS, n) the teeth-driven excitation (:func:`.force_law.excitation_at`;
        not read with the sinusoidal STE, ``p[P_EXCITATION_CYCLES] = 0``).
    :param trajectory_every: > 0: store every k-th step of the recorded part in ``out_trajectory``.
    :param lyapunov_d0: None: no Lyapunov exponent; a float: integrate a twin trajectory during the recorded
        part at this initial and renormalised distance (scaled, dimensionless), renormalised once per period.
        Each is its own compiled specialisation: every twin branch starts with ``lyapunov_d0 is not None``
        (a test on the argument itself, which Numba prunes when it is None; keep it so).
    :param out_poincare: float64 (n_record, N_STATE), state at the end of each recorded period.
    :param out_trajectory: float64 (n_record * n_steps // trajectory_every, N_STATE) or (0, N_STATE).
    :param out_trajectory_time: float64 matching ``out_trajectory`` rows (s).
    :param out_stats: float64 (N_STAT,) statistics, see ``_layout``.
    :return: ``STATUS_OK``, or the ``STATUS_*`` code of the failure (``out_stats`` then holds the statistics
        up to it, ``ST_FINAL_PHASE`` and ``ST_FINAL_TIME`` where it happened).

    ``out_stats[ST_LYAP_TIME]`` is the duration of the recorded part (s), over which the Lyapunov sum runs.
    """
    # work arrays, allocated once per stretch (the step loop allocates nothing): RK4 stages, the step start,
    # the twin and its step start (N_STATE,); the TVMS row at a constant torque (a one-row table, the same
    # bilinear value as the full table without the per-call torque search) and its torque grid; the STE
    # and its rate, and both flanks' TVMS, on the half-step grid; the period values; the stage blocks of
    # the current step (3), of a ramped period's 2 n_steps + 1 half-step points and of an event split
    k1 = np.empty(L.N_STATE)
    k2 = np.empty(L.N_STATE)
    k3 = np.empty(L.N_STATE)
    k4 = np.empty(L.N_STATE)
    tmp = np.empty(L.N_STATE)
    start = np.empty(L.N_STATE)
    twin = np.empty(L.N_STATE)
    twin_start = np.empty(L.N_STATE)
    row_table = np.empty((1, table.shape[1]))
    row_grid = np.empty(1)
    grid_ste = np.empty((4, 2 * n_steps + 1))
    grid_k = np.empty((2, 2 * n_steps))
    mesh_steps = np.empty((3, n_steps))
    period_values = np.empty(L.N_PERIOD_VALUES)
    stage_work = np.empty(stage_work_length(n_steps))
    # zeroed by loops: np.zeros would be one more compiled function on the first call
    row_grid[0] = 0.0
    for i in range(L.N_PERIOD_VALUES):
        period_values[i] = 0.0
    for i in range(stage_work.shape[0]):
        stage_work[i] = 0.0
    for i in range(L.N_STAT):
        out_stats[i] = 0.0
    out_stats[L.ST_DTE_MIN] = np.inf
    out_stats[L.ST_DTE_MAX] = -np.inf
    out_stats[L.ST_CONTACT_DEFLECTION_MIN] = np.inf
    out_stats[L.ST_CONTACT_DEFLECTION_MAX] = -np.inf
    out_stats[L.ST_MESH_FORCE_MIN] = np.inf
    out_stats[L.ST_MESH_FORCE_MAX] = -np.inf
    n_total = n_transient + n_record
    h = 1.0 / n_steps
    inv_span = 1.0 / (n_total * n_steps)
    bound = p[L.P_DIVERGENCE_BOUND]
    ste_per_period = p[L.P_EXCITATION_CYCLES] > 1.0  # tooth-indexed errors: the grid changes every period
    inv_cb = 1.0 / p[L.P_COS_BETA_B]
    time = time0
    out_stats[L.ST_FINAL_PHASE] = phase0
    out_stats[L.ST_FINAL_TIME] = time0
    # the speed must stay positive over the whole stretch (piecewise linear: breakpoints suffice)
    for i in range(speed_bp_rpm.shape[0]):
        if not speed_bp_rpm[i] > 0.0:
            return L.STATUS_BAD_SPEED
    status = _state_status(state, bound)
    if status != L.STATUS_OK:
        return status
    length_m = p[L.P_LYAP_LENGTH]
    i_traj = 0
    step_global = int(0)  # noqa: UP018 - not a literal: the calls taking it would compile a copy for 0
    time_record0 = time0
    # the table the off-grid (event split) sub-steps read: the one-row table at a torque constant over the
    # whole stretch (a ramp between +T and -T passes through 0: not constant in |T|), else the full table
    split_tab = table
    split_grid = ln_torque_grid
    if table.shape[0] > 1:
        constant = True
        for i in range(1, torque_bp_nm.shape[0]):
            if torque_bp_nm[i] != torque_bp_nm[0]:
                constant = False
        if constant:
            blend_torque_row(table, ln_torque_grid, abs(torque_bp_nm[0]), row_table)
            row_grid[0] = 0.0
            split_tab = row_table
            split_grid = row_grid
    tabulate_ste_grid(phase0, n_steps, p, excitation, grid_ste)
    stage = stage_work[: 3 * L.N_STAGE_VALUES]
    period_stage = stage_work[3 * L.N_STAGE_VALUES : (2 * n_steps + 4) * L.N_STAGE_VALUES]
    split_stage = stage_work[(2 * n_steps + 4) * L.N_STAGE_VALUES : stage_work_length(n_steps)]
    period_values[L.PERIOD_INV_M_P] = 1.0 / p[L.P_MASS_P]
    period_values[L.PERIOD_INV_M_G] = 1.0 / p[L.P_MASS_G]
    period_values[L.PERIOD_INV_M_E] = 1.0 / p[L.P_MASS_E]
    split_args = (split_tab, split_grid, excitation, speed_bp_rpm, torque_bp_nm, period_values, split_stage)
    rk4_work = (k1, k2, k3, k4, tmp)
    tab_torque_abs = -1.0  # |torque| held by grid_k (-1: none yet)
    # running statistics in registers, written to out_stats at the end (or at a failure)
    dte_shift = 0.0
    sums = (0.0, 0.0, np.inf, -np.inf, 0.0, 0.0, 0.0)  # see _record_step
    delta_now, b_now = mesh_deflection_at_phase(state, phase0, p, excitation)
    delta_twin = 0.0
    for period in range(n_total):
        recording = period >= n_transient
        if lyapunov_d0 is not None and recording and period == n_transient:
            vel_scale = _twin_velocity_scale(p, speed_bp_rpm, step_global * inv_span, length_m)
            _seed_twin(twin, state, lyapunov_d0, length_m, vel_scale)
            delta_twin, _ = mesh_deflection_at_phase(twin, phase0 + step_global * h, p, excitation)
        if recording and period == n_transient:
            dte_shift = state[L.S_X]
            time_record0 = time
        torque_abs = set_period_values(
            period_values,
            p,
            speed_bp_rpm,
            torque_bp_nm,
            step_global * inv_span,
            (step_global + n_steps) * inv_span,
        )
        if ste_per_period and period > 0:
            tabulate_ste_grid(phase0 + period, n_steps, p, excitation, grid_ste)
        if torque_abs >= 0.0 and torque_abs != tab_torque_abs:
            tabulate_stiffness_grid(
                table, ln_torque_grid, torque_abs, phase0, n_steps, row_table, row_grid, grid_k
            )
            tab_torque_abs = torque_abs
        period_constant = (
            period_values[L.PERIOD_SPEED_CONSTANT] != 0.0 and period_values[L.PERIOD_TORQUE_CONSTANT] != 0.0
        )
        f_mesh_period = period_values[L.PERIOD_F_MESH]
        if period_constant:
            stage_constants(stage, period_values)
            stages = stage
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
            stages = period_stage
        k_rec0 = (period - n_transient) * n_steps  # recorded steps before this period
        zone_changed = False
        split_done = False  # step j was taken by the general step below: the loop only records it
        j = 0
        while j < n_steps:
            # (int(ZONE_AUTO): the constant, not a literal type, so that the force law's calls, which LLVM
            # inlines and folds on it, are compiled once for every zone lock, not also for the literal)
            # unsplit steps: this loop makes no call (a call in the loop would cost the step loop about
            # half its speed: every float live across it is spilled); a step whose contact zone changes
            # is left, undone, to the general step below, and recorded here after it
            while j < n_steps:
                if split_done:
                    split_done = False
                else:
                    if period_constant:
                        stage_inputs_constant(stage, j, n_steps, f_mesh_period, grid_ste, grid_k)
                        o0 = 0
                    else:
                        o0 = 2 * j * L.N_STAGE_VALUES
                    zone0 = contact_zone(delta_now, b_now)
                    for i in range(L.N_STATE):
                        start[i] = state[i]
                    dt = rk4_step_stages(state, h, stages, o0, p, int(L.ZONE_AUTO), k1, k2, k3, k4, tmp)
                    o2 = o0 + 2 * L.N_STAGE_VALUES
                    delta1 = mesh_deflection(
                        state, stages[o2 + L.STAGE_STE], p[L.P_COS_BETA_B], p[L.P_SIN_BETA_B]
                    )
                    b1 = stages[o2 + L.STAGE_HALF_BACKLASH]
                    total = 0.0
                    for i in range(L.N_STATE):
                        total += state[i]
                    zone_changed = contact_zone(delta1, b1) != zone0 and math.isfinite(delta1)
                    undo = zone_changed or not (math.isfinite(total) and abs(state[L.S_X]) <= bound)
                    delta1_twin = 0.0
                    if lyapunov_d0 is not None and recording and not undo:
                        zone0_twin = contact_zone(delta_twin, b_now)
                        for i in range(L.N_STATE):
                            twin_start[i] = twin[i]
                        rk4_step_stages(twin, h, stages, o0, p, int(L.ZONE_AUTO), k1, k2, k3, k4, tmp)
                        delta1_twin = mesh_deflection(
                            twin, stages[o2 + L.STAGE_STE], p[L.P_COS_BETA_B], p[L.P_SIN_BETA_B]
                        )
                        if contact_zone(delta1_twin, b1) != zone0_twin and math.isfinite(delta1_twin):
                            undo = True
                            for i in range(L.N_STATE):
                                twin[i] = twin_start[i]
                    if undo:
                        # undone: the general step below redoes it (split, or reports the status)
                        for i in range(L.N_STATE):
                            state[i] = start[i]
                        break
                    delta_now = delta1
                    b_now = b1
                    if lyapunov_d0 is not None and recording:
                        delta_twin = delta1_twin
                    step_global += 1
                    time += dt
                if recording:
                    trajectory = (out_trajectory, out_trajectory_time, trajectory_every, i_traj, time)
                    sums, i_traj = _record_step_end(
                        sums,
                        state,
                        delta_now,
                        b_now,
                        dte_shift,
                        mesh_steps,
                        j,
                        stages,
                        o0,
                        p,
                        trajectory,
                        k_rec0 + j + 1,
                    )
                j += 1
            if j >= n_steps:
                break
            # the general step j (its stage inputs from stages[o0], set by the loop above): the undone trial
            # step left the zone (``start`` still holds the step start): split it from the trial; else (a
            # non-finite or diverged trial) the step from its start, which reports the status
            phase = phase0 + step_global * h
            fraction = step_global * inv_span
            first_step = SPLIT_FROM_TRIAL if zone_changed else SPLIT_FROM_START
            dt, delta_now = split_event_step(
                state,
                start,
                h,
                stages,
                o0,
                phase,
                fraction,
                inv_span,
                p,
                split_args,
                delta_now,
                rk4_work,
                first_step,
            )
            if lyapunov_d0 is not None and recording:
                _, delta_twin = split_event_step(
                    twin,
                    start,
                    h,
                    stages,
                    o0,
                    phase,
                    fraction,
                    inv_span,
                    p,
                    split_args,
                    delta_twin,
                    rk4_work,
                    int(SPLIT_FROM_START),
                )
            b_now = stages[o0 + 2 * L.N_STAGE_VALUES + L.STAGE_HALF_BACKLASH]
            step_global += 1
            status = _state_status(state, bound)
            if status != L.STATUS_OK:
                _write_stats(out_stats, dte_shift, sums)
                if recording:
                    _add_mesh_period(out_stats, mesh_steps, j, inv_cb)
                out_stats[L.ST_FINAL_PHASE] = phase0 + step_global * h
                out_stats[L.ST_FINAL_TIME] = time + dt
                out_stats[L.ST_N_TOTAL_STEPS] = step_global
                return status
            time += dt
            split_done = True
        if recording:
            _add_mesh_period(out_stats, mesh_steps, n_steps, inv_cb)
            r = period - n_transient
            for i in range(L.N_STATE):
                out_poincare[r, i] = state[i]
            if lyapunov_d0 is not None:
                vel_scale = _twin_velocity_scale(p, speed_bp_rpm, step_global * inv_span, length_m)
                d = _lyapunov_distance(state, twin, length_m, vel_scale)
                if d > 0.0 and math.isfinite(d):
                    out_stats[L.ST_LYAP_LOG_SUM] += math.log(d / lyapunov_d0)
                    ratio = lyapunov_d0 / d
                    for i in range(L.N_STATE):
                        twin[i] = state[i] + ratio * (twin[i] - state[i])
                else:
                    # coincident or lost twin: reseed along the fixed direction
                    _seed_twin(twin, state, lyapunov_d0, length_m, vel_scale)
                delta_twin, _ = mesh_deflection_at_phase(twin, phase0 + step_global * h, p, excitation)
    _write_stats(out_stats, dte_shift, sums)
    out_stats[L.ST_LYAP_TIME] = time - time_record0
    out_stats[L.ST_FINAL_PHASE] = phase0 + step_global * h
    out_stats[L.ST_FINAL_TIME] = time
    out_stats[L.ST_N_TOTAL_STEPS] = step_global
    return L.STATUS_OK
