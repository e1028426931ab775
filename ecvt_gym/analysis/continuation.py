"""Pseudo-arclength continuation of periodic orbits, with folds, period doublings, Neimark-Sacker and grazing.

The unknowns are the orbit's section state and the parameter, ``y = (x / scale, lambda / lambda_scale)``
(scaled so that every entry is of order one).  A branch point solves ``P^n(x, lambda) - x = 0``; from it the
tangent ``t`` is the null vector of ``[D P^n - I, dP^n/dlambda]`` (the state columns from the variational
equations, the parameter column by central differences of the map), the predictor steps ``ds`` along ``t``
and Newton's method corrects on the hyperplane orthogonal to ``t`` (MODEL.md section 9), so the branch goes
round folds where a natural-parameter continuation (and a sweep) jumps.  The step adapts to the corrector's
iteration count.

At every point the Floquet multipliers give the stability (stable where all lie inside the unit circle) and
five test functions are watched; a sign change between two points is located by the Illinois (modified
regula falsi) iteration on the arclength, each trial point corrected onto the branch:

* ``fold`` (saddle-node, a multiplier through +1): the tangent's parameter component;
* ``period_doubling`` (a multiplier through -1): ``Re prod(mu + 1)``;
* ``neimark_sacker`` (a complex pair through the unit circle): ``prod(|mu|^2 - 1)`` over the complex pairs;
* ``grazing`` (contact loss starts or ends, or back contact): the orbit's contact-loss margin
  ``min delta - b`` and back-contact margin ``min delta + b`` (:class:`PeriodicOrbit`).

:func:`switch_branch` starts the 2nT branch at a located period doubling along the critical eigenvector
(the period-doubled branch of ``P^2n`` crosses the nT branch there, tangent to that vector).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import check_finite, check_int_range, check_positive
from ..dynamics import GearDynamics
from ..dynamics._layout import N_STATE, S_X
from ..dynamics.parameters import DynamicParameters
from ..dynamics.single_dof import SingleDofBacklash
from ..dynamics.tangent import state_scales, tangent_map
from ._npz import save_compressed_npz
from .orbits import PeriodicOrbit, ShootingError, find_periodic_orbit, orbit_from_tangent

__all__ = ["OrbitFamily", "OrbitBranch", "SpecialPoint", "continue_orbit", "switch_branch"]

SINGLE_DOF_PARAMETERS = (
    "frequency_ratio",
    "mean_force",
    "alternating_force",
    "damping_ratio",
    "stiffness_variation",
)
TEST_FUNCTIONS = ("fold", "period_doubling", "neimark_sacker", "contact_loss_grazing", "back_contact_grazing")


class OrbitFamily:
    """A parameter value -> (model, speed_rpm, torque_nm): what continuation varies.

    :param system: a :class:`GearDynamics` or a :class:`SingleDofBacklash`.
    :param parameter: for a gear model ``"speed_rpm"``, ``"torque_nm"`` or a :class:`DynamicParameters`
        field; for the single-DOF oscillator one of ``SINGLE_DOF_PARAMETERS``.
    :param speed_rpm: the fixed speed (gear model, when the parameter is not the speed).
    :param torque_nm: the fixed torque (gear model, when the parameter is not the torque).
    :param frequency_ratio: the fixed Omega (single-DOF, when the parameter is not Omega).
    :param steps_per_period: RK4 steps per mesh period for the whole branch (None: the gear model's rule at
        ``speed_for_steps_rpm``; the single-DOF oscillator's own count).
    :param speed_for_steps_rpm: the speed whose step count is used (the lowest speed of a speed branch).
    """

    def __init__(
        self,
        system: GearDynamics | SingleDofBacklash,
        parameter: str,
        speed_rpm: float | None = None,
        torque_nm: float | None = None,
        frequency_ratio: float | None = None,
        steps_per_period: int | None = None,
        speed_for_steps_rpm: float | None = None,
    ) -> None:
        self.system = system
        self.parameter = parameter
        self._models: dict[float, GearDynamics] = {}
        if isinstance(system, SingleDofBacklash):
            if parameter not in SINGLE_DOF_PARAMETERS:
                raise ValueError(
                    f"parameter must be one of {SINGLE_DOF_PARAMETERS} for a SingleDofBacklash, "
                    f"got {parameter!r}"
                )
            if parameter != "frequency_ratio" and frequency_ratio is None:
                raise ValueError(
                    "frequency_ratio (Omega) must be given when it is not the continued parameter"
                )
            self.frequency_ratio = (
                None if frequency_ratio is None else check_positive("frequency_ratio", frequency_ratio)
            )
            self.steps_per_period = system.steps_per_period if steps_per_period is None else steps_per_period
        elif isinstance(system, GearDynamics):
            fields = DynamicParameters.field_names()
            if parameter not in ("speed_rpm", "torque_nm", *fields):
                raise ValueError(
                    "parameter must be 'speed_rpm', 'torque_nm' or a DynamicParameters field "
                    f"{list(fields)}, got {parameter!r}"
                )
            if parameter != "speed_rpm" and speed_rpm is None:
                raise ValueError("speed_rpm must be given when it is not the continued parameter")
            if parameter != "torque_nm" and torque_nm is None:
                raise ValueError("torque_nm must be given when it is not the continued parameter")
            self.speed_rpm = None if speed_rpm is None else check_positive("speed_rpm", speed_rpm)
            self.torque_nm = None if torque_nm is None else check_finite("torque_nm", torque_nm)
            if steps_per_period is None:
                ref = speed_for_steps_rpm if speed_for_steps_rpm is not None else self.speed_rpm
                steps_per_period = system.steps_for_speed(ref)
            self.steps_per_period = steps_per_period
        else:
            raise TypeError(
                f"system must be a GearDynamics or a SingleDofBacklash, got {type(system).__name__}"
            )

    def __call__(self, value: float) -> tuple[GearDynamics, float, float]:
        """(model, speed_rpm, torque_nm) at the parameter value."""
        lam = float(value)
        s, p = self.system, self.parameter
        if isinstance(s, SingleDofBacklash):
            if p == "frequency_ratio":
                return s.model, s.speed_rpm(lam), s.torque_nm()
            if p == "mean_force":
                return s.model, s.speed_rpm(self.frequency_ratio), s.torque_nm(lam)
            osc = s.replace(**{p: lam})
            return self._model(lam, lambda: osc.model), osc.speed_rpm(self.frequency_ratio), osc.torque_nm()
        if p == "speed_rpm":
            return s, lam, self.torque_nm
        if p == "torque_nm":
            return s, self.speed_rpm, lam
        model = self._model(
            lam,
            lambda: GearDynamics(
                s.gear,
                s.params.replace(**{p: lam}),
                stiffness=s.stiffness,
                steps_per_period=s.steps_per_period,
            ),
        )
        return model, self.speed_rpm, self.torque_nm

    def _model(self, lam: float, build) -> GearDynamics:
        if lam not in self._models:
            if len(self._models) > 64:
                self._models.clear()
            self._models[lam] = build()
        return self._models[lam]


@dataclass(frozen=True)
class SpecialPoint:
    """A located bifurcation or grazing point of a branch.

    :param kind: one of ``TEST_FUNCTIONS``.
    :param parameter_value: where it is (the continued parameter's unit).
    :param orbit: the orbit there.
    :param index: the branch point after which it lies.
    """

    kind: str
    parameter_value: float
    orbit: PeriodicOrbit
    index: int

    def summary(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "parameter_value": self.parameter_value,
            "index": self.index,
            "multipliers_abs": [float(v) for v in np.abs(self.orbit.multipliers[:4])],
            "multipliers_real": [float(v) for v in self.orbit.multipliers[:4].real],
        }


@dataclass(frozen=True)
class OrbitBranch:
    """A continued branch of nT orbits (one row per point, in arclength order).

    :param parameter: the continued parameter's name; ``values``: (n,) its values.
    :param period: n of the nT orbits.
    :param orbits: the :class:`PeriodicOrbit` at each point.
    :param special_points: the located folds, period doublings, Neimark-Sacker and grazing points.
    :param newton_iterations: (n,) corrector iterations per point.
    :param seconds: wall time of the continuation (s).
    :param settings: how it was run; ``settings["end"]`` says why the branch ended (left the parameter
        range, ``max_points``, or the step fell below ``min_step`` because the corrector failed).
    """

    parameter: str
    values: np.ndarray
    period: int
    orbits: list[PeriodicOrbit]
    special_points: list[SpecialPoint]
    newton_iterations: np.ndarray
    seconds: float
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def stable(self) -> np.ndarray:
        """(n,) True where the orbit is stable."""
        return np.array([o.stable for o in self.orbits])

    @property
    def dte_ptp_m(self) -> np.ndarray:
        """(n,) peak-to-peak DTE over each orbit (m)."""
        return np.array([o.dte_ptp_m for o in self.orbits])

    @property
    def poincare_dte_m(self) -> np.ndarray:
        """(n, period) the DTE at the section (m)."""
        return np.array([o.poincare_states[:, S_X] for o in self.orbits])

    @property
    def max_multiplier_modulus(self) -> np.ndarray:
        return np.array([o.max_multiplier_modulus for o in self.orbits])

    def points(self, kind: str) -> list[float]:
        """Parameter values of the special points of a kind."""
        return [sp.parameter_value for sp in self.special_points if sp.kind == kind]

    def summary(self) -> dict[str, Any]:
        return {
            "parameter": self.parameter,
            "period": self.period,
            "n_points": len(self.orbits),
            "range": [float(self.values.min()), float(self.values.max())],
            "n_stable": int(self.stable.sum()),
            "newton_iterations_mean": float(self.newton_iterations.mean()),
            "seconds": self.seconds,
            "special_points": [sp.summary() for sp in self.special_points],
            "settings": dict(self.settings),
        }

    def save_npz(self, path: str | Path) -> Path:
        """The branch's arrays and its special points; returns the file written."""
        mult = np.array([o.multipliers for o in self.orbits])
        return save_compressed_npz(
            path,
            parameter=np.array(self.parameter),
            values=self.values,
            period=self.period,
            states=np.array([o.state for o in self.orbits]),
            multipliers=mult,
            stable=self.stable,
            dte_ptp_m=self.dte_ptp_m,
            poincare_dte_m=self.poincare_dte_m,
            special_kinds=np.array([sp.kind for sp in self.special_points], dtype="U24"),
            special_values=np.array([sp.parameter_value for sp in self.special_points]),
        )


class _Continuer:
    """The arclength machinery over scaled unknowns for one family, period and section."""

    def __init__(self, family, period, phase0, lam_scale, x_scale, tolerance, max_iterations):
        self.family = family
        self.period = period
        self.phase0 = phase0
        self.lam_scale = lam_scale
        self.x_scale = x_scale
        self.tol = tolerance
        self.max_iterations = max_iterations

    def unscale(self, y):
        return y[:N_STATE] * self.x_scale, y[N_STATE] * self.lam_scale

    def evaluate(self, y):
        """Residual (N,), its Jacobian (N, N+1) scaled, the tangent result and the model at ``y``."""
        x, lam = self.unscale(y)
        model, speed, torque = self.family(lam)
        steps = self.family.steps_per_period
        tan = tangent_map(model, x, speed, torque, self.period, self.phase0, steps)
        res = (tan.final_state - x) / self.x_scale
        d_lam = 1.0e-6 * self.lam_scale
        plus = self._plain(x, lam + d_lam)
        minus = self._plain(x, lam - d_lam)
        p_lam = (plus - minus) / (2.0 * d_lam) * self.lam_scale / self.x_scale
        jac = np.empty((N_STATE, N_STATE + 1))
        jac[:, :N_STATE] = tan.columns * self.x_scale[None, :] / self.x_scale[:, None] - np.eye(N_STATE)
        jac[:, N_STATE] = p_lam
        return res, jac, tan, model

    def _plain(self, x, lam):
        model, speed, torque = self.family(lam)
        r = model.integrate(
            x,
            speed,
            torque,
            n_periods=self.period,
            n_transient=0,
            phase0=self.phase0,
            steps_per_period=self.family.steps_per_period,
        )
        return r.final_state

    def correct(self, y_pred, t):
        """Newton on ``[P(x) - x; t . (y - y_pred)] = 0``: (y, jac, tan, model, iterations) or None."""
        y = y_pred.copy()
        for it in range(self.max_iterations + 1):
            try:
                res, jac, tan, model = self.evaluate(y)
            except Exception:  # a divergent trial: the caller shortens the step
                return None
            g = float(t @ (y - y_pred))
            if max(np.max(np.abs(res)), abs(g)) < self.tol:
                return y, jac, tan, model, it
            if it == self.max_iterations:
                return None
            big = np.vstack([jac, t[None, :]])
            y = y - np.linalg.solve(big, np.concatenate([res, [g]]))
        return None

    @staticmethod
    def tangent(jac, t_prev):
        big = np.vstack([jac, t_prev[None, :]])
        rhs = np.zeros(N_STATE + 1)
        rhs[-1] = 1.0
        z = np.linalg.solve(big, rhs)
        return z / np.linalg.norm(z)

    def orbit(self, y, tan, model, it):
        x, lam = self.unscale(y)
        _, speed, torque = self.family(lam)
        return orbit_from_tangent(model, x, tan, self.period, speed, torque, self.phase0, it, 0.0)


def _tests(orbit: PeriodicOrbit, t: np.ndarray) -> dict[str, float]:
    mu = orbit.multipliers
    pairs = mu[mu.imag > 1e-12]
    return {
        "fold": float(t[N_STATE]),
        "period_doubling": float(np.prod(mu + 1.0).real),
        "neimark_sacker": float(np.prod(np.abs(pairs) ** 2 - 1.0)) if pairs.size else 1.0,
        "contact_loss_grazing": orbit.contact_loss_margin_m,
        "back_contact_grazing": orbit.back_contact_margin_m,
    }


def _n_complex_unstable(orbit: PeriodicOrbit) -> int:
    mu = orbit.multipliers
    return int(np.sum((np.abs(mu) > 1.0) & (np.abs(mu.imag) > 1e-12)))


def _locate(c, kind, y_a, t_a, s_b, tau_a, tau_b, iterations=12):
    """Illinois iteration on the arclength s in (0, s_b) from point a for the zero of test ``kind``."""
    lo, hi, f_lo, f_hi = 0.0, s_b, tau_a, tau_b
    best = None
    side = 0
    for _ in range(iterations):
        s = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        out = c.correct(y_a + s * t_a, t_a)
        if out is None:
            return best
        y, jac, tan, model, it = out
        t = c.tangent(jac, t_a)
        orbit = c.orbit(y, tan, model, it)
        f = _tests(orbit, t)[kind]
        best = (y, orbit)
        if abs(s - lo) < 1e-10 * s_b or abs(hi - s) < 1e-10 * s_b or f == 0.0:
            break
        if (f > 0) == (f_lo > 0):
            lo, f_lo = s, f
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            hi, f_hi = s, f
            if side == 1:
                f_lo *= 0.5
            side = 1
    return best


def _run(c, y0, t0, bounds, step, min_step, max_step, max_points, detect, n_iter0):
    ys, orbits, iters, special = [], [], [], []
    out = c.correct(y0, t0)
    if out is None:
        raise ShootingError("the starting orbit does not solve the map (corrector failed at the first point)")
    y, jac, tan, model, it = out
    t = c.tangent(jac, t0)
    orbit = c.orbit(y, tan, model, n_iter0 + it)
    ys.append(y)
    orbits.append(orbit)
    iters.append(n_iter0 + it)
    tests = _tests(orbit, t)
    ds = step
    lo, hi = bounds
    end = "max_points"
    while len(ys) < max_points:
        out = c.correct(y + ds * t, t)
        if out is None:
            ds *= 0.5
            if ds < min_step:
                end = "step below min_step (the corrector failed)"
                break
            continue
        y_new, jac_new, tan_new, model_new, it = out
        t_new = c.tangent(jac_new, t)
        orbit_new = c.orbit(y_new, tan_new, model_new, it)
        tests_new = _tests(orbit_new, t_new)
        if detect:
            for kind in TEST_FUNCTIONS:
                a, b = tests[kind], tests_new[kind]
                if a * b < 0.0:
                    if kind == "neimark_sacker" and _n_complex_unstable(orbit) == _n_complex_unstable(
                        orbit_new
                    ):
                        continue
                    found = _locate(c, kind, y, t, ds, a, b)
                    if found is not None:
                        _, lam = c.unscale(found[0])
                        special.append(SpecialPoint(kind, float(lam), found[1], len(ys) - 1))
        y, t, orbit, tests = y_new, t_new, orbit_new, tests_new
        ys.append(y)
        orbits.append(orbit)
        iters.append(it)
        lam = c.unscale(y)[1]
        if not lo <= lam <= hi:
            end = "left the parameter range"
            break
        ds = min(ds * 1.5, max_step) if it <= 2 else (ds * 0.7 if it >= 5 else ds)
    values = np.array([c.unscale(v)[1] for v in ys])
    return values, orbits, np.array(iters), special, end


def _branch(parameter: str, period: int, run: tuple, t_start: float, settings: dict[str, Any]) -> OrbitBranch:
    """The :class:`OrbitBranch` of a finished :func:`_run` (its values, orbits, iterations, points, end)."""
    values, orbits, iters, special, end = run
    return OrbitBranch(
        parameter=parameter,
        values=values,
        period=period,
        orbits=orbits,
        special_points=special,
        newton_iterations=iters,
        seconds=time.perf_counter() - t_start,
        settings={**settings, "end": end},
    )


def continue_orbit(
    system: GearDynamics | SingleDofBacklash,
    parameter: str,
    start: float,
    stop: float,
    period: int = 1,
    initial_state: np.ndarray | None = None,
    speed_rpm: float | None = None,
    torque_nm: float | None = None,
    frequency_ratio: float | None = None,
    steps_per_period: int | None = None,
    phase0: float = 0.0,
    step: float = 0.01,
    max_step: float = 0.03,
    min_step: float = 1.0e-6,
    max_points: int = 2000,
    tolerance: float = 1.0e-9,
    max_iterations: int = 8,
    detect: bool = True,
) -> OrbitBranch:
    """Continue the nT orbit found at ``parameter = start`` towards ``stop`` by pseudo-arclength.

    :param system: a :class:`GearDynamics` or a :class:`SingleDofBacklash`.
    :param parameter: what varies (see :class:`OrbitFamily`); ``start``, ``stop``: the range; the branch
        ends when it leaves ``[min, max]`` of them, after ``max_points`` points or when the step falls below
        ``min_step``.
    :param period: n of the nT orbit.
    :param initial_state: a guess of the orbit's section state at ``start`` (None: shooting from the static
        state after a transient).
    :param speed_rpm, torque_nm, frequency_ratio: the fixed operating values (see :class:`OrbitFamily`).
    :param steps_per_period: RK4 steps per mesh period for the whole branch (None: see :class:`OrbitFamily`).
    :param phase0: mesh phase of the Poincare section (cycles).
    :param step: first arclength step, ``max_step``, ``min_step``: its bounds (scaled units: the parameter
        range is 1, the state in backlash units).
    :param tolerance: corrector tolerance (scaled residual).
    :param detect: locate folds, period doublings, Neimark-Sacker and grazing points.
    """
    a = check_finite("start", start)
    b = check_finite("stop", stop)
    if a == b:
        raise ValueError(f"start and stop must differ, got {a!r} twice")
    n = check_int_range("period", period, 1, 4096)
    check_positive("step", step)
    check_positive("max_step", max_step)
    check_positive("min_step", min_step)
    check_int_range("max_points", max_points, 2)
    low = min(a, b)
    family = OrbitFamily(
        system,
        parameter,
        speed_rpm=speed_rpm,
        torque_nm=torque_nm,
        frequency_ratio=frequency_ratio,
        steps_per_period=steps_per_period,
        speed_for_steps_rpm=low if parameter == "speed_rpm" else None,
    )
    t_start = time.perf_counter()
    model, speed, torque = family(a)
    orbit = find_periodic_orbit(
        model,
        speed,
        torque,
        period=n,
        initial_state=initial_state,
        phase0=phase0,
        steps_per_period=family.steps_per_period,
        tolerance=tolerance,
    )
    lam_scale = abs(b - a)
    c = _Continuer(family, n, phase0, lam_scale, state_scales(model, speed), tolerance, max_iterations)
    y0 = np.concatenate([orbit.state / c.x_scale, [a / lam_scale]])
    t0 = np.zeros(N_STATE + 1)
    t0[N_STATE] = 1.0 if b > a else -1.0
    # the first tangent from the augmented system oriented towards stop
    _, jac, _, _ = c.evaluate(y0)
    t0 = c.tangent(jac, t0)
    run = _run(
        c, y0, t0, (low, max(a, b)), step, min_step, max_step, max_points, detect, orbit.newton_iterations
    )
    settings = {
        "start": a,
        "stop": b,
        "steps_per_period": family.steps_per_period,
        "phase0": phase0,
        "speed_rpm": speed_rpm,
        "torque_nm": torque_nm,
        "frequency_ratio": frequency_ratio,
    }
    return _branch(parameter, n, run, t_start, settings)


def switch_branch(
    branch: OrbitBranch,
    point: SpecialPoint,
    system: GearDynamics | SingleDofBacklash,
    stop: float,
    step: float = 0.01,
    max_step: float = 0.03,
    max_points: int = 2000,
    tolerance: float = 1.0e-9,
    detect: bool = True,
    **fixed: float,
) -> OrbitBranch:
    """The 2nT branch born at a period doubling of ``branch``, continued towards ``stop``.

    The first predictor steps from the doubling point along the eigenvector of the multiplier nearest -1
    (parameter component 0); the corrector, orthogonal to it, lands on the period-doubled branch.
    :param fixed: the fixed operating values of the family (``speed_rpm``, ``torque_nm``,
        ``frequency_ratio``), as given to :func:`continue_orbit`.
    """
    if point.kind != "period_doubling":
        raise ValueError(f"switch_branch needs a period_doubling point, got a {point.kind!r} point")
    settings = branch.settings
    family = OrbitFamily(
        system,
        branch.parameter,
        steps_per_period=settings["steps_per_period"],
        **{k: v for k, v in fixed.items() if v is not None},
    )
    orbit = point.orbit
    mu, vec = np.linalg.eig(orbit.jacobian)
    k = int(np.argmin(np.abs(mu + 1.0)))
    model, speed, _ = family(point.parameter_value)
    x_scale = state_scales(model, speed)
    v = np.real(vec[:, k]) / x_scale
    v /= np.linalg.norm(v)
    n = 2 * branch.period
    lam_scale = abs(stop - point.parameter_value)
    c = _Continuer(family, n, settings["phase0"], lam_scale, x_scale, tolerance, 8)
    y_pd = np.concatenate([orbit.state / x_scale, [point.parameter_value / lam_scale]])
    t0 = np.concatenate([v, [0.0]])
    t_start = time.perf_counter()
    # the first point: off the nT branch along v, corrected orthogonally to v
    first = c.correct(y_pd + step * t0, t0)
    if first is None:
        raise ShootingError("no period-doubled orbit found next to the period-doubling point")
    y1, jac, _, _, _ = first
    # orient the tangent away from the doubling point
    t1 = c.tangent(jac, t0)
    lo, hi = sorted((point.parameter_value, stop))
    span = hi - lo
    run = _run(c, y1, t1, (lo - 0.05 * span, hi + 0.05 * span), step, 1e-6, max_step, max_points, detect, 0)
    return _branch(branch.parameter, n, run, t_start, {**settings, "switched_from": point.parameter_value})
