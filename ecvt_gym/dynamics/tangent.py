"""The mesh-period Poincare map with its Jacobian: :func:`tangent_map`.

At a constant speed and torque the stroboscopic map over ``n`` mesh periods, ``P^n: s(phase0) ->
s(phase0 + n)``, is exact (the mesh phase is the integration variable), and its Jacobian comes from the
variational equations integrated beside the state by the same RK4 steps, with the saltation matrices at the
contact events (:mod:`ecvt_gym.dynamics.kernels.variational`).  This is what the shooting, Floquet,
continuation and Lyapunov-spectrum tools of :mod:`ecvt_gym.analysis` call; they never call the kernel.

The inputs are validated by :meth:`GearDynamics.job` (the one validation of a stretch), so a bad speed,
torque or state is refused with the same message as for :meth:`GearDynamics.integrate`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .._validation import check_finite_array
from ._layout import N_STATE, P_LYAP_LENGTH, STATUS_OK
from .kernels.variational import integrate_tangent
from .results import IntegrationError

if TYPE_CHECKING:
    from .jobs import StretchJob
    from .model import GearDynamics

__all__ = ["TangentResult", "tangent_map", "map_job", "state_scales"]


@dataclass(frozen=True)
class TangentResult:
    """What :func:`tangent_map` gives (SI units, phases in mesh cycles).

    :param final_state: the state after ``n_periods`` mesh periods (N_STATE,).
    :param poincare_states: the state at the end of each period (n_periods, N_STATE).
    :param columns: the propagated columns (N_STATE, N_STATE): the Jacobian ``D P^n`` when started from the
        identity without orthonormalisation, else the orthonormalised ones.
    :param log_r: (N_STATE,) sums of ``ln R_ii`` of the re-orthonormalisations (zeros without them).
    :param trace_integral: the phase integral of the trace of the flow's Jacobian (equal to the time
        integral of the trace in time, dimensionless).
    :param log_saltation: the sum of ``ln|det S|`` over the contact events.
    :param n_events: the number of contact events (zone changes) on the way.
    :param mesh_deflection_m: (n_periods * steps_per_period + 1,) the mesh deflection delta at every RK4
        step (m), the start first.
    :param dte_m: the DTE coordinate at the same steps (m).
    :param time_s: the time integrated (s).
    :param steps_per_period: RK4 steps per mesh period used.
    """

    final_state: np.ndarray
    poincare_states: np.ndarray
    columns: np.ndarray
    log_r: np.ndarray
    trace_integral: float
    log_saltation: float
    n_events: int
    mesh_deflection_m: np.ndarray
    dte_m: np.ndarray
    time_s: float
    steps_per_period: int


def state_scales(model: GearDynamics, speed_rpm: float) -> np.ndarray:
    """(N_STATE,) natural scales of the state entries: the model's deflection length (the larger of the half
    backlash and the STE amplitude, >= 1 um) for the displacements, that length times the mesh angular
    frequency at ``speed_rpm`` for the velocities (the scales of the Lyapunov distance)."""
    length = float(model.packed_parameters(0.0)[P_LYAP_LENGTH])
    omega = 2.0 * np.pi * model.mesh_frequency_hz(speed_rpm)
    return np.array([length] * (N_STATE // 2) + [length * omega] * (N_STATE // 2))


def map_job(
    model: GearDynamics,
    state: np.ndarray,
    speed_rpm: float,
    torque_nm: float,
    n_periods: int,
    phase0: float,
    steps_per_period: int | None,
    trajectory_every: int = 0,
) -> StretchJob:
    """The stretch of the map ``P^n``: ``n_periods`` mesh periods from the section at ``phase0``, no
    transient, at a constant speed and torque; ``job.result().final_state`` is ``P^n(state)``.

    The arguments are those of :meth:`GearDynamics.job`, which validates them.
    :raises ValueError: ``speed_rpm`` or ``torque_nm`` given as breakpoints (the map needs them constant).
    """
    job = model.job(
        state,
        speed_rpm=speed_rpm,
        torque_nm=torque_nm,
        n_periods=n_periods,
        n_transient=0,
        phase0=phase0,
        trajectory_every=trajectory_every,
        steps_per_period=steps_per_period,
    )
    if job.speed_bp_rpm.size != 1 or job.torque_bp_nm.size != 1:
        raise ValueError(
            "the map P^n needs a constant speed_rpm and torque_nm (scalars): the map is periodic"
        )
    return job


def tangent_map(
    model: GearDynamics,
    state: np.ndarray,
    speed_rpm: float,
    torque_nm: float,
    n_periods: int = 1,
    phase0: float = 0.0,
    steps_per_period: int | None = None,
    columns: np.ndarray | None = None,
    orthonormalise: bool = False,
) -> TangentResult:
    """Integrate ``n_periods`` mesh periods of the state and of its variational equations.

    :param model: the :class:`GearDynamics`.
    :param state: (N_STATE,) start state (m, m/s).
    :param speed_rpm: constant pinion speed (rpm); ``torque_nm``: constant pinion torque (N m).
    :param n_periods: mesh periods (>= 1).
    :param phase0: mesh phase of the start (cycles): the Poincare section.
    :param steps_per_period: RK4 steps per mesh period (None: the model's choice at this speed).
    :param columns: (N_STATE, N_STATE) start columns (None: the identity, giving the Jacobian of the map;
        with ``orthonormalise`` the identity of the scaled coordinates, ``diag(state_scales)``).
    :param orthonormalise: re-orthonormalise the columns once per mesh period (in the scaled coordinates of
        :func:`state_scales`) and sum ``ln R_ii`` (the Lyapunov spectrum).
    :raises IntegrationError: the state became non-finite.
    """
    job = map_job(model, state, speed_rpm, torque_nm, n_periods, phase0, steps_per_period)
    scale = state_scales(model, float(job.speed_bp_rpm[0]))
    if columns is None:
        # the identity in the coordinates the columns are measured in: scaled ones when orthonormalised
        phi = np.diag(scale) if orthonormalise else np.eye(N_STATE)
    else:
        phi = check_finite_array("columns", columns, ndim=2)
        if phi.shape != (N_STATE, N_STATE):
            raise ValueError(f"columns must have shape ({N_STATE}, {N_STATE}), got {phi.shape}")
    if not isinstance(orthonormalise, (bool, np.bool_)):
        raise TypeError(f"orthonormalise must be a bool, got {type(orthonormalise).__name__}")
    n_steps = job.steps_per_period
    s = job.state
    poincare = np.empty((job.n_record, N_STATE))
    trace = np.empty((job.n_record * n_steps + 1, 2))
    sums = np.zeros(3 + N_STATE)
    status, time_s = integrate_tangent(
        s,
        phi,
        job.phase0,
        job.n_record,
        n_steps,
        job.params,
        job.stiffness_table,
        job.ln_torque_grid,
        job.excitation,
        float(job.speed_bp_rpm[0]),
        float(job.torque_bp_nm[0]),
        bool(orthonormalise),
        scale,
        poincare,
        trace,
        sums,
    )
    if status != STATUS_OK:
        raise IntegrationError.from_status(status, job.phase0, time_s, job.failure_hint(job))
    return TangentResult(
        final_state=s,
        poincare_states=poincare,
        columns=phi,
        log_r=sums[3:].copy(),
        trace_integral=float(sums[0]),
        log_saltation=float(sums[1]),
        n_events=int(sums[2]),
        mesh_deflection_m=trace[:, 0].copy(),
        dte_m=trace[:, 1].copy(),
        time_s=float(time_s),
        steps_per_period=n_steps,
    )
