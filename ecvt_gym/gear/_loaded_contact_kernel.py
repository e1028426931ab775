"""Numba kernels of the loaded tooth contact: slice separations, the normal approach and the LTE tables.

Model (``docs/gear_and_tvms.md`` section 6; every length along the tooth normal, in m):

* each slice j of tooth pair k (the Gauss nodes of :func:`ecvt_gym.gear._slice_kernel.slot_slices`) starts
  with a separation ``e_kj`` from the flank micro-geometry and errors (:func:`slice_separation`): material
  removed by the modifications adds to it, material standing proud (slope and pitch deviations, run-out)
  subtracts;
* at mesh phase phi and normal force F_n the rigid bodies approach by ``delta`` (the loaded transmission error
  along the normal); slice j carries ``f_kj = (delta - e_kj)^+ / C_kj`` per unit axial width, with
  ``C_kj = c_kj + cos(beta_b) c_w (bracket_kj - ln w_k)`` the series tooth + Weber contact compliance and
  ``w_k = F_k / L_k`` the pair's load over its geometric contact-line length (the line load of the slice
  TVMS);
* for fixed compliances ``G(delta) = sum W_kj f_kj`` is convex, piecewise linear and increasing: Newton from
  the right (a start where every slice is loaded) reaches the root of ``G = F_n`` monotonically in at most as
  many steps as there are slices; the pair loads then update the compliances, and that fixed point is
  iterated to 1e-13 F_n (the loop of the slice TVMS, which this reproduces when every ``e_kj = 0``).

Outputs per (phase, torque) in ``out``: ``OUT_LTE`` delta; ``OUT_UNLOADED_TE`` the smallest separation of the
slices in the zone (the unloaded, kinematic TE: where the flanks first touch); ``OUT_SECANT`` F_n / (delta -
unloaded TE); ``OUT_TANGENT`` dF_n / d delta at fixed phase (with the load dependence of the Weber term);
``OUT_LOADED_FRACTION`` the loaded share of the total contact-line length (the contact pattern).

Tooth identity: in drive the pair in slot k at phase phi is pair ``q = floor(phi) - k``; the coast flank is
evaluated at the mirrored phase ``psi = -phi`` and its slot k holds pair ``q = k - floor(psi) - 1`` (the same
sequence, run backwards).  Pinion tooth ``q mod z1`` meets gear tooth ``q mod z2``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ecvt_gym.gear._slice_kernel import (
    MIN_CONTACT_BRACKET,
    SLICE_AXIAL,
    SLICE_BRACKET,
    SLICE_ROLL,
    SLICE_ROWS,
    SLICE_TOOTH_COMPLIANCE,
    SLICE_WEIGHT,
    SV_CONTACT_FACTOR,
    SV_TORQUE_MIN,
    slot_slices,
)
from ecvt_gym.gear.contact_lines import (
    MESH_BASE_PITCH,
    MESH_BASE_RADIUS_PINION,
    MESH_COS_BETA_B,
    MESH_LINE_OF_ACTION,
    MESH_N_TEETH,
)

# ---------------------------------------------------------------- micro-geometry vector of one flank (MG_*)
# per member (pinion at offset 0, gear at MG_MEMBER_SIZE); lengths along the tooth normal (m), roll lengths
# on the member's own line of action from its base tangent point N1 or N2 (m)
MG_TIP_AMOUNT = 0
MG_TIP_START = 1
MG_TIP_END = 2  # roll length of the member's tip
MG_TIP_EXPONENT = 3  # 1 linear, 2 parabolic
MG_ROOT_AMOUNT = 4
MG_ROOT_START = 5
MG_ROOT_END = 6  # roll length of the member's start of active profile
MG_ROOT_EXPONENT = 7
MG_CROWNING = 8  # lead crowning: removal C (2 y / B - 1)^2
MG_PROFILE_SLOPE = 9  # excess f_Ha (s - mid) / length
MG_PROFILE_MID = 10
MG_PROFILE_LENGTH = 11
MG_HELIX_SLOPE = 12  # excess f_Hb (y / B - 1/2)
MG_RUNOUT_AMPLITUDE = 13  # excess R sin(theta + phase): signed for the flank's line of action
MG_RUNOUT_PHASE = 14  # rad
MG_TEETH = 15
MG_MEMBER_SIZE = 16
MG_MISALIGNMENT = 2 * MG_MEMBER_SIZE  # pair: separation f_ma (y / B - 1/2)
MG_FACE_WIDTH = MG_MISALIGNMENT + 1
MG_SIZE = MG_FACE_WIDTH + 1

# outputs
OUT_LTE = 0
OUT_UNLOADED_TE = 1
OUT_SECANT = 2
OUT_TANGENT = 3
OUT_LOADED_FRACTION = 4
OUT_SIZE = 5

_MAX_SHARING_ITER = 200
#: a pair out of contact is given this share of F_n in its Weber line load (only its compliance's log sees it)
_LOAD_FLOOR_SHARE = 1e-12


@njit(cache=True, inline="always")
def _relief(s, amount, start, end, exponent):
    """Material removed by a relief of ``amount`` that grows from 0 at ``start`` to ``amount`` at ``end``."""
    if amount == 0.0:
        return 0.0
    t = (s - start) / (end - start)
    if t <= 0.0:
        return 0.0
    if t > 1.0:
        t = 1.0
    return amount * t if exponent < 1.5 else amount * t * t


@njit(cache=True, inline="always")
def _member_removal(mg, o, s, y_rel, crown_coord):
    """Removal minus excess of one member's flank at its roll length ``s`` and axial position (normal, m)."""
    e = _relief(s, mg[o + MG_TIP_AMOUNT], mg[o + MG_TIP_START], mg[o + MG_TIP_END], mg[o + MG_TIP_EXPONENT])
    e += _relief(
        s, mg[o + MG_ROOT_AMOUNT], mg[o + MG_ROOT_START], mg[o + MG_ROOT_END], mg[o + MG_ROOT_EXPONENT]
    )
    e += mg[o + MG_CROWNING] * crown_coord * crown_coord
    e -= mg[o + MG_PROFILE_SLOPE] * (s - mg[o + MG_PROFILE_MID]) / mg[o + MG_PROFILE_LENGTH]
    e -= mg[o + MG_HELIX_SLOPE] * y_rel
    return e


