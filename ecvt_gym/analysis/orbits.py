"""Periodic orbits of the gear model by shooting on the mesh-period Poincare map, with Floquet stability.

At a constant speed and torque the map ``P`` over one mesh period is exact (MODEL.md section 9); an nT orbit
solves ``P^n(x) - x = 0``.  :func:`find_periodic_orbit` solves it by Newton's method with the Jacobian
``D P^n`` from the variational equations (:func:`ecvt_gym.dynamics.tangent.tangent_map`, saltation matrices at
the contact events), in the scaled coordinates of :func:`ecvt_gym.dynamics.tangent.state_scales` (lengths over
the backlash scale, velocities over it times the mesh angular frequency), with a backtracking line search.
``jacobian="finite_difference"`` takes central differences of the map instead (the check of the variational
Jacobian, 2 N_STATE extra maps per iteration).

The Floquet multipliers are the eigenvalues of ``D P^n`` at the orbit; the orbit is stable when all lie inside
the unit circle, and ``ln|mu_max| / (n T_mesh)`` is its largest Lyapunov exponent.  The orbit carries its
mesh deflection and DTE at every RK4 step, so its contact pattern (shares of the orbit apart and in back
contact, contact events per orbit) and its grazing margins (how far the orbit's extreme deflections are from
the contact boundaries ``+-b``) come with it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import check_finite_array, check_int_range, check_positive
from ..dynamics import GearDynamics
from ..dynamics._layout import N_STATE
from ..dynamics.tangent import TangentResult, map_job, state_scales, tangent_map

__all__ = ["PeriodicOrbit", "ShootingError", "find_periodic_orbit", "map_jacobian_fd", "extremum_refined"]

JACOBIANS = ("variational", "finite_difference")


class ShootingError(RuntimeError):
    """Newton's method on the Poincare map did not converge (the message says how far it got)."""


def extremum_refined(samples: np.ndarray, kind: str = "min") -> float:
    """The minimum (or maximum) of a sampled smooth curve, refined by the parabola through the extreme sample
    and its two neighbours (periodic at the ends: the samples cover whole periods, last == first)."""
    y = np.asarray(samples, dtype=np.float64)
    sign = 1.0 if kind == "min" else -1.0
    z = sign * y
    i = int(np.argmin(z))
    n = y.size - 1  # the last sample repeats the first (whole periods)
    if n < 3:
        return float(y[i])
    a = z[(i - 1) % n] if i > 0 else z[n - 1]
    c = z[(i + 1) % n] if i < n else z[1]
    b = z[i]
    den = a - 2.0 * b + c
    if den <= 0.0:
        return float(y[i])
    return float(sign * (b - 0.125 * (a - c) ** 2 / den))


