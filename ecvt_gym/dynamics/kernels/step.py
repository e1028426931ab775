"""The RK4 step in mesh phase on tabulated stage blocks, and its split at a contact event.

**The step.**  Classical RK4 of ``h`` mesh cycles (:func:`rk4_step_stages`): the four stages read three
consecutive stage blocks (start, middle, end phase; ``STAGE_*`` layout, see :mod:`.stages`); time advances
beside the state by Simpson's rule on dt/dphase.  The zone lock is an argument: the unsplit step passes the
compile-time constant ``ZONE_AUTO``, so its code has no branch on it.

**The event split.** The backlash force law is not smooth at ``|delta| = b``, and RK4 across the kink loses
its order. A step whose contact zone changed is redone by :func:`split_event_step` (from the step start, or
from the undone trial step of the unsplit loop): first on the start zone's locked force law (its smooth
extension past the boundary), so that the cubic Hermite interpolant of delta over the step is accurate up to
the crossing; if that trajectory does not leave the zone after all, it is the step. Otherwise the crossing is
located on the interpolant (:func:`hermite_crossing`, safeguarded Newton; the boundary ``+/- b`` moves with
the phase when the teeth drive the excitation) and the step is taken as two RK4 sub-steps, each with its own
zone's force law locked. Their stage inputs at the step's ends are the grid's; the three inner points (the
sub-steps' middles and the event) are formed on the fly (:func:`.stages.stage_block_at`).
"""

from __future__ import annotations

import math

from numba import njit

from ..._jit import HELPER, KERNEL
from .. import _layout as L
from .force_law import contact_zone, mesh_deflection, rhs_stage
from .stages import stage_block_at


@njit(**KERNEL, inline="always")
def rk4_step_stages(s, h, stage, o0, p, zone_lock, k1, k2, k3, k4, tmp):
    """One RK4 step of ``h`` mesh cycles with the force law of ``zone_lock`` (see :func:`rhs_stage`), in place
    on ``s``, the stage inputs given as three consecutive blocks of ``stage`` from index ``o0``; returns the
    time increment (s) (Simpson's rule on dt/dphase).

    :param k1: work array (N_STATE,); on return the derivative at the step start. ``k2, k3, k4, tmp``: work.
    """
    half = 0.5 * h
    rhs_stage(s, stage, o0, p, zone_lock, k1)
    for i in range(L.N_STATE):
        tmp[i] = s[i] + half * k1[i]
    o = o0 + L.N_STAGE_VALUES
    rhs_stage(tmp, stage, o, p, zone_lock, k2)
    for i in range(L.N_STATE):
        tmp[i] = s[i] + half * k2[i]
    rhs_stage(tmp, stage, o, p, zone_lock, k3)
    for i in range(L.N_STATE):
        tmp[i] = s[i] + h * k3[i]
    o = o0 + 2 * L.N_STAGE_VALUES
    rhs_stage(tmp, stage, o, p, zone_lock, k4)
    sixth = h / 6.0
    for i in range(L.N_STATE):
        s[i] += sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return sixth * (
        stage[o0 + L.STAGE_DT_DPHASE]
        + 4.0 * stage[o0 + L.N_STAGE_VALUES + L.STAGE_DT_DPHASE]
        + stage[o + L.STAGE_DT_DPHASE]
    )


@njit(**KERNEL)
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


