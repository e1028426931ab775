"""Reference implementations of the SAME gear model as the Numba core, for benchmarks and cross-checks.

Three ways to integrate the reduced 6-DOF backlash model of :mod:`ecvt_gym.dynamics` (MODEL.md section 5),
all with the mesh phase as the independent variable, the same packed parameters
(:meth:`GearDynamics.packed_parameters`) and the same TVMS table, so that only the integrator and the
language differ:

* :class:`PythonGearModel`: the right-hand side and the RK4 step (with the kernel's contact-event split)
  written in plain Python on floats and lists, including a plain-Python port of the bilinear TVMS lookup
  ``mesh_stiffness_interp``.  It is what the kernel would cost without Numba.
* :func:`rhs_phase`: the model's right-hand side as its specification, compiled (``@njit``), every input
  evaluated on the fly at the phase (ramps, STE, TVMS lookup).  The production kernels integrate the same
  force law on tabulated stage inputs (:mod:`ecvt_gym.dynamics.kernels.force_law`);
  ``tests/test_benchmark_references.py`` checks that the two agree.
* :class:`ScipyGearRHS` + :func:`solve_ivp_stretch`: ``scipy.integrate.solve_ivp`` (RK45, DOP853, ...) on the
  model's right-hand side; the state carries the elapsed time as an 11th entry (``dt/dphase``).  The
  right-hand side is either the compiled :func:`rhs_phase` called from Python (``rhs="numba"``, the fastest
  a scipy user could get) or the plain-Python one (``rhs="python"``).
* :func:`kernel_dte_samples`: the production path, :meth:`GearDynamics.integrate`, sampled on the same phase
  grid, for comparisons.

Nothing here is used by ecvt_gym itself.  ``tests/test_benchmark_references.py`` checks that the references
agree with the kernel (the correctness of a speed comparison depends on it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

from ecvt_gym._validation import check_choice, check_finite_array, check_int_range, check_positive
from ecvt_gym.dynamics import GearDynamics
from ecvt_gym.dynamics import _layout as L
from ecvt_gym.dynamics.kernels.stages import ramp_value
from ecvt_gym.dynamics.tangent import map_job
from ecvt_gym.gear._mesh_stiffness_kernel import mesh_stiffness_interp

__all__ = [
    "rhs_phase",
    "PythonGearModel",
    "PythonStretch",
    "ScipyGearRHS",
    "SolveIvpStretch",
    "solve_ivp_stretch",
    "kernel_dte_samples",
    "operating_arrays",
]

TWO_PI = 2.0 * math.pi


@njit(cache=True, nogil=True)
def rhs_phase(
    s, phase, fraction, p, table, ln_torque_grid, speed_bp_rpm, torque_bp_nm, zone_lock, ste_m, ste_rate, ds
):
    """Right-hand side d(state)/d(phase) of the reduced 6-DOF model; returns dt/dphase (s per mesh cycle).

    The equations of :mod:`ecvt_gym.dynamics.kernels.force_law`, every input evaluated at ``phase``.

    :param s: float64 (N_STATE,) state (m, m/s).
    :param phase: mesh phase (mesh cycles).
    :param fraction: position of ``phase`` in the stretch, in [0, 1], for the speed and torque ramps.
    :param p: float64 (N_PARAM,) packed parameters.
    :param table: TVMS table (n_torque, n_phase) in N/m along the tooth normal.
    :param ln_torque_grid: ln of the table's torque grid (N m).
    :param speed_bp_rpm: pinion speed breakpoints (rpm, > 0).
    :param torque_bp_nm: pinion torque breakpoints (N m).
    :param zone_lock: ``ZONE_AUTO``: the contact law follows delta (backlash dead zone, branch-free);
        ``ZONE_DRIVE``, ``ZONE_APART`` or ``ZONE_BACK``: the force law of that zone whatever delta is.
    :param ste_m: static transmission error e at ``phase`` (m).
    :param ste_rate: its derivative de/dphase (m per mesh cycle).
    :param ds: float64 (N_STATE,) output, derivatives per mesh cycle.
    """
    speed_rpm = ramp_value(speed_bp_rpm, fraction)
    torque_nm = ramp_value(torque_bp_nm, fraction)
    f_mesh = p[L.P_TEETH_P] * speed_rpm / 60.0
    dt_dphase = 1.0 / f_mesh
    cb = p[L.P_COS_BETA_B]
    sb = p[L.P_SIN_BETA_B]
    b = p[L.P_HALF_BACKLASH]
    e_rate = ste_rate * f_mesh
    delta = (s[L.S_X] + s[L.S_Z_P] - s[L.S_Z_G]) * cb + (s[L.S_Y_P] - s[L.S_Y_G]) * sb - ste_m
    delta_rate = (s[L.S_V_X] + s[L.S_V_Z_P] - s[L.S_V_Z_G]) * cb + (s[L.S_V_Y_P] - s[L.S_V_Y_G]) * sb - e_rate
    if zone_lock == L.ZONE_AUTO:
        # backlash dead zone, branch-free: f(d) = d - clip(d, -b, b)
        f_delta = delta - min(max(delta, -b), b)
        damping_share = 1.0 if f_delta != 0.0 else p[L.P_GAP_DAMPING]
        coast = delta < 0.0
    elif zone_lock == L.ZONE_DRIVE:
        f_delta = delta - b
        damping_share = 1.0
        coast = False
    elif zone_lock == L.ZONE_BACK:
        f_delta = delta + b
        damping_share = 1.0
        coast = True
    else:
        f_delta = 0.0
        damping_share = p[L.P_GAP_DAMPING]
        coast = False
    k_mesh = mesh_stiffness_interp(table, ln_torque_grid, phase, abs(torque_nm), coast)
    f_normal = k_mesh * f_delta + p[L.P_C_MESH] * delta_rate * damping_share
    f_axial = f_normal * sb
    f_loa = f_normal * cb
    m_p = p[L.P_MASS_P]
    m_g = p[L.P_MASS_G]
    a_y_p = (-f_axial - p[L.P_C_Y_P] * s[L.S_V_Y_P] - p[L.P_K_Y_P] * s[L.S_Y_P]) / m_p
    a_z_p = (-f_loa - p[L.P_C_Z_P] * s[L.S_V_Z_P] - p[L.P_K_Z_P] * s[L.S_Z_P]) / m_p
    a_y_g = (f_axial - p[L.P_C_Y_G] * s[L.S_V_Y_G] - p[L.P_K_Y_G] * s[L.S_Y_G]) / m_g
    a_z_g = (f_loa - p[L.P_C_Z_G] * s[L.S_V_Z_G] - p[L.P_K_Z_G] * s[L.S_Z_G]) / m_g
    a_x = (torque_nm / p[L.P_BASE_RADIUS_P] - f_loa) / p[L.P_MASS_E]
    ds[L.S_Y_P] = s[L.S_V_Y_P] * dt_dphase
    ds[L.S_Z_P] = s[L.S_V_Z_P] * dt_dphase
    ds[L.S_Y_G] = s[L.S_V_Y_G] * dt_dphase
    ds[L.S_Z_G] = s[L.S_V_Z_G] * dt_dphase
    ds[L.S_X] = s[L.S_V_X] * dt_dphase
    ds[L.S_V_Y_P] = a_y_p * dt_dphase
    ds[L.S_V_Z_P] = a_z_p * dt_dphase
    ds[L.S_V_Y_G] = a_y_g * dt_dphase
    ds[L.S_V_Z_G] = a_z_g * dt_dphase
    ds[L.S_V_X] = a_x * dt_dphase
    return dt_dphase


def operating_arrays(
    model: GearDynamics, speed_rpm: float | np.ndarray, torque_nm: float | np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Speed, torque breakpoints and packed parameters exactly as :meth:`GearDynamics.integrate` builds them.

    :param model: the gear model.
    :param speed_rpm: pinion speed (rpm), scalar or breakpoints, > 0.
    :param torque_nm: pinion torque (N m), scalar or breakpoints.
    :return: (speed breakpoints, torque breakpoints, packed parameter vector), float64.
    """
    speeds = check_finite_array("speed_rpm", speed_rpm).ravel()
    if np.any(speeds <= 0.0):
        raise ValueError("speed_rpm must be > 0 rpm everywhere")
    torques = check_finite_array("torque_nm", torque_nm).ravel()
    return speeds, torques, model.packed_parameters(torques)


