"""Empirical floors for the cost of one RK4 step, and the clock they are converted with.

* :func:`measure_clock_ghz`: the core clock, from a chain of dependent float64 multiplies (4 cycles each
  on every Intel core since Skylake and on AMD Zen; a chain cannot be reordered without fastmath), because
  this virtual machine exposes no hardware counters to ``perf``.
* :func:`linear_floor_stretch`: the minimal RK4 kernel of the same 10-state linear system (constant mesh
  stiffness, teeth always in contact, no STE, no table, no ramps, no statistics, no event check): the
  floor of any RK4 on this model written in this style (arrays in, arrays out, the mass divisions folded
  into per-stretch factors ``dt/dphase / m``, as in every kernel here).
* :func:`needed_work_stretch`: RK4 of the full model at constant speed and torque doing only the work the
  physics needs: the TVMS lookup in phase on the torque row blended once per stretch (the torque does not
  change), one sine/cosine pair per distinct stage phase (3 per step, the end one reused by the next step),
  the backlash dead zone and the contact-zone test at the end of each step.  It gives the same numbers as
  the production kernel while contact does not change zone (the test checks it); a step where the zone
  changes is where the production kernel would split (not done here: rare, a few % of steps at most).

Nothing here is used by ecvt_gym; these are measuring sticks for ``docs/performance.md``.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

from ecvt_gym.dynamics import GearDynamics
from ecvt_gym.dynamics import _layout as L
from ecvt_gym.gear._mesh_stiffness_kernel import phase_cell, torque_coordinate

__all__ = [
    "measure_clock_ghz",
    "measure_latencies_cycles",
    "critical_path_cycles",
    "CRITICAL_PATH_OPS",
    "CRITICAL_PATH_OPS_AS_WRITTEN",
    "CRITICAL_PATH_OPS_LINEAR",
    "linear_floor_stretch",
    "needed_work_stretch",
    "blended_row",
    "MUL_LATENCY_CYCLES",
]

#: latency of a dependent float64 multiply (cycles): Intel Skylake to Sapphire Rapids, AMD Zen 1-4
MUL_LATENCY_CYCLES = 4
TWO_PI = 2.0 * math.pi


@njit(cache=True)
def _mul_chain(n, factor):
    x = 1.0
    for _ in range(n):
        x = x * factor
    return x


@njit(cache=True)
def _add_chain(n, increment):
    x = 1.0
    for _ in range(n):
        x = x + increment
    return x


@njit(cache=True)
def _div_chain(n, divisor):
    x = 1.0
    for _ in range(n):
        x = x / divisor
    return x


@njit(cache=True)
def _clip_chain(n, bound):
    # the backlash dead zone on a dependency chain: x -> x - clip(x, -b, b) + b (a fixed point chain)
    x = 1.0
    for _ in range(n):
        x = x - min(max(x, -bound), bound) + bound
    return x


def _best_time(fn, n: int, arg: float, repeats: int) -> float:
    fn(1000, arg)
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(n, arg)
        best = min(best, time.perf_counter() - t0)
    return best


def measure_clock_ghz(n: int = 2_000_000, repeats: int = 101) -> float:
    """Effective core clock (GHz) from the time of ``n`` dependent multiplies, best of ``repeats``.

    Short chains repeated many times: on a shared machine the best run is the one nobody preempted.
    """
    return MUL_LATENCY_CYCLES * n / _best_time(_mul_chain, n, 1.0000001, repeats) / 1e9


def measure_latencies_cycles(n: int = 2_000_000, repeats: int = 101) -> dict[str, float]:
    """Latencies (cycles) of the float64 operations on the RK4 critical path, measured as dependency chains.

    Each chain is timed against the multiply chain (``MUL_LATENCY_CYCLES`` by assumption, which fixes the
    clock): ``add`` (add or subtract), ``mul``, ``div``, ``clip`` (max, min, subtract, add of the dead zone:
    the add of the chain is subtracted to leave the clip itself), and ``clock_ghz``.  Chains are short
    (about a millisecond) and repeated: on a shared machine the best run is one that was not preempted.
    """
    t_mul = _best_time(_mul_chain, n, 1.0000001, repeats)
    cycle_s = t_mul / (MUL_LATENCY_CYCLES * n)
    t_add = _best_time(_add_chain, n, 1.0e-9, repeats)
    n_slow = max(1000, n // 5)  # the slower chains run fewer links, so every run stays short
    t_div = _best_time(_div_chain, n_slow, 1.0000001, repeats)
    t_clip = _best_time(_clip_chain, n_slow, 0.5, repeats)
    add = t_add / n / cycle_s
    return {
        "clock_ghz": 1e-9 / cycle_s,
        "add": add,
        "mul": float(MUL_LATENCY_CYCLES),
        "div": t_div / n_slow / cycle_s,
        "clip": t_clip / n_slow / cycle_s - add,
    }


#: operations on the critical path of one RK4 step (4 stages + the update) that the physics needs, counted on
#: the right-hand side (docs/performance.md has the count line by line), with the mass divisions folded into
#: per-stretch factors ``dt/dphase / m`` (constants at constant speed); "forward" is a store-to-load forward
#: (the stage state goes through the ``tmp`` array), taken as 5 cycles.
CRITICAL_PATH_OPS = {"add": 33, "mul": 20, "div": 0, "clip": 4, "forward": 4}
#: the same, with the right-hand side as written in MODEL.md (``/ m`` then ``* dt/dphase``): 4 divisions more
CRITICAL_PATH_OPS_AS_WRITTEN = {"add": 33, "mul": 20, "div": 4, "clip": 4, "forward": 4}
#: the linear system alone (no dead zone, no STE), divisions folded (what ``linear_floor_stretch`` runs)
CRITICAL_PATH_OPS_LINEAR = {"add": 33, "mul": 20, "div": 0, "clip": 0, "forward": 4}
STORE_FORWARD_CYCLES = 5.0


def critical_path_cycles(latencies: dict[str, float], ops: dict[str, int] | None = None) -> float:
    """Cycles of one RK4 step's dependency chain from operation counts and measured latencies."""
    ops = CRITICAL_PATH_OPS if ops is None else ops
    return (
        ops["add"] * latencies["add"]
        + ops["mul"] * latencies["mul"]
        + ops["div"] * latencies["div"]
        + ops["clip"] * latencies["clip"]
        + ops["forward"] * STORE_FORWARD_CYCLES
    )


