"""The whole chain from the wheel demand to the motor: ratios, clipping, power flows and the pinion ramps.

Chain (pinion on the motor shaft)::

    motor = pinion --(helical pair z_g/z_p = 68/25)--> variator (ratio i, the action) --(final drive)--> wheel
    n_motor = i_pair * i * i_final * n_wheel       T_pinion = T_motor - J_rotor dw/dt (J_rotor = 0 default)

MODEL.md writes ``n_motor = i * i_final * n_wheel``: its ``i_final`` is our ``i_pair * i_final`` (the fixed
reduction between variator and wheels, the helical pair included).

Driveline losses: the helical mesh and the final drive have constant torque efficiencies; the variator's loss
depends on its ratio and torque (:mod:`ecvt_gym.drivetrain.variator`; a constant efficiency when its loss
coefficients are zero).  Each stage passes torque forward divided by its efficiency when driving and
multiplied by it when braking (power flowing back); with constant efficiencies, ``T_pinion = T_wheel /
(R eta)`` driving and ``T_wheel eta / R`` braking, ``eta = eta_mesh eta_var eta_final``.  The loss power is
``P_pinion - P_wheel``, >= 0 whenever the wheels or the variator's input turn.

Demands the motor cannot meet at the chosen ratio are clipped (never silently): the drive torque that is not
delivered is the *traction deficit* (the vehicle would fall behind the cycle; the environment counts and
penalises it), the braking torque that is not recuperated goes to the *friction brakes* (the vehicle follows
the cycle, the energy is lost as heat).  When braking, the motor torque is also capped at ``-w / (2 k_c)``,
the torque of maximum recovered electrical power (beyond it more braking torque returns less energy, because
copper loss grows as T^2); a blended-braking controller does the same, and at low speed this fades
regeneration out naturally.

Energy bookkeeping, exact for every operating point and hence for any sum of them::

    P_electrical = P_wheel,delivered + P_driveline_loss + P_motor_loss + P_rotor   (P_rotor = J w dw/dt)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ecvt_gym._validation import check_broadcast, check_finite_array, check_int_range, check_range
from ecvt_gym.drivetrain import _kernels as K
from ecvt_gym.drivetrain import layout as L
from ecvt_gym.drivetrain.cycles import MAX_SPEED_KMH
from ecvt_gym.drivetrain.motor import TractionMotor
from ecvt_gym.drivetrain.results import OperatingPoint, OperatingPoints, PinionRamp
from ecvt_gym.drivetrain.variator import Variator
from ecvt_gym.drivetrain.vehicle import RoadLoad, VehicleParameters, WheelDemand

__all__ = ["DrivelineParameters", "Drivetrain", "OperatingPoint", "OperatingPoints", "PinionRamp"]

#: largest wheel torque demand accepted, N m (far beyond any road vehicle: a bound against garbage input)
MAX_WHEEL_TORQUE_NM = 1e6
#: largest motor angular acceleration accepted, rad/s^2 (the same kind of bound)
MAX_MOTOR_ACCELERATION_RAD_S2 = 1e7
#: most breakpoints of one interval ramp
MAX_RAMP_POINTS = 100_000


@dataclass(frozen=True)
class DrivelineParameters:
    """Fixed ratios and efficiencies of the driveline (the variator has its own).

    :param pair_ratio: helical pair ratio z_g / z_p, dimensionless (68/25 = 2.72, the default gear pair).
    :param final_drive_ratio: final drive (differential) ratio, dimensionless (2.5).
    :param mesh_efficiency: helical pair efficiency, dimensionless (0.985: ground helical gears lose 1-2 %).
    :param final_drive_efficiency: final drive efficiency, dimensionless (0.98).
    :param regen_at_best_recovery: cap the braking motor torque at the maximum-recovery torque
        ``-w / (2 k_c)`` (True) or only at the motor's generating envelope (False).
    """

    pair_ratio: float = 68.0 / 25.0
    final_drive_ratio: float = 2.5
    mesh_efficiency: float = 0.985
    final_drive_efficiency: float = 0.98
    regen_at_best_recovery: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "pair_ratio", check_range("pair_ratio", self.pair_ratio, 0.1, 20.0))
        object.__setattr__(
            self, "final_drive_ratio", check_range("final_drive_ratio", self.final_drive_ratio, 0.5, 20.0)
        )
        object.__setattr__(
            self,
            "mesh_efficiency",
            check_range("mesh_efficiency", self.mesh_efficiency, 0.5, 1.0, low_inclusive=False),
        )
        object.__setattr__(
            self,
            "final_drive_efficiency",
            check_range("final_drive_efficiency", self.final_drive_efficiency, 0.5, 1.0, low_inclusive=False),
        )
        if not isinstance(self.regen_at_best_recovery, (bool, np.bool_)):
            raise TypeError(f"regen_at_best_recovery must be a bool, got {self.regen_at_best_recovery!r}")

    @classmethod
    def for_gear(cls, gear: object, **parameters: float | bool) -> DrivelineParameters:
        """Driveline whose pair ratio is the gear pair's ``teeth_gear / teeth_pinion``.

        :param gear: a :class:`ecvt_gym.gear.HelicalGearPair` (anything with ``teeth_pinion`` and
            ``teeth_gear``).
        :param parameters: the other :class:`DrivelineParameters` fields.
        """
        try:
            z_p = int(gear.teeth_pinion)  # type: ignore[attr-defined]
            z_g = int(gear.teeth_gear)  # type: ignore[attr-defined]
        except AttributeError:
            raise TypeError(
                f"gear must have teeth_pinion and teeth_gear (a HelicalGearPair), got {type(gear).__name__}"
            ) from None
        if "pair_ratio" in parameters:
            raise TypeError("pair_ratio is taken from the gear; do not pass it to for_gear")
        return cls(pair_ratio=z_g / z_p, **parameters)  # type: ignore[arg-type]


class Drivetrain:
    """Vehicle, motor, variator and fixed driveline composed into the chain the environment drives.

    :param vehicle: vehicle parameters (default: compact EV).
    :param motor: traction motor (default: calibrated 80 kW / 200 N m / 16000 rpm).
    :param variator: variator (default: ratio 0.5-2.5 at 1.5 per second).
    :param driveline: fixed ratios and efficiencies (default: 68/25 pair, 2.5 final drive).
    """

    def __init__(
        self,
        vehicle: VehicleParameters | None = None,
        motor: TractionMotor | None = None,
        variator: Variator | None = None,
        driveline: DrivelineParameters | None = None,
    ) -> None:
        self.vehicle = VehicleParameters() if vehicle is None else vehicle
        self.motor = TractionMotor() if motor is None else motor
        self.variator = Variator() if variator is None else variator
        self.driveline = DrivelineParameters() if driveline is None else driveline
        for name, obj, cls in (
            ("vehicle", self.vehicle, VehicleParameters),
            ("motor", self.motor, TractionMotor),
            ("variator", self.variator, Variator),
            ("driveline", self.driveline, DrivelineParameters),
        ):
            if not isinstance(obj, cls):
                raise TypeError(f"{name} must be a {cls.__name__}, got {type(obj).__name__}")
        self.road_load = RoadLoad(self.vehicle)
        p = np.zeros(L.N_PARAMS, dtype=np.float64)
        p[: L.N_MOTOR] = self.motor.param_vector
        p[L.D_PAIR_RATIO] = self.driveline.pair_ratio
        p[L.D_FINAL_RATIO] = self.driveline.final_drive_ratio
        p[L.D_ETA_MESH] = self.driveline.mesh_efficiency
        p[L.D_ETA_VARIATOR] = self.variator.efficiency
        p[L.D_ETA_FINAL] = self.driveline.final_drive_efficiency
        p[L.D_REGEN_BEST_CAP] = 1.0 if self.driveline.regen_at_best_recovery else 0.0
        p[L.D_VAR_RATIO_LOSS] = self.variator.ratio_loss_per_log_ratio
        p[L.D_VAR_DRAG_TORQUE] = self.variator.drag_torque_nm
        p.setflags(write=False)
        self._params = p
        veh = self.vehicle
        c = np.zeros(L.N_RAMP, dtype=np.float64)
        c[L.R_INERTIAL_MASS] = veh.inertial_mass_kg
        c[L.R_WEIGHT] = veh.mass_kg * veh.gravity_mps2
        c[L.R_ROLLING] = veh.rolling_resistance_coefficient
        c[L.R_AERO] = veh.aero_coefficient_n_s2_per_m2
        c[L.R_WHEEL_RADIUS] = veh.wheel_radius_m
        c[L.R_FIXED_RATIO] = self.driveline.pair_ratio * self.driveline.final_drive_ratio
        c[L.R_RATE_MAX] = self.variator.max_ratio_rate_per_s
        c[L.R_RATIO_TIME_CONSTANT] = self.variator.ratio_time_constant_s
        c.setflags(write=False)
        self._ramp_constants = c
        #: highest wheel speed accepted, rad/s: the cycles' speed limit MAX_SPEED_KMH at this wheel radius
        self.max_wheel_speed_rad_s = MAX_SPEED_KMH / 3.6 / veh.wheel_radius_m

    # ------------------------------------------------------------------ ratios
    @property
    def param_vector(self) -> np.ndarray:
        """The motor and driveline parameters the kernels read, float64 (``layout.N_PARAMS``,), read-only.

        Entries ``layout.M_*`` (motor, SI units) then ``layout.D_*`` (ratios, efficiencies); the same array on
        every call (it cannot be written).
        """
        return self._params

    @property
    def driveline_efficiency(self) -> float:
        """``eta_mesh eta_variator eta_final``, dimensionless: the chain's torque efficiency at ratio 1
        without the variator's drag torque (exact for a constant-efficiency variator, the plain
        :class:`Variator`; the push-belt model's losses also depend on ratio and torque)."""
        d = self.driveline
        return d.mesh_efficiency * self.variator.efficiency * d.final_drive_efficiency

    def total_ratio(self, ratio: float) -> float:
        """Motor speed over wheel speed, ``pair * ratio * final``.

        :param ratio: variator ratio.
        """
        r = check_range("ratio", ratio, self.variator.ratio_min, self.variator.ratio_max)
        return self.driveline.pair_ratio * r * self.driveline.final_drive_ratio

    def ratio_limit_for_speed(self, wheel_speed_rad_s: float) -> float:
        """Highest variator ratio that keeps the motor at or below its maximum speed (within the range).

        :param wheel_speed_rad_s: wheel speed, rad/s, in ``[0, max_wheel_speed_rad_s]``.
        :return: the ratio; ``ratio_max`` at standstill; ``ratio_min`` if even that overspeeds the motor.
        """
        w = check_range("wheel_speed_rad_s", wheel_speed_rad_s, 0.0, self.max_wheel_speed_rad_s, "rad/s")
        if w == 0.0:
            return self.variator.ratio_max
        r = self.motor.max_speed_rad_s / (w * self.driveline.pair_ratio * self.driveline.final_drive_ratio)
        return min(max(r, self.variator.ratio_min), self.variator.ratio_max)

    # ------------------------------------------------------------------ operating points
    def _input_ranges(self) -> tuple[tuple[str, float, float, str], ...]:
        """``(name, low, high, unit)`` of the operating-point inputs, in argument order (bounds inclusive)."""
        return (
            ("wheel_speed_rad_s", 0.0, self.max_wheel_speed_rad_s, "rad/s"),
            ("wheel_torque_nm", -MAX_WHEEL_TORQUE_NM, MAX_WHEEL_TORQUE_NM, "N m"),
            ("ratio", self.variator.ratio_min, self.variator.ratio_max, ""),
            (
                "motor_acceleration_rad_s2",
                -MAX_MOTOR_ACCELERATION_RAD_S2,
                MAX_MOTOR_ACCELERATION_RAD_S2,
                "rad/s^2",
            ),
        )

    def operating_point(
        self,
        wheel_speed_rad_s: float,
        wheel_torque_nm: float,
        ratio: float,
        motor_acceleration_rad_s2: float = 0.0,
    ) -> OperatingPoint:
        """The chain's operating point for a wheel demand at a variator ratio.

        :param wheel_speed_rad_s: wheel speed, rad/s, in ``[0, max_wheel_speed_rad_s]``.
        :param wheel_torque_nm: wheel torque demand, N m (negative: braking), ``|T| <= MAX_WHEEL_TORQUE_NM``.
        :param ratio: variator ratio in ``[ratio_min, ratio_max]``.
        :param motor_acceleration_rad_s2: motor angular acceleration, rad/s^2; only matters with a rotor
            inertia (``TractionMotor.rotor_inertia_kg_m2 > 0``).
        :return: the :class:`OperatingPoint` (motor speed and torque clipped to the envelope, power flows).
        """
        values = (wheel_speed_rad_s, wheel_torque_nm, ratio, motor_acceleration_rad_s2)
        w, t, r, a = (
            check_range(name, value, low, high, unit)
            for (name, low, high, unit), value in zip(self._input_ranges(), values, strict=True)
        )
        row = np.empty(L.N_OP, dtype=np.float64)
        K.operating_point(w, t, r, a, self._params, row)
        return OperatingPoint.from_row(r, row)

    def operating_points(
        self,
        wheel_speed_rad_s: object,
        wheel_torque_nm: object,
        ratio: object,
        motor_acceleration_rad_s2: object = 0.0,
    ) -> OperatingPoints:
        """Vectorised :meth:`operating_point`: its parameters as arrays (or scalars) broadcast together, in
        the same ranges; the :class:`OperatingPoints` hold 1-D arrays, flattened in C order."""
        w = check_finite_array("wheel_speed_rad_s", wheel_speed_rad_s, min_len=1)
        t = check_finite_array("wheel_torque_nm", wheel_torque_nm, min_len=1)
        r = check_finite_array("ratio", ratio, min_len=1)
        a = check_finite_array("motor_acceleration_rad_s2", motor_acceleration_rad_s2, min_len=1)
        w, t, r, a = (
            x.ravel()
            for x in check_broadcast(
                wheel_speed_rad_s=w, wheel_torque_nm=t, ratio=r, motor_acceleration_rad_s2=a
            )
        )
        for (name, low, high, unit), values in zip(self._input_ranges(), (w, t, r, a), strict=True):
            outside = (values < low) | (values > high)
            if outside.any():
                bad = float(values[outside][0])
                raise ValueError(f"{name} must be in [{low:g}, {high:g}] {unit} everywhere, got {bad!r}")
        out = np.empty((w.size, L.N_OP), dtype=np.float64)
        K.operating_points(w, t, r, a, self._params, out)
        return OperatingPoints.from_rows(r, out)

    def cycle_operating_points(self, demand: WheelDemand, ratio: object) -> OperatingPoints:
        """Operating points on every interval of a wheel demand (interval-mean speed and torque).

        The ratio is held over each interval; with a rotor inertia, the motor also supplies the rotor's share
        of the vehicle acceleration (``J R a / r_wheel``).  Ratio changes inside an interval are the business
        of :meth:`interval_ramp`.

        :param demand: from :meth:`RoadLoad.wheel_demand`.
        :param ratio: one ratio for the whole cycle or one per interval.
        """
        if not isinstance(demand, WheelDemand):
            raise TypeError(f"demand must be a WheelDemand, got {type(demand).__name__}")
        r = check_finite_array("ratio", ratio, min_len=1)
        total = self.driveline.pair_ratio * r * self.driveline.final_drive_ratio
        accel = total * demand.acceleration_mps2 / self.vehicle.wheel_radius_m
        return self.operating_points(demand.wheel_speed_rad_s, demand.wheel_torque_nm, r, accel)

    # ------------------------------------------------------------------ one control interval
    def interval_ramp(
        self, demand: WheelDemand, index: int, ratio_start: float, ratio_end: float, n_points: int = 9
    ) -> PinionRamp:
        """The chain through interval ``index`` of a wheel demand at ``n_points`` breakpoints uniform in time.

        The vehicle speed is linear in time over the interval (constant acceleration), the road load is
        re-evaluated at each breakpoint (aerodynamic drag follows v^2), and the ratio follows
        :meth:`Variator.ratio_profile`.  Each breakpoint is clipped to the motor envelope.  With a rotor
        inertia, the motor acceleration ``d(R w_wheel)/dt = R' w_wheel + R w_wheel'`` is taken from the same
        profiles (``R'`` is the ratio rate while the ratio moves, 0 once it holds, the held side at the kink).
        Between breakpoints, the segment midpoints carry the segment's mean motor acceleration; the energies
        are their powers times the segment lengths.

        One compiled call after scalar checks: cheap enough for every step of a step loop, which reads the
        arrays of the returned ramp (``rows``, ``energy_flows_j``, ...; :mod:`ecvt_gym.drivetrain.layout`).

        :param demand: from :meth:`RoadLoad.wheel_demand`.
        :param index: interval index in ``[0, demand.n_intervals - 1]``.
        :param ratio_start: ratio at the interval start, in the variator's range.
        :param ratio_end: ratio at the interval end, reachable at the rate limit (e.g. from
            :meth:`Variator.apply`).
        :param n_points: number of breakpoints, in ``[2, MAX_RAMP_POINTS]``.
        :return: the :class:`PinionRamp`.
        """
        if type(demand) is not WheelDemand and not isinstance(demand, WheelDemand):
            raise TypeError(f"demand must be a WheelDemand, got {type(demand).__name__}")
        n_intervals = demand.time_s.shape[0]
        k = index
        if not (type(k) is int and 0 <= k < n_intervals):
            k = check_int_range("index", index, 0, n_intervals - 1)
        n = n_points
        if not (type(n) is int and 2 <= n <= MAX_RAMP_POINTS):
            n = check_int_range("n_points", n_points, 2, MAX_RAMP_POINTS)
        dt = demand.dt_s  # a finite float > 0 (WheelDemand checks it)
        r0, r1 = self.variator.check_move(ratio_start, ratio_end, dt)
        time_s = np.empty(n)
        ratio = np.empty(n)
        rows = np.empty((n, L.N_OP))
        segment_rows = np.empty((n - 1, L.N_OP))
        energy = np.empty(L.N_ENERGY)
        K.interval_ramp_rows(
            dt,
            demand.vehicle_speed_start_mps.item(k),  # Python floats: the fastest kernel dispatch
            demand.vehicle_speed_end_mps.item(k),
            demand.acceleration_mps2.item(k),
            demand.grade_rad.item(k),
            r0,
            r1,
            self._ramp_constants,
            self._params,
            time_s,
            ratio,
            rows,
            segment_rows,
            energy,
        )
        for arr in (time_s, ratio, rows, segment_rows, energy):
            arr.setflags(write=False)
        return PinionRamp(time_s, ratio, rows, segment_rows, energy)
