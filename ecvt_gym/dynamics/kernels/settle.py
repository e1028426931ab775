"""A stretch followed by settling chunks at its end point, in one compiled call.

:func:`integrate_settled` runs :func:`.stretch.integrate_stretch`, then, while the recorded Poincare section
has not settled (:func:`.period.section_settled`) and chunks are left, integrates ``n_record`` more periods
from where the last one ended (state, mesh phase and time carried, no transient) at the end point's
constant speed and torque, and records those instead.  With ``settle[SE_MAX_CHUNKS] = 0`` it is the stretch
alone.  Every run of the stretch kernel receives the arguments a Python loop of :meth:`GearDynamics.job`
and :meth:`GearDynamics.continue_job` would give it, so the results are those of that loop, bit for bit.
The stretch's arguments travel as one tuple (``StretchJob.kernel_arguments``), the settling's as another.

The section the rule reads is the Poincare DTE relative to a pattern of the forcing
(:func:`forced_section_into`): with tooth errors the forcing repeats only after ``span`` mesh periods and a
locked motion moves its section point from tooth pair to tooth pair; removing the quasi-static DTE of each
sample's tooth pair leaves what the period test should see.  An empty pattern (identical teeth) reads the
samples as they are.
"""

from __future__ import annotations

from numba import njit

from ..._jit import HELPER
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
def integrate_settled(stretch, settling):
    """A stretch, then its settling chunks; returns the status of the last run of the stretch kernel.

    :param stretch: the arguments of :func:`.stretch.integrate_stretch`, in its order (a tuple); its
        outputs hold the last record's on return.
    :param settling: ``(settle, end_p, end_speed_bp_rpm, end_torque_bp_nm, section_pattern, out_chunks)``:
        float64 (N_SETTLE,) the rule (``SE_*``); float64 (N_PARAM,) the packed parameters at the end torque;
        float64 (1,) the end point's pinion speed (rpm) and torque (N m); float64 (span,) or (0,) the
        forcing's pattern of the section DTE (m); int64 (1,) receives the number of chunks integrated.
    """
    status = integrate_stretch(*stretch)
    settle, end_p, end_speed_bp_rpm, end_torque_bp_nm, section_pattern, out_chunks = settling
    max_chunks = int(settle[L.SE_MAX_CHUNKS])
    chunks = 0
    if max_chunks > 0:
        n_transient, n_record, out_poincare, out_stats = stretch[3], stretch[4], stretch[14], stretch[17]
        section = out_poincare[:, L.S_X].copy()
        while status == L.STATUS_OK and chunks < max_chunks:
            forced_section_into(out_poincare, section_pattern, n_transient + chunks * n_record, section)
            dte_ptp = max(out_stats[L.ST_DTE_MAX] - out_stats[L.ST_DTE_MIN], 0.0)
            if section_settled(section, dte_ptp, settle):
                break
            chunks += 1
            status = integrate_stretch(*_chunk(stretch, end_p, end_speed_bp_rpm, end_torque_bp_nm))
    out_chunks[0] = chunks
    return status


@njit(**HELPER)
def _chunk(s, end_p, end_speed_bp_rpm, end_torque_bp_nm):
    """The stretch kernel's arguments of the next chunk: ``s`` from its end (final state, phase and time of
    the last run), no transient, the end point's parameters and breakpoints, the same outputs."""
    stats = s[17]
    no_transient = s[3] - s[3]  # 0 of the argument's own integer type: the stretch kernel's one signature
    return (
        s[0], stats[L.ST_FINAL_PHASE], stats[L.ST_FINAL_TIME], no_transient, s[4], s[5], end_p, s[7], s[8],
        s[9], end_speed_bp_rpm, end_torque_bp_nm, s[12], s[13], s[14], s[15], s[16], s[17],
    )  # fmt: skip
