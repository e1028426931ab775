"""``ECVTGear-v0``: choose the ECVT speed ratio along a drive cycle, paying for gear vibration and loss."""

from __future__ import annotations

import math
from collections.abc import Generator
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from ecvt_gym._validation import check_choice, check_finite_array, check_int_range, check_range
from ecvt_gym.analysis.classify import code_to_label
from ecvt_gym.drivetrain import _kernels as _dk
from ecvt_gym.envs import _kernels as _ek
from ecvt_gym.envs import _parts, indicators
from ecvt_gym.envs.observation import observation_bounds, observation_names
from ecvt_gym.envs.reward import COST_TERMS, GearReward, RewardWeights
from ecvt_gym.envs.window_jobs import WindowJob

__all__ = [
    "ECVTGearEnv",
    "WindowJob",
    "ACTION_TYPES",
    "ENERGY_KEYS",
    "MIN_STEPS_PER_PERIOD",
    "N_QUASI_STATIC_PHASES",
]

#: The two action conventions: a box [-1, 1] mapped onto the variator range, or the physical ratio.
ACTION_TYPES = ("normalized", "ratio")

#: Energy flows of one interval (J) reported in ``info["energy_<key>_j"]`` and summed in ``energy_totals``:
#: ``electrical = wheel + driveline_loss + motor_loss`` at every instant; the wheel demand is met by
#: ``wheel + friction_brake`` (braking, friction_brake counted negative) ``+ unmet`` (traction deficit).
ENERGY_KEYS = ("electrical", "wheel", "driveline_loss", "motor_loss", "friction_brake", "unmet")

#: Fewest RK4 steps per mesh period the environment uses (the step count follows the fastest mode otherwise).
MIN_STEPS_PER_PERIOD = 16

#: Mesh phases at which the quasi-static (low-speed) transmission error is evaluated.
N_QUASI_STATIC_PHASES = 16
_QS_PHASES = tuple(k / N_QUASI_STATIC_PHASES for k in range(N_QUASI_STATIC_PHASES))

#: Traction energy deficit (J per interval) below which an interval counts as met (rounding of the chain).
UNMET_TOLERANCE_J = 1e-3

_RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
_RAD_S_TO_RPM = 30.0 / math.pi  # the drivetrain's own conversion (its rpm columns), kept bit for bit

# energy flow -> entry of the drivetrain kernel's energy vector
_ENERGY_INDEX = (
    ("electrical", _dk.E_ELECTRICAL),
    ("wheel", _dk.E_WHEEL),
    ("driveline_loss", _dk.E_DRIVELINE_LOSS),
    ("motor_loss", _dk.E_MOTOR_LOSS),
    ("friction_brake", _dk.E_FRICTION_BRAKE),
    ("unmet", _dk.E_UNMET),
)

# info keys, formatted once
_REWARD_INFO_KEY = {k: f"reward_{k}" for k in COST_TERMS}
_ENERGY_INFO_KEYS = tuple((k, f"energy_{k}_j") for k in ENERGY_KEYS)

# what a gear window hands back (the fields of StretchResult the environment reads)
_WINDOW_FIELDS = (
    "final_phase",
    "dte_mean_m",
    "dte_rms_m",
    "dte_min_m",
    "dte_max_m",
    "contact_loss_share",
    "lyapunov_per_s",
    "trajectory_time_s",
    "trajectory",
)


# the gear-dynamics modules the step reads, bound once by the first environment built (the package is imported
# lazily, for the start-up time; a function-level import on every step costs about a microsecond each)
_gear_model: Any = None
_layout: Any = None


def _bind_dynamics_modules() -> None:
    global _gear_model, _layout
    if _layout is None:
        from ecvt_gym.dynamics import _layout as layout
        from ecvt_gym.dynamics import model as gear_model

        _gear_model, _layout = gear_model, layout


# ------------------------------------------------------------------------------------------------------------
# plain records passed between the parts of one step
# ------------------------------------------------------------------------------------------------------------
def _run_to_end(steps: Generator) -> Any:
    """Drive a simulation generator of the env: run the job it yields (if any) and return its result."""
    try:
        job = next(steps)
    except StopIteration as done:
        return done.value
    job.run()
    try:
        steps.send(None)
    except StopIteration as done:
        return done.value
    raise RuntimeError("the gear window yielded more than one job")  # pragma: no cover


class _Point(NamedTuple):
    """The motor (pinion) operating point at the end of an interval: what the observation reads.

    A named tuple (immutable like the frozen dataclass it was, a fifth of its construction cost per step).
    """

    motor_speed_rad_s: float
    motor_torque_nm: float
    motor_loss_w: float
    torque_limit_nm: float  # envelope torque at this speed in the direction of the torque (>= 0)


@dataclass
class _GearOutcome:
    """What one gear window gave: the indicators, the carried state, and the trace for the dashboard."""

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
    lyapunov_per_period: float  # 0 when not computed
    steps_per_period: int = 0
    poincare_dte_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    trace_time_s: np.ndarray | None = None
    trace_dte_m: np.ndarray | None = None
    failure_message: str = ""