@njit(cache=True, nogil=True, inline="always")
def _normal_projection(s, offset, cb, sb):
    """Mesh deflection (``offset`` 0, m) or its rate (``offset`` 5, m/s) along the tooth normal, STE aside."""
    return (s[offset + 4] + s[offset + 1] - s[offset + 3]) * cb + (s[offset] - s[offset + 2]) * sb


@njit(cache=True, nogil=True, inline="always")
def _zone(delta, half_backlash):
    """Contact zone of a deflection (m): 1 drive flank, -1 back flank, 0 inside the backlash."""
    return 1 if delta > half_backlash else (-1 if delta < -half_backlash else 0)


@njit(cache=True, nogil=True, inline="always")
def _motion_rhs(s, f_normal, p, dtdp, q, force_x, ds):
    """d(state)/d(phase) from the mesh force along the tooth normal (N): the part every floor shares."""
    f_axial = f_normal * p[L.P_SIN_BETA_B]
    f_loa = f_normal * p[L.P_COS_BETA_B]
    ds[0] = s[5] * dtdp
    ds[1] = s[6] * dtdp
    ds[2] = s[7] * dtdp
    ds[3] = s[8] * dtdp
    ds[4] = s[9] * dtdp
    ds[5] = (-f_axial - p[L.P_C_Y_P] * s[5] - p[L.P_K_Y_P] * s[0]) * q[0]
    ds[6] = (-f_loa - p[L.P_C_Z_P] * s[6] - p[L.P_K_Z_P] * s[1]) * q[0]
    ds[7] = (f_axial - p[L.P_C_Y_G] * s[7] - p[L.P_K_Y_G] * s[2]) * q[1]
    ds[8] = (f_loa - p[L.P_C_Z_G] * s[8] - p[L.P_K_Z_G] * s[3]) * q[1]
    ds[9] = (force_x - f_loa) * q[2]


@njit(cache=True, nogil=True, inline="always")
def _linear_rhs(s, p, k_mesh, dtdp, q, force_x, ds):
    cb = p[L.P_COS_BETA_B]
    sb = p[L.P_SIN_BETA_B]
    delta = _normal_projection(s, 0, cb, sb)
    delta_rate = _normal_projection(s, 5, cb, sb)
    f_normal = k_mesh * (delta - p[L.P_HALF_BACKLASH]) + p[L.P_C_MESH] * delta_rate
    _motion_rhs(s, f_normal, p, dtdp, q, force_x, ds)


