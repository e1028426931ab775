"""Numba kernels of the drivetrain: motor envelope, motor loss power, the wheel-to-motor operating point and
one control interval (breakpoints, segment midpoints, energies).

Parameters reach the kernels as one contiguous float64 vector (``M_*`` motor and ``D_*`` driveline entries of
:mod:`ecvt_gym.drivetrain.layout`); an operating point is written into a float64 row laid out by the ``OP_*``
constants, the energies of an interval into a vector laid out by ``E_*``.  The Python front ends
(:class:`ecvt_gym.drivetrain.motor.TractionMotor`, :class:`ecvt_gym.drivetrain.powertrain.Drivetrain`) build
the vectors, validate every input and allocate every output; the kernels never validate and never allocate.

All speeds are in rad/s, torques in N m, powers in W.
"""

from __future__ import annotations

import math

from numba import njit

from ecvt_gym._jit import KERNEL
from ecvt_gym.drivetrain import layout as L

# relative tolerance on the maximum speed, so that a ratio computed to put the motor exactly at its maximum
# speed is not flagged as overspeed by floating-point rounding
_SPEED_TOL = 1.0 + 1e-12


@njit(**KERNEL, inline="always")
def _envelope_limit(speed_magnitude, torque_limit, power_limit, max_speed):
    """Torque limit magnitude in N m: ``torque_limit`` up to the corner speed, ``power_limit / w`` above it,
    nothing above ``max_speed`` (speeds in rad/s, powers in W)."""
    if speed_magnitude > max_speed * _SPEED_TOL:
        return 0.0
    if speed_magnitude * torque_limit <= power_limit:
        return torque_limit
    return power_limit / speed_magnitude


@njit(**KERNEL, inline="always")
def motor_max_torque(speed_rad_s, p):
    """Motoring torque limit in N m (>= 0) at a speed magnitude in rad/s."""
    return _envelope_limit(abs(speed_rad_s), p[L.M_PEAK_TORQUE], p[L.M_PEAK_POWER], p[L.M_MAX_SPEED])


@njit(**KERNEL, inline="always")
def motor_min_torque(speed_rad_s, p):
    """Generating torque limit in N m (<= 0) at a speed magnitude in rad/s."""
    return 0.0 - _envelope_limit(abs(speed_rad_s), p[L.M_REGEN_TORQUE], p[L.M_REGEN_POWER], p[L.M_MAX_SPEED])


@njit(**KERNEL, inline="always")
def motor_loss_components(torque_nm, speed_rad_s, p):
    """Loss powers ``(copper, iron, mechanical)`` in W at a torque (N m) and speed (rad/s)."""
    w = abs(speed_rad_s)
    wb = p[L.M_BASE_SPEED]
    wmax = p[L.M_MAX_SPEED]
    # copper: q-axis (torque) current plus the d-axis field-weakening current above base speed
    fw = 0.0
    if w > wb:
        fw = p[L.M_FW_TORQUE] * (1.0 - wb / w) / (1.0 - wb / wmax)
    copper = p[L.M_K_COPPER] * (torque_nm * torque_nm + fw * fw)
    # iron: hysteresis ~ f B^2, eddy ~ f^2 B^2; B constant to base speed, ~ wb / w above (voltage limit)
    x = w / wb
    se = p[L.M_EDDY_SHARE]
    if x <= 1.0:
        iron = p[L.M_IRON_BASE] * ((1.0 - se) * x + se * x * x)
    else:
        iron = p[L.M_IRON_BASE] * ((1.0 - se) / x + se)
    # mechanical: bearing friction (constant torque) and windage (~ w^3)
    y = w / wmax
    mech = p[L.M_FRICTION_MAX] * y + p[L.M_WINDAGE_MAX] * y * y * y
    return copper, iron, mech


@njit(**KERNEL, inline="always")
def motor_loss_power(torque_nm, speed_rad_s, p):
    """Total motor loss power in W at a torque (N m) and speed (rad/s)."""
    copper, iron, mech = motor_loss_components(torque_nm, speed_rad_s, p)
    return copper + iron + mech


@njit(**KERNEL)
def motor_loss_components_array(torque_nm, speed_rad_s, p, out):
    """Loss components over flat arrays, written into the rows of ``out`` (3, n): copper, iron, mechanical."""
    for k in range(out.shape[1]):
        c, i, m = motor_loss_components(torque_nm[k], speed_rad_s[k], p)
        out[0, k] = c
        out[1, k] = i
        out[2, k] = m