# ------------------------------------------------------------------------------------------------------------
# plain Python
# ------------------------------------------------------------------------------------------------------------
@dataclass
class PythonStretch:
    """What :meth:`PythonGearModel.integrate` returns.

    :param dte_m: DTE after every ``sample_every``-th RK4 step (m).
    :param sample_phase: mesh phase of each sample (mesh cycles).
    :param poincare_states: state at the end of every mesh period (n_periods, N_STATE).
    :param final_state: state at the end (N_STATE,).
    :param final_time_s: time at the end (s).
    :param n_rk4_steps: RK4 steps taken (an event step counts once).
    :param n_event_splits: steps split at a contact event (each costs two extra RK4 sub-steps).
    """

    dte_m: np.ndarray
    sample_phase: np.ndarray
    poincare_states: np.ndarray
    final_state: np.ndarray
    final_time_s: float
    n_rk4_steps: int
    n_event_splits: int


class PythonGearModel:
    """Plain-Python (no Numba, no numpy in the loop) RK4 of the model the kernels integrate.

    The right-hand side mirrors :func:`rhs_phase` line by line; the step is the kernel's algorithm (classical
    RK4 in mesh phase, split at a change of contact zone located on the cubic Hermite interpolant of the mesh
    deflection along the start zone's locked trajectory) in its plainest form: every stage evaluated on the
    fly, the crossing found by 48 bisections (the kernel reads tabulated stage inputs and finds the same
    crossing by safeguarded Newton, ``hermite_crossing``: the two agree to round-off, which
    ``tests/test_benchmark_references.py`` checks).  Parameters are unpacked into
    attributes once, as a careful Python programmer would.

    :param model: the gear model (its TVMS table and geometry are used).
    :param speed_rpm: pinion speed (rpm): scalar or breakpoints spread uniformly over the stretch.
    :param torque_nm: pinion torque (N m): scalar or breakpoints.
    """

    def __init__(
        self, model: GearDynamics, speed_rpm: float | np.ndarray, torque_nm: float | np.ndarray
    ) -> None:
        speeds, torques, p = operating_arrays(model, speed_rpm, torque_nm)
        self.speed_bp_rpm = [float(v) for v in speeds]
        self.torque_bp_nm = [float(v) for v in torques]
        self.table = [[float(v) for v in row] for row in model.table_n_per_m]
        self.ln_torque_grid = [float(v) for v in model.ln_torque_grid]
        self.n_torque = len(self.table)
        self.n_phase = len(self.table[0])
        self.m_p = float(p[L.P_MASS_P])
        self.m_g = float(p[L.P_MASS_G])
        self.m_e = float(p[L.P_MASS_E])
        self.k_y_p = float(p[L.P_K_Y_P])
        self.k_z_p = float(p[L.P_K_Z_P])
        self.k_y_g = float(p[L.P_K_Y_G])
        self.k_z_g = float(p[L.P_K_Z_G])
        self.c_y_p = float(p[L.P_C_Y_P])
        self.c_z_p = float(p[L.P_C_Z_P])
        self.c_y_g = float(p[L.P_C_Y_G])
        self.c_z_g = float(p[L.P_C_Z_G])
        self.c_mesh = float(p[L.P_C_MESH])
        self.gap_damping = float(p[L.P_GAP_DAMPING])
        self.sb = float(p[L.P_SIN_BETA_B])
        self.cb = float(p[L.P_COS_BETA_B])
        self.r_bp = float(p[L.P_BASE_RADIUS_P])
        self.b = float(p[L.P_HALF_BACKLASH])
        self.e_a = float(p[L.P_STE_AMPLITUDE])
        self.e_phase = float(p[L.P_STE_PHASE])
        self.teeth = float(p[L.P_TEETH_P])

    # --- pieces of the right-hand side ----------------------------------------------------------------------
    @staticmethod
    def _ramp(breakpoints: list[float], fraction: float) -> float:
        n = len(breakpoints)
        if n == 1:
            return breakpoints[0]
        u = min(max(fraction, 0.0), 1.0)
        pos = u * (n - 1)
        i = min(int(pos), n - 2)
        w = pos - i
        return breakpoints[i] * (1.0 - w) + breakpoints[i + 1] * w

    def stiffness_n_per_m(self, phase_cycles: float, torque_abs_nm: float, coast: bool) -> float:
        """TVMS table lookup (plain-Python port of ``mesh_stiffness_interp``), N/m along the tooth normal."""
        table = self.table
        n_phase = self.n_phase
        ph = -phase_cycles if coast else phase_cycles
        ph = ph - math.floor(ph)
        xp = ph * n_phase
        j0 = min(int(xp), n_phase - 1)
        fp = xp - j0
        j1 = j0 + 1 if j0 + 1 < n_phase else 0
        if self.n_torque == 1:
            return table[0][j0] * (1.0 - fp) + table[0][j1] * fp
        grid = self.ln_torque_grid
        lt = math.log(torque_abs_nm) if torque_abs_nm > 0.0 else grid[0]
        if lt <= grid[0]:
            i0, ft = 0, 0.0
        elif lt >= grid[-1]:
            i0, ft = self.n_torque - 2, 1.0
        else:
            i0 = 0
            while grid[i0 + 1] < lt:
                i0 += 1
            ft = (lt - grid[i0]) / (grid[i0 + 1] - grid[i0])
        r0 = table[i0]
        r1 = table[i0 + 1]
        return (1.0 - ft) * ((1.0 - fp) * r0[j0] + fp * r0[j1]) + ft * ((1.0 - fp) * r1[j0] + fp * r1[j1])

    def deflection_m(self, s: list[float], phase: float) -> float:
        """Mesh deflection delta along the tooth normal (m), STE included."""
        e = self.e_a * math.sin(TWO_PI * phase + self.e_phase)
        return (s[4] + s[1] - s[3]) * self.cb + (s[0] - s[2]) * self.sb - e

    def zone(self, delta: float) -> int:
        """1: drive-flank contact, -1: back flank, 0: teeth apart."""
        if delta > self.b:
            return 1
        if delta < -self.b:
            return -1
        return 0

    def rhs(self, s: list[float], phase: float, fraction: float, zone_lock: int, ds: list[float]) -> float:
        """d(state)/d(phase) into ``ds`` (per mesh cycle); returns dt/dphase (s per mesh cycle)."""
        speed = self._ramp(self.speed_bp_rpm, fraction)
        torque = self._ramp(self.torque_bp_nm, fraction)
        f_mesh = self.teeth * speed / 60.0
        dtdp = 1.0 / f_mesh
        cb = self.cb
        sb = self.sb
        b = self.b
        angle = TWO_PI * phase + self.e_phase
        e = self.e_a * math.sin(angle)
        e_rate = self.e_a * TWO_PI * f_mesh * math.cos(angle)
        y_p, z_p, y_g, z_g, x, v_y_p, v_z_p, v_y_g, v_z_g, v_x = s
        delta = (x + z_p - z_g) * cb + (y_p - y_g) * sb - e
        delta_rate = (v_x + v_z_p - v_z_g) * cb + (v_y_p - v_y_g) * sb - e_rate
        if zone_lock == L.ZONE_AUTO:
            f_delta = delta - min(max(delta, -b), b)
            share = 1.0 if f_delta != 0.0 else self.gap_damping
            coast = delta < 0.0
        elif zone_lock == L.ZONE_DRIVE:
            f_delta, share, coast = delta - b, 1.0, False
        elif zone_lock == L.ZONE_BACK:
            f_delta, share, coast = delta + b, 1.0, True
        else:
            f_delta, share, coast = 0.0, self.gap_damping, False
        k_mesh = self.stiffness_n_per_m(phase, abs(torque), coast)
        f_normal = k_mesh * f_delta + self.c_mesh * delta_rate * share
        f_axial = f_normal * sb
        f_loa = f_normal * cb
        ds[0] = v_y_p * dtdp
        ds[1] = v_z_p * dtdp
        ds[2] = v_y_g * dtdp
        ds[3] = v_z_g * dtdp
        ds[4] = v_x * dtdp
        ds[5] = (-f_axial - self.c_y_p * v_y_p - self.k_y_p * y_p) / self.m_p * dtdp
        ds[6] = (-f_loa - self.c_z_p * v_z_p - self.k_z_p * z_p) / self.m_p * dtdp
        ds[7] = (f_axial - self.c_y_g * v_y_g - self.k_y_g * y_g) / self.m_g * dtdp
        ds[8] = (f_loa - self.c_z_g * v_z_g - self.k_z_g * z_g) / self.m_g * dtdp
        ds[9] = (torque / self.r_bp - f_loa) / self.m_e * dtdp
        return dtdp

    # --- steps ---------------------------------------------------------------------------------------------
    def rk4_step(
        self, s: list[float], phase: float, h: float, fraction0: float, dfraction: float, zone_lock: int
    ) -> tuple[float, list[float]]:
        """One classical RK4 step of ``h`` cycles in place on ``s``; returns (dt, derivative at the start)."""
        k1 = [0.0] * L.N_STATE
        k2 = [0.0] * L.N_STATE
        k3 = [0.0] * L.N_STATE
        k4 = [0.0] * L.N_STATE
        half = 0.5 * h
        g1 = self.rhs(s, phase, fraction0, zone_lock, k1)
        fmid = fraction0 + 0.5 * dfraction
        g2 = self.rhs([s[i] + half * k1[i] for i in range(L.N_STATE)], phase + half, fmid, zone_lock, k2)
        self.rhs([s[i] + half * k2[i] for i in range(L.N_STATE)], phase + half, fmid, zone_lock, k3)
        tmp = [s[i] + h * k3[i] for i in range(L.N_STATE)]
        g4 = self.rhs(tmp, phase + h, fraction0 + dfraction, zone_lock, k4)
        sixth = h / 6.0
        for i in range(L.N_STATE):
            s[i] += sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        return sixth * (g1 + 4.0 * g2 + g4), k1

    def rk4_step_events(
        self, s: list[float], phase: float, h: float, fraction0: float, dfraction: float
    ) -> tuple[float, bool]:
        """RK4 step split at a contact-zone change, as the kernel's event split; returns (dt, split).

        A trial step with the force law following delta; if the contact zone changed, the step is redone
        with the start zone's law locked, and if that trajectory leaves the zone too, the crossing is located
        on it (bisection on the cubic Hermite interpolant of delta) and the step is taken as two zone-locked
        sub-steps.  ``split`` is True when the step was redone.
        """
        b = self.b
        delta0 = self.deflection_m(s, phase)
        zone0 = self.zone(delta0)
        start = list(s)
        dt, k1 = self.rk4_step(s, phase, h, fraction0, dfraction, L.ZONE_AUTO)
        phase1 = phase + h
        delta1 = self.deflection_m(s, phase1)
        zone1 = self.zone(delta1)
        if zone1 == zone0 or not math.isfinite(delta1):
            return dt, False
        # redo the step on the start zone's locked (smooth) force law: the crossing is located on it
        s[:] = start
        dt_locked, k1 = self.rk4_step(s, phase, h, fraction0, dfraction, zone0)
        delta1 = self.deflection_m(s, phase1)
        zone1 = self.zone(delta1)
        if zone1 == zone0 or not math.isfinite(delta1):
            return dt_locked, True
        if zone0 == 1:
            level = b
        elif zone0 == -1:
            level = -b
        else:
            level = b if zone1 == 1 else -b
        zone_after = zone1 if (zone0 == 0 or b == 0.0) else 0
        two_pi_e = self.e_a * TWO_PI
        rate0 = (
            (k1[4] + k1[1] - k1[3]) * self.cb
            + (k1[0] - k1[2]) * self.sb
            - two_pi_e * math.cos(TWO_PI * phase + self.e_phase)
        )
        dtdp1 = 60.0 / (self.teeth * self._ramp(self.speed_bp_rpm, fraction0 + dfraction))
        v = [s[i + 5] * dtdp1 for i in range(5)]
        rate1 = (
            (v[4] + v[1] - v[3]) * self.cb
            + (v[0] - v[2]) * self.sb
            - two_pi_e * math.cos(TWO_PI * phase1 + self.e_phase)
        )
        m0 = rate0 * h
        m1 = rate1 * h
        lo, hi = 0.0, 1.0
        g_lo = delta0 - level
        for _ in range(48):
            th = 0.5 * (lo + hi)
            th2 = th * th
            th3 = th2 * th
            value = (
                (2.0 * th3 - 3.0 * th2 + 1.0) * delta0
                + (th3 - 2.0 * th2 + th) * m0
                + (-2.0 * th3 + 3.0 * th2) * delta1
                + (th3 - th2) * m1
                - level
            )
            if (value > 0.0) == (g_lo > 0.0):
                lo, g_lo = th, value
            else:
                hi = th
        theta = 0.5 * (lo + hi)
        s[:] = start
        h_a = theta * h
        dt_a, _ = self.rk4_step(s, phase, h_a, fraction0, theta * dfraction, zone0)
        dt_b, _ = self.rk4_step(
            s, phase + h_a, h - h_a, fraction0 + theta * dfraction, (1.0 - theta) * dfraction, zone_after
        )
        return dt_a + dt_b, True

    def integrate(
        self,
        state: np.ndarray,
        n_periods: int,
        steps_per_period: int,
        phase0: float = 0.0,
        sample_every: int = 1,
    ) -> PythonStretch:
        """Integrate ``n_periods`` mesh periods (no transient split: the ramps span these periods).

        :param state: float64 (N_STATE,) initial state (m, m/s).
        :param n_periods: mesh periods (>= 1).
        :param steps_per_period: RK4 steps per mesh period (>= 4).
        :param phase0: mesh phase at the start (cycles).
        :param sample_every: keep the DTE after every k-th step.
        """
        s0 = check_finite_array("state", state, ndim=1)
        if s0.shape != (L.N_STATE,):
            raise ValueError(f"state must have shape ({L.N_STATE},), got {s0.shape}")
        n_periods = check_int_range("n_periods", n_periods, 1)
        n_steps = check_int_range("steps_per_period", steps_per_period, 4)
        sample_every = check_int_range("sample_every", sample_every, 1)
        s = [float(v) for v in s0]
        h = 1.0 / n_steps
        inv_span = 1.0 / (n_periods * n_steps)
        time_s = 0.0
        dte: list[float] = []
        sample_phase: list[float] = []
        poincare = np.empty((n_periods, L.N_STATE))
        k = 0
        splits = 0
        for period in range(n_periods):
            for _ in range(n_steps):
                dt, split = self.rk4_step_events(s, phase0 + k * h, h, k * inv_span, inv_span)
                splits += split
                time_s += dt
                k += 1
                if k % sample_every == 0:
                    dte.append(s[L.S_X])
                    sample_phase.append(phase0 + k * h)
            poincare[period] = s
        return PythonStretch(
            dte_m=np.array(dte),
            sample_phase=np.array(sample_phase),
            poincare_states=poincare,
            final_state=np.array(s),
            final_time_s=time_s,
            n_rk4_steps=k,
            n_event_splits=splits,
        )