@dataclass(frozen=True)
class PeriodicOrbit:
    """An nT periodic orbit of the gear model at one constant speed and torque (SI units).

    :param state: (N_STATE,) the orbit's state at the Poincare section (phase ``phase0``).
    :param period: n: the orbit closes after n mesh periods.
    :param speed_rpm: pinion speed (rpm); ``torque_nm``: pinion torque (N m).
    :param phase0: mesh phase of the section (cycles).
    :param steps_per_period: RK4 steps per mesh period of the map.
    :param jacobian: (N_STATE, N_STATE) ``D P^n`` at the orbit.
    :param multipliers: (N_STATE,) Floquet multipliers, by decreasing modulus.
    :param newton_iterations: Newton iterations taken.
    :param residual: the scaled residual ``max |P^n(x) - x| / scale`` at the solution.
    :param poincare_states: (n, N_STATE) the orbit's n section states.
    :param mesh_deflection_m: (n steps + 1,) mesh deflection delta at every RK4 step of the orbit (m).
    :param dte_m: (n steps + 1,) DTE at every RK4 step (m).
    :param half_backlash_m: b (m), for the contact pattern.
    :param period_s: the orbit's duration n / f_mesh (s).
    :param n_events: contact events (zone changes) per orbit.
    """

    state: np.ndarray
    period: int
    speed_rpm: float
    torque_nm: float
    phase0: float
    steps_per_period: int
    jacobian: np.ndarray
    multipliers: np.ndarray
    newton_iterations: int
    residual: float
    poincare_states: np.ndarray
    mesh_deflection_m: np.ndarray
    dte_m: np.ndarray
    half_backlash_m: float
    period_s: float
    n_events: int

    @property
    def label(self) -> str:
        """``"nT"``."""
        return f"{self.period}T"

    @property
    def max_multiplier_modulus(self) -> float:
        """``|mu_max|``."""
        return float(np.abs(self.multipliers[0]))

    @property
    def stable(self) -> bool:
        """All multipliers inside the unit circle."""
        return self.max_multiplier_modulus < 1.0

    @property
    def n_unstable(self) -> int:
        """Number of multipliers outside the unit circle (the orbit's unstable dimension)."""
        return int(np.sum(np.abs(self.multipliers) > 1.0))

    @property
    def lyapunov_per_s(self) -> float:
        """Largest Lyapunov exponent of the orbit, ``ln|mu_max| / (n T_mesh)`` (1/s)."""
        return float(np.log(self.max_multiplier_modulus) / self.period_s)

    @property
    def dte_ptp_m(self) -> float:
        """Peak-to-peak DTE over the orbit (m, on the RK4 steps)."""
        return float(np.ptp(self.dte_m))

    @property
    def mesh_deflection_min_m(self) -> float:
        """Smallest mesh deflection over the orbit (m), refined between the RK4 steps."""
        return extremum_refined(self.mesh_deflection_m, "min")

    @property
    def mesh_deflection_max_m(self) -> float:
        """Largest mesh deflection over the orbit (m), refined between the RK4 steps."""
        return extremum_refined(self.mesh_deflection_m, "max")

    @property
    def contact_loss_margin_m(self) -> float:
        """``min delta - b`` (m): > 0 the drive flank never separates; crosses 0 at contact-loss grazing."""
        return self.mesh_deflection_min_m - self.half_backlash_m

    @property
    def back_contact_margin_m(self) -> float:
        """``min delta + b`` (m): < 0 the orbit strikes the back flank; crosses 0 at back-contact grazing."""
        return self.mesh_deflection_min_m + self.half_backlash_m

    @property
    def contact_pattern(self) -> dict[str, float | int]:
        """Shares of the orbit's RK4 steps with the teeth apart and in back contact, events per orbit."""
        d = self.mesh_deflection_m[1:]
        b = self.half_backlash_m
        return {
            "apart_share": float(np.mean(np.abs(d) <= b)),
            "back_contact_share": float(np.mean(d < -b)),
            "events_per_orbit": self.n_events,
        }

    def summary(self) -> dict[str, Any]:
        """JSON-ready description: label, stability, multipliers, amplitudes, contact pattern."""
        return {
            "label": self.label,
            "speed_rpm": self.speed_rpm,
            "torque_nm": self.torque_nm,
            "stable": self.stable,
            "n_unstable": self.n_unstable,
            "multipliers_abs": [float(v) for v in np.abs(self.multipliers)],
            "multipliers_real": [float(v) for v in self.multipliers.real],
            "multipliers_imag": [float(v) for v in self.multipliers.imag],
            "lyapunov_per_s": self.lyapunov_per_s,
            "newton_iterations": self.newton_iterations,
            "residual": self.residual,
            "dte_ptp_m": self.dte_ptp_m,
            "dte_mean_m": float(np.mean(self.dte_m[1:])),
            "mesh_deflection_min_m": self.mesh_deflection_min_m,
            "mesh_deflection_max_m": self.mesh_deflection_max_m,
            "contact_loss_margin_m": self.contact_loss_margin_m,
            "back_contact_margin_m": self.back_contact_margin_m,
            **self.contact_pattern,
        }