@njit(**KERNEL)
def motor_loss_power_array(torque_nm, speed_rad_s, p, out):
    """Vectorised :func:`motor_loss_power` over flat arrays of equal length, written into ``out``."""
    for k in range(out.shape[0]):
        out[k] = motor_loss_power(torque_nm[k], speed_rad_s[k], p)


@njit(**KERNEL)
def motor_envelope_array(speed_rad_s, p, out_max, out_min):
    """Vectorised torque envelope over a flat speed array, written into ``out_max`` and ``out_min``."""
    for k in range(speed_rad_s.shape[0]):
        out_max[k] = motor_max_torque(speed_rad_s[k], p)
        out_min[k] = motor_min_torque(speed_rad_s[k], p)


@njit(**KERNEL, inline="always")
def variator_loss_share(ratio, p):
    """Torque-proportional loss share of the variator at a ratio: ``(1 - eta_0) + k_r |ln i|``, <= 0.5."""
    c = (1.0 - p[L.D_ETA_VARIATOR]) + p[L.D_VAR_RATIO_LOSS] * abs(math.log(ratio))
    return c if c < 0.5 else 0.5


@njit(**KERNEL, inline="always")
def variator_drag_torque(ratio, input_speed_rad_s, p):
    """Drag torque at the variator input, N m: ``T_d,0 * 2 / (1 + i)`` while the input turns, else 0.

    The minimum clamping force that holds the belt at zero load times the primary pulley's running radius,
    which at a fixed belt length and centre distance scales as ``2 / (1 + i)`` of its value at ratio 1.
    """
    if input_speed_rad_s <= 0.0:
        return 0.0
    return p[L.D_VAR_DRAG_TORQUE] * 2.0 / (1.0 + ratio)


@njit(**KERNEL, inline="always")
def pinion_torque_for_wheel(wheel_torque_nm, ratio, wheel_speed_rad_s, p):
    """Pinion torque that puts ``wheel_torque_nm`` on the wheels (N m), through final drive, variator, mesh.

    Each stage passes torque forward with its efficiency when power flows towards the wheels and backwards
    (multiplied by it) when it flows towards the motor; the variator adds its drag torque at its input
    (:func:`variator_drag_torque`) and its loss share depends on the ratio (:func:`variator_loss_share`).
    """
    t_var_out = (
        wheel_torque_nm / (p[L.D_FINAL_RATIO] * p[L.D_ETA_FINAL])
        if wheel_torque_nm >= 0.0
        else wheel_torque_nm * p[L.D_ETA_FINAL] / p[L.D_FINAL_RATIO]
    )
    keep = 1.0 - variator_loss_share(ratio, p)
    w_in = ratio * p[L.D_FINAL_RATIO] * wheel_speed_rad_s
    t_var_in = (t_var_out / (ratio * keep) if t_var_out >= 0.0 else t_var_out * keep / ratio) + (
        variator_drag_torque(ratio, w_in, p)
    )
    if t_var_in >= 0.0:
        return t_var_in / (p[L.D_PAIR_RATIO] * p[L.D_ETA_MESH])
    return t_var_in * p[L.D_ETA_MESH] / p[L.D_PAIR_RATIO]


@njit(**KERNEL, inline="always")
def wheel_torque_for_pinion(pinion_torque_nm, ratio, wheel_speed_rad_s, p):
    """The inverse of :func:`pinion_torque_for_wheel`: wheel torque delivered for a pinion torque, N m."""
    t_var_in = (
        pinion_torque_nm * p[L.D_PAIR_RATIO] * p[L.D_ETA_MESH]
        if pinion_torque_nm >= 0.0
        else pinion_torque_nm * p[L.D_PAIR_RATIO] / p[L.D_ETA_MESH]
    )
    w_in = ratio * p[L.D_FINAL_RATIO] * wheel_speed_rad_s
    x = t_var_in - variator_drag_torque(ratio, w_in, p)
    keep = 1.0 - variator_loss_share(ratio, p)
    t_var_out = x * ratio * keep if x >= 0.0 else x * ratio / keep
    if t_var_out >= 0.0:
        return t_var_out * p[L.D_FINAL_RATIO] * p[L.D_ETA_FINAL]
    return t_var_out * p[L.D_FINAL_RATIO] / p[L.D_ETA_FINAL]