@njit(cache=True)
def slice_separation(s, y, p, mg):
    """Separation (normal, m) of the flank pair at roll length ``s`` from N1 and axial position ``y``, from
    the profile and lead modifications and slope deviations of both members and the mesh misalignment (the
    pitch and run-out terms are per pair and added by the caller)."""
    face = mg[MG_FACE_WIDTH]
    y_rel = y / face - 0.5
    crown = 2.0 * y_rel
    e = _member_removal(mg, 0, s, y_rel, crown)
    e += _member_removal(mg, MG_MEMBER_SIZE, p[MESH_LINE_OF_ACTION] - s, y_rel, crown)
    return e + mg[MG_MISALIGNMENT] * y_rel


@njit(cache=True, inline="always")
def _runout_excess(mg, o, phase_actual):
    amp = mg[o + MG_RUNOUT_AMPLITUDE]
    if amp == 0.0:
        return 0.0
    theta = 2.0 * math.pi * phase_actual / mg[o + MG_TEETH]
    return amp * math.sin(theta + mg[o + MG_RUNOUT_PHASE])


@njit(cache=True)
def loaded_contact(
    phase,
    coast,
    torque_abs_nm,
    p,
    sv,
    spline,
    gl_x,
    gl_w,
    mg,
    pitch1,
    pitch2,
    work,
    sep,
    gain,
    lengths,
    loads,
    out,
):
    """Loaded tooth contact at one mesh phase and torque: fills ``out`` (``OUT_*``) and ``loads`` (N/slot).

    :param phase: mesh phase handed to the slot geometry (mesh cycles): the actual phase for the drive flank,
        the mirrored phase ``-phi`` for the coast flank.
    :param coast: True for the coast flank (tooth identity and run-out angle as in the module docstring).
    :param torque_abs_nm: pinion torque magnitude (N m), floored at ``sv[SV_TORQUE_MIN]``.
    :param p: plane-of-action vector (``MESH_*``); ``sv``, ``spline``, ``gl_x``, ``gl_w`` as for the TVMS.
    :param mg: micro-geometry vector of this flank (``MG_*``).
    :param pitch1: (z1,) flank position excess of each pinion tooth (normal, m); ``pitch2`` (z2,) the gear's.
    :param work: scratch (SLICE_ROWS, n_teeth, n_gauss); ``sep``, ``gain``: scratch (n_teeth, n_gauss);
        ``lengths``: scratch (n_teeth,), the contact-line length of each slot (m).
    :param loads: out (n_teeth,) normal load per slot (N).
    :param out: out (OUT_SIZE,).
    """
    n_teeth = int(p[MESH_N_TEETH])
    n_g = gl_x.shape[0]
    cb = p[MESH_COS_BETA_B]
    a_c = cb * sv[SV_CONTACT_FACTOR]
    torque = torque_abs_nm if torque_abs_nm > sv[SV_TORQUE_MIN] else sv[SV_TORQUE_MIN]
    f_n = torque / (p[MESH_BASE_RADIUS_PINION] * cb)
    cycle = math.floor(phase)
    frac = phase - cycle
    phase_actual = -phase if coast else phase
    z1 = pitch1.shape[0]
    z2 = pitch2.shape[0]
    k_tooth_sum = 0.0
    e_min = np.inf
    e_max = -np.inf
    for k in range(n_teeth):
        u = (frac + k) * p[MESH_BASE_PITCH]
        loads[k] = 0.0
        length, kt = slot_slices(u, k, p, sv, spline, gl_x, gl_w, work)
        lengths[k] = length
        if length <= 0.0:
            continue
        k_tooth_sum += kt
        loads[k] = kt  # tooth-only stiffness until the initial sharing below
        q = (int(cycle) - k) if not coast else (k - int(cycle) - 1)
        pair_term = (
            -pitch1[q % z1]
            - pitch2[q % z2]
            - _runout_excess(mg, 0, phase_actual)
            - _runout_excess(mg, MG_MEMBER_SIZE, phase_actual)
        )
        for j in range(n_g):
            e = slice_separation(work[SLICE_ROLL, k, j], work[SLICE_AXIAL, k, j], p, mg) + pair_term
            sep[k, j] = e
            if e < e_min:
                e_min = e
            if e > e_max:
                e_max = e
    for i in range(OUT_SIZE):
        out[i] = 0.0
    if k_tooth_sum <= 0.0:
        return
    # initial load sharing by tooth stiffness, then the fixed point of the pair line loads
    for k in range(n_teeth):
        loads[k] = f_n * loads[k] / k_tooth_sum if lengths[k] > 0.0 else 0.0
    delta = e_max
    for _it in range(_MAX_SHARING_ITER):
        g_sum = 0.0
        for k in range(n_teeth):
            if lengths[k] <= 0.0:
                continue
            w_load = loads[k] if loads[k] > _LOAD_FLOOR_SHARE * f_n else _LOAD_FLOOR_SHARE * f_n
            ln_w = math.log(w_load / lengths[k])
            for j in range(n_g):
                bracket = work[SLICE_BRACKET, k, j] - ln_w
                if bracket < MIN_CONTACT_BRACKET:
                    bracket = MIN_CONTACT_BRACKET
                g = work[SLICE_WEIGHT, k, j] / (work[SLICE_TOOTH_COMPLIANCE, k, j] + a_c * bracket)
                gain[k, j] = g
                g_sum += g
        # Newton from the right on the convex piecewise-linear G(delta) = sum g (delta - e)^+
        delta = e_max + f_n / g_sum
        for _newton in range(n_teeth * n_g + 4):
            s_sum = 0.0
            g_val = 0.0
            for k in range(n_teeth):
                if lengths[k] <= 0.0:
                    continue
                for j in range(n_g):
                    d = delta - sep[k, j]
                    if d > 0.0:
                        s_sum += gain[k, j]
                        g_val += gain[k, j] * d
            resid = g_val - f_n
            if resid <= 0.0 or s_sum <= 0.0:
                break
            delta -= resid / s_sum
        change = 0.0
        for k in range(n_teeth):
            if lengths[k] <= 0.0:
                continue
            f_new = 0.0
            for j in range(n_g):
                d = delta - sep[k, j]
                if d > 0.0:
                    f_new += gain[k, j] * d
            diff = abs(f_new - loads[k])
            if diff > change:
                change = diff
            loads[k] = f_new
        if change <= 1e-13 * f_n:
            break
    # tangent stiffness: dF_k/d delta = S_k / (1 - H_k) with the load dependence of the Weber term
    k_tan = 0.0
    width_loaded = 0.0
    width_total = 0.0
    for k in range(n_teeth):
        if lengths[k] <= 0.0:
            continue
        if loads[k] <= 0.0:
            for j in range(n_g):
                width_total += work[SLICE_WEIGHT, k, j]
            continue
        ln_w = math.log(loads[k] / lengths[k])
        s_k = 0.0
        h_k = 0.0
        for j in range(n_g):
            width_total += work[SLICE_WEIGHT, k, j]
            d = delta - sep[k, j]
            if d <= 0.0:
                continue
            width_loaded += work[SLICE_WEIGHT, k, j]
            bracket = work[SLICE_BRACKET, k, j] - ln_w
            c_total = work[SLICE_TOOTH_COMPLIANCE, k, j] + a_c * (
                bracket if bracket > MIN_CONTACT_BRACKET else MIN_CONTACT_BRACKET
            )
            g = work[SLICE_WEIGHT, k, j] / c_total
            s_k += g
            if bracket > MIN_CONTACT_BRACKET:
                h_k += g * d / c_total
        h_k *= a_c / loads[k]
        k_tan += s_k / (1.0 - h_k)
    out[OUT_LTE] = delta
    out[OUT_UNLOADED_TE] = e_min
    out[OUT_SECANT] = f_n / (delta - e_min)
    out[OUT_TANGENT] = k_tan
    out[OUT_LOADED_FRACTION] = width_loaded / width_total