def _sorted_multipliers(jac: np.ndarray) -> np.ndarray:
    mu = np.linalg.eigvals(jac)
    order = np.lexsort((-mu.imag, -np.abs(mu)))
    return mu[order]


def map_jacobian_fd(
    model: GearDynamics,
    state: np.ndarray,
    speed_rpm: float,
    torque_nm: float,
    n_periods: int = 1,
    phase0: float = 0.0,
    steps_per_period: int | None = None,
    relative_step: float = 1.0e-6,
) -> np.ndarray:
    """``D P^n`` by central differences of the map, each entry's step ``relative_step`` times its scale
    (:func:`state_scales`).  The check of the variational Jacobian; 2 N_STATE map evaluations."""
    step = check_positive("relative_step", relative_step)
    scale = state_scales(model, speed_rpm)
    s0 = check_finite_array("state", state, ndim=1)
    jac = np.empty((N_STATE, N_STATE))
    for k in range(N_STATE):
        e = np.zeros(N_STATE)
        e[k] = step * scale[k]
        plus = _plain_map(model, s0 + e, speed_rpm, torque_nm, n_periods, phase0, steps_per_period)
        minus = _plain_map(model, s0 - e, speed_rpm, torque_nm, n_periods, phase0, steps_per_period)
        jac[:, k] = (plus - minus) / (2.0 * e[k])
    return jac


def _plain_map(model, state, speed_rpm, torque_nm, n_periods, phase0, steps_per_period) -> np.ndarray:
    """``P^n(state)`` without the variational equations (the stretch kernel: the same state arithmetic)."""
    job = map_job(model, state, speed_rpm, torque_nm, n_periods, phase0, steps_per_period)
    return job.result().final_state


def orbit_from_tangent(
    model: GearDynamics,
    state: np.ndarray,
    tangent: TangentResult,
    period: int,
    speed_rpm: float,
    torque_nm: float,
    phase0: float,
    iterations: int,
    residual: float,
    jacobian: np.ndarray | None = None,
) -> PeriodicOrbit:
    """A :class:`PeriodicOrbit` from the tangent map integrated from its section state."""
    jac = tangent.columns if jacobian is None else jacobian
    return PeriodicOrbit(
        state=np.array(state, dtype=np.float64),
        period=period,
        speed_rpm=float(speed_rpm),
        torque_nm=float(torque_nm),
        phase0=float(phase0),
        steps_per_period=tangent.steps_per_period,
        jacobian=jac.copy(),
        multipliers=_sorted_multipliers(jac),
        newton_iterations=iterations,
        residual=float(residual),
        poincare_states=tangent.poincare_states.copy(),
        mesh_deflection_m=tangent.mesh_deflection_m,
        dte_m=tangent.dte_m,
        half_backlash_m=float(model.params.half_backlash_m),
        period_s=tangent.time_s,
        n_events=tangent.n_events,
    )


