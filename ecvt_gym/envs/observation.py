"""Flat, bounded observation of ``ECVTGear-v0``: the layout table and the normalisation of each entry.

Every entry is a physical quantity divided by a fixed scale of the drivetrain (documented per entry), then
clipped into ``[low, high]``; the vector is float32.  One table (:data:`_ROWS`) gives each entry's name,
meaning, unit, normalisation, bounds and value: the names, the box and the vector all come from it.  The
layout depends only on ``preview_s`` (the number of seconds of demand preview), so a trained policy and the
environment agree on it through :func:`observation_names`.  No entry depends on the episode's length or
position (nothing like an elapsed share), so training segments and whole test cycles give the same
distribution of every entry for the same driving.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any, NamedTuple

import numpy as np

__all__ = [
    "ObservationScales",
    "ObservationInputs",
    "ObservationRow",
    "observation_rows",
    "observation_names",
    "observation_table",
    "observation_bounds",
    "observation_vector",
]


@dataclass(frozen=True)
class ObservationScales:
    """Fixed normalisation scales (SI units) taken from the drivetrain at construction.

    :param wheel_speed_rad_s: wheel speed that maps to 1 (the wheel speed at the vehicle's top speed scale).
    :param wheel_torque_nm: wheel torque that maps to +-1 (peak motor torque through the largest ratio).
    :param motor_speed_rad_s: the motor's maximum speed.
    :param motor_torque_nm: the motor's peak torque.
    :param motor_loss_w: loss power that maps to 1 (10 % of the motor's peak power).
    :param backlash_m: half backlash of the gear pair (the DTE mean is given in units of 3 b).
    :param dte_ac_um: alternating DTE rms that maps to 1.
    :param dte_ptp_um: DTE peak-to-peak that maps to 1.
    :param max_ratio_rate_per_s: the variator's ratio-rate limit.
    """

    wheel_speed_rad_s: float
    wheel_torque_nm: float
    motor_speed_rad_s: float
    motor_torque_nm: float
    motor_loss_w: float
    backlash_m: float
    dte_ac_um: float = 10.0
    dte_ptp_um: float = 50.0
    max_ratio_rate_per_s: float = 1.0


@dataclass(frozen=True)
class ObservationRow:
    """One entry of the observation: what it is, its bounds, and how it is computed.

    :param name: entry name (``{k}`` in a preview row is the preview second).
    :param meaning: what the raw quantity is.
    :param unit: unit of the raw quantity.
    :param normalisation: how the raw quantity is scaled.
    :param low: lower bound of the scaled entry.
    :param high: upper bound.
    :param value: the scaled entry from an :class:`ObservationInputs` (and the preview second ``k``).
    """

    name: str
    meaning: str
    unit: str
    normalisation: str
    low: float
    high: float
    value: Callable[..., float]


class ObservationInputs(NamedTuple):
    """What the observation reads at the start of a control interval (all plain floats, SI units).

    :param wheel_speed: demanded wheel speed of the interval and the ``preview_s`` following ones, already
        divided by the wheel-speed scale (the last interval repeats at the episode's end).
    :param wheel_torque: the same for the wheel torque.
    :param ratio_scaled: engaged ratio, affine onto [-1, 1].
    :param ratio_rate_per_s: ratio rate of the last interval (1/s).
    :param motor_speed_rad_s: motor (pinion) speed (rad/s).
    :param motor_torque_nm: motor torque (N m).
    :param torque_limit_nm: envelope torque at that speed in the torque's direction (N m, >= 0).
    :param motor_loss_w: motor loss (W).
    :param gear: the last gear window (a ``GearWindow`` of :mod:`ecvt_gym.envs.gear_window`).
    :param unmet_share: share of the demanded traction power not delivered in the last interval.
    :param deficit_acceleration_mps2: vehicle deceleration by the traction deficit at the end of the last
        interval, m/s^2 (>= 0).
    """

    wheel_speed: list[float]
    wheel_torque: list[float]
    ratio_scaled: float
    ratio_rate_per_s: float
    motor_speed_rad_s: float
    motor_torque_nm: float
    torque_limit_nm: float
    motor_loss_w: float
    gear: Any
    unmet_share: float
    deficit_acceleration_mps2: float


def _util(o: ObservationInputs, s: ObservationScales) -> float:
    return abs(o.motor_torque_nm) / o.torque_limit_nm if o.torque_limit_nm > 0.0 else 0.0


#: The observation table: name, meaning, unit, normalisation, low, high, value(inputs, scales[, k]).
#: Preview rows (``{k}``) expand to one entry per preview second, speeds then torques.
_ROWS: tuple[ObservationRow, ...] = (
    ObservationRow(
        "wheel_speed_demand", "wheel speed demanded in the coming interval", "rad/s", "/ wheel speed scale",
        0, 1, lambda o, s: o.wheel_speed[0],
    ),
    ObservationRow(
        "wheel_torque_demand", "wheel torque demanded (negative: braking)", "N m", "/ wheel torque scale",
        -1, 1, lambda o, s: o.wheel_torque[0],
    ),
    ObservationRow(
        "wheel_speed_preview_{k}", "wheel speed demanded k s later", "rad/s", "/ wheel speed scale",
        0, 1, lambda o, s, k: o.wheel_speed[k],
    ),
    ObservationRow(
        "wheel_torque_preview_{k}", "wheel torque demanded k s later", "N m", "/ wheel torque scale",
        -1, 1, lambda o, s, k: o.wheel_torque[k],
    ),
    ObservationRow(
        "ratio", "variator ratio engaged now", "-", "affine: ratio_min -> -1, ratio_max -> +1",
        -1, 1, lambda o, s: o.ratio_scaled,
    ),
    ObservationRow(
        "ratio_rate", "ratio rate of the last interval", "1/s", "/ max ratio rate",
        -1, 1, lambda o, s: o.ratio_rate_per_s / s.max_ratio_rate_per_s,
    ),
    ObservationRow(
        "motor_speed", "motor (pinion) speed", "rad/s", "/ max motor speed",
        0, 1, lambda o, s: o.motor_speed_rad_s / s.motor_speed_rad_s,
    ),
    ObservationRow(
        "motor_torque", "motor (pinion) torque (negative: regeneration)", "N m", "/ peak motor torque",
        -1, 1, lambda o, s: o.motor_torque_nm / s.motor_torque_nm,
    ),
    ObservationRow(
        "torque_utilisation", "abs(motor torque) / envelope torque at that speed", "-", "none",
        0, 1, _util,
    ),
    ObservationRow(
        "motor_loss", "motor loss power", "W", "/ (0.1 x peak motor power)",
        0, 1, lambda o, s: o.motor_loss_w / s.motor_loss_w,
    ),
    ObservationRow(
        "dte_mean", "mean DTE over the recorded periods (static if not integrated)", "m", "/ (3 x b)",
        -1, 1, lambda o, s: o.gear.dte_mean_m / (3.0 * s.backlash_m),
    ),
    ObservationRow(
        "dte_ac_rms", "alternating DTE rms (about the mean)", "um", "/ 10 um",
        0, 1, lambda o, s: o.gear.dte_ac_rms_m * 1e6 / s.dte_ac_um,
    ),
    ObservationRow(
        "dte_ptp", "DTE peak-to-peak over the recorded periods", "um", "/ 50 um",
        0, 1, lambda o, s: o.gear.dte_ptp_m * 1e6 / s.dte_ptp_um,
    ),
    ObservationRow(
        "poincare_spread", "2 std / peak-to-peak of the Poincare DTE samples", "-", "none",
        0, 1, lambda o, s: o.gear.poincare_spread,
    ),
    ObservationRow(
        "aperiodic", "0: 1T, (n-1)/max_period: nT, 1: QP / chaos / unresolved", "-", "none",
        0, 1, lambda o, s: o.gear.aperiodic,
    ),
    ObservationRow(
        "contact_loss_share", "share of recorded time with teeth apart", "-", "none",
        0, 1, lambda o, s: o.gear.contact_loss_share,
    ),
    ObservationRow(
        "lyapunov", "largest Lyapunov exponent x mesh period (0 when off)", "-", "none",
        -1, 1, lambda o, s: o.gear.lyapunov_per_period,
    ),
    ObservationRow(
        "unmet_share", "share of the demanded traction power not delivered", "-", "none",
        0, 1, lambda o, s: o.unmet_share,
    ),
    ObservationRow(
        "gear_integrated", "1 if the gear dynamics were integrated, 0 if quasi-static", "-", "none",
        0, 1, lambda o, s: 1.0 if o.gear.integrated else 0.0,
    ),
    ObservationRow(
        "deficit_acceleration", "vehicle deceleration by the traction deficit at the last interval's end",
        "m/s^2", "/ 2 m/s^2", 0, 1, lambda o, s: o.deficit_acceleration_mps2 / 2.0,
    ),
)  # fmt: skip


def observation_rows(preview_s: int) -> list[ObservationRow]:
    """The observation's entries in order for a preview of ``preview_s`` seconds (preview rows expanded;
    each row's ``value`` then takes ``(inputs, scales)``)."""
    rows = []
    for row in _ROWS:
        if "{k}" not in row.name:
            rows.append(row)
            continue
        for k in range(1, preview_s + 1):
            rows.append(
                ObservationRow(
                    row.name.format(k=k),
                    row.meaning.replace("k s", f"{k} s"),
                    row.unit,
                    row.normalisation,
                    row.low,
                    row.high,
                    partial(row.value, k=k),
                )
            )
    return rows


def observation_names(preview_s: int) -> list[str]:
    """Names of the observation entries, in order, for a preview of ``preview_s`` seconds."""
    return [row.name for row in observation_rows(preview_s)]


def observation_bounds(preview_s: int) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` float32 arrays of the observation box."""
    rows = observation_rows(preview_s)
    low = np.array([row.low for row in rows], dtype=np.float32)
    high = np.array([row.high for row in rows], dtype=np.float32)
    return low, high


def observation_vector(
    rows: list[ObservationRow], inputs: ObservationInputs, scales: ObservationScales, low, high
) -> np.ndarray:
    """The float32 observation: every row's value, clipped into ``[low, high]``.

    A non-finite value (never seen in practice; the documented guard) is replaced by 0 (NaN) or the bound.
    """
    vals = [row.value(inputs, scales) for row in rows]
    if not all(map(math.isfinite, vals)):
        vals = np.nan_to_num(np.array(vals, dtype=np.float64), nan=0.0, posinf=1.0, neginf=-1.0)
    obs = np.array(vals, dtype=np.float32)
    np.maximum(obs, low, out=obs)
    np.minimum(obs, high, out=obs)
    return obs


def observation_table(preview_s: int = 3) -> str:
    """The observation layout as a Markdown table (index, name, meaning, unit, normalisation, min, max)."""
    lines = [
        "| index | name | meaning | unit | normalisation | min | max |",
        "|---|---|---|---|---|---|---|",
    ]
    for i, r in enumerate(observation_rows(preview_s)):
        lines.append(
            f"| {i} | `{r.name}` | {r.meaning} | {r.unit} | {r.normalisation} | {r.low:g} | {r.high:g} |"
        )
    return "\n".join(lines)
