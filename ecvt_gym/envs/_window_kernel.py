"""The gear window's compiled parts: its speed and torque breakpoints, and the settling decision's reads.

:func:`ramp_breakpoints`: the interval's ramp (uniform in time, ``m`` points) is compressed onto the first
``n_ramp`` mesh periods of the window with ``per`` breakpoints each and linearly interpolated there; the rest
of the window holds the end values (once per env step).

:func:`section_period` and :func:`worst_subsequence_std`: the period of the recorded Poincare DTE samples
(the classifier's own compiled tolerance and period search, :mod:`ecvt_gym.analysis._period_kernel`) and
how far its sub-sequences still spread; :func:`ecvt_gym.envs.indicators.motion_code` and
:func:`ecvt_gym.envs.gear_window.settled` read them after the window and after every settling chunk.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._jit import HELPER, KERNEL
from ..analysis._period_kernel import period_search, return_tolerance_into


@njit(**KERNEL)
def ramp_breakpoints(speed_rpm, torque_nm, min_speed_rpm, n_ramp, per, speed_out, torque_out):
    """Fill ``speed_out``/``torque_out`` (n_out,) from the ramp; speeds held at ``min_speed_rpm`` or above.

    :return: True if the ramp is constant (then only entry 0 is written: the end values).
    """
    m = speed_rpm.shape[0]
    end_speed = max(speed_rpm[m - 1], min_speed_rpm)
    end_torque = torque_nm[m - 1]
    constant = True
    for k in range(m):
        if max(speed_rpm[k], min_speed_rpm) != end_speed or torque_nm[k] != end_torque:
            constant = False
            break
    if constant:
        speed_out[0] = end_speed
        torque_out[0] = end_torque
        return True
    span = float(n_ramp * per)
    step = 1.0 / (m - 1)  # the ramp's points at j * step, the last at 1 (as numpy.linspace places them)
    for i in range(speed_out.shape[0]):
        x = min(i / span, 1.0)
        speed_out[i] = _interp_uniform(x, step, m, speed_rpm, min_speed_rpm)
        torque_out[i] = _interp_uniform(x, step, m, torque_nm, -1e300)
    return False


@njit(**HELPER)
def _interp_uniform(x, step, m, values, floor):
    """Linear interpolation at ``x`` in [0, 1] of ``max(values, floor)`` given at ``j * step`` (the last at
    1): ``slope (x - x_j) + y_j`` between the knots, a knot's value exactly at a knot."""
    if x >= 1.0:
        return max(values[m - 1], floor)
    j = min(int(x / step), m - 2)
    while j > 0 and j * step > x:
        j -= 1
    while j < m - 2 and (j + 1) * step <= x:
        j += 1
    x_j = j * step
    y_j = max(values[j], floor)
    if x == x_j:
        return y_j
    x_next = (j + 1) * step if j + 1 < m - 1 else 1.0
    slope = (max(values[j + 1], floor) - y_j) / (x_next - x_j)
    return slope * (x - x_j) + y_j


@njit(**KERNEL)
def section_period(section_dte_m, abs_tol_m, rel_tol, noise_rel_tol, max_n):
    """Smallest period ``n <= max_n`` of contiguous float64 Poincare DTE samples (0: none), with the return
    tolerance ``max(rel_tol * range, noise_rel_tol * max |x|, abs_tol_m)`` of
    :func:`ecvt_gym.analysis.classify_motion`."""
    points = section_dte_m.reshape((section_dte_m.shape[0], 1))
    tol = np.empty(1)
    return_tolerance_into(points, rel_tol, noise_rel_tol, np.full(1, abs_tol_m), np.empty(0), tol)
    period, _ = period_search(points, tol, max_n)
    return period


@njit(**KERNEL)
def worst_subsequence_std(values, period):
    """The largest population standard deviation among the ``period`` sub-sequences ``values[j::period]``."""
    n_values = values.shape[0]
    worst = 0.0
    for j in range(min(period, n_values)):
        total = 0.0
        count = 0
        for k in range(j, n_values, period):
            total += values[k]
            count += 1
        mean = total / count
        squares = 0.0
        for k in range(j, n_values, period):
            squares += (values[k] - mean) ** 2
        worst = max(worst, math.sqrt(squares / count))
    return worst