@njit(cache=True, nogil=True)
def _linear_floor_core(state, n_total_steps, h, p, k_mesh, dtdp, q, force_x, k1, k2, k3, k4, tmp):
    half = 0.5 * h
    sixth = h / 6.0
    for _ in range(n_total_steps):
        _linear_rhs(state, p, k_mesh, dtdp, q, force_x, k1)
        for i in range(L.N_STATE):
            tmp[i] = state[i] + half * k1[i]
        _linear_rhs(tmp, p, k_mesh, dtdp, q, force_x, k2)
        for i in range(L.N_STATE):
            tmp[i] = state[i] + half * k2[i]
        _linear_rhs(tmp, p, k_mesh, dtdp, q, force_x, k3)
        for i in range(L.N_STATE):
            tmp[i] = state[i] + h * k3[i]
        _linear_rhs(tmp, p, k_mesh, dtdp, q, force_x, k4)
        for i in range(L.N_STATE):
            state[i] += sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


def linear_floor_stretch(
    model: GearDynamics,
    state: np.ndarray,
    speed_rpm: float,
    torque_nm: float,
    mesh_stiffness_n_per_m: float,
    n_periods: int,
    steps_per_period: int,
) -> np.ndarray:
    """RK4 of the linear system (constant stiffness, drive-flank contact, no STE); returns the state.

    :param model: the gear model (masses, bearings, damping, geometry).
    :param state: float64 (N_STATE,) initial state, not modified.
    :param speed_rpm: constant pinion speed (rpm).
    :param torque_nm: constant pinion torque (N m).
    :param mesh_stiffness_n_per_m: constant mesh stiffness along the tooth normal (N/m).
    :param n_periods: mesh periods.
    :param steps_per_period: RK4 steps per mesh period.
    """
    p = model.packed_parameters(torque_nm)
    s = np.array(state, dtype=np.float64)
    dtdp = 60.0 / (p[L.P_TEETH_P] * speed_rpm)
    work = [np.empty(L.N_STATE) for _ in range(5)]
    _linear_floor_core(
        s,
        n_periods * steps_per_period,
        1.0 / steps_per_period,
        p,
        mesh_stiffness_n_per_m,
        dtdp,
        _inverse_mass_factors(p, dtdp),
        torque_nm / p[L.P_BASE_RADIUS_P],
        *work,
    )
    return s


def _inverse_mass_factors(p: np.ndarray, dtdp: float) -> np.ndarray:
    """dt/dphase over the pinion, gear and equivalent masses: the divisions folded out of the loop."""
    return np.array([dtdp / p[L.P_MASS_P], dtdp / p[L.P_MASS_G], dtdp / p[L.P_MASS_E]])


def blended_row(model: GearDynamics, torque_nm: float) -> np.ndarray:
    """The drive flank's TVMS table row at |torque| (linear in ln|T|, clamped, as the kernel); the coast
    flank's stiffness is the same row read at the mirrored phase (``_row_lookup(row, n, -phase)``).

    Returned with one extra entry (the first repeated) so that ``row[j + 1]`` is the periodic neighbour.
    """
    table = model.table_n_per_m
    if table.shape[0] == 1:
        row = table[0].copy()
    else:
        i0, ft = torque_coordinate(model.ln_torque_grid, abs(float(torque_nm)))
        row = (1.0 - ft) * table[i0] + ft * table[i0 + 1]
    return np.append(row, row[0])


@njit(cache=True, nogil=True, inline="always")
def _row_lookup(row, n_phase, phase):
    """Stiffness (N/m) of a blended row at a mesh phase (cycles): periodic-linear, as the kernel reads it."""
    j0, j1, fp = phase_cell(phase, n_phase, False)
    return row[j0] + fp * (row[j1] - row[j0])


@njit(cache=True, nogil=True, inline="always")
def _contact_terms(s, e, e_rate, p):
    """Deflection delta (m), dead-zone deflection f(delta) (m) and mesh damping force (N): the contact law."""
    cb = p[L.P_COS_BETA_B]
    sb = p[L.P_SIN_BETA_B]
    b = p[L.P_HALF_BACKLASH]
    delta = _normal_projection(s, 0, cb, sb) - e
    delta_rate = _normal_projection(s, 5, cb, sb) - e_rate
    f_delta = delta - min(max(delta, -b), b)
    share = 1.0 if f_delta != 0.0 else p[L.P_GAP_DAMPING]
    return delta, f_delta, p[L.P_C_MESH] * delta_rate * share