@njit(cache=True)
def loaded_contact_many(phases, torques, coast, p, sv, spline, gl_x, gl_w, mg, pitch1, pitch2, out):
    """:func:`loaded_contact` at each (actual phase, torque): ``coast[i]`` selects the flank (``mg`` and the
    pitch arrays have a leading flank axis: 0 drive, 1 coast); ``out`` (n, OUT_SIZE)."""
    n_teeth = int(p[MESH_N_TEETH])
    work = np.empty((SLICE_ROWS, n_teeth, gl_x.shape[0]))
    sep = np.empty((n_teeth, gl_x.shape[0]))
    gain = np.empty((n_teeth, gl_x.shape[0]))
    lengths = np.empty(n_teeth)
    loads = np.empty(n_teeth)
    for i in range(phases.shape[0]):
        f = 1 if coast[i] else 0
        ph = -phases[i] if coast[i] else phases[i]
        loaded_contact(
            ph,
            coast[i],
            torques[i],
            p,
            sv,
            spline,
            gl_x,
            gl_w,
            mg[f],
            pitch1[f],
            pitch2[f],
            work,
            sep,
            gain,
            lengths,
            loads,
            out[i],
        )


@njit(cache=True)
def build_loaded_tables(
    ln_torque_grid, n_phase, n_cycles, p, sv, spline, gl_x, gl_w, mg, pitch1, pitch2, out
):
    """Tables ``out[flank, cycle, torque row, phase column, OUT_*]`` at actual phase ``cycle + j / n_phase``
    (flank 0 drive, 1 coast, the coast read at the mirrored phase)."""
    n_torque = ln_torque_grid.shape[0]
    n = 2 * n_cycles * n_torque * n_phase
    phases = np.empty(n)
    torques = np.empty(n)
    coast = np.empty(n, dtype=np.bool_)
    row = 0
    for f in range(2):
        for m in range(n_cycles):
            for i in range(n_torque):
                torque = math.exp(ln_torque_grid[i])
                for j in range(n_phase):
                    phases[row] = m + j / n_phase
                    torques[row] = torque
                    coast[row] = f == 1
                    row += 1
    loaded_contact_many(
        phases, torques, coast, p, sv, spline, gl_x, gl_w, mg, pitch1, pitch2, out.reshape((n, OUT_SIZE))
    )