@njit(**KERNEL)
def operating_point(wheel_speed_rad_s, wheel_torque_nm, ratio, motor_accel_rad_s2, p, out):
    """Motor/pinion operating point and power flows for a wheel demand at a variator ratio.

    Chain: motor = pinion -> helical pair (z_g/z_p) -> variator (ratio) -> final drive -> wheels, so
    ``motor speed = pair * ratio * final * wheel speed``.  Pinion load torque from
    :func:`pinion_torque_for_wheel` (constant mesh and final-drive efficiencies, the variator's ratio- and
    torque-dependent loss).  The motor also accelerates its rotor: ``T_motor = T_pinion + J dw/dt``.  The
    motor torque is clipped to its envelope (and, when ``D_REGEN_BEST_CAP`` is set, not below the torque of
    maximum recovered power ``-w / (2 k_copper)``); the rotor acceleration is imposed by the cycle and the
    ratio, so a clip reduces the pinion torque.  Wheel torque below the demand is the traction deficit, above
    it (less braking than asked) goes to the friction brakes.

    :param wheel_speed_rad_s: wheel speed, rad/s, >= 0.
    :param wheel_torque_nm: wheel torque demand, N m (negative: braking).
    :param ratio: variator speed ratio (input speed / output speed), > 0.
    :param motor_accel_rad_s2: motor angular acceleration, rad/s^2 (0: quasi-static).
    :param p: parameter vector (``M_*`` and ``D_*`` layout).
    :param out: float64 (N_OP,) result vector, overwritten.
    """
    total = p[L.D_PAIR_RATIO] * ratio * p[L.D_FINAL_RATIO]
    w_m = total * wheel_speed_rad_s
    t_load = pinion_torque_for_wheel(wheel_torque_nm, ratio, wheel_speed_rad_s, p)
    t_acc = p[L.M_ROTOR_INERTIA] * motor_accel_rad_s2
    t_req = t_load + t_acc
    t_hi = motor_max_torque(w_m, p)
    t_lo_envelope = motor_min_torque(w_m, p)
    t_lo = t_lo_envelope
    if p[L.D_REGEN_BEST_CAP] > 0.5:
        t_best = -w_m / (2.0 * p[L.M_K_COPPER])
        if t_best > t_lo:
            t_lo = t_best
    t_m = t_req
    limited = 0.0
    if t_m > t_hi:
        t_m = t_hi
        limited = 1.0
    elif t_m < t_lo:
        t_m = t_lo
        limited = 1.0
    if limited == 0.0:
        t_p = t_load
        t_w_del = wheel_torque_nm  # exact: no rounding residue counted as a deficit
    else:
        t_p = t_m - t_acc
        t_w_del = wheel_torque_for_pinion(t_p, ratio, wheel_speed_rad_s, p)
    deficit = wheel_torque_nm - t_w_del
    brake = 0.0
    if deficit < 0.0:
        brake = -deficit
        deficit = 0.0
    p_wheel = t_w_del * wheel_speed_rad_s
    p_pinion = t_p * w_m
    p_rotor = t_acc * w_m
    p_loss = motor_loss_power(t_m, w_m, p)
    out[L.OP_TOTAL_RATIO] = total
    out[L.OP_MOTOR_SPEED] = w_m
    out[L.OP_MOTOR_TORQUE_DEMAND] = t_req
    out[L.OP_MOTOR_TORQUE] = t_m
    out[L.OP_WHEEL_TORQUE_DEMAND] = wheel_torque_nm
    out[L.OP_WHEEL_TORQUE_DELIVERED] = t_w_del
    out[L.OP_TRACTION_DEFICIT] = deficit
    out[L.OP_FRICTION_BRAKE_TORQUE] = brake
    out[L.OP_WHEEL_POWER] = p_wheel
    out[L.OP_DRIVELINE_LOSS] = p_pinion - p_wheel
    out[L.OP_MOTOR_LOSS] = p_loss
    out[L.OP_ELECTRICAL_POWER] = p_pinion + p_rotor + p_loss
    out[L.OP_FRICTION_BRAKE_POWER] = brake * wheel_speed_rad_s
    out[L.OP_UNMET_POWER] = deficit * wheel_speed_rad_s
    out[L.OP_TORQUE_LIMITED] = limited
    out[L.OP_OVERSPEED] = 1.0 if w_m > p[L.M_MAX_SPEED] * _SPEED_TOL else 0.0
    out[L.OP_PINION_TORQUE] = t_p
    out[L.OP_ROTOR_POWER] = p_rotor
    out[L.OP_MOTOR_TORQUE_MAX] = t_hi
    out[L.OP_MOTOR_TORQUE_MIN] = t_lo_envelope