# ------------------------------------------------------------------------------------------------------------
# scipy.integrate.solve_ivp
# ------------------------------------------------------------------------------------------------------------
class ScipyGearRHS:
    """Right-hand side ``fun(phase, y)`` for ``solve_ivp``: y = (10 states, elapsed time in s).

    :param model: the gear model.
    :param speed_rpm: pinion speed (rpm), scalar or breakpoints spread uniformly over the stretch.
    :param torque_nm: pinion torque (N m), scalar or breakpoints.
    :param n_periods: length of the stretch in mesh cycles (the span of the ramps).
    :param phase0: mesh phase at the start (cycles).
    :param rhs: ``"numba"``: call the compiled :func:`rhs_phase`; ``"python"``: the plain-Python
        :meth:`PythonGearModel.rhs`.
    """

    def __init__(
        self,
        model: GearDynamics,
        speed_rpm: float | np.ndarray,
        torque_nm: float | np.ndarray,
        n_periods: int,
        phase0: float = 0.0,
        rhs: str = "numba",
    ) -> None:
        self.kind = check_choice("rhs", rhs, ("numba", "python"))
        self.speeds, self.torques, self.p = operating_arrays(model, speed_rpm, torque_nm)
        self.table = model.table_n_per_m
        self.grid = model.ln_torque_grid
        self.phase0 = float(phase0)
        self.inv_span = 1.0 / check_int_range("n_periods", n_periods, 1)
        self._py = PythonGearModel(model, speed_rpm, torque_nm) if self.kind == "python" else None
        self.n_calls = 0

    def __call__(self, phase: float, y: np.ndarray) -> np.ndarray:
        self.n_calls += 1
        fraction = (phase - self.phase0) * self.inv_span
        out = np.empty(L.N_STATE + 1)
        if self._py is None:
            ds = np.empty(L.N_STATE)
            angle = TWO_PI * phase + self.p[L.P_STE_PHASE]
            ste_m = self.p[L.P_STE_AMPLITUDE] * math.sin(angle)
            ste_rate = self.p[L.P_STE_AMPLITUDE] * TWO_PI * math.cos(angle)  # de/dphase, m per cycle
            inputs = (self.p, self.table, self.grid, self.speeds, self.torques)
            out[L.N_STATE] = rhs_phase(
                y[: L.N_STATE], phase, fraction, *inputs, L.ZONE_AUTO, ste_m, ste_rate, ds
            )
            out[: L.N_STATE] = ds
        else:
            ds_list = [0.0] * L.N_STATE
            out[L.N_STATE] = self._py.rhs(y[: L.N_STATE].tolist(), phase, fraction, L.ZONE_AUTO, ds_list)
            out[: L.N_STATE] = ds_list
        return out


