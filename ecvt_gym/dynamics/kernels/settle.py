"""A stretch followed by settling chunks at its end point, in one compiled call.

:func:`integrate_settled` runs :func:`.stretch.integrate_stretch`, then, while the recorded Poincare section
has not settled (:func:`.period.section_settled`) and chunks are left, integrates ``n_record`` more periods
from where the last one ended (state, mesh phase and time carried, no transient) at the end point's
constant speed and torque, and records those instead.  With ``settle[SE_MAX_CHUNKS] = 0`` it is the stretch
alone.  Every run of the stretch kernel receives the arguments a Python loop of :meth:`GearDynamics.job`
and :meth:`GearDynamics.continue_job` would give it, so the results are those of that loop, bit for bit.

The section the rule reads is the Poincare DTE relative to a pattern of the forcing
(:func:`forced_section_into`): with tooth errors the forcing repeats only after ``span`` mesh periods and a
locked motion moves its section point from tooth pair to tooth pair; removing the quasi-static DTE of each
sample's tooth pair leaves what the period test should see.  An empty pattern (identical teeth) reads the
samples as they are.
"""

from __future__ import annotations

from numba import njit

from .. import _layout as L
from .period import section_settled
from .stretch import integrate_stretch


@njit(cache=True, nogil=True)
def forced_section_into(poincare, pattern, n_before, out):
    """``out[k] = poincare[k, S_X] - pattern[(n_before + k + 1) % len(pattern)]`` (the samples alone for an
    empty pattern): the DTE of a record's section points relative to the forcing's pattern, where the
    record started ``n_before`` mesh periods after the pattern's phase origin (the stretch's start)."""
    span = pattern.shape[0]
    for k in range(poincare.shape[0]):
        x = poincare[k, L.S_X]
        if span > 0:
            x -= pattern[(n_before + k + 1) % span]
        out[k] = x
    return out


# KERNEL options (_jit.KERNEL) spelled out: the stretch kernel it calls is compiled with them
@njit(cache=True, nogil=True, error_model="numpy")
def integrate_settled(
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
    settle,
    end_p,
    end_speed_bp_rpm,
    end_torque_bp_nm,
    section_pattern,
    out_chunks,
):
    """The stretch of :func:`.stretch.integrate_stretch` (the first 18 arguments), then its settling chunks.

    :param settle: float64 (N_SETTLE,) the settling rule (``SE_*``).
    :param end_p: float64 (N_PARAM,) the packed parameters at the end torque (the chunks').
    :param end_speed_bp_rpm: float64 (1,) the end point's pinion speed.
    :param end_torque_bp_nm: float64 (1,) the end point's pinion torque.
    :param section_pattern: float64 (span,) or (0,): the forcing's pattern of the section DTE (m).
    :param out_chunks: int64 (1,) receives the number of chunks integrated after the stretch.
    :return: the status of the last run of the stretch kernel (the outputs are those of the last record).
    """
    status = integrate_stretch(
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
    )
    max_chunks = int(settle[L.SE_MAX_CHUNKS])
    chunks = 0
    if max_chunks > 0:
        section = out_poincare[:, L.S_X].copy()
        while status == L.STATUS_OK and chunks < max_chunks:
            forced_section_into(out_poincare, section_pattern, n_transient + chunks * n_record, section)
            dte_ptp = max(out_stats[L.ST_DTE_MAX] - out_stats[L.ST_DTE_MIN], 0.0)
            if section_settled(section, dte_ptp, settle):
                break
            chunks += 1
            status = integrate_stretch(
                state,
                out_stats[L.ST_FINAL_PHASE],
                out_stats[L.ST_FINAL_TIME],
                0,
                n_record,
                n_steps,
                end_p,
                table,
                ln_torque_grid,
                excitation,
                end_speed_bp_rpm,
                end_torque_bp_nm,
                trajectory_every,
                lyapunov_d0,
                out_poincare,
                out_trajectory,
                out_trajectory_time,
                out_stats,
            )
    out_chunks[0] = chunks
    return status
