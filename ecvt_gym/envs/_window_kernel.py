"""The gear window's compiled part: its speed and torque breakpoints.

:func:`ramp_breakpoints`: the interval's ramp (uniform in time, ``m`` points) is compressed onto the first
``n_ramp`` mesh periods of the window with ``per`` breakpoints each and linearly interpolated there; the rest
of the window holds the end values (once per env step).
"""

from __future__ import annotations

from numba import njit

from .._jit import HELPER, KERNEL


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
