"""Parallel drivers of the stretch kernel: many independent stretches, and sweep branches with continuation.

Both spread their work over the cores with Numba ``prange`` and have each unit of work write only into its
own rows of the outputs, so the results are those of the sequential calls, bit for bit, whatever the number
of threads.

* :func:`integrate_stretches`: independent stretches (the batched environments' gear windows), each
  :func:`.stretch.integrate_stretch` on its own arrays.
* :func:`sweep_branches`: the points of a bifurcation sweep branch by branch, branches in parallel, points in
  order inside a branch, each continuing from the final state and phase of the one before.

Each stretch allocates its own work arrays (a few microseconds against milliseconds of integration); a
thread's small arrays come from its own allocator arena, so two threads do not write one cache line.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .. import _layout as L
from .stretch import integrate_stretch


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
    excitation,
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
    :param lyapunov_d0: None, or the Lyapunov twin distance (all points; see :func:`integrate_stretch`).
    :param out_poincare: float64 (n_points, n_record, N_STATE).
    :param out_stats: float64 (n_points, N_STAT).
    :param out_status: int64 (n_points,) kernel status per point (STATUS_NOT_RUN until integrated).
    """
    for j in prange(branch_points.shape[0]):
        state = np.empty(L.N_STATE)
        no_trajectory = np.empty((0, L.N_STATE))
        no_trajectory_time = np.empty(0)
        for c in range(col_start[j], col_end[j]):
            point = branch_points[j, c]
            if point < 0:
                continue
            if continuation and branch_valid[j] == 1:
                for i in range(L.N_STATE):
                    state[i] = branch_states[j, i]
                phase = branch_phases[j]
            else:
                for i in range(L.N_STATE):
                    state[i] = initial_states[point, i]
                phase = initial_phase
            status = integrate_stretch(
                state,
                phase,
                0.0,
                n_transient[point],
                n_record,
                n_steps[point],
                params[point],
                table,
                ln_torque_grid,
                excitation,
                speeds_rpm[point],
                torques_nm[point],
                0,
                lyapunov_d0,
                out_poincare[point],
                no_trajectory,
                no_trajectory_time,
                out_stats[point],
            )
            out_status[point] = status
            if status == L.STATUS_OK:
                for i in range(L.N_STATE):
                    branch_states[j, i] = state[i]
                final_phase = out_stats[point, L.ST_FINAL_PHASE]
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
    excitations,
    speeds_bp_rpm,
    torques_bp_nm,
    trajectory_every,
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
    scalar ones arrays (float64: ``phase0s``, ``time0s``; int64: ``n_transients``, ``n_records``,
    ``n_steps``, ``trajectory_every``; bool: ``active``), but ``lyapunov_d0``: one for all, None or the
    twin distance (each its own specialisation of ``integrate_stretch``).  Each stretch writes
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
                excitations[j],
                speeds_bp_rpm[j],
                torques_bp_nm[j],
                trajectory_every[j],
                lyapunov_d0,
                out_poincare[j],
                out_trajectory[j],
                out_trajectory_time[j],
                out_stats[j],
            )
