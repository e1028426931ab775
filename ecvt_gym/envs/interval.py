"""One control interval of ``ECVTGear-v0`` as a function over an explicit state record.

:func:`simulate_interval` reads top to bottom what a step does physically:

1. the variator moves the engaged ratio toward the command (rate-saturated first-order lag);
2. the drivetrain ramps through the interval (vehicle speed linear in time, road load, ratio profile, motor
   envelope) and integrates every energy flow;
3. the gear window integrates the pair from the carried state through the interval's pinion speed and torque
   (:mod:`ecvt_gym.envs.gear_window`);
4. the costs of :class:`ecvt_gym.envs.reward.RewardWeights` are measured and weighted into the reward (the
   DTE term above the quasi-static loaded TE at the end torque, the floor no schedule can avoid).

The function changes nothing: it returns an :class:`IntervalOutcome` holding the next :class:`IntervalState`.
:func:`begin_interval` and :func:`end_interval` are its two halves around the gear window's job, so that a
vector environment can integrate the windows of several environments in one compiled call
(:func:`ecvt_gym.dynamics.run_jobs`).
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from ecvt_gym.analysis.classify import code_to_label
from ecvt_gym.drivetrain import layout as L
from ecvt_gym.dynamics import GearDynamics
from ecvt_gym.envs.gear_window import GearWindow, WindowPlan, WindowSettings, prepare_window, read_window
from ecvt_gym.envs.reward import COST_TERMS, GearReward

__all__ = [
    "ENERGY_KEYS",
    "EndPoint",
    "end_point",
    "IntervalModel",
    "IntervalState",
    "IntervalPlan",
    "IntervalOutcome",
    "begin_interval",
    "end_interval",
    "simulate_interval",
]

#: Energy flows of one interval (J) reported in ``info["energy_<key>_j"]`` and summed in ``energy_totals``:
#: ``electrical = wheel + driveline_loss + motor_loss + rotor_kinetic`` at every instant (the last: energy
#: stored in the rotor inertia); the wheel demand is met by ``wheel + friction_brake`` (braking,
#: friction_brake counted negative) ``+ unmet`` (traction deficit).
ENERGY_KEYS = (
    "electrical",
    "wheel",
    "driveline_loss",
    "motor_loss",
    "rotor_kinetic",
    "friction_brake",
    "unmet",
)

#: Traction energy deficit (J per interval) below which an interval counts as met (rounding of the chain).
UNMET_TOLERANCE_J = 1e-3

_RPM_PER_RAD_S = 30.0 / math.pi
# the info keys of each cost's reward contribution and of each energy flow
_REWARD_INFO_KEYS = tuple("reward_" + name for name in COST_TERMS)
_ENERGY_INFO_KEYS = tuple(f"energy_{key}_j" for key in ENERGY_KEYS)
# the ramp's columns read once per interval: the two clipping flags and the traction deficit
_FLAG_AND_DEFICIT_COLUMNS = (L.OP_TORQUE_LIMITED, L.OP_OVERSPEED, L.OP_TRACTION_DEFICIT)


class EndPoint(NamedTuple):
    """The motor (pinion) operating point at the end of an interval (what the observation reads)."""

    motor_speed_rad_s: float
    motor_torque_nm: float
    motor_loss_w: float
    torque_limit_nm: float  # envelope torque at this speed in the direction of the torque (>= 0)


@dataclass(frozen=True)
class IntervalModel:
    """The physical parts an interval runs through (built once by the environment)."""

    drivetrain: Any
    dynamics: GearDynamics
    reward: GearReward
    window: WindowSettings
    ramp_points: int
    #: ``(torque_nm, ac_rms_m)`` of :func:`ecvt_gym.envs.gear_window.loaded_te_floor` for ``dynamics``
    loaded_te_floor: tuple[np.ndarray, np.ndarray]


def end_point(row: np.ndarray) -> EndPoint:
    """The :class:`EndPoint` of one operating-point row of the drivetrain (``layout.OP_*`` columns)."""
    values = row.tolist()
    torque = values[L.OP_MOTOR_TORQUE]
    limit = values[L.OP_MOTOR_TORQUE_MAX] if torque >= 0.0 else -values[L.OP_MOTOR_TORQUE_MIN]
    return EndPoint(values[L.OP_MOTOR_SPEED], torque, values[L.OP_MOTOR_LOSS], limit)


@dataclass(frozen=True)
class IntervalState:
    """What carries from one interval to the next: the ratio, its rate, the end point, the gear window, and
    the vehicle deceleration by the traction deficit at the end point (m/s^2, the jerk cost's reference)."""

    ratio: float
    ratio_rate_per_s: float
    point: EndPoint
    gear: GearWindow
    deficit_acceleration_mps2: float = 0.0


@dataclass
class IntervalPlan:
    """An interval up to its gear window (:func:`begin_interval`); ``window.job`` is the window to run."""

    state: IntervalState
    target_ratio: float
    time_s: float
    dt_s: float
    wheel_speed_rad_s: float
    wheel_torque_nm: float
    ratio: float
    ratio_rate_per_s: float
    ramp: Any
    end: EndPoint
    window: WindowPlan


@dataclass
class IntervalOutcome:
    """Everything one interval gave: the next state, the reward and its terms, energies, the info dict."""

    state: IntervalState
    reward: float
    costs: dict[str, float]
    energy_j: dict[str, float]
    unmet_share: float
    failure: bool
    info: dict[str, Any]


def begin_interval(
    model: IntervalModel, state: IntervalState, demand: Any, index: int, target_ratio: float, keep_trace: bool
) -> IntervalPlan:
    """Steps 1-2 and the preparation of step 3: everything up to the gear window's integration."""
    dt = float(demand.dt_s)
    # 1. the variator: the engaged ratio follows the command (rate-saturated first-order lag)
    ratio, _ = model.drivetrain.variator.apply(state.ratio, target_ratio, dt)
    rate = (ratio - state.ratio) / dt
    # 2. the drivetrain through the interval (breakpoints uniform in time, energies of every flow)
    ramp = model.drivetrain.interval_ramp(demand, index, state.ratio, ratio, model.ramp_points)
    rows = ramp.rows
    end = end_point(rows[-1])
    # 3. the gear window starts from the carried state, i.e. at the previous interval's end point: prepend
    # it, so that the jump of the cycle's acceleration between intervals becomes a short ramp, not a step
    prev = state.point
    speed_rpm = np.empty(rows.shape[0] + 1)
    speed_rpm[0] = prev.motor_speed_rad_s
    speed_rpm[1:] = rows[:, L.OP_MOTOR_SPEED]
    speed_rpm *= _RPM_PER_RAD_S
    torque_nm = np.empty(rows.shape[0] + 1)
    torque_nm[0] = prev.motor_torque_nm
    torque_nm[1:] = rows[:, L.OP_MOTOR_TORQUE]
    window = prepare_window(model.dynamics, model.window, state.gear, speed_rpm, torque_nm, keep_trace)
    return IntervalPlan(
        state=state,
        target_ratio=target_ratio,
        time_s=float(demand.time_s[index]),
        dt_s=dt,
        wheel_speed_rad_s=float(demand.wheel_speed_rad_s[index]),
        wheel_torque_nm=float(demand.wheel_torque_nm[index]),
        ratio=ratio,
        ratio_rate_per_s=rate,
        ramp=ramp,
        end=end,
        window=window,
    )


def end_interval(model: IntervalModel, plan: IntervalPlan) -> IntervalOutcome:
    """Step 3's result (the window's job is run here if it has not run) and step 4: costs and reward."""
    gear = read_window(model.dynamics, model.window, plan.window)
    dt = plan.dt_s
    e = plan.ramp.energy_j()
    rows = plan.ramp.rows
    limited, overspeeding, deficit_nm = (rows[:, column].tolist() for column in _FLAG_AND_DEFICIT_COLUMNS)
    torque_limited, overspeed = max(limited) > 0.5, max(overspeeding) > 0.5
    # the vehicle deceleration the traction deficit causes at each breakpoint, from the previous end point on
    vehicle = model.drivetrain.vehicle
    per_nm = 1.0 / (vehicle.wheel_radius_m * vehicle.inertial_mass_kg)
    deficit_acc = [v * per_nm for v in deficit_nm]
    jerk_variation = abs(deficit_acc[0] - plan.state.deficit_acceleration_mps2) + sum(
        map(abs, map(operator.sub, deficit_acc[1:], deficit_acc))
    )
    demand_traction_j = max(e["wheel"], 0.0) + e["unmet"]
    unmet_share = min(e["unmet"] / demand_traction_j, 1.0) if demand_traction_j > 0.0 else 0.0
    # 4. the cost terms (RewardWeights' fields) in their units, and the reward
    floor_m = float(np.interp(plan.window.end_torque_nm, *model.loaded_te_floor)) if gear.integrated else 0.0
    costs = {
        "dte_excess_rms_um": max(gear.dte_ac_rms_m - floor_m, 0.0) * 1e6 if gear.integrated else 0.0,
        "poincare_spread": gear.poincare_spread,
        "aperiodic": gear.aperiodic,
        "contact_loss_share": gear.contact_loss_share,
        "lyapunov_per_period": max(gear.lyapunov_per_period, 0.0),
        "motor_loss_kw": e["motor_loss"] / dt / 1000.0,
        "driveline_loss_kw": e["driveline_loss"] / dt / 1000.0,
        "unmet_power_kw": e["unmet"] / dt / 1000.0,
        "ratio_jerk_per_s2": abs(plan.ratio_rate_per_s - plan.state.ratio_rate_per_s) / dt,
        "vehicle_jerk_mps3": jerk_variation / dt,
        "numerical_failure": 1.0 if gear.failure else 0.0,
    }
    reward, contributions = model.reward(costs)
    info: dict[str, Any] = {
        "time_s": plan.time_s,
        "ratio": plan.ratio,
        "ratio_commanded": plan.target_ratio,
        "ratio_rate_per_s": plan.ratio_rate_per_s,
        "wheel_speed_rad_s": plan.wheel_speed_rad_s,
        "wheel_torque_demand_nm": plan.wheel_torque_nm,
        "motor_speed_rpm": plan.end.motor_speed_rad_s * _RPM_PER_RAD_S,
        "motor_torque_nm": plan.end.motor_torque_nm,
        "motor_loss_w": plan.end.motor_loss_w,
        "demand_clipped": torque_limited or overspeed,
        "unmet_demand": bool(e["unmet"] > UNMET_TOLERANCE_J),
        "motor_overspeed": overspeed,
        "unmet_share": unmet_share,
        "gear_integrated": gear.integrated,
        "steps_per_period": gear.steps_per_period,
        "gear_window_periods": gear.n_periods,
        "dte_ac_rms_um": gear.dte_ac_rms_m * 1e6,
        "loaded_te_ac_rms_um": floor_m * 1e6,
        "dte_mean_um": gear.dte_mean_m * 1e6,
        "dte_ptp_um": gear.dte_ptp_m * 1e6,
        "dte_min_um": gear.dte_min_m * 1e6,
        "dte_max_um": gear.dte_max_m * 1e6,
        "contact_deflection_mean_um": gear.contact_deflection_mean_m * 1e6,
        "dynamic_factor": gear.dynamic_factor,
        "motion": code_to_label(gear.motion_code),
    }
    info.update(costs)
    # the flag (its 0/1 cost is reward_numerical_failure)
    info["numerical_failure"] = gear.failure
    info.update(zip(_REWARD_INFO_KEYS, contributions.values(), strict=True))
    energy_j = {key: e[key] for key in ENERGY_KEYS}
    info.update(zip(_ENERGY_INFO_KEYS, energy_j.values(), strict=True))
    if gear.failure:
        info["failure_message"] = gear.failure_message
    next_state = IntervalState(
        ratio=plan.ratio,
        ratio_rate_per_s=plan.ratio_rate_per_s,
        point=plan.end,
        gear=gear,
        deficit_acceleration_mps2=deficit_acc[-1],
    )
    return IntervalOutcome(
        state=next_state,
        reward=float(reward),
        costs=costs,
        energy_j=energy_j,
        unmet_share=unmet_share,
        failure=gear.failure,
        info=info,
    )


def simulate_interval(
    model: IntervalModel, state: IntervalState, demand: Any, index: int, target_ratio: float, keep_trace: bool
) -> IntervalOutcome:
    """One control interval from ``state`` under the commanded ratio (changes nothing; see the module)."""
    return end_interval(model, begin_interval(model, state, demand, index, target_ratio, keep_trace))