@njit(**HELPER)
def event_crossing(s_end, ds_start, delta0, delta1, zone0, zone1, stage, o0, h, p):
    """Where a zone-locked step of ``h`` cycles from block ``o0`` left ``zone0``: ``(theta, zone_after)``.

    The boundary crossed first is the drive flank's ``+b`` or the coast flank's ``-b`` (with the teeth apart,
    the one towards ``zone1``); ``theta`` in [0, 1] is where ``g = delta - (+/-) b`` crosses zero on its
    cubic Hermite interpolant (values and rates per cycle at both ends; b moves with the phase when the teeth
    drive the excitation); ``zone_after`` is the zone on its far side.

    :param s_end: the locked step's end state; ``ds_start``: the derivative per cycle at the step start.
    :param delta0: ``delta1``: the mesh deflection at the step's ends (m).
    """
    cb = p[L.P_COS_BETA_B]
    sb = p[L.P_SIN_BETA_B]
    o2 = o0 + 2 * L.N_STAGE_VALUES
    b0 = stage[o0 + L.STAGE_HALF_BACKLASH]
    b1 = stage[o2 + L.STAGE_HALF_BACKLASH]
    if zone0 == L.ZONE_DRIVE:
        side = 1.0
    elif zone0 == L.ZONE_BACK:
        side = -1.0
    else:
        side = 1.0 if zone1 == L.ZONE_DRIVE else -1.0
    if zone0 == L.ZONE_APART or (b0 == 0.0 and b1 == 0.0):
        zone_after = zone1
    else:
        zone_after = L.ZONE_APART
    dt_dphase0 = stage[o0 + L.STAGE_DT_DPHASE]
    dt_dphase1 = stage[o2 + L.STAGE_DT_DPHASE]
    rate0 = mesh_deflection(ds_start, stage[o0 + L.STAGE_STE_RATE] * dt_dphase0, cb, sb)
    # written out: dt/dphase multiplies each term here, so the projection helper would round differently
    rate1 = (
        (s_end[L.S_V_X] + s_end[L.S_V_Z_P] - s_end[L.S_V_Z_G]) * cb * dt_dphase1
        + (s_end[L.S_V_Y_P] - s_end[L.S_V_Y_G]) * sb * dt_dphase1
        - stage[o2 + L.STAGE_STE_RATE] * dt_dphase1
    )
    b_rate0 = stage[o0 + L.STAGE_HALF_BACKLASH_RATE] * dt_dphase0
    b_rate1 = stage[o2 + L.STAGE_HALF_BACKLASH_RATE] * dt_dphase1
    theta = hermite_crossing(
        delta0 - side * b0, delta1 - side * b1, (rate0 - side * b_rate0) * h, (rate1 - side * b_rate1) * h
    )
    return theta, zone_after


@njit(**HELPER)
def split_stage_blocks(stage, o0, phase, theta, h_a, h_b, fraction0, dfraction, p, split_args):
    """The ``N_SPLIT_BLOCKS`` stage blocks of a step split at ``theta`` into sub-steps ``h_a``, ``h_b``, into
    ``split_args``' work array: the step's start and end blocks from the grid (``stage[o0]`` on), the inner
    three (the sub-steps' middles and the event) formed on the fly by :func:`.stages.stage_block_at`.

    :param fraction0: the stretch fraction at the step start; ``dfraction``: the step's share (0 and 0 at a
        constant speed and torque).
    """
    split_table, split_grid, excitation, speed_bp_rpm, torque_bp_nm, period_values, split_stage = split_args
    for i in range(L.N_STAGE_VALUES):
        split_stage[i] = stage[o0 + i]
        split_stage[4 * L.N_STAGE_VALUES + i] = stage[o0 + 2 * L.N_STAGE_VALUES + i]
    inner_phases = (phase + 0.5 * h_a, phase + h_a, phase + h_a + 0.5 * h_b)
    inner_fractions = (theta * 0.5, theta, theta + 0.5 * (1.0 - theta))
    for q in range(3):
        stage_block_at(
            split_stage,
            (q + 1) * L.N_STAGE_VALUES,
            inner_phases[q],
            fraction0 + inner_fractions[q] * dfraction,
            p,
            split_table,
            split_grid,
            excitation,
            speed_bp_rpm,
            torque_bp_nm,
            period_values,
        )


#: ``first_step`` of :func:`split_event_step`: the trial step on delta's law first, or the locked trial
SPLIT_FROM_START = 0
SPLIT_FROM_TRIAL = 1