@njit(cache=True, nogil=True, inline="always")
def _needed_rhs(s, phase, e, e_rate, fixed, ds):
    # fixed: what stays constant over the stretch (the same tuple for the four stages)
    p, row_drive, row_coast, n_phase, dtdp, q, force_x = fixed
    delta, f_delta, damping_force = _contact_terms(s, e, e_rate, p)
    if delta < 0.0:
        k_mesh = _row_lookup(row_coast, n_phase, -phase)
    else:
        k_mesh = _row_lookup(row_drive, n_phase, phase)
    _motion_rhs(s, k_mesh * f_delta + damping_force, p, dtdp, q, force_x, ds)


@njit(cache=True, nogil=True)
def _needed_core(
    state, phase0, n_total_steps, h, p, row_drive, row_coast, dtdp, q, force_x, out_dte, k1, k2, k3, k4, tmp
):
    n_phase = row_drive.shape[0] - 1
    fixed = (p, row_drive, row_coast, n_phase, dtdp, q, force_x)
    half = 0.5 * h
    sixth = h / 6.0
    e_a = p[L.P_STE_AMPLITUDE]
    e_ph = p[L.P_STE_PHASE]
    rate_scale = e_a * TWO_PI / dtdp
    b = p[L.P_HALF_BACKLASH]
    cb = p[L.P_COS_BETA_B]
    sb = p[L.P_SIN_BETA_B]
    n_zone_changes = 0
    angle = TWO_PI * phase0 + e_ph
    sin0 = math.sin(angle)
    cos0 = math.cos(angle)
    for k in range(n_total_steps):
        phase = phase0 + k * h
        angle_mid = TWO_PI * (phase + half) + e_ph
        sin_mid = math.sin(angle_mid)
        cos_mid = math.cos(angle_mid)
        angle_end = TWO_PI * (phase + h) + e_ph
        sin1 = math.sin(angle_end)
        cos1 = math.cos(angle_end)
        delta0 = _normal_projection(state, 0, cb, sb) - e_a * sin0
        _needed_rhs(state, phase, e_a * sin0, rate_scale * cos0, fixed, k1)
        for i in range(L.N_STATE):
            tmp[i] = state[i] + half * k1[i]
        _needed_rhs(tmp, phase + half, e_a * sin_mid, rate_scale * cos_mid, fixed, k2)
        for i in range(L.N_STATE):
            tmp[i] = state[i] + half * k2[i]
        _needed_rhs(tmp, phase + half, e_a * sin_mid, rate_scale * cos_mid, fixed, k3)
        for i in range(L.N_STATE):
            tmp[i] = state[i] + h * k3[i]
        _needed_rhs(tmp, phase + h, e_a * sin1, rate_scale * cos1, fixed, k4)
        for i in range(L.N_STATE):
            state[i] += sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        delta1 = _normal_projection(state, 0, cb, sb) - e_a * sin1
        if _zone(delta0, b) != _zone(delta1, b):
            n_zone_changes += 1
        out_dte[k] = state[L.S_X]
        sin0 = sin1
        cos0 = cos1
    return n_zone_changes


@njit(cache=True, nogil=True, inline="always")
def _tabulated_rhs(s, e, e_rate, k_drive, k_coast, p, dtdp, q, force_x, ds):
    delta, f_delta, damping_force = _contact_terms(s, e, e_rate, p)
    k_mesh = k_coast if delta < 0.0 else k_drive
    _motion_rhs(s, k_mesh * f_delta + damping_force, p, dtdp, q, force_x, ds)


