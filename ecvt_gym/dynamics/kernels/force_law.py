"""The mesh force law and the equations of motion of the reduced 6-DOF backlash model (MODEL.md section 5).

Reduced to the DTE coordinate (``'`` is d/dt, ``s_b, c_b`` = sin, cos of the base helix angle beta_b)::

    m_p y_p'' + c_py y_p' + k_py y_p = -F_n s_b       m_g y_g'' + c_gy y_g' + k_gy y_g = +F_n s_b
    m_p z_p'' + c_pz z_p' + k_pz z_p = -F_n c_b       m_g z_g'' + c_gz z_g' + k_gz z_g = +F_n c_b
    m_e x'' + F_n c_b = T / r_bp
    delta = (x + z_p - z_g) c_b + (y_p - y_g) s_b - e(phi),   e = e_a sin(2 pi phi + phi_e)
    F_n = k_m(phi, |T|, delta < 0) f(delta) + c_m delta' [|delta| > b],   f(d) = d - clip(d, -b, b)

``delta`` is the mesh deflection along the tooth normal (the static transmission error ``e`` included), ``b``
the half backlash.  The backlash dead zone ``f`` is written branch-free; while the teeth are apart only the
share ``P_GAP_DAMPING`` of the mesh damping acts.  The contact zone of ``delta`` (:func:`contact_zone`:
drive flank, apart, back flank) selects the flank whose TVMS acts (the coast flank's for ``delta < 0``).

The independent variable of the kernels is the mesh phase ``phi`` in mesh cycles, so :func:`rhs_stage`
returns derivatives per mesh cycle: each time derivative times ``dt/dphase = 1 / f_mesh``, with the mass
divisions folded into the factors ``q = dt/dphase / m`` of the stage block.  Every input that depends on
the phase or on the speed and torque ramps (STE, both flanks' TVMS, ``dt/dphase``, ``T / r_bp``) arrives
tabulated in a stage block (:mod:`.stages`), so the force law itself reads no table and calls no libm: its
inputs are index loads that do not depend on the state, ready before the step's dependency chain needs
them.
The zone lock fixes the force law of one zone whatever ``delta`` is: the zone-locked sub-steps of an event
split (:mod:`.step`) integrate each zone's smooth law up to and past the located contact event.

**Inlining.**  :func:`rhs_stage` is inlined by Numba (``inline="always"``) into the RK4 step: LLVM does
not inline it, and a call left in the step loop costs it about half its speed.  The small helpers it
calls (:func:`mesh_force`, :func:`mesh_deflection`, :func:`mesh_deflection_rate`, :func:`contact_force`)
are plain compiled functions that LLVM inlines (no call of them is left in the optimised stretch
kernel): inlined by Numba, whose inliner deep-copies a callee's IR once per block at every call site,
they cost seconds of the first compilation for the same machine code.
"""

from __future__ import annotations

import math

from numba import njit

from .._layout import (
    P_C_MESH,
    P_C_Y_G,
    P_C_Y_P,
    P_C_Z_G,
    P_C_Z_P,
    P_COS_BETA_B,
    P_GAP_DAMPING,
    P_HALF_BACKLASH,
    P_K_Y_G,
    P_K_Y_P,
    P_K_Z_G,
    P_K_Z_P,
    P_SIN_BETA_B,
    P_STE_AMPLITUDE,
    P_STE_PHASE,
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
    STAGE_DT_DPHASE,
    STAGE_FORCE_X,
    STAGE_K_COAST,
    STAGE_K_DRIVE,
    STAGE_Q_E,
    STAGE_Q_G,
    STAGE_Q_P,
    STAGE_STE,
    STAGE_STE_RATE,
    ZONE_APART,
    ZONE_AUTO,
    ZONE_BACK,
    ZONE_DRIVE,
)

TWO_PI = 2.0 * math.pi


@njit(cache=True, nogil=True)
def mesh_deflection(s, ste_m, cos_beta_b, sin_beta_b):
    """Mesh deflection delta along the tooth normal (m) of state ``s`` with the static transmission error
    ``ste_m`` (m) at its phase.

    Linear in ``s``: on the derivative of the state per mesh cycle, with the STE's rate per cycle, it gives
    d(delta)/d(phase).  Inlined (a call in the step loop would cost it about half its speed).
    """
    return (s[S_X] + s[S_Z_P] - s[S_Z_G]) * cos_beta_b + (s[S_Y_P] - s[S_Y_G]) * sin_beta_b - ste_m


@njit(cache=True, nogil=True)
def mesh_deflection_at_phase(s, phase, p):
    """Mesh deflection delta (m) of state ``s`` at mesh ``phase`` (cycles), the STE from its sinusoid."""
    e = p[P_STE_AMPLITUDE] * math.sin(TWO_PI * phase + p[P_STE_PHASE])
    return mesh_deflection(s, e, p[P_COS_BETA_B], p[P_SIN_BETA_B])