def find_periodic_orbit(
    model: GearDynamics,
    speed_rpm: float,
    torque_nm: float,
    period: int = 1,
    initial_state: np.ndarray | None = None,
    n_transient: int | None = None,
    phase0: float = 0.0,
    steps_per_period: int | None = None,
    tolerance: float = 1.0e-10,
    max_iterations: int = 40,
    jacobian: str = "variational",
) -> PeriodicOrbit:
    """Solve ``P^n(x) = x`` by Newton's method on the mesh-period Poincare map.

    :param model: the :class:`GearDynamics` (or ``SingleDofBacklash(...).model``).
    :param speed_rpm: constant pinion speed (rpm); ``torque_nm``: constant pinion torque (N m).
    :param period: n >= 1 mesh periods per orbit (1, 2, 4, ...); with tooth errors a multiple of
        ``model.excitation_span`` (the forcing's period in mesh periods).
    :param initial_state: (N_STATE,) first guess at the section (None: the static state).
    :param n_transient: mesh periods integrated from the guess before Newton starts (None: 0 with an
        ``initial_state``, 200 from the static state): lands near a stable orbit.
    :param phase0: mesh phase of the section (cycles).
    :param steps_per_period: RK4 steps per mesh period (None: the model's choice at this speed).
    :param tolerance: convergence when the scaled residual ``max |P^n(x) - x| / scale`` is below it.
    :param max_iterations: Newton iterations allowed.
    :param jacobian: ``"variational"`` (default) or ``"finite_difference"`` (the check).
    :raises ShootingError: no convergence; ``IntegrationError`` when the map itself fails.
    """
    n = check_int_range("period", period, 1, 4096)
    span = model.excitation_span
    if n % span:
        raise ValueError(
            f"period must be a multiple of {span} mesh periods with this model's tooth errors (its "
            f"excitation repeats once per {span} mesh cycles, so P^n over fewer is no return map), got {n}"
        )
    tol = check_positive("tolerance", tolerance)
    iters = check_int_range("max_iterations", max_iterations, 1, 1000)
    if jacobian not in JACOBIANS:
        raise ValueError(f"jacobian must be one of {JACOBIANS}, got {jacobian!r}")
    if initial_state is None:
        x = model.static_state(torque_nm)
        n_pre = 200 if n_transient is None else check_int_range("n_transient", n_transient, 0)
    else:
        x = check_finite_array("initial_state", initial_state, ndim=1)
        if x.shape != (N_STATE,):
            raise ValueError(f"initial_state must have shape ({N_STATE},), got {x.shape}")
        n_pre = 0 if n_transient is None else check_int_range("n_transient", n_transient, 0)
    if n_pre > 0:
        pre = model.integrate(
            x,
            speed_rpm=speed_rpm,
            torque_nm=torque_nm,
            n_periods=1,
            n_transient=n_pre - 1,
            phase0=phase0,
            steps_per_period=steps_per_period,
        )
        x = pre.final_state
    scale = state_scales(model, speed_rpm)
    eye = np.eye(N_STATE)
    tan = tangent_map(model, x, speed_rpm, torque_nm, n, phase0, steps_per_period)
    r = (tan.final_state - x) / scale
    norm = float(np.max(np.abs(r)))
    for it in range(iters + 1):
        jac = tan.columns if jacobian == "variational" else None
        if jac is None:
            jac = map_jacobian_fd(model, x, speed_rpm, torque_nm, n, phase0, tan.steps_per_period)
        if norm < tol:
            return orbit_from_tangent(model, x, tan, n, speed_rpm, torque_nm, phase0, it, norm, jac)
        if it == iters:
            break
        jac_scaled = jac * scale[None, :] / scale[:, None]
        try:
            dx = np.linalg.solve(jac_scaled - eye, -r)
        except np.linalg.LinAlgError:
            dx = np.linalg.lstsq(jac_scaled - eye, -r, rcond=None)[0]
        step = 1.0
        for _ in range(12):
            x_try = x + step * dx * scale
            try:
                tan_try = tangent_map(model, x_try, speed_rpm, torque_nm, n, phase0, steps_per_period)
            except Exception:  # a divergent trial step: shorten it
                step *= 0.5
                continue
            r_try = (tan_try.final_state - x_try) / scale
            norm_try = float(np.max(np.abs(r_try)))
            if norm_try < norm or norm_try < tol:
                break
            step *= 0.5
        else:
            raise ShootingError(
                f"{n}T orbit at {speed_rpm:g} rpm, {torque_nm:g} N m: the line search found no decrease of "
                f"the residual {norm:.3g} (iteration {it}); give a better initial_state or more n_transient"
            )
        x, tan, r, norm = x_try, tan_try, r_try, norm_try
    raise ShootingError(
        f"{n}T orbit at {speed_rpm:g} rpm, {torque_nm:g} N m: residual {norm:.3g} after {iters} Newton "
        f"iterations (tolerance {tol:g})"
    )
