"""The gear window of one control interval: breakpoints, the integration job, the motion indicators.

A 1 s control interval holds thousands of mesh periods; the environment integrates a short window instead
(:class:`WindowSettings`): ``n_transient`` mesh periods, over the first ``ramp_share`` of which the pinion
speed and torque ramp from the previous interval's end to this interval's end, then ``n_record`` recorded
periods at the end point.  The recorded periods stand for the interval (quasi-steady assumption,
``docs/environment.md``).  Below ``min_mesh_speed_rpm`` the mesh is quasi-static: the window is the loaded
static transmission error over the excitation's span (:func:`quasi_static_window`).

The window is prepared as a :class:`ecvt_gym.dynamics.StretchJob` by :func:`prepare_window` (through the
one front door, :meth:`GearDynamics.job`, with the settling rule of :attr:`WindowSettings.settling`), run
(alone or batched with other environments' windows, then its settling chunks),
and read back into a :class:`GearWindow` by :func:`read_window`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from ecvt_gym._validation import check_int_range, check_range
from ecvt_gym.dynamics import GearDynamics, Settling, StretchJob
from ecvt_gym.dynamics._layout import S_X
from ecvt_gym.dynamics.model import MAX_SPEED_RPM
from ecvt_gym.envs import indicators
from ecvt_gym.envs._window_kernel import ramp_breakpoints

__all__ = [
    "WindowSettings",
    "GearWindow",
    "prepare_window",
    "read_window",
    "quasi_static_window",
    "N_QUASI_STATIC_PHASES",
    "MIN_STEPS_PER_PERIOD",
    "loaded_te_floor",
    "quasi_static_phases",
    "MAX_QUASI_STATIC_PHASES",
]

#: Fewest RK4 steps per mesh period the environment uses (the step count follows the fastest mode otherwise).
MIN_STEPS_PER_PERIOD = 16

#: Mesh phases per mesh cycle at which the quasi-static (low-speed) transmission error is evaluated, over the
#: excitation's span (:func:`quasi_static_phases`).
N_QUASI_STATIC_PHASES = 16
#: At most this many phases over a long span (the hunting period of two gears with errors).
MAX_QUASI_STATIC_PHASES = 1024


@dataclass(frozen=True)
class WindowSettings:
    """How each control interval's gear window is integrated (the environment's keywords of that name).

    :param n_transient: mesh periods of ramp and settling (0 .. 10 000).
    :param n_record: recorded mesh periods (1 .. 10 000; >= the classifier's 8 with ``classify``).
    :param ramp_share: share of the transient over which speed and torque ramp, (0, 1].
    :param steps_per_fastest_mode: RK4 steps per period of the fastest linearised mode, [3, 1000].
    :param steps_per_period: fixed RK4 steps per mesh period (4 .. 100 000), overriding the line above.
    :param min_mesh_speed_rpm: below this pinion speed the mesh is quasi-static, [1, 20 000] rpm.
    :param classify: aperiodicity indicator from the motion classifier.
    :param max_period: largest period the per-step classifier looks for (1 .. 64).
    :param lyapunov: largest Lyapunov exponent each window (about twice the cost).
    :param settle_max_periods: adaptive settling: while the recorded Poincare sequence has not settled on a
        period of at most ``max_period`` (:attr:`settling`, the rule of :class:`ecvt_gym.dynamics.Settling`
        with the indicators' return tolerance), integrate ``n_record`` more periods at the interval's end
        point, carrying state and phase, and record those instead, until the window would exceed this many
        periods (0 .. 10 000, default 100; at or below ``n_transient + n_record``, or without ``classify``:
        the fixed window).
    """

    n_transient: int = 10
    n_record: int = 10
    ramp_share: float = 0.5
    steps_per_fastest_mode: float = 8.0
    steps_per_period: int | None = None
    min_mesh_speed_rpm: float = 1000.0
    classify: bool = True
    max_period: int = 3
    lyapunov: bool = False
    settle_max_periods: int = 100

    def __post_init__(self) -> None:
        checked = {
            "n_transient": check_int_range("n_transient", self.n_transient, 0, 10_000),
            "n_record": check_int_range("n_record", self.n_record, 1, 10_000),
            "ramp_share": check_range("ramp_share", self.ramp_share, 0.0, 1.0, low_inclusive=False),
            "steps_per_fastest_mode": check_range(
                "steps_per_fastest_mode", self.steps_per_fastest_mode, 3.0, 1000.0
            ),
            "steps_per_period": None
            if self.steps_per_period is None
            else check_int_range("steps_per_period", self.steps_per_period, 4, 100_000),
            "min_mesh_speed_rpm": check_range(
                "min_mesh_speed_rpm", self.min_mesh_speed_rpm, 1.0, 20000.0, "rpm"
            ),
            "max_period": check_int_range("max_period", self.max_period, 1, 64),
            "settle_max_periods": check_int_range("settle_max_periods", self.settle_max_periods, 0, 10_000),
        }
        for name in ("classify", "lyapunov"):
            value = getattr(self, name)
            if not isinstance(value, (bool, np.bool_)):
                raise TypeError(f"{name} must be a bool, got {value!r}")
            checked[name] = bool(value)
        if checked["classify"] and checked["n_record"] < indicators.MIN_POINTS:
            raise ValueError(
                f"n_record must be >= {indicators.MIN_POINTS} when classify=True (the classifier needs that "
                f"many Poincare points), got {checked['n_record']}"
            )
        for name, value in checked.items():
            object.__setattr__(self, name, value)
        object.__setattr__(
            self,
            "_settling",
            Settling(max_periods=self.settle_max_periods if self.classify else 0, max_period=self.max_period),
        )

    @property
    def settling(self) -> Settling:
        """The window's settling rule (no chunk without ``classify``), with the rule's defaults, which the
        indicators share: a 2 % return tolerance of the DTE peak-to-peak, every sub-sequence of the period
        within 1 % of it."""
        return self._settling

    def steps_for(self, dynamics: GearDynamics, min_speed_rpm: float) -> int:
        """RK4 steps per mesh period: fixed, or ``max(16, ceil(steps_per_fastest_mode f_max / f_mesh))``."""
        if self.steps_per_period is not None:
            return self.steps_per_period
        f_mesh = dynamics.mesh_frequency_hz(min_speed_rpm)
        return int(
            max(
                MIN_STEPS_PER_PERIOD,
                math.ceil(self.steps_per_fastest_mode * dynamics.fastest_mode_hz / f_mesh),
            )
        )


@dataclass
class GearWindow:
    """What one gear window gave: the indicators, the carried state, and the trace for the dashboard.

    ``phase`` is the mesh phase at the window's end (cycles, modulo ``GearDynamics.excitation_span``: its
    integer part is the tooth index); DTE statistics in m over the recorded periods (or over the quasi-static
    phases); ``contact_deflection_mean_m`` the flanks' mean elastic approach along the tooth normal (the
    mesh's own deflection, no backlash datum, signed: < 0 on the coast flank); ``dynamic_factor`` the peak
    over the static mesh force (1 in a quasi-static window; 0 where the static force is 0 and the factor
    undefined: a finite number for the info dict); ``lyapunov_per_period`` is 0 when not computed; ``trace_*``
    only when a trace was asked for.
    """

    integrated: bool
    failure: bool
    state: np.ndarray
    phase: float
    dte_mean_m: float
    dte_ac_rms_m: float
    dte_ptp_m: float
    dte_min_m: float
    dte_max_m: float
    poincare_spread: float
    motion_code: int
    aperiodic: float
    contact_loss_share: float
    lyapunov_per_period: float
    contact_deflection_mean_m: float = 0.0
    dynamic_factor: float = 0.0
    steps_per_period: int = 0
    n_periods: int = 0
    poincare_dte_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    trace_time_s: np.ndarray | None = None
    trace_dte_m: np.ndarray | None = None
    failure_message: str = ""


def quasi_static_window(
    dynamics: GearDynamics,
    torque_nm: float,
    speed_rpm: float,
    phase: float,
    failure: bool = False,
    message: str = "",
) -> GearWindow:
    """Quasi-static mesh (below ``min_mesh_speed_rpm``, or after a failure): the loaded static TE.

    While the pinion turns (``speed_rpm > 0``) under load (``torque_nm != 0``), the DTE is the static
    deflection under ``torque_nm`` with the mesh stiffness and the STE at each of
    :func:`quasi_static_phases` (the loaded transmission error, which the slowly
    turning pair traces at mesh frequency); its mean, rms about the mean and range are the window's
    statistics.  At standstill or without load nothing fluctuates.  No chaos in either case (motion "1T").
    The torque is clipped into the model's range here only for a failure window (the episode ends with it).
    """
    if failure:
        torque_nm = min(max(torque_nm, -dynamics.max_torque_nm), dynamics.max_torque_nm)
    state = dynamics.static_state(torque_nm)
    # the static mesh force over the phase-mean stiffness: the flanks' approach (0 without load)
    deflection = dynamics.static_contact_deflection_m(torque_nm)
    if speed_rpm > 0.0 and torque_nm != 0.0:
        xs = dynamics.quasi_static_dte_m(torque_nm, quasi_static_phases(dynamics)).tolist()
        mean = math.fsum(xs) / len(xs)
        ac = math.sqrt(math.fsum((x - mean) ** 2 for x in xs) / len(xs))
        lo, hi = min(xs), max(xs)
    else:
        mean, ac = float(state[S_X]), 0.0
        lo = hi = mean
    return GearWindow(
        integrated=False,
        failure=failure,
        state=state,
        phase=phase,
        dte_mean_m=mean,
        dte_ac_rms_m=ac,
        dte_ptp_m=hi - lo,
        dte_min_m=lo,
        dte_max_m=hi,
        poincare_spread=0.0,
        motion_code=1,
        aperiodic=0.0,
        contact_loss_share=0.0,
        lyapunov_per_period=0.0,
        contact_deflection_mean_m=deflection,
        dynamic_factor=1.0 if torque_nm != 0.0 else 0.0,
        failure_message=message,
    )


#: Signed pinion torques (N m, as shares of the model's largest torque) of the loaded-TE floor table
_FLOOR_TORQUE_SHARES = np.concatenate((-np.geomspace(1.0, 1e-3, 24), [0.0], np.geomspace(1e-3, 1.0, 24)))


def loaded_te_floor(dynamics: GearDynamics) -> tuple[np.ndarray, np.ndarray]:
    """``(torque_nm, ac_rms_m)``: the alternating rms of the quasi-static loaded transmission error against
    signed pinion torque, on a grid of 49 torques (interpolate with ``np.interp``).

    The loaded TE is what a slowly turning pair traces under a torque (static deflection with the TVMS and the
    STE over the excitation's span, :func:`quasi_static_phases`): the part of the DTE no ratio schedule can
    avoid at that torque.  The NVH cost is charged on the dynamic DTE above it.
    """
    torques = _FLOOR_TORQUE_SHARES * dynamics.max_torque_nm
    phases = quasi_static_phases(dynamics)
    ac = np.array(
        [float(dynamics.quasi_static_dte_m(float(t), phases).std()) if t != 0.0 else 0.0 for t in torques]
    )
    return torques, ac


def window_breakpoints(
    settings: WindowSettings, ramp_speed_rpm: np.ndarray, ramp_torque_nm: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Pinion speed/torque breakpoints of the window, uniform in mesh phase over the whole stretch.

    The ramp (uniform in time over the control interval, speeds held at ``min_mesh_speed_rpm`` or above) is
    compressed onto the first ``ramp_share * n_transient`` mesh periods with enough breakpoints per period to
    resolve it; the rest of the window holds the end values.  A constant ramp gives one breakpoint.
    """
    n_ramp = int(round(settings.ramp_share * settings.n_transient))
    m = ramp_speed_rpm.size
    if n_ramp == 0:
        return np.array([max(float(ramp_speed_rpm[-1]), settings.min_mesh_speed_rpm)]), ramp_torque_nm[
            -1:
        ].copy()
    per = max(1, math.ceil((m - 1) / n_ramp))  # breakpoints per mesh period: resolve the ramp's own points
    n_out = (settings.n_transient + settings.n_record) * per + 1
    speed, torque = np.empty(n_out), np.empty(n_out)
    if ramp_breakpoints(
        ramp_speed_rpm, ramp_torque_nm, settings.min_mesh_speed_rpm, n_ramp, per, speed, torque
    ):
        return speed[:1], torque[:1]
    return speed, torque


@dataclass
class WindowPlan:
    """A window ready to integrate: its job (None when quasi-static), or the quasi-static result."""

    job: StretchJob | None
    quasi_static: GearWindow | None
    end_speed_rpm: float
    end_torque_nm: float
    keep_trace: bool = False


def prepare_window(
    dynamics: GearDynamics,
    settings: WindowSettings,
    previous: GearWindow,
    speed_rpm: np.ndarray,
    torque_nm: np.ndarray,
    keep_trace: bool,
) -> WindowPlan:
    """The window of an interval from its ramp (the previous end point first, then the interval's ramp).

    :param previous: the last window (its state and phase are carried; a quasi-static one restarts the gear
        from static equilibrium at the window's first torque).
    :param speed_rpm: pinion speed along the ramp (rpm).
    :param torque_nm: pinion torque along the ramp (N m).
    :param keep_trace: keep the DTE trace of the recorded periods (for the dashboard).
    """
    end_speed, end_torque = float(speed_rpm[-1]), float(torque_nm[-1])
    if end_speed < settings.min_mesh_speed_rpm:
        return WindowPlan(
            None, quasi_static_window(dynamics, end_torque, end_speed, previous.phase), end_speed, end_torque
        )
    speed_bp, torque_bp = window_breakpoints(settings, speed_rpm, torque_nm)
    speeds, torques = speed_bp.tolist(), torque_bp.tolist()  # tens of breakpoints: plain floats are cheaper
    max_speed, max_abs_torque = max(speeds), max(max(torques), -min(torques))
    if max_speed > MAX_SPEED_RPM or max_abs_torque > dynamics.max_torque_nm:
        message = (
            f"the gear pair left the model's range (pinion speed up to {max_speed:.6g} rpm, limit "
            f"{MAX_SPEED_RPM:g}; |torque| up to {max_abs_torque:.6g} N m, limit "
            f"{dynamics.max_torque_nm:g}): the episode ends"
        )
        window = quasi_static_window(dynamics, end_torque, 0.0, 0.0, failure=True, message=message)
        return WindowPlan(None, window, end_speed, end_torque)
    state0 = previous.state if previous.integrated else dynamics.static_state(torques[0])
    job = dynamics.job(
        state0,
        speed_rpm=speed_bp,
        torque_nm=torque_bp,
        n_periods=settings.n_record,
        n_transient=settings.n_transient,
        phase0=previous.phase,
        trajectory_every=1 if keep_trace else 0,
        lyapunov=settings.lyapunov,
        steps_per_period=settings.steps_for(dynamics, min(speeds)),
        settle=settings.settling,
    )
    return WindowPlan(job, None, end_speed, end_torque, keep_trace)


def read_window(dynamics: GearDynamics, settings: WindowSettings, plan: WindowPlan) -> GearWindow:
    """The :class:`GearWindow` of a prepared window (its job, settling chunks included, run first if it has
    not run).

    The indicators are those of the last recorded chunk, read on its section relative to the forcing's
    pattern (``StretchJob.section_dte``: each tooth pair's loaded static TE with tooth errors, the samples
    themselves with identical teeth).  A numerical failure is returned (a quasi-static window flagged
    ``failure`` with the error's message), not raised: the environment ends the episode with the failure
    penalty.
    """
    if plan.job is None:
        return plan.quasi_static
    job = plan.job.run()
    if not job.ok:
        message = str(_error_of(job))
        return quasi_static_window(
            dynamics, plan.end_torque_nm, plan.end_speed_rpm, 0.0, failure=True, message=message
        )
    section, section_ptp = job.section_dte()
    res = job.result()
    pdte, ptp = res.poincare_dte_m, res.dte_ptp_m
    code = indicators.motion_code(section, section_ptp, settings.max_period, None) if settings.classify else 1
    lyap = 0.0
    if settings.lyapunov and math.isfinite(res.lyapunov_per_s):
        lyap = res.lyapunov_per_s / dynamics.mesh_frequency_hz(plan.end_speed_rpm)
    if settings.classify and settings.lyapunov and code < 1:
        code = indicators.motion_code(section, section_ptp, settings.max_period, lyap)
    ac = min(res.dte_rms_m, 0.5 * ptp)
    aper = indicators.aperiodicity(code, settings.max_period) if settings.classify else 0.0
    trace_t = trace_x = None
    if res.trajectory is not None:
        trace_t = res.trajectory_time_s.copy()
        trace_x = res.trajectory[:, S_X].copy()
    return GearWindow(
        integrated=True,
        failure=False,
        state=res.final_state,
        phase=res.final_phase % dynamics.excitation_span,
        dte_mean_m=res.dte_mean_m,
        dte_ac_rms_m=ac,
        dte_ptp_m=ptp,
        dte_min_m=res.dte_min_m,
        dte_max_m=res.dte_max_m,
        poincare_spread=indicators.poincare_spread(section, ptp),
        motion_code=code,
        aperiodic=aper,
        contact_loss_share=res.contact_loss_share,
        lyapunov_per_period=lyap,
        contact_deflection_mean_m=res.contact_deflection_mean_m,
        dynamic_factor=res.dynamic_factor if math.isfinite(res.dynamic_factor) else 0.0,
        steps_per_period=res.steps_per_period,
        n_periods=job.n_periods_integrated,
        poincare_dte_m=pdte,
        trace_time_s=trace_t,
        trace_dte_m=trace_x,
    )


def quasi_static_phases(dynamics: GearDynamics) -> np.ndarray:
    """The mesh phases (cycles) of the quasi-static transmission error: :data:`N_QUASI_STATIC_PHASES` per mesh
    cycle over the model's whole ``excitation_span`` (every tooth pair's cycle: with run-out the loaded TE
    holds the once-per-revolution order), spread uniformly over it and at most :data:`MAX_QUASI_STATIC_PHASES`
    (then each falls at another point of its mesh cycle)."""
    return _phases_over(dynamics.excitation_span)


@functools.lru_cache(maxsize=64)
def _phases_over(span: int) -> np.ndarray:
    """:func:`quasi_static_phases` for an excitation span (mesh cycles), read-only and shared."""
    n = int(min(N_QUASI_STATIC_PHASES * span, MAX_QUASI_STATIC_PHASES))
    phases = np.arange(n) * (span / n)
    phases.flags.writeable = False
    return phases


def _error_of(job: StretchJob) -> Exception:
    try:
        job.result()
    except Exception as exc:  # noqa: BLE001 - the IntegrationError of the failed job, as a message
        return exc
    return RuntimeError("the gear window failed")  # pragma: no cover (result() raises for a failed job)