@dataclass
class SolveIvpStretch:
    """What :func:`solve_ivp_stretch` returns: DTE at the sample phases, cost counters, final state."""

    dte_m: np.ndarray
    final_state: np.ndarray
    final_time_s: float
    n_rhs_calls: int
    n_steps_accepted: int
    success: bool
    message: str


def solve_ivp_stretch(
    model: GearDynamics,
    state: np.ndarray,
    speed_rpm: float | np.ndarray,
    torque_nm: float | np.ndarray,
    n_periods: int,
    sample_phase: np.ndarray,
    method: str = "DOP853",
    rtol: float = 1e-8,
    atol: np.ndarray | float = 1e-14,
    rhs: str = "numba",
    phase0: float = 0.0,
) -> SolveIvpStretch:
    """Integrate ``n_periods`` mesh cycles with ``scipy.integrate.solve_ivp`` and sample the DTE.

    :param model: the gear model.
    :param state: float64 (N_STATE,) initial state.
    :param speed_rpm: pinion speed (rpm), scalar or breakpoints.
    :param torque_nm: pinion torque (N m), scalar or breakpoints.
    :param n_periods: mesh cycles to integrate.
    :param sample_phase: increasing mesh phases (cycles) in [phase0, phase0 + n_periods] at which to report
        the DTE (solve_ivp's ``t_eval``: its dense output).
    :param method: any explicit ``solve_ivp`` method (``"RK45"``, ``"DOP853"``, ``"RK23"``).
    :param rtol: relative tolerance.
    :param atol: absolute tolerance, scalar or (N_STATE + 1,) per entry (the last is the time, s).
    :param rhs: ``"numba"`` or ``"python"`` right-hand side, see :class:`ScipyGearRHS`.
    :param phase0: mesh phase at the start (cycles).
    """
    s0 = check_finite_array("state", state, ndim=1)
    if s0.shape != (L.N_STATE,):
        raise ValueError(f"state must have shape ({L.N_STATE},), got {s0.shape}")
    method = check_choice("method", method, ("RK45", "DOP853", "RK23"))
    rtol = check_positive("rtol", rtol)
    fun = ScipyGearRHS(model, speed_rpm, torque_nm, n_periods, phase0=phase0, rhs=rhs)
    y0 = np.concatenate([s0, [0.0]])
    # the largest step: a quarter of a mesh period, so that the TVMS and STE shapes cannot be stepped over
    res = solve_ivp(
        fun,
        (phase0, phase0 + n_periods),
        y0,
        method=method,
        t_eval=np.asarray(sample_phase, dtype=np.float64),
        rtol=rtol,
        atol=atol,
        max_step=0.25,
    )
    final = res.y[:, -1] if res.y.shape[1] else np.full(L.N_STATE + 1, np.nan)
    return SolveIvpStretch(
        dte_m=res.y[L.S_X].copy(),
        final_state=final[: L.N_STATE].copy(),
        final_time_s=float(final[L.N_STATE]),
        n_rhs_calls=int(res.nfev),
        n_steps_accepted=int(res.t.size),
        success=bool(res.success),
        message=str(res.message),
    )


# ------------------------------------------------------------------------------------------------------------
# the production path, sampled on the same grid
# ------------------------------------------------------------------------------------------------------------
def kernel_dte_samples(
    model: GearDynamics,
    state: np.ndarray,
    speed_rpm: float,
    torque_nm: float,
    n_periods: int,
    steps_per_period: int,
    sample_every: int = 1,
    phase0: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """DTE from the production stretch (:func:`ecvt_gym.dynamics.tangent.map_job`, run as
    :meth:`GearDynamics.integrate` runs it) after every ``sample_every``-th RK4 step (no transient).

    :return: (sample phases in cycles, DTE in m).
    """
    res = map_job(
        model, state, speed_rpm, torque_nm, n_periods, phase0, steps_per_period, sample_every
    ).result()
    n = res.trajectory.shape[0]
    phases = phase0 + (np.arange(1, n + 1) * sample_every) / steps_per_period
    return phases, res.trajectory[:, L.S_X].copy()