@njit(**HELPER)
def split_event_step(
    s, start, h, stage, o0, phase, fraction0, dfraction, p, split_args, delta0, rk4_work, first_step
):
    """A grid step split at a contact event: its zone-locked trial and, if the zone changed, two zone-locked
    sub-steps split at the located event.

    The RK4 steps (the trial on delta's law, the trial on the start zone's locked law, the two sub-steps)
    are taken in one loop from one inlined copy of :func:`rk4_step_stages`: each inlined copy costs
    seconds of the first compilation, and a call of the step per sub-step cost the impact regime about
    5 % of its speed.

    :param s: the state (overwritten by the step's end state): the step start with ``first_step`` =
        ``SPLIT_FROM_START`` (``start`` is then a work array), the undone trial end with
        ``SPLIT_FROM_TRIAL`` (``start``: the step start).
    :param h: the step (mesh cycles); ``stage[o0]`` on: the grid's three stage blocks of the step.
    :param phase: mesh phase at the step start; ``fraction0``: its stretch fraction; ``dfraction``: the
        step's share of the stretch.
    :param split_args: ``(split_table, split_grid, excitation, speed_bp_rpm, torque_bp_nm, period_values,
        split_stage)``: the stiffness table the inner points read (the one-row table at a stretch-constant
        torque, else the full table) and its torque grid, the excitation table, the ramps, the
        ``PERIOD_INV_M_*`` entries, and the work array (``N_SPLIT_BLOCKS`` blocks) of the sub-steps' stage
        blocks.
    :param delta0: the mesh deflection at the step start (m).
    :param rk4_work: ``(k1, k2, k3, k4, tmp)`` work arrays (N_STATE,).
    :param first_step: ``SPLIT_FROM_START``: take the trial step on delta's law (``ZONE_AUTO``) first, a
        step whose zone does not change is the step; ``SPLIT_FROM_TRIAL``: that trial was taken and its
        zone changed.  Pass it as ``int(...)``: a literal would compile a copy per value.
    :return: the time increment (s) and the mesh deflection at the step end.
    """
    split_stage = split_args[6]
    k1, k2, k3, k4, tmp = rk4_work
    cb = p[L.P_COS_BETA_B]
    sb = p[L.P_SIN_BETA_B]
    o2 = o0 + 2 * L.N_STAGE_VALUES
    zone0 = contact_zone(delta0, stage[o0 + L.STAGE_HALF_BACKLASH])
    b1 = stage[o2 + L.STAGE_HALF_BACKLASH]
    e1 = stage[o2 + L.STAGE_STE]
    zone_after = zone0
    h_a = h
    h_b = 0.0
    dt_split = 0.0
    # kinds: 0 the trial on delta's law, 1 the trial locked on the start zone, 2 and 3 the sub-steps
    for kind in range(first_step, 4):
        if kind == 0:
            for i in range(L.N_STATE):
                start[i] = s[i]
            zone, h_k, blocks, o_k = L.ZONE_AUTO, h, stage, o0
        elif kind == 1:
            for i in range(L.N_STATE):
                s[i] = start[i]
            zone, h_k, blocks, o_k = zone0, h, stage, o0
        elif kind == 2:
            for i in range(L.N_STATE):
                s[i] = start[i]
            zone, h_k, blocks, o_k = zone0, h_a, split_stage, 0
        else:
            zone, h_k, blocks, o_k = zone_after, h_b, split_stage, 2 * L.N_STAGE_VALUES
        dt_k = rk4_step_stages(s, h_k, blocks, o_k, p, zone, k1, k2, k3, k4, tmp)
        if kind >= 2:
            dt_split += dt_k
            continue
        delta1 = mesh_deflection(s, e1, cb, sb)
        zone1 = contact_zone(delta1, b1)
        if zone1 == zone0 or not math.isfinite(delta1):
            return dt_k, delta1
        if kind == 0:
            continue
        # k1 holds the derivative per cycle at the step start
        theta, zone_after = event_crossing(s, k1, delta0, delta1, zone0, zone1, stage, o0, h, p)
        h_a = theta * h
        h_b = h - h_a
        split_stage_blocks(stage, o0, phase, theta, h_a, h_b, fraction0, dfraction, p, split_args)
    return dt_split, mesh_deflection(s, e1, cb, sb)
