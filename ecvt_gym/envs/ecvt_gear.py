"""``ECVTGear-v0``: choose the ECVT speed ratio along a drive cycle, paying for gear vibration and loss.

This module is the Gymnasium shell: spaces, ``reset``, ``step``, ``render`` and the observation.  The physics
of one control interval (variator, drivetrain ramp, gear window, indicators, costs) is
:func:`ecvt_gym.envs.interval.simulate_interval`, a function over an explicit :class:`IntervalState`.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from ecvt_gym._validation import check_choice, check_int_range, check_range
from ecvt_gym.dynamics import StretchJob
from ecvt_gym.envs import _parts
from ecvt_gym.envs.actions import ACTION_TYPES, RatioActions
from ecvt_gym.envs.baseline_queries import BaselineQueries
from ecvt_gym.envs.gear_window import (
    MIN_STEPS_PER_PERIOD,
    N_QUASI_STATIC_PHASES,
    WindowSettings,
    loaded_te_floor,
    quasi_static_window,
)
from ecvt_gym.envs.interval import (
    ENERGY_KEYS,
    IntervalModel,
    IntervalOutcome,
    IntervalPlan,
    IntervalState,
    begin_interval,
    end_interval,
    end_point,
)
from ecvt_gym.envs.observation import (
    ObservationInputs,
    observation_bounds,
    observation_names,
    observation_rows,
    observation_vector,
)
from ecvt_gym.envs.reward import GearReward, RewardWeights

__all__ = ["ECVTGearEnv", "ACTION_TYPES", "ENERGY_KEYS", "MIN_STEPS_PER_PERIOD", "N_QUASI_STATIC_PHASES"]

#: The keys ``reset(options=...)`` understands.
RESET_OPTIONS = ("start_s", "ratio")

_RPM_PER_RAD_S = 30.0 / math.pi

#: the per-step history kept for the dashboard (``env.history``)
_HISTORY_KEYS = (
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


class ECVTGearEnv(BaselineQueries, gym.Env, EzPickle):
    r"""Pick the speed ratio of an electric CVT along a drive cycle; the gear pair behind the motor vibrates.

    ## Description

    Drivetrain: *traction motor -> helical gear pair (pinion on the motor shaft) -> variator (speed ratio, the
    action) -> final drive -> wheels*.  A drive cycle (1 Hz speed trace) and the vehicle's road load give the
    wheel speed and torque demanded in every 1 s control interval (the reference).  The ratio sets the motor
    speed and torque, hence the motor loss and the speed and torque of the gear pair.  Each step integrates
    the 6-DOF backlash model of the pair (torque-dependent TVMS, RK4) over a window of mesh periods in one
    compiled call, giving the dynamic transmission error (DTE) and indicators of non-periodic (rattling,
    chaotic) motion. The agent trades motor efficiency against NVH without leaving the demand unmet or
    shifting harshly.  The variator is a push-belt CVT (:meth:`ecvt_gym.drivetrain.Variator.push_belt`):
    its loss depends on ratio and torque, and its ratio follows the command through a rate-saturated
    first-order lag (0.5 /s, 0.4 s), so a ratio is a state to be planned for, not a per-step lookup; the
    motor's rotor inertia (0.03 kg m^2) makes every ratio change cost torque and energy.

    **Quasi-steady gear window.**  A 1 s interval holds thousands of mesh periods (1700-6700 at 4000-16000
    rpm); integrating them all would cost seconds per step.  Each step integrates instead ``n_transient`` mesh
    periods, over the first ``ramp_share`` of which the pinion speed and torque ramp from the previous
    interval's end to this interval's end (the variator moving at its rate limit, the vehicle accelerating),
    then ``n_record`` recorded periods at the interval's end point.  While the recorded Poincare sequence has
    not settled on a period, ``n_record`` more periods follow at the end point (state carried), up to
    ``settle_max_periods`` in all; the last recorded chunk stands for the interval (the attractor, not the
    ramp's transient).  The gear state and the mesh phase carry over from window to window.  Defaults:
    10 + 10 periods, cap 100, RK4 steps per mesh period ``max(16, ceil(8 f_fastest / f_mesh))``.
    ``docs/environment.md`` has the cost, the agreement with a long window and the limits.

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
    box ``[ratio_min, ratio_max]`` in physical units.  The engaged ratio follows the command through
    the variator's lag and rate limit; with ``safety_layer=True`` a command that would overspeed the motor or
    leave traction unmet in the interval's ramp is replaced by the nearest safe one of 41
    (:meth:`safe_ratio_command`, ``info["safety_override"]``).  **Bad actions:** a finite action outside the
    box is clipped into it and counted (``info["action_clipped"]``, ``info["n_action_clipped"]``); a NaN or
    infinite action, or one of the wrong shape, raises ``ValueError`` naming the action (an agent bug, which
    a guessed ratio would hide).

    ## Observation Space

    One flat ``Box(float32)`` of ``18 + 2 * preview_s`` entries (24 with ``preview_s=3``), each a physical
    quantity over a fixed drivetrain scale, clipped into its bounds (table in ``docs/environment.md``, or
    :func:`ecvt_gym.envs.observation_table`): wheel speed and torque demand now and ``preview_s`` seconds
    ahead; ratio and ratio rate; motor speed, torque, torque utilisation and loss; DTE mean, alternating rms
    and peak-to-peak; Poincare spread, aperiodicity, contact-loss share, Lyapunov exponent; unmet share;
    whether the gear was integrated; the vehicle deceleration by the traction deficit.  No entry depends on
    the episode's length or position.  ``observation_names`` lists the entries.

    ## Rewards

    ``r = -sum_i w_i c_i`` over the terms of :class:`ecvt_gym.envs.RewardWeights` (their table:
    :func:`ecvt_gym.envs.cost_table`): DTE rms above the quasi-static loaded TE (um), Poincare spread,
    aperiodicity, contact-loss share, Lyapunov exponent (optional), motor loss (kW), driveline loss (kW),
    unmet traction power (kW), ratio jerk (1/s^2), vehicle jerk added by the drivetrain (m/s^3), numerical
    failure.  ``info`` holds each cost under its name in its unit and its signed contribution
    under ``"reward_" + name``, and the gear window's transmission-error metrics: ``dte_ac_rms_um``,
    ``dte_ptp_um`` (alternating DTE), ``loaded_te_ac_rms_um`` (its quasi-static floor),
    ``contact_deflection_mean_um`` (the mesh's own deflection, no backlash datum), ``dynamic_factor``
    (peak over static mesh force) and the raw DTE coordinate ``dte_mean_um`` / ``dte_min_um`` /
    ``dte_max_um``.

    ## Starting State

    The cycle start, or with ``segment_s`` a start second drawn uniformly by ``self.np_random``
    (``reset(options={"start_s": k})`` fixes it; without ``segment_s`` the episode then runs from ``k`` to the
    cycle's end; ``options={"ratio": r}`` sets the ratio); ratio ``initial_ratio``
    (default: mid-range), zero ratio rate, the gear at static equilibrium under the first motor torque, mesh
    phase 0.

    ## Episode End

    *Terminated* after the last interval of the cycle, or when the gear integration fails numerically or the
    cycle drives the pair outside the model's range (``info["numerical_failure"] = True`` with
    ``info["failure_message"]``, a finite observation, the failure penalty). *Truncated* at the end of a
    ``segment_s`` segment that stops before the cycle's end (the drive goes on: bootstrap from it), and by
    the ``TimeLimit`` wrapper (``max_episode_steps``, 3600 by default).

    ## Arguments

    | keyword | default | meaning |
    |---|---|---|
    | ``cycle`` | ``"wltc3b"`` | cycle name, ``DriveCycle``, or a list of them (one drawn per episode) |
    | ``vehicle`` | ``None`` | ``VehicleParameters`` or dict of its fields (or a ready ``Drivetrain``) |
    | ``motor`` | ``None`` | ``TractionMotor`` or dict of its fields (a dict over rotor inertia 0.03 kg m^2) |
    | ``variator`` | ``None`` | ``Variator`` or dict of its fields (a dict over ``Variator.push_belt()``) |
    | ``driveline`` | ``None`` | ``DrivelineParameters`` or dict (pair and final-drive ratio, efficiencies) |
    | ``gear`` | ``None`` | ``HelicalGearPair`` or dict of its fields |
    | ``dynamics`` | ``None`` | ``DynamicParameters`` or dict of its fields |
    | ``mesh_stiffness`` | ``None`` | ``None``: the gear's TVMS table; a float: constant stiffness, N/m |
    | ``excitation`` | ``"teeth"`` | loaded contact: stiffness, STE, backlash; ``"sinusoid"``: TVMS + STE |
    | ``micro_geometry`` | ``None`` | ``MeshMicroGeometry`` (None: ``ev_micro_geometry``), errors on 1 gear |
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
    | ``settle_max_periods`` | ``100`` | cap of the settling window (0: the fixed window) |
    | ``initial_ratio`` | ``None`` | ratio at reset; ``None``: the middle of the range |
    | ``gear_randomization`` | ``None`` | spreads in [0, 0.5] of gear parameters (docs/environment.md) |
    | ``safety_layer`` | ``False`` | project unsafe commands onto the nearest safe one |
    | ``render_mode`` | ``None`` | ``"rgb_array"`` (dashboard image) or ``"human"`` (window) |

    ## Attributes and helpers for baselines

    ``drivetrain`` (``operating_point(w_wheel, T_wheel, ratio)``), ``motor``, ``variator``, ``vehicle``,
    ``dynamics`` (the ``GearDynamics``), ``ratio`` / ``current_ratio`` (engaged ratio), ``demand`` (the
    ``WheelDemand``), ``cycle``, :meth:`action_to_ratio`, :meth:`ratio_to_action`,
    :meth:`current_wheel_demand` (wheel speed rad/s and torque N m of the coming interval),
    :meth:`lookahead_rewards` (the next step's reward for candidate ratios, through the gear core, leaving
    state and random generator untouched), :meth:`ratio_command_is_safe` / :meth:`safe_ratio_command` (the
    safety layer's test over the interval's ramp), ``interval_state``, ``interval_index`` and
    ``episode_steps`` (where the episode stands in ``demand``), ``nominal_dynamics`` (the gear model
    before randomisation), ``energy_totals`` (J), ``history`` (per-step lists).

    ## Version History

    * v0 (0.2.0): a sequential benchmark.  Push-belt variator with ratio- and torque-dependent loss and a
      lagged, rate-limited ratio (0.5 /s, 0.4 s) and a 0.03 kg m^2 rotor inertia by default; the gear window
      settles adaptively (``settle_max_periods``); the DTE cost is charged above the quasi-static loaded TE
      (``dte_excess_rms_um`` replaces ``dte_ac_rms_um`` as a cost; the latter stays in ``info``); new costs
      ``driveline_loss_kw`` and ``vehicle_jerk_mps3``; ``deficit_acceleration`` replaces ``cycle_progress``
      in the observation (same length); segment ends are truncations; ``gear_randomization`` (factors drawn
      per reset from ``np_random``, listed in the reset's ``info["gear_parameters"]``) and ``safety_layer``
      options; ``rotor_kinetic`` in ``energy_totals``.  The teeth drive the gear mesh
      (``excitation="teeth"``: the loaded contact of ``ev_micro_geometry``, tip relief and crowning, sets
      each flank's stiffness, the STE and the backlash; the imposed 5 um sinusoid of 0.1 is
      ``excitation="sinusoid"``).
      A cycle that drives the gear pair outside the model's range (pinion above 1e5 rpm, or beyond the
      stiffness table's torque) ends the episode with ``info["numerical_failure"]`` and a message.
    * v0 (0.1): first version.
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
        excitation: str = "teeth",
        micro_geometry: Any = None,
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
        settle_max_periods: int = 100,
        initial_ratio: float | None = None,
        gear_randomization: dict[str, float] | None = None,
        safety_layer: bool = False,
        render_mode: str | None = None,
    ) -> None:
        # every keyword as given (the env is rebuilt from them when unpickled, e.g. in a subprocess worker)
        EzPickle.__init__(self, **{k: v for k, v in locals().items() if k not in ("self", "__class__")})
        # ---- validation of the plain options (before anything is built) ----
        if render_mode is not None:
            check_choice("render_mode", render_mode, self.metadata["render_modes"])
        self.render_mode = render_mode
        self.action_type = str(check_choice("action_type", action_type, ACTION_TYPES))
        self.preview_s = check_int_range("preview_s", preview_s, 0, 30)
        self.ramp_points = check_int_range("ramp_points", ramp_points, 2, 1000)
        self.window_settings = WindowSettings(  # validates its fields
            n_transient=n_transient,
            n_record=n_record,
            ramp_share=ramp_share,
            steps_per_fastest_mode=steps_per_fastest_mode,
            steps_per_period=steps_per_period,
            min_mesh_speed_rpm=min_mesh_speed_rpm,
            classify=classify,
            max_period=max_period,
            lyapunov=lyapunov,
            settle_max_periods=settle_max_periods,
        )
        for name in WindowSettings.__dataclass_fields__:  # the window's settings as env attributes too
            setattr(self, name, getattr(self.window_settings, name))
        self.segment_s = None if segment_s is None else check_int_range("segment_s", segment_s, 1, 10**7)
        self.gear_randomization = _parts.check_gear_randomization(gear_randomization)
        if not isinstance(safety_layer, (bool, np.bool_)):
            raise TypeError(f"safety_layer must be a bool, got {safety_layer!r}")
        self.safety_layer = bool(safety_layer)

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
        self.dynamics = _parts.build_dynamics(gear, dynamics, mesh_stiffness, excitation, micro_geometry)
        if self.dynamics.excitation.kind == "teeth" and "ste_amplitude" in self.gear_randomization:
            raise ValueError(
                "gear_randomization['ste_amplitude'] acts only with excitation='sinusoid' (the teeth set the "
                "transmission error)"
            )
        #: the gear model as constructed (``dynamics`` is redrawn around it with ``gear_randomization``)
        self.nominal_dynamics = self.dynamics
        self.reward_function = GearReward(reward_weights)
        self.interval_model = self._interval_model()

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
        self.actions = RatioActions(action_type, self.ratio_min, self.ratio_max)
        self.action_space = self.actions.space
        low, high = observation_bounds(self.preview_s)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self._obs_rows = observation_rows(self.preview_s)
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
        self._state: IntervalState | None = None
        self._unmet_share = 0.0
        self._n_action_clipped = 0
        self._n_unmet_steps = 0
        self._n_clipped_steps = 0
        self._done = True
        self.energy_totals: dict[str, float] = {}
        self.history: dict[str, list[float]] = {}
        self._history_columns: tuple[list[float], ...] = ()
        #: ``(cycle time s, window)`` of the last integrated gear window with a trace (render modes only)
        self.last_window: tuple[float, Any] | None = None
        self._renderer = None
        self._safety_override = False
        #: a step prepared by :meth:`begin_step` and not finished yet (a vector env's batched path)
        self._prepared: tuple[np.ndarray, IntervalPlan, bool] | None = None

    def _interval_model(self) -> IntervalModel:
        return IntervalModel(
            drivetrain=self.drivetrain,
            dynamics=self.dynamics,
            reward=self.reward_function,
            window=self.window_settings,
            ramp_points=self.ramp_points,
            loaded_te_floor=loaded_te_floor(self.dynamics),
        )

    # --------------------------------------------------------------------------------------------------------
    # gymnasium API
    # --------------------------------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._prepared = None
        if options is None:
            options = {}
        elif not isinstance(options, dict):
            raise TypeError(f"options must be a dict (keys {list(RESET_OPTIONS)}) or None, got {options!r}")
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise ValueError(
                f"reset options {unknown} are not understood; allowed: {list(RESET_OPTIONS)} (the cycle is "
                "chosen at construction: ECVTGearEnv(cycle=...))"
            )
        if len(self._cycles) > 1:
            self._cycle_index = int(self.np_random.integers(len(self._cycles)))
        else:
            self._cycle_index = 0
        self._demand = self._demands[self._cycle_index]
        # the demand entries of the observation, normalised once per episode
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
        if self.gear_randomization:
            self.dynamics = _parts.randomized_dynamics(
                self.nominal_dynamics, self.gear_randomization, self.np_random
            )
            self.interval_model = self._interval_model()
        ratio = check_range(
            "options['ratio']", options.get("ratio", self.initial_ratio), self.ratio_min, self.ratio_max
        )
        self._n_action_clipped = 0
        self._n_unmet_steps = 0
        self._n_clipped_steps = 0
        self._done = False

        # operating point at the start of the first interval, gear at static equilibrium there, phase 0
        ramp = self.drivetrain.interval_ramp(self._demand, self._start, ratio, ratio, 2)
        point = end_point(ramp.rows[0])
        gear = quasi_static_window(
            self.dynamics, point.motor_torque_nm, point.motor_speed_rad_s * _RPM_PER_RAD_S, 0.0
        )
        self._state = IntervalState(ratio=ratio, ratio_rate_per_s=0.0, point=point, gear=gear)
        self._unmet_share = 0.0
        self.energy_totals = {k: 0.0 for k in ENERGY_KEYS}
        self.history = {key: [] for key in _HISTORY_KEYS}
        self._history_columns = tuple(self.history.values())  # in the order of _HISTORY_KEYS
        self.last_window = None
        obs = self._get_obs()
        info = {"cycle": self.cycle.name, "start_s": self._start, "n_steps": self._n_steps, "ratio": ratio}
        if self.gear_randomization:
            info["gear_parameters"] = {
                name: getattr(self.dynamics.params, name)
                for names in _parts.GEAR_RANDOMIZATION_FIELDS.values()
                for name in names
            }
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: Any):
        prepared = self._prepared
        if prepared is not None and np.array_equal(prepared[0], np.asarray(action, dtype=np.float32).ravel()):
            # the second half of a step a vector env began (its gear window already ran with others')
            self._prepared = None
            _, plan, clipped = prepared
        else:
            self._prepared = None
            plan, clipped = self._plan(action)
        return self._finish(end_interval(self.interval_model, plan), clipped)

    def begin_step(self, action: Any) -> StretchJob | None:
        """Prepare the step of ``action`` up to its gear window and return the window's job (None when the
        interval needs no integration).

        A vector environment runs the jobs of all its environments together
        (:func:`ecvt_gym.dynamics.run_jobs`) and then calls ``step(action)`` with the same action (through
        the wrappers), which finishes the prepared step; any other call of ``step`` or ``reset`` drops it.
        Nothing in the environment changes until ``step`` finishes.
        """
        plan, clipped = self._plan(action)
        self._prepared = (np.asarray(action, dtype=np.float32).ravel().copy(), plan, clipped)
        return plan.window.job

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
    def _require_episode(self, name: str) -> None:
        if self._done:
            raise RuntimeError(f"{name} needs a running episode: call reset() first")

    def _index_now(self) -> int:
        return self._start + min(self._k, self._n_steps - 1)

    def _plan(self, action: Any) -> tuple[IntervalPlan, bool]:
        if self._done:
            raise RuntimeError("step() called on a finished episode: call reset() first")
        target, clipped = self.actions.command(action)
        overridden = False
        if self.safety_layer:
            safe = self.safe_ratio_command(target)
            overridden = safe != target
            target = safe
        keep_trace = self.render_mode is not None
        plan = begin_interval(
            self.interval_model, self._state, self._demand, self._index_now(), target, keep_trace
        )
        self._safety_override = overridden
        return plan, clipped

    def _finish(self, out: IntervalOutcome, clipped: bool):
        """Commit an interval's outcome and return what :meth:`step` returns."""
        info = out.info
        self._state = out.state
        gear = out.state.gear
        if gear.trace_time_s is not None:
            self.last_window = (info["time_s"], gear)
        self._unmet_share = out.unmet_share
        self._n_action_clipped += clipped
        self._n_unmet_steps += info["unmet_demand"]
        self._n_clipped_steps += info["demand_clipped"]
        for k in ENERGY_KEYS:
            self.energy_totals[k] += out.energy_j[k]
        point = out.state.point
        for column, value in zip(
            self._history_columns,
            (
                info["time_s"],
                out.state.ratio,
                info["ratio_commanded"],
                info["wheel_speed_rad_s"],
                info["wheel_torque_demand_nm"],
                point.motor_speed_rad_s,
                point.motor_torque_nm,
                point.motor_loss_w,
                gear.dte_ac_rms_m * 1e6,
                out.reward,
            ),
            strict=True,
        ):
            column.append(value)
        self._k += 1
        info["action_clipped"] = clipped
        info["n_action_clipped"] = self._n_action_clipped
        info["n_unmet_steps"] = self._n_unmet_steps
        info["n_clipped_steps"] = self._n_clipped_steps
        info["safety_override"] = self._safety_override
        episode_over = self._k >= self._n_steps
        cycle_over = self._start + self._k >= self._demand.n_intervals
        terminated = bool(out.failure or (episode_over and cycle_over))
        truncated = bool(episode_over and not terminated)
        self._done = terminated or truncated
        obs = self._get_obs()
        if self.render_mode == "human":
            self.render()
        return obs, out.reward, terminated, truncated, info

    def _get_obs(self) -> np.ndarray:
        st = self._state
        idx = self._index_now()
        last = self._start + self._n_steps - 1
        rows = [idx] + [min(idx + k, last) for k in range(1, self.preview_s + 1)]
        p = st.point
        inputs = ObservationInputs(
            wheel_speed=[self._obs_wheel_speed[j] for j in rows],
            wheel_torque=[self._obs_wheel_torque[j] for j in rows],
            ratio_scaled=2.0 * (st.ratio - self.ratio_min) / (self.ratio_max - self.ratio_min) - 1.0,
            ratio_rate_per_s=st.ratio_rate_per_s,
            motor_speed_rad_s=p.motor_speed_rad_s,
            motor_torque_nm=p.motor_torque_nm,
            torque_limit_nm=p.torque_limit_nm,
            motor_loss_w=p.motor_loss_w,
            gear=st.gear,
            unmet_share=self._unmet_share,
            deficit_acceleration_mps2=st.deficit_acceleration_mps2,
        )
        return observation_vector(
            self._obs_rows, inputs, self.scales, self.observation_space.low, self.observation_space.high
        )
