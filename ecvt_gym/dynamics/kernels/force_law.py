"""The mesh force law and the equations of motion of the reduced 6-DOF backlash model (MODEL.md section 5).

Reduced to the DTE coordinate (``'`` is d/dt, ``s_b, c_b`` = sin, cos of the base helix angle beta_b)::

    m_p y_p'' + c_py y_p' + k_py y_p = -F_n s_b       m_g y_g'' + c_gy y_g' + k_gy y_g = +F_n s_b
    m_p z_p'' + c_pz z_p' + k_pz z_p = -F_n c_b       m_g z_g'' + c_gz z_g' + k_gz z_g = +F_n c_b
    m_e x'' + F_n c_b = T / r_bp
    delta = (x + z_p - z_g) c_b + (y_p - y_g) s_b - e(phi)
    F_n = k_m(phi, |T|, delta < 0) f(delta) + c_m f(delta)' [|delta| > b(phi)],   f(d) = d - clip(d, -b, b)

``delta`` is the mesh deflection along the tooth normal (the static transmission error ``e`` included), ``b``
the half backlash.  The backlash dead zone ``f`` is written branch-free; while the teeth are apart only the
share ``P_GAP_DAMPING`` of the mesh damping acts (on delta').  The contact zone of ``delta``
(:func:`contact_zone`: drive flank, apart, back flank) selects the flank whose stiffness acts (the coast
flank's for ``delta < 0``).

**Two excitations** (:func:`excitation_at`).  *Sinusoid* (``P_EXCITATION_CYCLES = 0``): the imposed
``e = e_a sin(2 pi phi + phi_e)``, ``b`` constant, ``k_m`` the slice TVMS: the paper-style model.
*Teeth* (``P_EXCITATION_CYCLES = n >= 1``): each flank has its own unloaded transmission error from the
micro-geometry and errors (:class:`ecvt_gym.gear.LoadedContact`), ``u_d(phi)`` on the drive flank and
``u_c(phi)`` on the coast flank (approaches, > 0 where material is removed), over the error period of ``n``
mesh cycles (the tooth pair in mesh is ``floor(phi) mod n``: the phase carries the tooth index).  The drive
flank touches at ``delta_0 = b + u_d``, the coast flank at ``delta_0 = -(b + u_c)`` (``delta_0`` the
approach without STE), so the model keeps its form with the flank-mean STE and a phase-dependent half
backlash::

    e(phi) = (u_d - u_c) / 2,      b(phi) = b + (u_d + u_c) / 2,

and ``k_m`` is the secant stiffness of the loaded contact about the unloaded TE, ``F_n / (LTE - u)``: in the
quasi-static limit the drive approach is then exactly the loaded TE at the torque.  The contact damping acts
on the rate of the flank approach ``f(delta)'``, which includes ``b'``.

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

from ..._jit import KERNEL
from ...gear._mesh_stiffness_kernel import phase_cell
from .. import _layout as L

TWO_PI = 2.0 * math.pi


@njit(**KERNEL)
def mesh_deflection(s, ste_m, cos_beta_b, sin_beta_b):
    """Mesh deflection delta along the tooth normal (m) of state ``s`` with the static transmission error
    ``ste_m`` (m) at its phase.

    Linear in ``s``: on the derivative of the state per mesh cycle, with the STE's rate per cycle, it gives
    d(delta)/d(phase).  Inlined (a call in the step loop would cost it about half its speed).
    """
    return (s[L.S_X] + s[L.S_Z_P] - s[L.S_Z_G]) * cos_beta_b + (s[L.S_Y_P] - s[L.S_Y_G]) * sin_beta_b - ste_m


@njit(**KERNEL)
def excitation_at(phase, p, excitation):
    """The excitation at mesh ``phase`` (cycles): ``(e, de/dphase, b, db/dphase)`` in m and m per cycle.

    :param excitation: float64 (N_EXC_ROWS, n) the teeth-driven table over ``p[P_EXCITATION_CYCLES]`` mesh
        cycles (periodic, linear between columns; its backlash rows widen ``P_HALF_BACKLASH``); with
        ``P_EXCITATION_CYCLES = 0`` (any shape, not read) the sinusoid of ``P_STE_AMPLITUDE``,
        ``P_STE_PHASE`` and the constant ``P_HALF_BACKLASH``.
    """
    n_cycles = p[L.P_EXCITATION_CYCLES]
    if n_cycles == 0.0:
        angle = TWO_PI * phase + p[L.P_STE_PHASE]
        amp = p[L.P_STE_AMPLITUDE]
        return amp * math.sin(angle), amp * TWO_PI * math.cos(angle), p[L.P_HALF_BACKLASH], 0.0
    j0, j1, fp = phase_cell(phase / n_cycles, excitation.shape[1], False)
    gp = 1.0 - fp
    return (
        gp * excitation[L.EXC_STE, j0] + fp * excitation[L.EXC_STE, j1],
        gp * excitation[L.EXC_STE_RATE, j0] + fp * excitation[L.EXC_STE_RATE, j1],
        p[L.P_HALF_BACKLASH]
        + (gp * excitation[L.EXC_HALF_BACKLASH, j0] + fp * excitation[L.EXC_HALF_BACKLASH, j1]),
        gp * excitation[L.EXC_HALF_BACKLASH_RATE, j0] + fp * excitation[L.EXC_HALF_BACKLASH_RATE, j1],
    )


@njit(**KERNEL)
def mesh_deflection_at_phase(s, phase, p, excitation):
    """Mesh deflection delta (m) of state ``s`` at mesh ``phase`` (cycles) and the half backlash b (m) there,
    the STE and b from :func:`excitation_at`."""
    e, _, b, _ = excitation_at(phase, p, excitation)
    return mesh_deflection(s, e, p[L.P_COS_BETA_B], p[L.P_SIN_BETA_B]), b


@njit(**KERNEL)
def contact_zone(delta, half_backlash):
    """Contact zone of a mesh deflection: ``ZONE_DRIVE`` (delta > b), ``ZONE_BACK`` (delta < -b), else
    ``ZONE_APART``."""
    if delta > half_backlash:
        return L.ZONE_DRIVE
    if delta < -half_backlash:
        return L.ZONE_BACK
    return L.ZONE_APART


@njit(**KERNEL)
def contact_force(delta, delta_rate, k_drive, k_coast, b, b_rate, p, zone_lock):
    """Normal mesh force ``F_n`` (N) and the contact deflection ``f(delta)`` (m) at the mesh deflection
    ``delta`` (m) and its rate ``delta_rate`` (m/s) with both flanks' stiffness (N/m) and the half backlash
    ``b`` (m) and its rate ``b_rate`` (m/s) at the phase: the force law of the module docstring, the one
    definition the right-hand side and the recorded statistics share.

    ``f(delta) = delta - clip(delta, -b, b)`` is the elastic approach of the flanks in contact: the mesh
    deflection less the backlash datum (``delta - b`` on the drive flank, ``delta + b`` on the coast flank,
    0 with the teeth apart); the static transmission error is already inside ``delta``.  The contact damping
    acts on its rate (``delta' -/+ b'``), the gap damping on ``delta'``.

    :param zone_lock: as in :func:`rhs_stage`.
    :return: ``(f_normal, f_delta)``.
    """
    if zone_lock == L.ZONE_AUTO:
        f_delta = delta - min(max(delta, -b), b)
        damping_share = 1.0 if f_delta != 0.0 else p[L.P_GAP_DAMPING]
        side = 1.0 if delta > 0.0 else -1.0
        approach_rate = delta_rate - (side * b_rate if f_delta != 0.0 else 0.0)
        k_mesh = k_coast if delta < 0.0 else k_drive
    elif zone_lock == L.ZONE_DRIVE:
        f_delta = delta - b
        approach_rate = delta_rate - b_rate
        damping_share = 1.0
        k_mesh = k_drive
    elif zone_lock == L.ZONE_BACK:
        f_delta = delta + b
        approach_rate = delta_rate + b_rate
        damping_share = 1.0
        k_mesh = k_coast
    else:
        f_delta = 0.0
        approach_rate = delta_rate
        damping_share = p[L.P_GAP_DAMPING]
        k_mesh = k_drive
    return k_mesh * f_delta + p[L.P_C_MESH] * approach_rate * damping_share, f_delta


@njit(**KERNEL)
def mesh_deflection_rate(s, ste_rate_m_s, cos_beta_b, sin_beta_b):
    """d(delta)/dt (m/s) of state ``s`` with the STE rate ``ste_rate_m_s`` (m/s): the projection of
    :func:`mesh_deflection` on the velocities."""
    return (
        (s[L.S_V_X] + s[L.S_V_Z_P] - s[L.S_V_Z_G]) * cos_beta_b
        + (s[L.S_V_Y_P] - s[L.S_V_Y_G]) * sin_beta_b
        - ste_rate_m_s
    )


@njit(**KERNEL)
def mesh_force(s, stage, o, p, zone_lock):
    """:func:`contact_force` ``(F_n, f(delta))`` of state ``s`` with the stage block at ``stage[o]``."""
    cb = p[L.P_COS_BETA_B]
    sb = p[L.P_SIN_BETA_B]
    delta = mesh_deflection(s, stage[o + L.STAGE_STE], cb, sb)
    delta_rate = mesh_deflection_rate(s, stage[o + L.STAGE_STE_RATE], cb, sb)
    return contact_force(
        delta,
        delta_rate,
        stage[o + L.STAGE_K_DRIVE],
        stage[o + L.STAGE_K_COAST],
        stage[o + L.STAGE_HALF_BACKLASH],
        stage[o + L.STAGE_HALF_BACKLASH_RATE],
        p,
        zone_lock,
    )


@njit(**KERNEL, inline="always")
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
    dt_dphase = stage[o + L.STAGE_DT_DPHASE]
    q_p = stage[o + L.STAGE_Q_P]
    q_g = stage[o + L.STAGE_Q_G]
    q_e = stage[o + L.STAGE_Q_E]
    force_x = stage[o + L.STAGE_FORCE_X]
    cb = p[L.P_COS_BETA_B]
    sb = p[L.P_SIN_BETA_B]
    f_axial = f_normal * sb
    f_loa = f_normal * cb
    ds[L.S_Y_P] = s[L.S_V_Y_P] * dt_dphase
    ds[L.S_Z_P] = s[L.S_V_Z_P] * dt_dphase
    ds[L.S_Y_G] = s[L.S_V_Y_G] * dt_dphase
    ds[L.S_Z_G] = s[L.S_V_Z_G] * dt_dphase
    ds[L.S_X] = s[L.S_V_X] * dt_dphase
    ds[L.S_V_Y_P] = (-f_axial - p[L.P_C_Y_P] * s[L.S_V_Y_P] - p[L.P_K_Y_P] * s[L.S_Y_P]) * q_p
    ds[L.S_V_Z_P] = (-f_loa - p[L.P_C_Z_P] * s[L.S_V_Z_P] - p[L.P_K_Z_P] * s[L.S_Z_P]) * q_p
    ds[L.S_V_Y_G] = (f_axial - p[L.P_C_Y_G] * s[L.S_V_Y_G] - p[L.P_K_Y_G] * s[L.S_Y_G]) * q_g
    ds[L.S_V_Z_G] = (f_loa - p[L.P_C_Z_G] * s[L.S_V_Z_G] - p[L.P_K_Z_G] * s[L.S_Z_G]) * q_g
    ds[L.S_V_X] = (force_x - f_loa) * q_e