@njit(cache=True, nogil=True)
def contact_zone(delta, half_backlash):
    """Contact zone of a mesh deflection: ``ZONE_DRIVE`` (delta > b), ``ZONE_BACK`` (delta < -b), else
    ``ZONE_APART``."""
    if delta > half_backlash:
        return ZONE_DRIVE
    if delta < -half_backlash:
        return ZONE_BACK
    return ZONE_APART


@njit(cache=True, nogil=True)
def contact_force(delta, delta_rate, k_drive, k_coast, p, zone_lock):
    """Normal mesh force ``F_n`` (N) and the contact deflection ``f(delta)`` (m) at the mesh deflection
    ``delta`` (m) and its rate ``delta_rate`` (m/s) with both flanks' stiffness (N/m): the force law of the
    module docstring, the one definition the right-hand side and the recorded statistics share.

    ``f(delta) = delta - clip(delta, -b, b)`` is the elastic approach of the flanks in contact: the mesh
    deflection less the backlash datum (``delta - b`` on the drive flank, ``delta + b`` on the coast flank,
    0 with the teeth apart); the static transmission error is already inside ``delta``.

    :param zone_lock: as in :func:`rhs_stage`.
    :return: ``(f_normal, f_delta)``.
    """
    b = p[P_HALF_BACKLASH]
    if zone_lock == ZONE_AUTO:
        f_delta = delta - min(max(delta, -b), b)
        damping_share = 1.0 if f_delta != 0.0 else p[P_GAP_DAMPING]
        k_mesh = k_coast if delta < 0.0 else k_drive
    elif zone_lock == ZONE_DRIVE:
        f_delta = delta - b
        damping_share = 1.0
        k_mesh = k_drive
    elif zone_lock == ZONE_BACK:
        f_delta = delta + b
        damping_share = 1.0
        k_mesh = k_coast
    else:
        f_delta = 0.0
        damping_share = p[P_GAP_DAMPING]
        k_mesh = k_drive
    return k_mesh * f_delta + p[P_C_MESH] * delta_rate * damping_share, f_delta


@njit(cache=True, nogil=True)
def mesh_deflection_rate(s, ste_rate_m_s, cos_beta_b, sin_beta_b):
    """d(delta)/dt (m/s) of state ``s`` with the STE rate ``ste_rate_m_s`` (m/s): the projection of
    :func:`mesh_deflection` on the velocities."""
    return (
        (s[S_V_X] + s[S_V_Z_P] - s[S_V_Z_G]) * cos_beta_b
        + (s[S_V_Y_P] - s[S_V_Y_G]) * sin_beta_b
        - ste_rate_m_s
    )


@njit(cache=True, nogil=True)
def mesh_force(s, stage, o, p, zone_lock):
    """:func:`contact_force` ``(F_n, f(delta))`` of state ``s`` with the stage block at ``stage[o]``."""
    cb = p[P_COS_BETA_B]
    sb = p[P_SIN_BETA_B]
    delta = mesh_deflection(s, stage[o + STAGE_STE], cb, sb)
    delta_rate = mesh_deflection_rate(s, stage[o + STAGE_STE_RATE], cb, sb)
    return contact_force(delta, delta_rate, stage[o + STAGE_K_DRIVE], stage[o + STAGE_K_COAST], p, zone_lock)


@njit(cache=True, nogil=True, inline="always")
def rhs_stage(s, stage, o, p, zone_lock, ds):
    """Right-hand side d(state)/d(phase) (per mesh cycle) into ``ds``, every phase- and ramp-dependent input
    read from the stage block at ``stage[o]`` (``STAGE_*`` layout).

    :param s: float64 (N_STATE,) state (m, m/s).
    :param stage: float64 array of stage blocks; the block used starts at index ``o``: the STE (m) and its
        rate de/dt (m/s), both flanks' TVMS at the stage phase (N/m), dt/dphase (s per mesh cycle), the
        factors ``dt/dphase / m`` of the three masses and ``T / r_bp`` (N).
    :param p: float64 (N_PARAM,) packed parameters.
    :param zone_lock: ``ZONE_AUTO``: the force law follows delta (backlash dead zone, branch-free; the
        flank is selected after delta); ``ZONE_DRIVE``, ``ZONE_APART`` or ``ZONE_BACK``: the force law of
        that zone whatever delta is.  The unsplit step passes the compile-time constant ``ZONE_AUTO``, so
        the other branches fold away there.
    :param ds: float64 (N_STATE,) output.
    """
    f_normal, _ = mesh_force(s, stage, o, p, zone_lock)
    dt_dphase = stage[o + STAGE_DT_DPHASE]
    q_p = stage[o + STAGE_Q_P]
    q_g = stage[o + STAGE_Q_G]
    q_e = stage[o + STAGE_Q_E]
    force_x = stage[o + STAGE_FORCE_X]
    cb = p[P_COS_BETA_B]
    sb = p[P_SIN_BETA_B]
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