@njit(**KERNEL)
def operating_points(wheel_speed_rad_s, wheel_torque_nm, ratio, motor_accel_rad_s2, p, out):
    """:func:`operating_point` over flat arrays of equal length; row ``k`` of ``out`` (n, N_OP) per point."""
    for k in range(out.shape[0]):
        operating_point(wheel_speed_rad_s[k], wheel_torque_nm[k], ratio[k], motor_accel_rad_s2[k], p, out[k])


# ---------------------------------------------------------------- one control interval (the env step)
@njit(**KERNEL)
def ratio_path(ratio_start, ratio_command, t_s, rate_max, time_constant_s):
    """``(ratio, ratio rate)`` at time ``t_s`` after a step of the command to ``ratio_command``.

    The actuator is a first-order lag with rate saturation: ``di/dt = clip((i_c - i) / tau, -r_max,
    r_max)``.  While the error exceeds ``tau r_max`` the ratio moves at the limit, then it approaches the
    command exponentially with time constant ``tau``; ``tau = 0`` is the pure rate limit (the ratio holds once
    it reaches the command; at that instant the held side, rate 0, is returned).
    """
    err = ratio_command - ratio_start
    sign = 1.0 if err > 0.0 else (-1.0 if err < 0.0 else 0.0)
    e0 = abs(err)
    band = time_constant_s * rate_max
    t_sat = (e0 - band) / rate_max if e0 > band else 0.0
    if t_s < t_sat * (1.0 - 1e-9):
        return ratio_start + sign * rate_max * t_s, sign * rate_max
    if time_constant_s <= 0.0:
        return ratio_command, 0.0
    e1 = e0 if e0 < band else band
    decay = math.exp(-(t_s - t_sat) / time_constant_s)
    return ratio_command - sign * e1 * decay, sign * e1 * decay / time_constant_s


@njit(**KERNEL)
def ratio_command_for(ratio_start, ratio_end, dt_s, rate_max, time_constant_s):
    """The command that takes the ratio from ``ratio_start`` to ``ratio_end`` in ``dt_s`` (inverse of
    :func:`ratio_path`, which is monotone in the command); ``ratio_end`` when ``tau = 0`` or no move."""
    delta = ratio_end - ratio_start
    if time_constant_s <= 0.0 or delta == 0.0:
        return ratio_end
    sign = 1.0 if delta > 0.0 else -1.0
    a = abs(delta)
    tau = time_constant_s
    band = tau * rate_max
    e_lin = a / (1.0 - math.exp(-dt_s / tau))  # never saturated: a = e0 (1 - exp(-dt / tau))
    if e_lin <= band:
        return ratio_start + sign * e_lin
    # saturated for t_sat = dt - u, then the lag for u: a = r_max (dt - u) + band (1 - exp(-u / tau)),
    # decreasing in u; bisection on u in [0, dt]
    lo, hi = 0.0, dt_s
    for _ in range(80):
        u = 0.5 * (lo + hi)
        g = rate_max * (dt_s - u) + band * (1.0 - math.exp(-u / tau)) - a
        if g > 0.0:
            lo = u
        else:
            hi = u
    u = 0.5 * (lo + hi)
    return ratio_start + sign * (band + rate_max * (dt_s - u))


@njit(**KERNEL)
def ratio_profile(ratio_start, ratio_end, dt_s, rate_max, time_constant_s, out):
    """The variator ratio at ``n = out.shape[0]`` uniform times ``0 .. dt_s`` (both ends), into ``out``.

    The path of :func:`ratio_path` under the command that ends the step at ``ratio_end``
    (:func:`ratio_command_for`); the last sample is ``ratio_end`` exactly.  ``ratio_end`` must be reachable
    within ``dt_s`` (the caller checks).
    """
    n = out.shape[0]
    step_t = dt_s / (n - 1)
    cmd = ratio_command_for(ratio_start, ratio_end, dt_s, rate_max, time_constant_s)
    for k in range(n - 1):
        out[k] = ratio_path(ratio_start, cmd, k * step_t, rate_max, time_constant_s)[0]
    out[n - 1] = ratio_end