@njit(cache=True, nogil=True)
def _tabulated_core(
    state,
    n_total_steps,
    h,
    p,
    e_tab,
    erate_tab,
    kd_tab,
    kc_tab,
    dtdp,
    q,
    force_x,
    out_dte,
    k1,
    k2,
    k3,
    k4,
    tmp,
):
    n_half = e_tab.shape[0]
    half = 0.5 * h
    sixth = h / 6.0
    b = p[L.P_HALF_BACKLASH]
    cb = p[L.P_COS_BETA_B]
    sb = p[L.P_SIN_BETA_B]
    n_zone_changes = 0
    m = 0
    delta0 = _normal_projection(state, 0, cb, sb) - e_tab[0]
    for k in range(n_total_steps):
        m1 = m + 1
        m2 = m + 2
        if m2 >= n_half:
            m2 -= n_half
        _tabulated_rhs(state, e_tab[m], erate_tab[m], kd_tab[m], kc_tab[m], p, dtdp, q, force_x, k1)
        for i in range(L.N_STATE):
            tmp[i] = state[i] + half * k1[i]
        _tabulated_rhs(tmp, e_tab[m1], erate_tab[m1], kd_tab[m1], kc_tab[m1], p, dtdp, q, force_x, k2)
        for i in range(L.N_STATE):
            tmp[i] = state[i] + half * k2[i]
        _tabulated_rhs(tmp, e_tab[m1], erate_tab[m1], kd_tab[m1], kc_tab[m1], p, dtdp, q, force_x, k3)
        for i in range(L.N_STATE):
            tmp[i] = state[i] + h * k3[i]
        _tabulated_rhs(tmp, e_tab[m2], erate_tab[m2], kd_tab[m2], kc_tab[m2], p, dtdp, q, force_x, k4)
        for i in range(L.N_STATE):
            state[i] += sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        delta1 = _normal_projection(state, 0, cb, sb) - e_tab[m2]
        if _zone(delta0, b) != _zone(delta1, b):
            n_zone_changes += 1
        delta0 = delta1
        out_dte[k] = state[L.S_X]
        m = m2
    return n_zone_changes


def _stage_tables(p: np.ndarray, row: np.ndarray, phase0: float, steps_per_period: int, dtdp: float):
    """STE (m), its rate (m per cycle) and drive/coast stiffness (N/m) on the half-step grid of one period."""
    n_phase = row.shape[0] - 1
    grid = phase0 + np.arange(2 * steps_per_period) * (0.5 / steps_per_period)
    angle = TWO_PI * grid + p[L.P_STE_PHASE]
    e_tab = p[L.P_STE_AMPLITUDE] * np.sin(angle)
    erate_tab = p[L.P_STE_AMPLITUDE] * TWO_PI / dtdp * np.cos(angle)
    kd_tab = np.array([_row_lookup(row, n_phase, g) for g in grid])
    kc_tab = np.array([_row_lookup(row, n_phase, -g) for g in grid])
    return e_tab, erate_tab, kd_tab, kc_tab


def needed_work_stretch(
    model: GearDynamics,
    state: np.ndarray,
    speed_rpm: float,
    torque_nm: float,
    n_periods: int,
    steps_per_period: int,
    phase0: float = 0.0,
    tabulated: bool = False,
) -> tuple[np.ndarray, np.ndarray, int]:
    """RK4 of the full model at constant speed and torque doing only the needed work (see module docstring).

    :param tabulated: False: the STE's sine and cosine on the fly, the TVMS looked up in the row blended once
        per stretch.  True: the STE and the TVMS tabulated once per stretch on the RK4 grid: at a fixed step
        in mesh phase every stage falls on the half-step grid ``phase0 + m h / 2``, which is periodic with
        ``2 n_steps`` entries per mesh period, so the STE (sine and cosine) and the drive- and coast-flank
        stiffness there are computed once per stretch (exact at constant torque; with a torque ramp the two
        bracketing table rows would be tabulated and blended, two extra multiply-adds per stage).
    :return: (final state, DTE after every step (m), number of steps whose contact zone changed).
    """
    p = model.packed_parameters(torque_nm)
    row = blended_row(model, torque_nm)
    s = np.array(state, dtype=np.float64)
    dtdp = 60.0 / (p[L.P_TEETH_P] * speed_rpm)
    q = _inverse_mass_factors(p, dtdp)
    force_x = torque_nm / p[L.P_BASE_RADIUS_P]
    h = 1.0 / steps_per_period
    out = np.empty(n_periods * steps_per_period)
    work = [np.empty(L.N_STATE) for _ in range(5)]
    if tabulated:
        tables = _stage_tables(p, row, phase0, steps_per_period, dtdp)
        changes = _tabulated_core(s, out.size, h, p, *tables, dtdp, q, force_x, out, *work)
    else:
        # coast flank: k_coast(phase) = k_drive(-phase); the lookup negates the phase, so the same row serves
        changes = _needed_core(s, phase0, out.size, h, p, row, row, dtdp, q, force_x, out, *work)
    return s, out, int(changes)
