"""The one door to the 6-DOF backlash gear model: :class:`GearDynamics`.

The front end validates every input, converts the parameters into the packed vector the kernels read, picks
the RK4 step count and allocates the outputs; the arithmetic lives in the compiled kernels of
:mod:`ecvt_gym.dynamics.kernels`, which nothing outside this package calls.  Three entry points:

* :meth:`GearDynamics.integrate`: one stretch, a :class:`StretchResult` (or :class:`IntegrationError`);
* :meth:`GearDynamics.job`: the same stretch prepared as a :class:`StretchJob` (named fields), optionally
  settled at its end point (:class:`ecvt_gym.dynamics.Settling`), to run later alone or batched with others
  by :func:`ecvt_gym.dynamics.run_jobs` (the environment's path);
* :meth:`GearDynamics.sweep`: many points integrated branch by branch in parallel, each continuing from the
  one before (:func:`ecvt_gym.analysis.bifurcation_sweep` plans the branches and classifies the result).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .._validation import check_finite, check_finite_array, check_int_range, check_range
from . import _layout as L
from .excitation import MeshExcitation, mesh_excitation
from .jobs import StretchJob
from .kernels import packing as K
from .parameters import DynamicParameters
from .results import IntegrationError, StretchResult
from .settling import Settling
from .sweep_points import SweepPoints, run_sweep_points

__all__ = ["GearDynamics", "StretchResult", "IntegrationError", "StretchJob", "SweepPoints"]

#: RK4 steps per period of the fastest linearised mode (convergence study in docs/dynamics.md).
STEPS_PER_FASTEST_MODE = 32
#: Lower bound of the RK4 step count per mesh period (resolves the STE and the TVMS shape at any speed).
MIN_STEPS_PER_MESH_PERIOD = 64
#: Upper bound on steps per mesh period accepted from a user.
MAX_STEPS_PER_MESH_PERIOD = 100_000
#: Initial and renormalised twin distance of the Lyapunov estimate (relative to the state scales).
LYAPUNOV_D0 = 1.0e-9
MAX_SPEED_RPM = 100_000.0
MAX_TORQUE_NM = 100_000.0
MAX_PERIODS = 50_000_000


#: the state entries :meth:`GearDynamics._static_displacements` gives, in its order (velocities stay 0)
_STATIC_COORDINATES = [L.S_Y_P, L.S_Z_P, L.S_Y_G, L.S_Z_G, L.S_X]


class GearDynamics:
    """The 6-DOF helical gear pair with backlash, reduced to the DTE coordinate (MODEL.md section 5).

    :param gear: a :class:`ecvt_gym.gear.HelicalGearPair` (default: ``HelicalGearPair()``).  Only its
        geometry is read: base radii, base helix angle and transverse base pitch (the pinion tooth count
        follows from them).
    :param params: :class:`DynamicParameters` (default: ``DynamicParameters()``).
    :param stiffness: the mesh's stiffness and excitation (:mod:`ecvt_gym.dynamics.excitation`): a
        :class:`ecvt_gym.gear.LoadedContact` (the teeth drive the excitation: each flank's loaded-contact
        stiffness, unloaded transmission error and backlash), or the slice TVMS with the imposed sinusoidal
        STE of ``params``: a :class:`ecvt_gym.gear.MeshStiffness` (default: ``MeshStiffness(gear)``), a
        ``(table_n_per_m, ln_torque_grid)`` pair in the layout of :mod:`ecvt_gym.gear._mesh_stiffness_kernel`,
        or a constant in N/m.
    :param steps_per_period: RK4 steps per mesh period; None (default) picks them per stretch from the fastest
        linearised mode: ``max(64, ceil(32 f_max / f_mesh_min))`` (see docs/dynamics.md).
    """

    def __init__(
        self,
        gear: Any | None = None,
        params: DynamicParameters | None = None,
        stiffness: Any | None = None,
        steps_per_period: int | None = None,
    ) -> None:
        if gear is None:
            from ..gear import HelicalGearPair  # lazy: the gear package is built alongside

            gear = HelicalGearPair()
        geo = getattr(gear, "geometry", None)
        needed = (
            "base_radius_pinion_m",
            "base_radius_gear_m",
            "base_helix_angle_rad",
            "transverse_base_pitch_m",
        )
        if geo is None or not all(hasattr(geo, name) for name in needed):
            raise TypeError(f"gear must have a .geometry with {', '.join(needed)}, got {type(gear).__name__}")
        if params is None:
            params = DynamicParameters()
        if not isinstance(params, DynamicParameters):
            raise TypeError(f"params must be a DynamicParameters, got {type(params).__name__}")
        if stiffness is None:
            from ..gear import MeshStiffness  # lazy, as above

            stiffness = MeshStiffness(gear)
        self.gear = gear
        self.params = params
        self.stiffness = stiffness
        #: the mesh excitation: ``excitation.kind`` is "teeth" or "sinusoid"
        self.excitation: MeshExcitation = mesh_excitation(stiffness)
        self.excitation.check_backlash(params)
        #: drive-flank mesh stiffness (n_torque, n_phase) along the tooth normal (N/m) and its ln|T| grid
        self.table_n_per_m = self.excitation.drive_table_n_per_m
        self.ln_torque_grid = self.excitation.ln_torque_grid
        self._row_means = self.table_n_per_m.mean(axis=1)
        self.base_radius_pinion_m = check_range("base_radius_pinion_m", geo.base_radius_pinion_m, 0.0, 10.0)
        self.base_radius_gear_m = check_range("base_radius_gear_m", geo.base_radius_gear_m, 0.0, 10.0)
        self.base_helix_angle_rad = check_range("base_helix_angle_rad", geo.base_helix_angle_rad, 0.0, 1.4)
        pitch = check_range(
            "transverse_base_pitch_m", geo.transverse_base_pitch_m, 0.0, 1.0, low_inclusive=False
        )
        teeth = 2.0 * math.pi * self.base_radius_pinion_m / pitch
        self.pinion_teeth = int(round(teeth))
        if abs(teeth - self.pinion_teeth) > 1e-6 * teeth or self.pinion_teeth < 1:
            raise ValueError(f"2 pi r_bp / p_bt = {teeth!r} is not a tooth count: inconsistent gear geometry")
        if steps_per_period is not None:
            steps_per_period = check_int_range(
                "steps_per_period", steps_per_period, 4, MAX_STEPS_PER_MESH_PERIOD
            )
        self.steps_per_period = steps_per_period
        i_p, i_g = params.pinion_inertia_kg_m2, params.gear_inertia_kg_m2
        r_p, r_g = self.base_radius_pinion_m, self.base_radius_gear_m
        #: equivalent mass of the DTE coordinate, m_e = I_p I_g / (I_p r_bg^2 + I_g r_bp^2) (kg)
        self.equivalent_mass_kg = i_p * i_g / (i_p * r_g**2 + i_g * r_p**2)
        self._base_vector = self._pack_fixed()
        #: the constants of the statics and of the torque-dependent packing (``K_*`` of the layout); the
        #: last: the excitation's share of every divergence bound, largest half backlash + largest STE (m)
        ex, statics = self.excitation, np.zeros(L.N_STATICS)
        statics[[L.K_SIN_BETA_B, L.K_COS_BETA_B, L.K_BASE_RADIUS_P, L.K_MASS_E]] = (
            math.sin(self.base_helix_angle_rad), math.cos(self.base_helix_angle_rad),
            self.base_radius_pinion_m, self.equivalent_mass_kg,
        )  # fmt: skip
        statics[[L.K_K_Y_P, L.K_K_Z_P, L.K_K_Y_G, L.K_K_Z_G, L.K_HALF_BACKLASH, L.K_MESH_DAMPING_RATIO]] = (
            params.pinion_bearing_axial_stiffness_n_per_m, params.pinion_bearing_radial_stiffness_n_per_m,
            params.gear_bearing_axial_stiffness_n_per_m, params.gear_bearing_radial_stiffness_n_per_m,
            params.half_backlash_m, params.mesh_damping_ratio,
        )  # fmt: skip
        statics[L.K_K_MIN] = float(ex.flank_table_n_per_m.min())
        statics[L.K_EXCITATION_BOUND] = ex.half_backlash_bound_m(params) + ex.ste_bound_m(params)
        self._statics = statics
        k_max = float(self.excitation.flank_table_n_per_m.max())
        #: highest natural frequency of the linearised model at the table's largest stiffness (Hz)
        self.fastest_mode_hz = float(self.natural_frequencies_hz(k_max)[-1])
        #: largest |pinion torque| the model accepts (N m): the top of a torque-dependent stiffness table
        #: (beyond it the stiffness would be extrapolated), else MAX_TORQUE_NM
        self.max_torque_nm = (
            min(MAX_TORQUE_NM, float(np.exp(self.ln_torque_grid[-1])))
            if self.ln_torque_grid.size > 1
            else MAX_TORQUE_NM
        )

    def __repr__(self) -> str:
        return (
            f"GearDynamics(z_p={self.pinion_teeth}, m_e={self.equivalent_mass_kg:.4g} kg, "
            f"excitation={self.excitation.kind!r}, table={self.table_n_per_m.shape}, "
            f"fastest mode {self.fastest_mode_hz:.0f} Hz, "
            f"params={self.params})"
        )

    def report(self, torque_nm: float = 100.0) -> dict[str, float | int | list[float]]:
        """Derived quantities of the model at a torque, with units in the keys (for the CLI and the docs).

        :param torque_nm: pinion torque (N m) for the torque-dependent entries.
        """
        t = self._check_torque("torque_nm", torque_nm)
        k = self.mean_mesh_stiffness_n_per_m(t)
        v = self.packed_parameters(t)
        return {
            "pinion_teeth": self.pinion_teeth,
            "equivalent_mass_kg": self.equivalent_mass_kg,
            "mean_mesh_stiffness_n_per_m": k,
            "mesh_damping_n_s_per_m": float(v[L.P_C_MESH]),
            "bearing_damping_n_s_per_m": [float(v[i]) for i in (L.P_C_Y_P, L.P_C_Z_P, L.P_C_Y_G, L.P_C_Z_G)],
            "natural_frequencies_hz": [float(f) for f in self.natural_frequencies_hz(k)],
            "fastest_mode_hz": self.fastest_mode_hz,
            "static_dte_m": float(self.static_state(t)[L.S_X]),
            "steps_per_fastest_mode": STEPS_PER_FASTEST_MODE,
            "min_steps_per_mesh_period": MIN_STEPS_PER_MESH_PERIOD,
        }

    # ----- model matrices and derived quantities -----------------------------------------------------------
    def mass_matrix(self) -> np.ndarray:
        """Diagonal mass matrix of the reduced coordinates (y_p, z_p, y_g, z_g, x) in kg."""
        p = self.params
        return np.diag(
            [p.pinion_mass_kg, p.pinion_mass_kg, p.gear_mass_kg, p.gear_mass_kg, self.equivalent_mass_kg]
        )

    def stiffness_matrix(self, mesh_stiffness_n_per_m: float) -> np.ndarray:
        """Linear stiffness matrix (N/m) in contact: diag(bearings) + k g g^T, k along the tooth normal."""
        p = self.params
        g = self.mesh_direction()
        bearings = np.diag(
            [
                p.pinion_bearing_axial_stiffness_n_per_m,
                p.pinion_bearing_radial_stiffness_n_per_m,
                p.gear_bearing_axial_stiffness_n_per_m,
                p.gear_bearing_radial_stiffness_n_per_m,
                0.0,
            ]
        )
        return bearings + mesh_stiffness_n_per_m * np.outer(g, g)

    def mesh_direction(self) -> np.ndarray:
        """d(delta)/dq for q = (y_p, z_p, y_g, z_g, x): (sin b, cos b, -sin b, -cos b, cos b), b = beta_b."""
        sb, cb = math.sin(self.base_helix_angle_rad), math.cos(self.base_helix_angle_rad)
        return np.array([sb, cb, -sb, -cb, cb])

    def natural_frequencies_hz(self, mesh_stiffness_n_per_m: float) -> np.ndarray:
        """Undamped natural frequencies (Hz, ascending) of the linearised model in contact."""
        m = np.diag(self.mass_matrix())
        k = self.stiffness_matrix(mesh_stiffness_n_per_m)
        scaled = k / np.sqrt(np.outer(m, m))
        eig = np.linalg.eigvalsh(scaled)
        return np.sqrt(np.clip(eig, 0.0, None)) / (2.0 * math.pi)

    @property
    def excitation_span(self) -> int:
        """Mesh cycles after which the mesh excitation repeats: 1 for the sinusoid and for identical teeth;
        ``z_1``, ``z_2`` or the hunting period ``lcm(z_1, z_2)`` with tooth errors (run-out, pitch
        deviations), where the mesh phase's integer part is the tooth index.  The forcing's period is this
        many mesh periods: a periodic orbit spans a multiple of it."""
        return max(int(self.excitation.n_cycles), 1)

    def mesh_frequency_hz(self, speed_rpm: float) -> float:
        """Mesh frequency z_p n_p / 60 (Hz) at pinion speed ``speed_rpm``."""
        return self.pinion_teeth * float(speed_rpm) / 60.0

    def mean_mesh_stiffness_n_per_m(self, torque_nm: float) -> float:
        """Phase-mean of the table's mesh stiffness at |torque| (linear in ln|T|, clamped like the kernel)."""
        return float(K.mean_mesh_stiffness(float(torque_nm), self._row_means, self.ln_torque_grid))

    def mesh_damping_n_s_per_m(self, torque_nm: float) -> float:
        """Mesh damping c_m = 2 zeta_m sqrt(k_mean(|T|) m_e) / cos(beta_b) along the normal (N s/m).

        m_e / cos^2(beta_b) is the mass the DTE coordinate presents along the tooth normal, so zeta_m is the
        damping ratio of the torsional mesh mode on rigid bearings.
        """
        return float(K.mesh_damping(float(torque_nm), self._row_means, self.ln_torque_grid, self._statics))

    def _pack_fixed(self) -> np.ndarray:
        p = self.params
        v = np.zeros(L.N_PARAM)
        v[L.P_MASS_P] = p.pinion_mass_kg
        v[L.P_MASS_G] = p.gear_mass_kg
        v[L.P_MASS_E] = self.equivalent_mass_kg
        v[L.P_K_Y_P] = p.pinion_bearing_axial_stiffness_n_per_m
        v[L.P_K_Z_P] = p.pinion_bearing_radial_stiffness_n_per_m
        v[L.P_K_Y_G] = p.gear_bearing_axial_stiffness_n_per_m
        v[L.P_K_Z_G] = p.gear_bearing_radial_stiffness_n_per_m
        zb = 2.0 * p.bearing_damping_ratio
        v[L.P_C_Y_P] = zb * math.sqrt(v[L.P_K_Y_P] * p.pinion_mass_kg)
        v[L.P_C_Z_P] = zb * math.sqrt(v[L.P_K_Z_P] * p.pinion_mass_kg)
        v[L.P_C_Y_G] = zb * math.sqrt(v[L.P_K_Y_G] * p.gear_mass_kg)
        v[L.P_C_Z_G] = zb * math.sqrt(v[L.P_K_Z_G] * p.gear_mass_kg)
        v[L.P_SIN_BETA_B] = math.sin(self.base_helix_angle_rad)
        v[L.P_COS_BETA_B] = math.cos(self.base_helix_angle_rad)
        v[L.P_BASE_RADIUS_P] = self.base_radius_pinion_m
        v[L.P_HALF_BACKLASH] = p.half_backlash_m
        v[L.P_STE_AMPLITUDE] = p.ste_amplitude_m
        v[L.P_STE_PHASE] = p.ste_phase_rad
        v[L.P_TEETH_P] = float(self.pinion_teeth)
        v[L.P_GAP_DAMPING] = 1.0 if p.mesh_damping_in_separation else 0.0
        ex = self.excitation
        v[L.P_EXCITATION_CYCLES] = float(ex.n_cycles)
        v[L.P_LYAP_LENGTH] = max(ex.half_backlash_bound_m(p), ex.ste_bound_m(p), 1.0e-6)
        return v

    def packed_parameters(self, torque_nm: float | np.ndarray) -> np.ndarray:
        """The kernel's parameter vector for a stretch at the torque (breakpoints) given (N m).

        The mesh damping uses the mean stiffness at the mean |torque|; the divergence bound is 1000 times
        the largest static deflection scale (backlash + STE + static |DTE| at the largest |torque| and the
        smallest tabulated stiffness).  Cheap enough to call for every environment step (a few us).
        """
        abs_torques = np.abs(np.asarray(torque_nm, dtype=np.float64)).ravel()
        return self._pack(abs_torques, float(abs_torques.max()))

    def _pack(self, abs_torques: np.ndarray, max_abs_torque_nm: float) -> np.ndarray:
        """:meth:`packed_parameters` from ``|torque|`` (1-D float64) and its maximum."""
        if abs_torques.size == 1:
            return self._pack_at(max_abs_torque_nm, max_abs_torque_nm)
        return self._pack_at(float(abs_torques.sum()) / abs_torques.size, max_abs_torque_nm)

    def _pack_at(self, mean_abs_torque_nm: float, max_abs_torque_nm: float) -> np.ndarray:
        """The packed vector at a mean and a largest |torque| (N m), in one compiled call
        (:func:`ecvt_gym.dynamics.kernels.packing.pack_parameters`)."""
        return K.pack_parameters(
            self._base_vector,
            mean_abs_torque_nm,
            max_abs_torque_nm,
            self._row_means,
            self.ln_torque_grid,
            self._statics,
        )

    # ----- statics ------------------------------------------------------------------------------------------
    def _static_coordinates(
        self, torque_nm: float, k_mesh: float, ste_m: float, half_backlash_m: float | None = None
    ) -> np.ndarray:
        q = np.zeros(L.N_STATE)
        q[_STATIC_COORDINATES] = self._static_displacements(torque_nm, k_mesh, ste_m, half_backlash_m)
        return q

    def _static_displacements(
        self, torque_nm: float, k_mesh: float, ste_m: float, half_backlash_m: float | None = None
    ) -> tuple[float, float, float, float, float]:
        """``(y_p, z_p, y_g, z_g, x)`` of the static equilibrium (m) at a torque, mesh stiffness, STE and half
        backlash (default the model's): the bearings' deflections under the normal mesh force and the DTE
        (:func:`ecvt_gym.dynamics.kernels.packing.static_displacements`)."""
        b = self.params.half_backlash_m if half_backlash_m is None else half_backlash_m
        return K.static_displacements(float(torque_nm), float(k_mesh), float(ste_m), float(b), self._statics)

    def quasi_static_dte_m(self, torque_nm: float, phases: Sequence[float] | np.ndarray) -> np.ndarray:
        """Static DTE (m) at each mesh phase (cycles) under a constant torque: the loaded static transmission
        error over a mesh cycle, ``static_state(torque_nm, phase=ph)[S_X]`` for every phase.

        :param torque_nm: pinion torque (N m), within the model's torque range.
        :param phases: mesh phases (cycles).
        """
        t = self._check_torque("torque_nm", torque_nm)
        ph = np.asarray(phases, dtype=np.float64).ravel()
        e, b = self.excitation.ste_and_half_backlash_m(ph, self.params)
        # the bearings' share (an infinitely stiff mesh without backlash), then the mesh's at each phase
        bearings = self._static_displacements(t, math.inf, 0.0, 0.0)[-1]
        cb = math.cos(self.base_helix_angle_rad)
        if t == 0.0:
            return bearings + e / cb
        f_n = t / (self.base_radius_pinion_m * cb)
        return bearings + (np.copysign(b, t) + f_n / self.excitation.stiffness_at(ph, t) + e) / cb

    def static_contact_deflection_m(self, torque_nm: float) -> float:
        """The flanks' static elastic approach along the tooth normal under a constant torque (m): the normal
        mesh force over the phase-mean stiffness of the loaded flank, signed (< 0 on the coast flank); the
        mesh's own deflection, without the backlash datum and the bearings' share of the DTE."""
        t = self._check_torque("torque_nm", torque_nm)
        if t == 0.0:
            return 0.0
        f_n = t / (self.base_radius_pinion_m * math.cos(self.base_helix_angle_rad))
        return f_n / self.mean_mesh_stiffness_n_per_m(t)

    def _check_torque(self, name: str, torque_nm: Any) -> float:
        return check_range(name, torque_nm, -self.max_torque_nm, self.max_torque_nm, unit="N m")

    def static_state(self, torque_nm: float, phase: float | None = None) -> np.ndarray:
        """Static equilibrium at a constant pinion torque: bearing deflections, backlash and mesh deflection.

        :param torque_nm: pinion torque (N m), negative loads the coast flank.
        :param phase: None (default): phase-mean mesh stiffness and no STE; a mesh phase (cycles): the
            stiffness and the STE at that phase (the quasi-static state there).
        :return: float64 (N_STATE,) state with zero velocities.
        """
        t = self._check_torque("torque_nm", torque_nm)
        if phase is None:
            k = self.mean_mesh_stiffness_n_per_m(t)
            e = 0.0
        else:
            ph = check_finite("phase", phase)
            k = self.excitation.stiffness_at(ph, t)
            e, b = self.excitation.ste_and_half_backlash_m(ph, self.params)
            return self._static_coordinates(t, k, e, b)
        return self._static_coordinates(t, k, e)

    # ----- integration ------------------------------------------------------------------------------------
    def steps_for_speed(self, speed_rpm: float) -> int:
        """RK4 steps per mesh period at the (lowest) pinion speed of a stretch.

        ``steps_per_period`` if it was fixed, else ``max(64, ceil(32 f_max / f_mesh))``: 32 steps per
        period of the fastest linearised mode (docs/dynamics.md has the convergence study).
        """
        if self.steps_per_period is not None:
            return self.steps_per_period
        f_mesh = self.mesh_frequency_hz(speed_rpm)
        n = math.ceil(STEPS_PER_FASTEST_MODE * self.fastest_mode_hz / f_mesh)
        return int(min(max(MIN_STEPS_PER_MESH_PERIOD, n), MAX_STEPS_PER_MESH_PERIOD))

    def job(
        self,
        state: np.ndarray,
        speed_rpm: float | np.ndarray = 6000.0,
        torque_nm: float | np.ndarray = 100.0,
        n_periods: int = 200,
        n_transient: int = 200,
        phase0: float = 0.0,
        trajectory_every: int = 0,
        lyapunov: bool = False,
        time0_s: float = 0.0,
        steps_per_period: int | None = None,
        settle: Settling | None = None,
    ) -> StretchJob:
        """A stretch of ``n_transient + n_periods`` mesh periods, validated, packed and allocated, not run.

        The arguments are those of :meth:`integrate`, and ``settle``: a :class:`Settling` rule, under which
        the stretch goes on in chunks of ``n_periods`` at its last speed and torque breakpoints while its
        Poincare section has not settled (:mod:`ecvt_gym.dynamics.settling`; the result is the last chunk's,
        ``job.n_settling_chunks`` how many ran).  ``job.run()`` integrates it (or
        :func:`ecvt_gym.dynamics.run_jobs` with other jobs, on all cores); ``job.result()`` gives the
        :class:`StretchResult` or raises the :class:`IntegrationError`.  The job holds its own copy of the
        state.
        """
        s = check_finite_array("state", state, ndim=1)
        if s.shape != (L.N_STATE,):
            raise ValueError(f"state must have shape ({L.N_STATE},), got {s.shape}")
        speeds, speed_min, speed_max = self._breakpoints("speed_rpm", speed_rpm)
        if speed_min <= 0.0 or speed_max > MAX_SPEED_RPM:
            bad = speeds[(speeds <= 0.0) | (speeds > MAX_SPEED_RPM)][0]
            raise ValueError(
                f"speed_rpm must be in (0, {MAX_SPEED_RPM:g}] rpm everywhere in a stretch "
                f"(the mesh phase is the integration variable), got {bad!r}"
            )
        torques, torque_min, torque_max = self._breakpoints("torque_nm", torque_nm)
        max_abs_torque = max(-torque_min, torque_max)
        if max_abs_torque > self.max_torque_nm:
            raise ValueError(
                f"torque_nm must be in [-{self.max_torque_nm:g}, {self.max_torque_nm:g}] N m (the range of "
                "the mesh stiffness table; build a MeshStiffness with a larger max torque to go beyond), "
                f"got {torques[np.argmax(np.abs(torques))]!r}"
            )
        n_periods = check_int_range("n_periods", n_periods, 1, MAX_PERIODS)
        n_transient = check_int_range("n_transient", n_transient, 0, MAX_PERIODS)
        phase0 = check_finite("phase0", phase0)
        time0_s = check_finite("time0_s", time0_s)
        trajectory_every = check_int_range("trajectory_every", trajectory_every, 0)
        if not isinstance(lyapunov, (bool, np.bool_)):
            raise TypeError(f"lyapunov must be a bool, got {type(lyapunov).__name__}")
        if steps_per_period is None:
            n_steps = self.steps_for_speed(speed_min)
        else:
            n_steps = check_int_range("steps_per_period", steps_per_period, 4, MAX_STEPS_PER_MESH_PERIOD)
        n_traj = (n_periods * n_steps) // trajectory_every if trajectory_every > 0 else 0
        params = self._pack(np.abs(torques), max_abs_torque)
        if settle is None:
            settle_vector, end_params, pattern = np.zeros(L.N_SETTLE), params, np.zeros(0)  # no chunk
        elif not isinstance(settle, Settling):
            raise TypeError(f"settle must be a Settling or None, got {type(settle).__name__}")
        else:
            settle_vector = settle.vector(n_transient, n_periods)
            end_torque = torques.item(-1)
            end_params = params  # the chunks' (at the end torque) where a chunk may run and the torque moves
            if torques.size > 1 and settle_vector[L.SE_MAX_CHUNKS] > 0:
                end_params = self._pack_at(abs(end_torque), abs(end_torque))
            pattern = self._section_pattern(end_torque, phase0)
        return StretchJob(
            state=s,  # check_finite_array's own copy
            phase0=phase0,
            time0_s=time0_s,
            n_transient=n_transient,
            n_record=n_periods,
            steps_per_period=n_steps,
            params=params,
            stiffness_table=self.excitation.flank_table_n_per_m,
            ln_torque_grid=self.ln_torque_grid,
            excitation=self.excitation.table,
            speed_bp_rpm=speeds,
            torque_bp_nm=torques,
            trajectory_every=trajectory_every,
            lyapunov=bool(lyapunov),
            lyapunov_d0=LYAPUNOV_D0,
            poincare=np.empty((n_periods, L.N_STATE)),
            trajectory=np.empty((n_traj, L.N_STATE)),
            trajectory_time_s=np.empty(n_traj),
            stats=np.empty(L.N_STAT),
            settle=settle_vector,
            end_params=end_params,
            section_pattern=pattern,
            failure_hint=self._failure_hint,
        )

    def _section_pattern(self, torque_nm: float, phase0: float) -> np.ndarray:
        """The quasi-static DTE at the section phases ``phase0 + j`` (j < excitation_span) under the torque:
        what a settling rule and the motion indicators remove from each section sample with tooth errors
        (empty with identical teeth, whose samples are read as they are)."""
        span = self.excitation_span
        if span == 1:
            return np.zeros(0)
        return self.quasi_static_dte_m(torque_nm, phase0 + np.arange(span, dtype=np.float64))

    def continue_job(self, job: StretchJob, speed_rpm: float, torque_nm: float) -> StretchJob:
        """Rewind a job that ran to integrate ``job.n_record`` more mesh periods from where it ended, at a
        constant pinion speed (rpm) and torque (N m).

        The final state, mesh phase and time carry on; there is no transient; the RK4 steps per period, the
        trajectory and the Lyapunov setting stay.  The job's own arrays are reused, so its previous result
        is overwritten: read it first.  Returns the same job, ready to run (``run()``), without settling
        chunks.  Integrates what :meth:`job` would for the same stretch from the job's final state, without
        its allocations.

        :raises RuntimeError: the job has not run, or its integration failed.
        """
        if not job.ok:
            raise RuntimeError("continue_job needs a job that ran without a failure")
        speed = check_range("speed_rpm", speed_rpm, 0.0, MAX_SPEED_RPM, unit="rpm", low_inclusive=False)
        torque = self._check_torque("torque_nm", torque_nm)
        if job.torque_bp_nm.size != 1 or job.torque_bp_nm[0] != torque:
            torques = np.full(1, torque)
            job.params = self._pack_at(abs(torque), abs(torque))
            job.torque_bp_nm = torques
        job.speed_bp_rpm = np.full(1, speed)
        job.phase0 = job.final_phase
        job.time0_s = float(job.stats[L.ST_FINAL_TIME])
        job.n_transient = 0
        job.settle = np.zeros(L.N_SETTLE)
        job.end_params = job.params
        job.n_settling_chunks = 0
        if job.section_pattern.size:
            job.section_pattern = self._section_pattern(torque, job.phase0)
        job.status = None
        return job

    def integrate(
        self,
        state: np.ndarray,
        speed_rpm: float | np.ndarray = 6000.0,
        torque_nm: float | np.ndarray = 100.0,
        n_periods: int = 200,
        n_transient: int = 200,
        phase0: float = 0.0,
        trajectory_every: int = 0,
        lyapunov: bool = False,
        time0_s: float = 0.0,
        steps_per_period: int | None = None,
    ) -> StretchResult:
        """Integrate ``n_transient + n_periods`` mesh periods in one compiled call.

        :param state: float64 (N_STATE,) initial state (m, m/s), not modified.
        :param speed_rpm: pinion speed (rpm): a scalar or breakpoints spread uniformly in mesh phase over
            the whole stretch (piecewise linear); every value must be in (0, 1e5].
        :param torque_nm: pinion torque (N m): scalar or breakpoints as for the speed; may be negative
            (coast flank); ``|torque|`` at most :attr:`max_torque_nm` (the stiffness table's range).
        :param n_periods: recorded mesh periods (>= 1).
        :param n_transient: discarded mesh periods before them (>= 0).
        :param phase0: mesh phase at the start (mesh cycles).
        :param trajectory_every: > 0: keep every k-th RK4 step of the recorded part (0: no trajectory).
        :param lyapunov: True: twin-trajectory largest Lyapunov exponent over the recorded part.
        :param time0_s: time at the start (s), only carried into the reported times.
        :param steps_per_period: override of the RK4 step count per mesh period (None: the model's choice).
        :raises IntegrationError: the state became non-finite or divergent.
        """
        return self.job(
            state,
            speed_rpm=speed_rpm,
            torque_nm=torque_nm,
            n_periods=n_periods,
            n_transient=n_transient,
            phase0=phase0,
            trajectory_every=trajectory_every,
            lyapunov=lyapunov,
            time0_s=time0_s,
            steps_per_period=steps_per_period,
        ).result()

    # the body lives in sweep_points.py with its helpers; ``self`` is its ``model`` argument
    sweep = run_sweep_points

    @staticmethod
    def _breakpoints(name: str, values: Any) -> tuple[np.ndarray, float, float]:
        """``(breakpoints, min, max)``: a contiguous float64 1-D copy of finite scalar or 1-D ``values`` and
        its extremes as floats (a short float64 array read once through a list: its sum is finite exactly
        when every entry is, unless finite entries overflow, which takes the full check)."""
        if type(values) is float and values - values == 0.0:  # a finite Python float: no array to check
            return np.full(1, values), values, values
        short = type(values) is np.ndarray and values.ndim == 1 and values.size <= 64
        if short and values.dtype == np.float64:
            as_list = values.tolist()
            if as_list and math.isfinite(sum(as_list)):
                return values.copy(), min(as_list), max(as_list)
        arr = check_finite_array(name, values)
        if arr.ndim > 1:
            raise ValueError(f"{name} must be a scalar or 1-D breakpoints, got shape {arr.shape}")
        arr = np.ascontiguousarray(arr.ravel(), dtype=np.float64)
        return arr, float(arr.min()), float(arr.max())

    def _failure_hint(self, job: StretchJob) -> str:
        """What to change when a stretch with this job's inputs fails (the :class:`IntegrationError` hint)."""
        n_steps, speeds, torques = job.steps_per_period, job.speed_bp_rpm, job.torque_bp_nm
        f_mesh = self.mesh_frequency_hz(float(speeds.min()))
        return (
            f"{n_steps} RK4 steps per mesh period at {speeds.min():g} rpm give "
            f"{n_steps * f_mesh / self.fastest_mode_hz:.3g} steps per period of the fastest mode "
            f"({self.fastest_mode_hz:.4g} Hz); increase steps_per_period, or check the parameters "
            f"(torque {torques.min():g}..{torques.max():g} N m, damping ratios "
            f"{self.params.bearing_damping_ratio:g}/{self.params.mesh_damping_ratio:g}) "
            "and the initial state."
        )