@njit(**KERNEL)
def interval_ramp_rows(
    dt_s,
    v_start_mps,
    v_end_mps,
    accel_mps2,
    grade_rad,
    ratio_start,
    ratio_end,
    c,
    p,
    time_out,
    ratio_out,
    rows,
    seg_rows,
    energy_out,
):
    """Operating points through one control interval and the energy of each flow (midpoint rule).

    The arithmetic of ``Drivetrain.interval_ramp`` (see there for the physics) in one call: breakpoints
    uniform in time (``n = time_out.shape[0]``), vehicle speed linear in time, the road load re-evaluated at
    each breakpoint, the ratio from :func:`ratio_profile`; segment midpoints with the segment's mean motor
    acceleration; each energy the sum over the segments of power times segment length, in segment order.

    :param dt_s: interval length, s.
    :param v_start_mps: vehicle speed at the interval start, m/s.
    :param v_end_mps: at the end, m/s.
    :param accel_mps2: interval acceleration, m/s^2.
    :param grade_rad: road grade, rad.
    :param ratio_start: variator ratio at the start.
    :param ratio_end: at the end (reachable at the rate limit).
    :param c: float64 (N_RAMP,) vehicle/driveline constants (``R_*`` layout).
    :param p: float64 (N_PARAMS,) motor/driveline parameters (``M_*``, ``D_*``).
    :param time_out: float64 (n,) out: times from the interval start, s.
    :param ratio_out: float64 (n,) out: ratios.
    :param rows: float64 (n, N_OP) out: breakpoint operating points.
    :param seg_rows: float64 (n - 1, N_OP) out: segment-midpoint operating points.
    :param energy_out: float64 (N_ENERGY,) out: energy of each flow, J (``E_*`` layout).
    """
    n = time_out.shape[0]
    step_frac = 1.0 / (n - 1)
    rate_max = c[L.R_RATE_MAX]
    tau = c[L.R_RATIO_TIME_CONSTANT]
    cmd = ratio_command_for(ratio_start, ratio_end, dt_s, rate_max, tau)
    standstill = v_start_mps == 0.0 and v_end_mps == 0.0
    steady = c[L.R_INERTIAL_MASS] * accel_mps2 + c[L.R_WEIGHT] * (
        c[L.R_ROLLING] * math.cos(grade_rad) + math.sin(grade_rad)
    )
    r_w = c[L.R_WHEEL_RADIUS]
    fixed = c[L.R_FIXED_RATIO]
    aero = c[L.R_AERO]
    ratio_profile(ratio_start, ratio_end, dt_s, rate_max, tau, ratio_out)
    for j in range(L.N_ENERGY):
        energy_out[j] = 0.0
    v_prev = 0.0  # the previous breakpoint's vehicle speed, road force and motor speed
    f_prev = 0.0
    w_prev = 0.0
    for k in range(n):
        frac = k * step_frac if k < n - 1 else 1.0
        t = frac * dt_s
        time_out[k] = t
        r = ratio_out[k]
        vk = v_start_mps + frac * (v_end_mps - v_start_mps)
        fk = 0.0 if standstill else steady + aero * vk * vk
        rr = ratio_path(ratio_start, cmd, t, rate_max, tau)[1]
        a_m = fixed * (rr * vk / r_w + r * accel_mps2 / r_w)
        operating_point(vk / r_w, fk * r_w, r, a_m, p, rows[k])
        wk = fixed * r * vk / r_w
        if k > 0:  # the segment [k - 1, k]: midpoint state, mean motor acceleration, energies
            v_mid = 0.5 * (vk + v_prev)
            r_mid = 0.5 * (r + ratio_out[k - 1])
            h = t - time_out[k - 1]
            seg_force = 0.0 if standstill else f_prev + aero * (v_mid * v_mid - v_prev * v_prev)
            seg = seg_rows[k - 1]
            operating_point(v_mid / r_w, seg_force * r_w, r_mid, (wk - w_prev) / h, p, seg)
            for j in range(len(L.ENERGY_POWER_COLUMNS)):
                energy_out[j] += seg[L.ENERGY_POWER_COLUMNS[j]] * h
            pe = seg[L.OP_ELECTRICAL_POWER] * h
            if pe > 0.0:
                energy_out[L.E_ELECTRICAL_DRAWN] += pe
            else:
                energy_out[L.E_ELECTRICAL_REGENERATED] -= pe
        v_prev = vk
        f_prev = fk
        w_prev = wk