class ECVTGearEnv(gym.Env, EzPickle):
    r"""Pick the speed ratio of an electric CVT along a drive cycle; the gear pair behind the motor vibrates.

    ## Description

    Drivetrain: *traction motor -> helical gear pair (pinion on the motor shaft) -> variator (speed ratio, the
    action) -> final drive -> wheels*.  A drive cycle (1 Hz speed trace) and the vehicle's road load give the
    wheel speed and torque demanded in every 1 s control interval (the reference).  The ratio sets the motor
    speed and torque, hence the motor loss and the speed and torque of the gear pair.  Each step integrates
    the 6-DOF backlash model of the pair (torque-dependent TVMS, RK4) over a window of mesh periods in one
    compiled call, giving the dynamic transmission error (DTE) and indicators of non-periodic (rattling,
    chaotic) motion. The agent trades motor efficiency against NVH without leaving the demand unmet or
    shifting harshly.

    **Quasi-steady gear window.**  A 1 s interval holds thousands of mesh periods (1700-6700 at 4000-16000
    rpm); integrating them all would cost seconds per step.  Each step integrates instead ``n_transient`` mesh
    periods, over the first ``ramp_share`` of which the pinion speed and torque ramp from the previous
    interval's end to this interval's end (the variator moving at its rate limit, the vehicle accelerating),
    then ``n_record`` recorded periods at the interval's end point.  The recorded window stands for the whole
    interval: the motion is assumed to settle on the same attractor within the interval.  The gear state and
    the mesh phase carry over from window to window.  Defaults: 10 + 10 periods, RK4 steps per mesh period
    ``max(16, ceil(8 f_fastest / f_mesh))``.  ``docs/environment.md`` has the cost and the limits.

    **Low speed.**  Below ``min_mesh_speed_rpm`` (1000 rpm: mesh frequency 417 Hz, a fifth of the first mode)
    the mesh is quasi-static: the DTE is the loaded static transmission error over a mesh cycle (static
    deflection with the TVMS and STE at 16 phases), no chaos is charged, and the gear restarts from static
    equilibrium when the speed rises again.  At standstill or zero torque nothing fluctuates.

    **Energy.**  Every power flow of an interval is integrated (trapezoid rule over ``ramp_points`` instants)
    along the interval's ramp: ``electrical = wheel + driveline loss + motor loss`` at every instant, the
    wheel demand met by ``wheel + friction brakes + unmet``.  Totals in ``energy_totals`` (J).

    ## Action Space

    ``Box(-1, 1, (1,), float32)`` (``action_type="normalized"``, default), mapped affinely onto the variator:

    | index | meaning | unit | min | max |
    |---|---|---|---|---|
    | 0 | commanded ratio, ``ratio_min + (a + 1) / 2 (ratio_max - ratio_min)`` | - | -1 | 1 |

    :meth:`action_to_ratio` and :meth:`ratio_to_action` convert both ways.  ``action_type="ratio"`` makes the
    box ``[ratio_min, ratio_max]`` in physical units.  The engaged ratio follows the command at most at the
    variator's rate limit.  **Bad actions:** a finite action outside the box is clipped into it and counted
    (``info["action_clipped"]``, ``info["n_action_clipped"]``); a NaN or infinite action, or one of the wrong
    shape, raises ``ValueError`` naming the action (an agent bug, which a guessed ratio would hide).

    ## Observation Space

    One flat ``Box(float32)`` of ``18 + 2 * preview_s`` entries (24 with ``preview_s=3``), each a physical
    quantity over a fixed drivetrain scale, clipped into its bounds (table in ``docs/environment.md``, or
    :func:`ecvt_gym.envs.observation_table`): wheel speed and torque demand now and ``preview_s`` seconds
    ahead; ratio and ratio rate; motor speed, torque, torque utilisation and loss; DTE mean, alternating rms
    and peak-to-peak; Poincare spread, aperiodicity, contact-loss share, Lyapunov exponent; unmet share;
    whether the gear was integrated; cycle progress.  ``observation_names`` lists the entries.

    ## Rewards

    ``r = -sum_i w_i c_i`` over the terms of :mod:`ecvt_gym.envs.reward`: alternating DTE rms (um), Poincare
    spread, aperiodicity, contact-loss share, Lyapunov exponent (optional), motor loss (kW), unmet traction
    power (kW), ratio jerk (1/s^2), numerical failure.  ``info`` holds each cost under its name in its unit
    and its signed contribution under ``"reward_" + name``.

    ## Starting State

    The cycle start, or with ``segment_s`` a start second drawn uniformly by ``self.np_random``
    (``reset(options={"start_s": k})`` fixes it; without ``segment_s`` the episode then runs from ``k`` to the
    cycle's end; ``options={"ratio": r}`` sets the ratio); ratio ``initial_ratio``
    (default: mid-range), zero ratio rate, the gear at static equilibrium under the first motor torque, mesh
    phase 0.

    ## Episode End

    *Terminated* after the last interval of the cycle (segment), or when the gear integration fails
    numerically (``info["numerical_failure"] = True``, a finite observation, the failure penalty). *Truncated*
    only by the ``TimeLimit`` wrapper (``max_episode_steps``, 3600 by default).

    ## Arguments

    | keyword | default | meaning |
    |---|---|---|
    | ``cycle`` | ``"wltc3b"`` | cycle name, ``DriveCycle``, or a list of them (one drawn per episode) |
    | ``vehicle`` | ``None`` | ``VehicleParameters`` or dict of its fields (or a ready ``Drivetrain``) |
    | ``motor`` | ``None`` | ``TractionMotor`` or dict of its fields |
    | ``variator`` | ``None`` | ``Variator`` or dict of its fields (range, rate limit, efficiency) |
    | ``driveline`` | ``None`` | ``DrivelineParameters`` or dict (pair and final-drive ratio, efficiencies) |
    | ``gear`` | ``None`` | ``HelicalGearPair`` or dict of its fields |
    | ``dynamics`` | ``None`` | ``DynamicParameters`` or dict of its fields |
    | ``mesh_stiffness`` | ``None`` | ``None``: the gear's TVMS table; a float: constant stiffness, N/m |
    | ``reward_weights`` | ``None`` | ``RewardWeights`` or dict of some of its fields |
    | ``action_type`` | ``"normalized"`` | ``"normalized"`` (box [-1, 1]) or ``"ratio"`` (physical ratio) |
    | ``segment_s`` | ``None`` | episode length (s) at a random start; ``None``: the whole cycle |
    | ``preview_s`` | ``3`` | seconds of demand preview in the observation (0 .. 30) |
    | ``n_transient`` | ``10`` | mesh periods of ramp and settling in each gear window |
    | ``n_record`` | ``10`` | recorded mesh periods in each gear window (>= 8 with ``classify``) |
    | ``ramp_share`` | ``0.5`` | share of the transient over which speed and torque ramp |
    | ``ramp_points`` | ``9`` | instants of the interval ramp (energy integral, gear breakpoints) |
    | ``steps_per_fastest_mode`` | ``8`` | RK4 steps per period of the fastest linearised mode |
    | ``steps_per_period`` | ``None`` | fixed RK4 steps per mesh period (overrides the line above) |
    | ``min_mesh_speed_rpm`` | ``1000`` | below this pinion speed the mesh is quasi-static |
    | ``classify`` | ``True`` | aperiodicity indicator from ``classify_motion`` |
    | ``max_period`` | ``3`` | largest period the per-step classifier looks for |
    | ``lyapunov`` | ``False`` | largest Lyapunov exponent each step (about twice the cost) |
    | ``initial_ratio`` | ``None`` | ratio at reset; ``None``: the middle of the range |
    | ``render_mode`` | ``None`` | ``"rgb_array"`` (dashboard image) or ``"human"`` (window) |

    ## Attributes and helpers for baselines

    ``drivetrain`` (``operating_point(w_wheel, T_wheel, ratio)``), ``motor``, ``variator``, ``vehicle``,
    ``dynamics`` (the ``GearDynamics``), ``ratio`` / ``current_ratio`` (engaged ratio), ``demand`` (the
    ``WheelDemand``), ``cycle``, :meth:`action_to_ratio`, :meth:`ratio_to_action`,
    :meth:`current_wheel_demand` (wheel speed rad/s and torque N m of the coming interval),
    :meth:`lookahead_rewards` (the next step's reward for candidate ratios, through the gear core, leaving
    state and random generator untouched), ``energy_totals`` (J), ``history`` (per-step lists).

    ## Version History

    * v0: first version.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 4}

    def __init__(
        self,
        cycle: Any = "wltc3b",
        vehicle: Any = None,
        motor: Any = None,
        variator: Any = None,
        driveline: Any = None,
        gear: Any = None,
        dynamics: Any = None,
        mesh_stiffness: float | None = None,
        reward_weights: RewardWeights | dict[str, float] | None = None,
        action_type: str = "normalized",
        segment_s: int | None = None,
        preview_s: int = 3,
        n_transient: int = 10,
        n_record: int = 10,
        ramp_share: float = 0.5,
        ramp_points: int = 9,
        steps_per_fastest_mode: float = 8.0,
        steps_per_period: int | None = None,
        min_mesh_speed_rpm: float = 1000.0,
        classify: bool = True,
        max_period: int = 3,
        lyapunov: bool = False,
        initial_ratio: float | None = None,
        render_mode: str | None = None,
    ) -> None:
        EzPickle.__init__(
            self,
            cycle=cycle,
            vehicle=vehicle,
            motor=motor,
            variator=variator,
            driveline=driveline,
            gear=gear,
            dynamics=dynamics,
            mesh_stiffness=mesh_stiffness,
            reward_weights=reward_weights,
            action_type=action_type,
            segment_s=segment_s,
            preview_s=preview_s,
            n_transient=n_transient,
            n_record=n_record,
            ramp_share=ramp_share,
            ramp_points=ramp_points,
            steps_per_fastest_mode=steps_per_fastest_mode,
            steps_per_period=steps_per_period,
            min_mesh_speed_rpm=min_mesh_speed_rpm,
            classify=classify,
            max_period=max_period,
            lyapunov=lyapunov,
            initial_ratio=initial_ratio,
            render_mode=render_mode,
        )
        # ---- validation of the plain options (before anything is built) ----
        if render_mode is not None:
            check_choice("render_mode", render_mode, self.metadata["render_modes"])
        self.render_mode = render_mode
        self.action_type = str(check_choice("action_type", action_type, ACTION_TYPES))
        self.preview_s = check_int_range("preview_s", preview_s, 0, 30)
        self.n_transient = check_int_range("n_transient", n_transient, 0, 10_000)
        self.n_record = check_int_range("n_record", n_record, 1, 10_000)
        self.ramp_share = check_range("ramp_share", ramp_share, 0.0, 1.0, low_inclusive=False)
        self.ramp_points = check_int_range("ramp_points", ramp_points, 2, 1000)
        self.steps_per_fastest_mode = check_range(
            "steps_per_fastest_mode", steps_per_fastest_mode, 3.0, 1000.0
        )
        self.steps_per_period = (
            None
            if steps_per_period is None
            else check_int_range("steps_per_period", steps_per_period, 4, 100_000)
        )
        self.min_mesh_speed_rpm = check_range("min_mesh_speed_rpm", min_mesh_speed_rpm, 1.0, 20000.0, "rpm")
        if not isinstance(classify, (bool, np.bool_)):
            raise TypeError(f"classify must be a bool, got {classify!r}")
        self.classify = bool(classify)
        self.max_period = check_int_range("max_period", max_period, 1, 64)
        if self.classify and self.n_record < indicators.MIN_POINTS:
            raise ValueError(
                f"n_record must be >= {indicators.MIN_POINTS} when classify=True (the classifier needs that "
                f"many Poincare points), got {self.n_record}"
            )
        if not isinstance(lyapunov, (bool, np.bool_)):
            raise TypeError(f"lyapunov must be a bool, got {lyapunov!r}")
        self.lyapunov = bool(lyapunov)
        self.segment_s = None if segment_s is None else check_int_range("segment_s", segment_s, 1, 10**7)

        # ---- the parts: reference (cycle), drivetrain, gear dynamics, reward ----
        self._cycles = _parts.resolve_cycles(cycle)
        self.drivetrain = _parts.build_drivetrain(vehicle, motor, variator, driveline)
        self.vehicle = self.drivetrain.vehicle
        self.motor = self.drivetrain.motor
        self.variator = self.drivetrain.variator
        self.road_load = self.drivetrain.road_load
        self._demands = [self.road_load.wheel_demand(c) for c in self._cycles]
        if self.segment_s is not None:
            shortest = min(d.n_intervals for d in self._demands)
            if self.segment_s > shortest:
                raise ValueError(
                    f"segment_s must be in [1, {shortest}] s (the shortest cycle's length), "
                    f"got {self.segment_s}"
                )
        self.dynamics = _parts.build_dynamics(gear, dynamics, mesh_stiffness)
        _bind_dynamics_modules()
        # the chain's read-only kernel vector (motor + driveline) for the envelope of the end point
        self._drive_params = self.drivetrain._params
        self.reward_function = GearReward(reward_weights)

        self.ratio_min = float(self.variator.ratio_min)
        self.ratio_max = float(self.variator.ratio_max)
        self.max_ratio_rate_per_s = float(self.variator.max_ratio_rate_per_s)
        if initial_ratio is None:
            self.initial_ratio = 0.5 * (self.ratio_min + self.ratio_max)
        else:
            self.initial_ratio = check_range(
                "initial_ratio", initial_ratio, self.ratio_min, self.ratio_max, "(variator range)"
            )

        # ---- spaces ----
        if self.action_type == "normalized":
            self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        else:
            self.action_space = spaces.Box(
                np.float32(self.ratio_min), np.float32(self.ratio_max), shape=(1,), dtype=np.float32
            )
        low, high = observation_bounds(self.preview_s)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self._obs_low = self.observation_space.low.copy()
        self._obs_high = self.observation_space.high.copy()
        self.observation_names = observation_names(self.preview_s)
        self.scales = _parts.observation_scales(self.drivetrain, self.dynamics, self.max_ratio_rate_per_s)

        # ---- episode state (set properly by reset) ----
        self._demand = self._demands[0]
        self._cycle_index = 0
        self._obs_wheel_speed: list[float] = []  # the demand over its observation scales (set by reset)
        self._obs_wheel_torque: list[float] = []
        self._start = 0
        self._n_steps = self._demand.n_intervals if self.segment_s is None else self.segment_s
        self._k = 0
        self._ratio = self.initial_ratio
        self._ratio_rate = 0.0
        self._gear_state = np.zeros(self.dynamics_state_size)
        self._phase = 0.0
        self._point: _Point | None = None
        self._gear: _GearOutcome | None = None
        self._unmet_share = 0.0
        self._n_action_clipped = 0
        self._n_unmet_steps = 0
        self._n_clipped_steps = 0
        self._done = True
        self.energy_totals: dict[str, float] = {}
        self.history: dict[str, list[float]] = {}
        #: ``(cycle time s, window)`` of the last integrated gear window with a trace (render modes only)
        self.last_window: tuple[float, _GearOutcome] | None = None
        self._renderer = None
        self._pending: tuple | None = None  # a step between step_begin and its end

    # --------------------------------------------------------------------------------------------------------
    # conversions and queries for baselines
    # --------------------------------------------------------------------------------------------------------
    @property
    def dynamics_state_size(self) -> int:
        from ecvt_gym.dynamics._layout import N_STATE

        return N_STATE

    @property
    def ratio(self) -> float:
        """The variator ratio engaged now (dimensionless)."""
        return self._ratio

    @property
    def current_ratio(self) -> float:
        """Alias of :attr:`ratio`."""
        return self._ratio

    @property
    def demand(self) -> Any:
        """The ``WheelDemand`` of the cycle driven in this episode."""
        return self._demand

    @property
    def cycle(self) -> Any:
        """The ``DriveCycle`` driven in this episode."""
        return self._cycles[self._cycle_index]

    def action_to_ratio(self, action: Any) -> float | np.ndarray:
        """Ratio for a normalised action ``a``: ``ratio_min + (a + 1) / 2 (ratio_max - ratio_min)``.

        Works on scalars and arrays (a shape-(1,) action gives a float); no clipping.  With
        ``action_type="ratio"`` the action *is* the ratio and is returned as it is.

        :param action: the action (normalised, or physical with ``action_type="ratio"``).
        """
        a = np.asarray(action, dtype=np.float64)
        if self.action_type == "ratio":
            out = a
        else:
            out = self.ratio_min + 0.5 * (a + 1.0) * (self.ratio_max - self.ratio_min)
        return float(out.reshape(-1)[0]) if out.size == 1 else out

    def ratio_to_action(self, ratio: Any) -> np.ndarray:
        """Action (float32 array of the action space's shape for a scalar) that commands ``ratio``.

        :param ratio: variator ratio(s), dimensionless; no clipping.
        """
        r = np.asarray(ratio, dtype=np.float64)
        if self.action_type == "ratio":
            a = r
        else:
            a = 2.0 * (r - self.ratio_min) / (self.ratio_max - self.ratio_min) - 1.0
        a = a.astype(np.float32)
        return a.reshape(1) if a.size == 1 else a

    def current_wheel_demand(self) -> tuple[float, float]:
        """``(wheel speed rad/s, wheel torque N m)`` demanded in the interval the next :meth:`step` drives."""
        idx = self._index_now()
        return float(self._demand.wheel_speed_rad_s[idx]), float(self._demand.wheel_torque_nm[idx])

    def lookahead_rewards(self, ratios: Any) -> np.ndarray:
        """Reward the next step would give for each commanded ratio, through the gear core; changes nothing.

        The env's gear state, ratio, counters, history and random generator are left exactly as they were, so
        the call is deterministic and may be repeated.  Costs one gear window per candidate.

        :param ratios: candidate commanded ratios, shape ``(n,)``, finite (clipped into the variator range).
        :return: float64 ``(n,)`` rewards.
        """
        cand = check_finite_array("ratios", ratios, ndim=None, min_len=1).reshape(-1)
        if self._done:
            raise RuntimeError("lookahead_rewards needs a running episode: call reset() first")
        out = np.empty(cand.size)
        for i in range(cand.size):
            target = min(max(float(cand[i]), self.ratio_min), self.ratio_max)
            outcome = _run_to_end(self._simulate(target, keep_trace=False))
            out[i] = outcome["reward"]
        return out

    # --------------------------------------------------------------------------------------------------------
    # gymnasium API
    # --------------------------------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._pending = None
        options = {} if options is None else dict(options)
        if len(self._cycles) > 1:
            self._cycle_index = int(self.np_random.integers(len(self._cycles)))
        else:
            self._cycle_index = 0
        self._demand = self._demands[self._cycle_index]
        # the demand entries of the observation, normalised once per episode (the same divisions)
        s = self.scales
        self._obs_wheel_speed = (self._demand.wheel_speed_rad_s / s.wheel_speed_rad_s).tolist()
        self._obs_wheel_torque = (self._demand.wheel_torque_nm / s.wheel_torque_nm).tolist()
        n_total = self._demand.n_intervals
        if "start_s" in options:
            # a fixed start: a segment of segment_s seconds, or (whole-cycle mode) the rest of the cycle
            last = n_total - (self.segment_s if self.segment_s is not None else 1)
            self._start = check_int_range("options['start_s']", options["start_s"], 0, last)
            self._n_steps = self.segment_s if self.segment_s is not None else n_total - self._start
        elif self.segment_s is not None:
            self._n_steps = self.segment_s
            self._start = int(self.np_random.integers(0, n_total - self._n_steps + 1))
        else:
            self._n_steps = n_total
            self._start = 0
        self._k = 0
        ratio0 = options.get("ratio", self.initial_ratio)
        self._ratio = check_range("options['ratio']", ratio0, self.ratio_min, self.ratio_max)
        self._ratio_rate = 0.0
        self._n_action_clipped = 0
        self._n_unmet_steps = 0
        self._n_clipped_steps = 0
        self._done = False

        # operating point at the start of the first interval, gear at static equilibrium there
        ramp = self.drivetrain.interval_ramp(self._demand, self._start, self._ratio, self._ratio, 2)
        self._point = self._end_point(ramp.points, 0)
        self._phase = 0.0
        self._gear = self._quasi_static(
            self._point.motor_torque_nm, self._point.motor_speed_rad_s * _RPM_PER_RAD_S, self._phase
        )
        self._gear_state = self._gear.state
        self._unmet_share = 0.0
        self.energy_totals = {k: 0.0 for k in ENERGY_KEYS}
        self.history = {
            key: []
            for key in (
                "time_s",
                "ratio",
                "ratio_commanded",
                "wheel_speed_rad_s",
                "wheel_torque_nm",
                "motor_speed_rad_s",
                "motor_torque_nm",
                "motor_loss_w",
                "dte_ac_rms_um",
                "reward",
            )
        }
        self.last_window = None
        obs = self._get_obs()
        info = {
            "cycle": self.cycle.name,
            "start_s": self._start,
            "n_steps": self._n_steps,
            "ratio": self._ratio,
        }
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: Any):
        if self._pending is not None:
            # the second half of a step begun by step_begin (a vector env that ran the window with others,
            # calling step through the wrappers now): the action must be the one the step was begun with
            target, clipped = self._action_to_target(action)
            if (target, clipped) != self._pending[:2]:
                raise RuntimeError(
                    "step(action) called while a step begun by step_begin() with another action is pending"
                )
            return self.step_end()
        job = self.step_begin(action)
        if job is not None:
            job.run()
        return self.step_end()

    def step_begin(self, action: Any) -> WindowJob | None:
        """First half of :meth:`step`: everything up to the gear window's compiled integration.

        Returns the window's :class:`WindowJob` (or ``None`` when the interval needs no integration: a
        quasi-static window).  The caller may run it, alone (``job.run()``) or with other environments'
        jobs (:func:`ecvt_gym.envs.window_jobs.run_window_jobs`, on all cores), then finishes the step with
        :meth:`step_end` or with ``step(action)`` (the same action: through the wrappers), which runs the
        job if it has not run and returns what :meth:`step` returns.  ``step(a)`` is exactly
        ``step_begin(a)``, ``run``, ``step_end()``; nothing in the env changes before the step is finished,
        and ``reset`` (or :meth:`step_discard`) drops a pending step.
        """
        if self._done:
            raise RuntimeError("step() called on a finished episode: call reset() first")
        if self._pending is not None:
            raise RuntimeError("step_begin() called twice: finish the pending step with step_end() first")
        target, clipped = self._action_to_target(action)
        steps = self._simulate(target, keep_trace=self.render_mode is not None)
        try:
            job = next(steps)
        except StopIteration as done:  # no gear window to integrate
            self._pending = (target, clipped, None, None, done.value)
            return None
        self._pending = (target, clipped, steps, job, None)
        return job

    def step_discard(self) -> None:
        """Drop a step begun by :meth:`step_begin` (nothing of it was committed); no-op without one."""
        self._pending = None

    def step_end(self):
        """Second half of :meth:`step` (after :meth:`step_begin`): runs the job if it has not run, returns
        the step's result."""
        if self._pending is None:
            raise RuntimeError("step_end() called without a pending step: call step_begin() first")
        _, clipped, steps, job, out = self._pending
        self._pending = None
        if steps is not None:
            job.run()
            try:
                steps.send(None)
            except StopIteration as done:
                out = done.value
            else:  # pragma: no cover (the simulation yields one job at most)
                raise RuntimeError("the gear window yielded more than one job")
        if clipped:
            self._n_action_clipped += 1
        self._commit(out)
        info = out["info"]
        info["action_clipped"] = clipped
        info["n_action_clipped"] = self._n_action_clipped
        info["n_unmet_steps"] = self._n_unmet_steps
        info["n_clipped_steps"] = self._n_clipped_steps
        terminated = bool(out["failure"] or self._k >= self._n_steps)
        self._done = terminated
        obs = self._get_obs()
        if self.render_mode == "human":
            self.render()
        return obs, float(out["reward"]), terminated, False, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        if self._renderer is None:
            from ecvt_gym.envs.render import Dashboard

            self._renderer = Dashboard(self)
        return self._renderer.draw(self.render_mode)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # --------------------------------------------------------------------------------------------------------
    # internals
    # --------------------------------------------------------------------------------------------------------
    def _index_now(self) -> int:
        return self._start + min(self._k, self._n_steps - 1)

    def _action_to_target(self, action: Any) -> tuple[float, bool]:
        if isinstance(action, np.ndarray) and action.shape == (1,) and action.dtype.kind == "f":
            value = float(action[0])  # what agents pass: the general conversion below gives the same float
        else:
            try:
                a = np.asarray(action, dtype=np.float64)
            except (TypeError, ValueError):
                raise ValueError(f"action must be a numeric array of shape (1,), got {action!r}") from None
            if a.size != 1 or a.ndim > 1:
                raise ValueError(f"action must have shape (1,) (one commanded ratio), got shape {a.shape}")
            value = float(a.reshape(-1)[0])
        if not math.isfinite(value):
            raise ValueError(
                f"action must be finite, got {value!r}: a NaN or infinite action is an agent bug, not a ratio"
            )
        low = float(self.action_space.low[0])
        high = float(self.action_space.high[0])
        clipped = value < low or value > high
        value = min(max(value, low), high)
        if self.action_type == "ratio":
            ratio = value
        else:  # action_to_ratio on a scalar (the same arithmetic)
            ratio = self.ratio_min + 0.5 * (value + 1.0) * (self.ratio_max - self.ratio_min)
        return min(max(ratio, self.ratio_min), self.ratio_max), clipped

    def _end_point(self, points: Any, j: int = -1) -> _Point:
        """The ``_Point`` at row ``j`` of an ``OperatingPoints``."""
        return self._point_from(
            float(points.motor_speed_rad_s[j]),
            float(points.motor_torque_nm[j]),
            float(points.motor_loss_w[j]),
        )

    def _point_from(self, w: float, t: float, loss_w: float) -> _Point:
        """The ``_Point`` of a motor speed (rad/s), torque (N m) and loss (W) of the chain (finite)."""
        p = self._drive_params
        limit = float(_dk.motor_max_torque(w, p)) if t >= 0.0 else -float(_dk.motor_min_torque(w, p))
        return _Point(motor_speed_rad_s=w, motor_torque_nm=t, motor_loss_w=loss_w, torque_limit_nm=limit)

    def _quasi_static(
        self, torque_nm: float, speed_rpm: float, phase: float, failure: bool = False, message: str = ""
    ) -> _GearOutcome:
        """Quasi-static mesh (below ``min_mesh_speed_rpm``): the loaded static transmission error.

        While the pinion turns (``speed_rpm > 0``) under load (``torque_nm != 0``), the DTE is the static
        deflection under ``torque_nm`` with the mesh stiffness and the STE at each of
        :data:`N_QUASI_STATIC_PHASES` phases of a mesh cycle (the loaded transmission error, which the slowly
        turning pair traces at mesh frequency); its mean, rms about the mean and range are the window's
        statistics.  At standstill or without load nothing fluctuates: the DTE is the static value, its
        alternating part 0.  No chaos in either case (indicators 0, motion "1T").
        """
        s_x = _layout.S_X
        state = self.dynamics.static_state(torque_nm)
        if speed_rpm > 0.0 and torque_nm != 0.0:
            # static_state(torque_nm, phase=ph)[S_X] at every phase in one pass (the same numbers; the
            # torque was checked by the call above)
            xs = self.dynamics._static_dte_at_phases_m(torque_nm, _QS_PHASES)
            mean, ac, lo, hi = float(xs.mean()), float(xs.std()), float(xs.min()), float(xs.max())
        else:
            mean, ac = float(state[s_x]), 0.0
            lo = hi = mean
        return _GearOutcome(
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
            failure_message=message,
        )

    def _steps_per_period(self, min_speed_rpm: float) -> int:
        if self.steps_per_period is not None:
            return self.steps_per_period
        f_mesh = self.dynamics.mesh_frequency_hz(min_speed_rpm)
        n = math.ceil(self.steps_per_fastest_mode * self.dynamics.fastest_mode_hz / f_mesh)
        return int(max(MIN_STEPS_PER_PERIOD, n))

    def _breakpoints(
        self, ramp_speed_rpm: np.ndarray, ramp_torque_nm: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Pinion speed/torque breakpoints of the gear window (uniform in mesh phase over the whole stretch).

        The previous interval's end point followed by the interval's ramp (uniform in time over the control
        interval) is compressed onto the first ``ramp_share * n_transient`` mesh periods; the rest of the
        window holds the interval's end values.
        """
        n_ramp = int(round(self.ramp_share * self.n_transient))
        if n_ramp == 0:
            return np.maximum(ramp_speed_rpm[-1:], self.min_mesh_speed_rpm), ramp_torque_nm[-1:].copy()
        m = ramp_speed_rpm.size
        # breakpoints per mesh period: resolve the ramp's own points
        per = max(1, math.ceil((m - 1) / n_ramp))
        n_out = (self.n_transient + self.n_record) * per + 1
        speed, torque = np.empty(n_out), np.empty(n_out)
        constant = _ek.window_breakpoints(
            ramp_speed_rpm,
            ramp_torque_nm,
            self.min_mesh_speed_rpm,
            n_ramp,
            per,
            np.empty((2, m)),
            speed,
            torque,
        )
        if constant:
            return speed[:1].copy(), torque[:1].copy()
        return speed, torque

    def _gear_window(self, speed_rpm: np.ndarray, torque_nm: np.ndarray, keep_trace: bool) -> Generator:
        """Integrate one gear window from the carried state; a numerical failure is returned, not raised.

        A generator (``yield from`` it): it yields the window's :class:`WindowJob` once, to be run before it
        is resumed, and returns the ``_GearOutcome`` (a quasi-static window returns without yielding).
        """
        end_speed = float(speed_rpm[-1])
        end_torque = float(torque_nm[-1])
        if end_speed < self.min_mesh_speed_rpm:
            return self._quasi_static(end_torque, end_speed, self._phase)
        speed_bp, torque_bp = self._breakpoints(speed_rpm, torque_nm)
        if self._gear is None or not self._gear.integrated:
            # out of a quasi-static interval: start from static equilibrium at the window's first torque
            state0 = self.dynamics.static_state(float(torque_bp[0]))
        else:
            state0 = self._gear_state
        n_steps = self._steps_per_period(float(speed_bp.min()))
        try:
            res = yield from self._integrate_window(state0, speed_bp, torque_bp, n_steps, keep_trace)
        except _gear_model.IntegrationError as exc:
            return self._quasi_static(end_torque, end_speed, 0.0, failure=True, message=str(exc))
        ptp = max(float(res["dte_max_m"]) - float(res["dte_min_m"]), 0.0)
        ac = min(float(res["dte_rms_m"]), 0.5 * ptp)
        lyap = 0.0
        if self.lyapunov and res["lyapunov_per_s"] is not None and math.isfinite(res["lyapunov_per_s"]):
            lyap = float(res["lyapunov_per_s"]) / self.dynamics.mesh_frequency_hz(end_speed)
        pdte = res["poincare_dte_m"]
        spread = indicators.poincare_spread(pdte, ptp)
        if self.classify:
            code = indicators.motion_code(pdte, ptp, self.max_period, lyap if self.lyapunov else None)
            aper = indicators.aperiodicity(code, self.max_period)
        else:
            code, aper = 1, 0.0
        trace_t = trace_x = None
        if keep_trace and res["trajectory"] is not None:
            trace_t = np.asarray(res["trajectory_time_s"], dtype=np.float64).copy()
            trace_x = np.asarray(res["trajectory"][:, _layout.S_X], dtype=np.float64).copy()
        return _GearOutcome(
            integrated=True,
            failure=False,
            state=res["final_state"],
            phase=float(res["final_phase"]) % 1.0,
            dte_mean_m=float(res["dte_mean_m"]),
            dte_ac_rms_m=ac,
            dte_ptp_m=ptp,
            dte_min_m=float(res["dte_min_m"]),
            dte_max_m=float(res["dte_max_m"]),
            poincare_spread=spread,
            motion_code=code,
            aperiodic=aper,
            contact_loss_share=float(res["contact_loss_share"]),
            lyapunov_per_period=lyap,
            steps_per_period=n_steps,
            poincare_dte_m=pdte,
            trace_time_s=trace_t,
            trace_dte_m=trace_x,
        )

    def _integrate_window(
        self, state0: np.ndarray, speed_bp: np.ndarray, torque_bp: np.ndarray, n_steps: int, keep_trace: bool
    ) -> Generator:
        """One gear window through the compiled stretch kernel, without the per-call input checks.

        A generator: yields the kernel call as a :class:`WindowJob` (when the inputs are inside the front
        end's limits), then returns the window's results.

        Mirrors :meth:`GearDynamics.integrate` (same kernel, same arguments, same parameter vector and the
        same reduction of the statistics) on inputs the environment has made valid: a finite carried state,
        1-D breakpoints, pinion speeds >= ``min_mesh_speed_rpm``.  Anything outside the front end's limits,
        and any non-OK kernel status, goes through ``GearDynamics.integrate`` itself, which raises exactly
        what it always raised (the clear ``ValueError`` or the ``IntegrationError`` with its hint).
        """
        gear_model, lay = _gear_model, _layout
        N_STATE = lay.N_STATE  # noqa: N806 (the layout's names)

        dyn = self.dynamics
        trajectory_every = 1 if keep_trace else 0
        abs_torque = np.abs(torque_bp)
        max_abs_torque = float(abs_torque.max())
        in_limits = (
            float(speed_bp.max()) <= gear_model.MAX_SPEED_RPM
            and max_abs_torque <= gear_model.MAX_TORQUE_NM
            and state0.shape == (N_STATE,)
        )
        status = -1
        if in_limits:
            state = np.array(state0, dtype=np.float64)  # the kernel leaves the final state here
            # packed_parameters(torque_bp), bit for bit
            params = dyn._packed_parameters_unchecked(abs_torque, max_abs_torque)
            poincare = np.empty((self.n_record, N_STATE))
            if trajectory_every > 0:
                n_traj = self.n_record * n_steps
                traj, traj_t = np.empty((n_traj, N_STATE)), np.empty(n_traj)
            else:
                traj, traj_t = np.empty((0, N_STATE)), np.empty(0)
            stats = np.empty(lay.N_STAT)
            job = WindowJob(
                state,
                float(self._phase),
                0.0,
                self.n_transient,
                self.n_record,
                n_steps,
                params,
                dyn.table_n_per_m,
                dyn.ln_torque_grid,
                speed_bp,
                torque_bp,
                trajectory_every,
                bool(self.lyapunov),
                gear_model.LYAPUNOV_D0,
                poincare,
                traj,
                traj_t,
                stats,
            )
            yield job
            status = job.status
        if status != gear_model.STATUS_OK:
            # the front end raises its own error (same inputs, deterministic), or returns the same result
            res = dyn.integrate(
                state=state0,
                speed_rpm=speed_bp,
                torque_nm=torque_bp,
                n_periods=self.n_record,
                n_transient=self.n_transient,
                phase0=self._phase,
                trajectory_every=trajectory_every,
                lyapunov=self.lyapunov,
                steps_per_period=n_steps,
            )
            out = {name: getattr(res, name) for name in _WINDOW_FIELDS}
            out["final_state"] = np.array(res.final_state, dtype=np.float64)
            out["poincare_dte_m"] = np.array(res.poincare_dte_m, dtype=np.float64)
            return out
        out = gear_model._stats_summary(stats)
        out["final_state"] = state
        out["final_phase"] = float(stats[lay.ST_FINAL_PHASE])
        out["poincare_dte_m"] = poincare[:, lay.S_X].copy()
        out["lyapunov_per_s"] = (
            float(stats[lay.ST_LYAP_LOG_SUM] / stats[lay.ST_LYAP_TIME]) if self.lyapunov else None
        )
        out["trajectory_time_s"] = traj_t if trajectory_every > 0 else None
        out["trajectory"] = traj if trajectory_every > 0 else None
        return out

    def _simulate(self, target_ratio: float, keep_trace: bool) -> Generator:
        """Everything one step would do, without changing the env: returns the outcome to commit.

        A generator: yields the gear window's :class:`WindowJob` (if any) once, then returns the outcome.
        """
        d = self._demand
        dt = float(d.dt_s)
        idx = self._index_now()
        ws = float(d.wheel_speed_rad_s[idx])
        wt = float(d.wheel_torque_nm[idx])
        r0 = self._ratio
        # the ratio, the demand and the interval index are valid by construction here: the unchecked paths
        # of the drivetrain (the same arithmetic as Variator.apply and Drivetrain.interval_ramp)
        r1, _ = self.variator._apply_unchecked(r0, target_ratio, dt)
        rate = (r1 - r0) / dt
        jerk = abs(rate - self._ratio_rate) / dt
        n = self.ramp_points
        _, _, rows, _, energy = self.drivetrain._ramp_rows(d, idx, r0, r1, n)
        energy_j = energy.tolist()
        e = {key: energy_j[j] for key, j in _ENERGY_INDEX}
        last_row = rows[-1].tolist()
        end = self._point_from(
            last_row[_dk.OP_MOTOR_SPEED], last_row[_dk.OP_MOTOR_TORQUE], last_row[_dk.OP_MOTOR_LOSS]
        )
        # the window starts from the carried state, i.e. at the previous interval's end point: prepend it, so
        # that the jump of the cycle's acceleration between intervals becomes a short ramp, not a torque step
        prev = self._point
        speeds = np.empty(n + 1)
        speeds[0] = prev.motor_speed_rad_s * _RPM_PER_RAD_S
        np.multiply(rows[:, _dk.OP_MOTOR_SPEED], _RAD_S_TO_RPM, out=speeds[1:])
        torques = np.empty(n + 1)
        torques[0] = prev.motor_torque_nm
        torques[1:] = rows[:, _dk.OP_MOTOR_TORQUE]
        gear = yield from self._gear_window(speeds, torques, keep_trace)

        demand_traction_j = max(e["wheel"], 0.0) + e["unmet"]
        unmet_share = min(e["unmet"] / demand_traction_j, 1.0) if demand_traction_j > 0.0 else 0.0
        costs = {
            "dte_ac_rms_um": gear.dte_ac_rms_m * 1e6,
            "poincare_spread": gear.poincare_spread,
            "aperiodic": gear.aperiodic,
            "contact_loss_share": gear.contact_loss_share,
            "lyapunov_per_period": max(gear.lyapunov_per_period, 0.0),
            "motor_loss_kw": e["motor_loss"] / dt / 1000.0,
            "unmet_power_kw": e["unmet"] / dt / 1000.0,
            "ratio_jerk_per_s2": jerk,
            "numerical_failure": 1.0 if gear.failure else 0.0,
        }
        reward, contributions = self.reward_function(costs)
        flag_max = rows.max(axis=0).tolist()  # one reduction for both flag columns (flags are 0.0 / 1.0)
        overspeed = flag_max[_dk.OP_OVERSPEED] > 0.5
        clipped = flag_max[_dk.OP_TORQUE_LIMITED] > 0.5 or overspeed
        info: dict[str, Any] = {
            "time_s": float(d.time_s[idx]),
            "ratio": r1,
            "ratio_commanded": target_ratio,
            "ratio_rate_per_s": rate,
            "wheel_speed_rad_s": ws,
            "wheel_torque_demand_nm": wt,
            "motor_speed_rpm": end.motor_speed_rad_s * _RPM_PER_RAD_S,
            "motor_torque_nm": end.motor_torque_nm,
            "motor_loss_w": end.motor_loss_w,
            "demand_clipped": clipped,
            "unmet_demand": bool(e["unmet"] > UNMET_TOLERANCE_J),
            "motor_overspeed": overspeed,
            "unmet_share": unmet_share,
            "gear_integrated": gear.integrated,
            "numerical_failure": gear.failure,
            "steps_per_period": gear.steps_per_period,
            "dte_mean_um": gear.dte_mean_m * 1e6,
            "dte_ptp_um": gear.dte_ptp_m * 1e6,
            "dte_min_um": gear.dte_min_m * 1e6,
            "dte_max_um": gear.dte_max_m * 1e6,
            "motion": code_to_label(gear.motion_code),
        }
        info.update(costs)
        info["numerical_failure"] = gear.failure  # the flag (its cost, 0/1, is in reward_numerical_failure)
        for k, v in contributions.items():
            info[_REWARD_INFO_KEY.get(k) or f"reward_{k}"] = v
        for k, info_key in _ENERGY_INFO_KEYS:
            info[info_key] = e[k]
        if gear.failure:
            info["failure_message"] = gear.failure_message
        return {
            "reward": float(reward),
            "failure": gear.failure,
            "ratio": r1,
            "rate": rate,
            "point": end,
            "gear": gear,
            "energy": e,
            "unmet_share": unmet_share,
            "info": info,
            "target": target_ratio,
        }

    def _commit(self, out: dict[str, Any]) -> None:
        info = out["info"]
        self._ratio = out["ratio"]
        self._ratio_rate = out["rate"]
        self._point = out["point"]
        gear: _GearOutcome = out["gear"]
        self._gear = gear
        if gear.trace_time_s is not None:
            self.last_window = (info["time_s"], gear)
        self._gear_state = gear.state
        self._phase = gear.phase
        self._unmet_share = out["unmet_share"]
        if info["unmet_demand"]:
            self._n_unmet_steps += 1
        if info["demand_clipped"]:
            self._n_clipped_steps += 1
        for k in ENERGY_KEYS:
            self.energy_totals[k] += float(out["energy"][k])
        h = self.history
        h["time_s"].append(info["time_s"])
        h["ratio"].append(out["ratio"])
        h["ratio_commanded"].append(out["target"])
        h["wheel_speed_rad_s"].append(info["wheel_speed_rad_s"])
        h["wheel_torque_nm"].append(info["wheel_torque_demand_nm"])
        h["motor_speed_rad_s"].append(self._point.motor_speed_rad_s)
        h["motor_torque_nm"].append(self._point.motor_torque_nm)
        h["motor_loss_w"].append(self._point.motor_loss_w)
        h["dte_ac_rms_um"].append(gear.dte_ac_rms_m * 1e6)
        h["reward"].append(out["reward"])
        self._k += 1

    def _get_obs(self) -> np.ndarray:
        s = self.scales
        idx = self._index_now()
        p = self._point
        g = self._gear
        last = self._start + self._n_steps - 1
        ahead = [min(idx + k, last) for k in range(1, self.preview_s + 1)]
        ws, wt = self._obs_wheel_speed, self._obs_wheel_torque
        vals = [ws[idx], wt[idx]]
        vals += [ws[j] for j in ahead]
        vals += [wt[j] for j in ahead]
        span = self.ratio_max - self.ratio_min
        vals += [
            2.0 * (self._ratio - self.ratio_min) / span - 1.0,
            self._ratio_rate / s.max_ratio_rate_per_s,
            p.motor_speed_rad_s / s.motor_speed_rad_s,
            p.motor_torque_nm / s.motor_torque_nm,
            abs(p.motor_torque_nm) / p.torque_limit_nm if p.torque_limit_nm > 0.0 else 0.0,
            p.motor_loss_w / s.motor_loss_w,
            g.dte_mean_m / (3.0 * s.backlash_m),
            g.dte_ac_rms_m * 1e6 / s.dte_ac_um,
            g.dte_ptp_m * 1e6 / s.dte_ptp_um,
            g.poincare_spread,
            g.aperiodic,
            g.contact_loss_share,
            g.lyapunov_per_period,
            self._unmet_share,
            1.0 if g.integrated else 0.0,
            self._k / self._n_steps,
        ]
        if all(map(math.isfinite, vals)):
            obs = np.array(vals, dtype=np.float32)  # the same rounding as float64 -> float32 astype
        else:  # never seen in practice; kept as the documented guard
            obs64 = np.nan_to_num(np.array(vals, dtype=np.float64), nan=0.0, posinf=1.0, neginf=-1.0)
            obs = obs64.astype(np.float32)
        # np.clip into the box, without its Python-level dispatch (the same values: obs holds no NaN)
        np.maximum(obs, self._obs_low, out=obs)
        np.minimum(obs, self._obs_high, out=obs)
        return obs
