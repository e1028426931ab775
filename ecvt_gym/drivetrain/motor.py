"""Traction motor: torque envelope, motoring and regenerative limits, and a loss-power model.

The motor is a permanent-magnet synchronous machine described by its envelope and by its loss power
``P_loss(T, w)`` (never by an efficiency alone, which is undefined at zero power)::

    copper      k_c (T^2 + T_fw(w)^2)          k_c = P_cu,peak / T_peak^2
                T_fw(w) = c_fw T_peak (1 - w_b/w) / (1 - w_b/w_max)   for w > w_b, else 0
    iron        P_fe,b [(1 - s_e) x + s_e x^2]  x = w / w_b <= 1   (hysteresis ~ f, eddy ~ f^2, full flux)
                P_fe,b [(1 - s_e) / x + s_e]     x > 1              (flux ~ w_b / w at the voltage limit)
    mechanical  P_f,max (w / w_max) + P_w,max (w / w_max)^3            (bearing friction, windage)

``T_fw`` is the field-weakening d-axis current expressed in torque units: above base speed the inverter must
drive a d-axis current that grows towards ``c_fw`` times the peak-torque current at maximum speed, and it
heats the copper whatever the torque.  Losses depend on ``|T|`` and ``|w|``: generating uses the same
current and flux, hence the same losses.  The electrical (DC-side) power is ``P_el = T w + P_loss`` in both
quadrants.

Calibration (:meth:`TractionMotor.calibrated`): the *shape* of the loss map comes from the five physical loss
figures (copper loss at peak torque, iron loss at base speed and its eddy share, friction and windage at
maximum speed); all of them are then multiplied by one factor so that the best efficiency on the motoring
envelope equals the target.  Scaling every loss by one factor leaves the location of the optimum unchanged
(the optimum minimises ``P_loss / P_mech``), so the procedure is closed-form after one 2-D minimisation.  The
defaults are that calibration for a 96.5 % peak, inside the 96-97 % measured for the 2010 Prius and 2011 Leaf
traction motors (ORNL benchmark reports).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from ecvt_gym._validation import check_broadcast, check_finite_array, check_int_range, check_range
from ecvt_gym.drivetrain import _kernels as K
from ecvt_gym.drivetrain import layout as L

__all__ = ["TractionMotor", "EfficiencyMap"]

_RPM_TO_RAD_S = math.pi / 30.0


def _torque_speed(torque_nm: object, speed_rad_s: object) -> tuple[np.ndarray, np.ndarray]:
    t = check_finite_array("torque_nm", torque_nm, min_len=1)
    w = check_finite_array("speed_rad_s", speed_rad_s, min_len=1)
    t, w = check_broadcast(torque_nm=t, speed_rad_s=w)
    return t, w


def _finite_scalar(name: str, value: object) -> float | None:
    """``float(value)`` for a finite real scalar, ``None`` for an array; raises on bad scalars."""
    if isinstance(value, (float, int, np.floating, np.integer)) and not isinstance(value, bool):
        out = float(value)
        if not math.isfinite(out):
            raise ValueError(f"{name} must be finite, got {out!r}")
        return out
    if isinstance(value, bool):
        raise TypeError(f"{name} must be a real number, got bool {value!r}")
    return None


@dataclass(frozen=True, eq=False)
class EfficiencyMap:
    """Motor efficiency on a speed x torque grid (one quadrant).

    Arrays indexed ``[i_torque, i_speed]``.  ``efficiency`` is output over input power: ``P_mech / P_el`` when
    motoring, ``P_el / P_mech`` (both negative) when generating; it is finite everywhere because the grid
    excludes zero speed and zero torque.  Generating efficiency is negative where the losses exceed the
    mechanical input (the machine then draws power).  Points beyond the envelope are computed too and flagged
    by ``within_envelope``.

    :param speed_rpm: grid speeds, rpm, (n_speed,).
    :param torque_nm: grid torques, N m, (n_torque,) (negative when generating).
    :param mechanical_power_w: ``T w``, W.
    :param loss_power_w: motor loss power, W.
    :param electrical_power_w: DC-side power, W.
    :param efficiency: output / input power, dimensionless.
    :param within_envelope: True where the point lies inside the torque envelope.
    :param generating: True for the generating quadrant.
    """

    speed_rpm: np.ndarray
    torque_nm: np.ndarray
    mechanical_power_w: np.ndarray
    loss_power_w: np.ndarray
    electrical_power_w: np.ndarray
    efficiency: np.ndarray
    within_envelope: np.ndarray
    generating: bool

    def peak(self) -> tuple[float, float, float]:
        """Best efficiency on the grid inside the envelope: ``(efficiency, speed_rpm, torque_nm)``."""
        eta = np.where(self.within_envelope, self.efficiency, -np.inf)
        i, j = np.unravel_index(int(np.argmax(eta)), eta.shape)
        return float(self.efficiency[i, j]), float(self.speed_rpm[j]), float(self.torque_nm[i])


@dataclass(frozen=True)
class TractionMotor:
    """Traction motor of a compact EV (PMSM); defaults calibrated to a 96.5 % peak efficiency.

    Envelope: ``peak_torque_nm`` up to the base speed ``w_b = peak_power / peak_torque`` (3820 rpm by
    default), constant power above it, nothing above ``max_speed_rpm``; generating mirrors it with its own
    torque and power limits.

    :param peak_torque_nm: motoring peak torque, N m (200; Prius 2010: 207 N m).
    :param peak_power_kw: motoring peak power, kW (80; Prius 2010: 60 kW, Leaf 2011: 80 kW).
    :param max_speed_rpm: maximum speed, rpm (16000: the paper's pinion speed range; Prius 2010: 13500).
    :param regen_torque_nm: generating torque limit (magnitude), N m (200).
    :param regen_power_kw: generating power limit (magnitude), kW (60: battery charge-power limit of a
        ~40 kWh pack at ~1.5C).
    :param copper_loss_at_peak_torque_w: winding loss at peak torque (q-axis current only), W (3905.1;
        calibrated, shape value 5000).
    :param field_weakening_current_share: d-axis current at maximum speed as a share of the peak-torque
        current, dimensionless (0.9: an interior-PM machine with a 4:1 constant-power speed range runs
        near its characteristic current at maximum speed).
    :param iron_loss_at_base_speed_w: no-load iron loss at base speed, W (702.9; calibrated, shape 900).
    :param eddy_current_share: eddy-current share of that iron loss, dimensionless (0.5).
    :param friction_loss_at_max_speed_w: bearing and seal friction loss at maximum speed, W (117.2;
        calibrated, shape 150).
    :param windage_loss_at_max_speed_w: windage (rotor air drag) loss at maximum speed, W (312.4;
        calibrated, shape 400).
    :param rotor_inertia_kg_m2: inertia of rotor, motor shaft and pinion about the motor axis, kg m^2
        (0: off, the pinion torque then equals the motor torque; ~0.02 for a 9 kg rotor of 65 mm radius).
        When set, the motor also supplies ``J dw/dt``: ratio changes and accelerations cost torque and energy.
    """

    peak_torque_nm: float = 200.0
    peak_power_kw: float = 80.0
    max_speed_rpm: float = 16000.0
    regen_torque_nm: float = 200.0
    regen_power_kw: float = 60.0
    copper_loss_at_peak_torque_w: float = 3905.1
    field_weakening_current_share: float = 0.9
    iron_loss_at_base_speed_w: float = 702.9
    eddy_current_share: float = 0.5
    friction_loss_at_max_speed_w: float = 117.2
    windage_loss_at_max_speed_w: float = 312.4
    rotor_inertia_kg_m2: float = 0.0

    def __post_init__(self) -> None:
        chk = [
            ("peak_torque_nm", 1.0, 5000.0, "N m"),
            ("peak_power_kw", 0.1, 2000.0, "kW"),
            ("max_speed_rpm", 100.0, 50000.0, "rpm"),
            ("regen_torque_nm", 0.0, 5000.0, "N m"),
            ("regen_power_kw", 0.0, 2000.0, "kW"),
            ("copper_loss_at_peak_torque_w", 0.0, 1e6, "W"),
            ("field_weakening_current_share", 0.0, 2.0, ""),
            ("iron_loss_at_base_speed_w", 0.0, 1e6, "W"),
            ("eddy_current_share", 0.0, 1.0, ""),
            ("friction_loss_at_max_speed_w", 0.0, 1e6, "W"),
            ("windage_loss_at_max_speed_w", 0.0, 1e6, "W"),
            ("rotor_inertia_kg_m2", 0.0, 10.0, "kg m^2"),
        ]
        for name, lo, hi, unit in chk:
            object.__setattr__(self, name, check_range(name, getattr(self, name), lo, hi, unit))
        if self.copper_loss_at_peak_torque_w <= 0.0:
            raise ValueError(
                "copper_loss_at_peak_torque_w must be > 0 W (a lossless winding makes the "
                f"regeneration optimum undefined), got {self.copper_loss_at_peak_torque_w!r}"
            )
        if self.base_speed_rpm >= self.max_speed_rpm:
            raise ValueError(
                f"peak_power_kw / peak_torque_nm gives a base speed of {self.base_speed_rpm:.1f} rpm, which "
                f"must be below max_speed_rpm = {self.max_speed_rpm:g} rpm"
            )
        object.__setattr__(self, "_params", self._build_vector())

    # ------------------------------------------------------------------ derived
    @property
    def base_speed_rad_s(self) -> float:
        """Base (corner) speed ``peak_power / peak_torque``, rad/s."""
        return self.peak_power_kw * 1000.0 / self.peak_torque_nm

    @property
    def base_speed_rpm(self) -> float:
        """Base (corner) speed, rpm."""
        return self.base_speed_rad_s / _RPM_TO_RAD_S

    @property
    def max_speed_rad_s(self) -> float:
        """Maximum speed, rad/s."""
        return self.max_speed_rpm * _RPM_TO_RAD_S

    @property
    def copper_loss_coefficient_w_per_nm2(self) -> float:
        """``k_c = P_cu,peak / T_peak^2``, W/(N m)^2."""
        return self.copper_loss_at_peak_torque_w / self.peak_torque_nm**2

    @property
    def param_vector(self) -> np.ndarray:
        """The motor part of the kernel parameter vector, float64 (``layout.N_MOTOR``,), read-only (entries
        ``layout.M_*``, SI units)."""
        return self._params  # type: ignore[attr-defined]

    def _build_vector(self) -> np.ndarray:
        p = np.zeros(L.N_MOTOR, dtype=np.float64)
        p[L.M_PEAK_TORQUE] = self.peak_torque_nm
        p[L.M_PEAK_POWER] = self.peak_power_kw * 1000.0
        p[L.M_MAX_SPEED] = self.max_speed_rad_s
        p[L.M_REGEN_TORQUE] = self.regen_torque_nm
        p[L.M_REGEN_POWER] = self.regen_power_kw * 1000.0
        p[L.M_K_COPPER] = self.copper_loss_coefficient_w_per_nm2
        p[L.M_FW_TORQUE] = self.field_weakening_current_share * self.peak_torque_nm
        p[L.M_IRON_BASE] = self.iron_loss_at_base_speed_w
        p[L.M_EDDY_SHARE] = self.eddy_current_share
        p[L.M_FRICTION_MAX] = self.friction_loss_at_max_speed_w
        p[L.M_WINDAGE_MAX] = self.windage_loss_at_max_speed_w
        p[L.M_BASE_SPEED] = self.base_speed_rad_s
        p[L.M_ROTOR_INERTIA] = self.rotor_inertia_kg_m2
        p.setflags(write=False)
        return p

    # ------------------------------------------------------------------ envelope
    def max_torque_nm(self, speed_rad_s: object) -> float | np.ndarray:
        """Motoring torque limit (>= 0), N m, at a speed in rad/s (sign ignored; 0 above max speed).

        :param speed_rad_s: motor speed, rad/s, scalar or array.
        """
        return self._envelope_side(speed_rad_s, K.motor_max_torque, 0)

    def min_torque_nm(self, speed_rad_s: object) -> float | np.ndarray:
        """Generating torque limit (<= 0), N m, at a speed in rad/s (sign ignored; 0 above max speed).

        :param speed_rad_s: motor speed, rad/s, scalar or array.
        """
        return self._envelope_side(speed_rad_s, K.motor_min_torque, 1)

    def _envelope_side(self, speed_rad_s: object, scalar_kernel: object, side: int) -> float | np.ndarray:
        s = _finite_scalar("speed_rad_s", speed_rad_s)
        if s is not None:
            return scalar_kernel(s, self._params)  # type: ignore[attr-defined, operator]
        return self._envelope(speed_rad_s)[side]

    def _envelope(self, speed_rad_s: object) -> tuple[np.ndarray, np.ndarray]:
        w = check_finite_array("speed_rad_s", speed_rad_s, min_len=1)
        hi = np.empty(w.size)
        lo = np.empty(w.size)
        K.motor_envelope_array(w.ravel(), self._params, hi, lo)  # type: ignore[attr-defined]
        return hi.reshape(w.shape), lo.reshape(w.shape)

    def clip_torque(
        self, torque_nm: object, speed_rad_s: object
    ) -> tuple[float | np.ndarray, float | np.ndarray]:
        """Clip a torque demand to the envelope.

        :param torque_nm: demanded motor torque, N m (negative: generating).
        :param speed_rad_s: motor speed, rad/s.
        :return: ``(clipped_torque_nm, unmet_torque_nm)`` with ``unmet = demand - clipped`` (zero inside the
            envelope; positive for an unmet drive demand, negative for an unmet braking demand).
        """
        t = _finite_scalar("torque_nm", torque_nm)
        w = _finite_scalar("speed_rad_s", speed_rad_s)
        if t is not None and w is not None:
            hi = K.motor_max_torque(w, self._params)  # type: ignore[attr-defined]
            lo = K.motor_min_torque(w, self._params)  # type: ignore[attr-defined]
            c = min(max(t, lo), hi)
            return c, t - c
        tt, ww = _torque_speed(torque_nm, speed_rad_s)
        hi, lo = self._envelope(ww)
        c = np.clip(tt, lo, hi)
        return c, tt - c

    # ------------------------------------------------------------------ losses
    def loss_power_w(self, torque_nm: object, speed_rad_s: object) -> float | np.ndarray:
        """Motor loss power (copper + iron + mechanical), W; >= 0, finite everywhere, zero power included.

        :param torque_nm: motor torque, N m (either sign).
        :param speed_rad_s: motor speed, rad/s (either sign).
        """
        t = _finite_scalar("torque_nm", torque_nm)
        w = _finite_scalar("speed_rad_s", speed_rad_s)
        if t is not None and w is not None:
            return K.motor_loss_power(t, w, self._params)  # type: ignore[attr-defined]
        tt, ww = _torque_speed(torque_nm, speed_rad_s)
        out = np.empty(tt.size)
        K.motor_loss_power_array(tt.ravel(), ww.ravel(), self._params, out)  # type: ignore[attr-defined]
        return out.reshape(tt.shape)

    def loss_components_w(self, torque_nm: object, speed_rad_s: object) -> dict[str, np.ndarray]:
        """Loss power split into ``"copper"``, ``"iron"`` and ``"mechanical"`` arrays, W.

        :param torque_nm: motor torque, N m.
        :param speed_rad_s: motor speed, rad/s.
        """
        tt, ww = _torque_speed(torque_nm, speed_rad_s)
        out = np.empty((3, tt.size))
        K.motor_loss_components_array(tt.ravel(), ww.ravel(), self._params, out)  # type: ignore[attr-defined]
        return {
            "copper": out[0].reshape(tt.shape),
            "iron": out[1].reshape(tt.shape),
            "mechanical": out[2].reshape(tt.shape),
        }

    def electrical_power_w(self, torque_nm: object, speed_rad_s: object) -> float | np.ndarray:
        """DC-side electrical power ``T w + P_loss``, W (negative: the motor charges the battery).

        :param torque_nm: motor torque, N m (negative: generating).
        :param speed_rad_s: motor speed, rad/s (>= 0 in the vehicle).
        """
        t = _finite_scalar("torque_nm", torque_nm)
        w = _finite_scalar("speed_rad_s", speed_rad_s)
        if t is not None and w is not None:
            return t * w + K.motor_loss_power(t, w, self._params)  # type: ignore[attr-defined]
        tt, ww = _torque_speed(torque_nm, speed_rad_s)
        return tt * ww + self.loss_power_w(tt, ww)

    # ------------------------------------------------------------------ maps
    def efficiency_map(
        self,
        speed_rpm: object | None = None,
        torque_nm: object | None = None,
        n_speed: int = 161,
        n_torque: int = 101,
        generating: bool = False,
    ) -> EfficiencyMap:
        """Efficiency over a speed x torque grid (one quadrant).

        :param speed_rpm: grid speeds, rpm, all > 0 (default ``n_speed`` points from 1 % to 100 % of the
            maximum speed).
        :param torque_nm: grid torques, N m, all > 0 (all < 0 if ``generating``); default ``n_torque`` points
            from 1 % to 100 % of the peak (or regen) torque.
        :param n_speed: number of default speeds, in [2, 4001].
        :param n_torque: number of default torques, in [2, 4001].
        :param generating: map the generating quadrant instead of motoring.
        :return: the :class:`EfficiencyMap`.
        """
        if not isinstance(generating, (bool, np.bool_)):
            raise TypeError(f"generating must be a bool, got {type(generating).__name__}")
        if speed_rpm is None:
            n_speed = check_int_range("n_speed", n_speed, 2, 4001)
            s = np.linspace(0.01, 1.0, n_speed) * self.max_speed_rpm
        else:
            s = check_finite_array("speed_rpm", speed_rpm, ndim=1)
            if np.any(s <= 0.0):
                raise ValueError(
                    "speed_rpm must be > 0 rpm everywhere (efficiency is undefined at zero speed)"
                )
        t_lim = self.regen_torque_nm if generating else self.peak_torque_nm
        if torque_nm is None:
            n_torque = check_int_range("n_torque", n_torque, 2, 4001)
            if t_lim <= 0.0:
                raise ValueError("regen_torque_nm is 0: there is no generating quadrant to map")
            t = np.linspace(0.01, 1.0, n_torque) * t_lim * (-1.0 if generating else 1.0)
        else:
            t = check_finite_array("torque_nm", torque_nm, ndim=1)
            if generating and np.any(t >= 0.0):
                raise ValueError("torque_nm must be < 0 N m everywhere when generating=True")
            if not generating and np.any(t <= 0.0):
                raise ValueError(
                    "torque_nm must be > 0 N m everywhere (efficiency is undefined at zero torque)"
                )
        w = s * _RPM_TO_RAD_S
        tt, ww = np.meshgrid(t, w, indexing="ij")
        p_mech = tt * ww
        p_loss = self.loss_power_w(tt, ww)
        p_el = p_mech + p_loss
        eta = p_el / p_mech if generating else p_mech / p_el
        hi, lo = self._envelope(ww)
        inside = (tt >= lo) & (tt <= hi)
        return EfficiencyMap(
            speed_rpm=s,
            torque_nm=t,
            mechanical_power_w=p_mech,
            loss_power_w=p_loss,
            electrical_power_w=p_el,
            efficiency=eta,
            within_envelope=inside,
            generating=bool(generating),
        )

    def peak_efficiency(self) -> tuple[float, float, float]:
        """Best motoring efficiency inside the envelope: ``(efficiency, speed_rpm, torque_nm)``.

        Found by a 241 x 201 grid search refined by a bounded Nelder-Mead minimisation of ``P_loss / P_mech``.
        """
        from scipy.optimize import minimize

        m = self.efficiency_map(n_speed=241, n_torque=201)
        _, s0, t0 = m.peak()
        w_max = self.max_speed_rad_s
        t_pk = self.peak_torque_nm

        def loss_ratio(z: np.ndarray) -> float:
            w = float(np.clip(z[0], 1e-3, 1.0)) * w_max
            t = float(np.clip(z[1], 1e-3, 1.0)) * t_pk
            t = min(t, K.motor_max_torque(w, self._params))  # type: ignore[attr-defined]
            return K.motor_loss_power(t, w, self._params) / (t * w)  # type: ignore[attr-defined]

        z0 = np.array([s0 * _RPM_TO_RAD_S / w_max, t0 / t_pk])
        res = minimize(loss_ratio, z0, method="Nelder-Mead", options={"xatol": 1e-7, "fatol": 1e-12})
        z = res.x if res.fun <= loss_ratio(z0) else z0
        w = float(np.clip(z[0], 1e-3, 1.0)) * w_max
        t = min(float(np.clip(z[1], 1e-3, 1.0)) * t_pk, K.motor_max_torque(w, self._params))  # type: ignore[attr-defined]
        q = loss_ratio(np.array([w / w_max, t / t_pk]))
        return 1.0 / (1.0 + q), w / _RPM_TO_RAD_S, t

    @classmethod
    def calibrated(cls, peak_efficiency: float = 0.965, **parameters: float) -> TractionMotor:
        """A motor whose loss figures are scaled together so its best motoring efficiency is the target.

        :param peak_efficiency: target best efficiency, in [0.80, 0.995].
        :param parameters: any :class:`TractionMotor` field; the five loss figures set the shape of the map.
        :return: the calibrated motor (``peak_efficiency()`` equals the target to about 1e-6).
        """
        target = check_range("peak_efficiency", peak_efficiency, 0.80, 0.995)
        names = {f.name for f in fields(cls)}
        for key in parameters:
            if key not in names:
                raise TypeError(f"unknown TractionMotor parameter {key!r}; allowed: {sorted(names)}")
        shape = cls(**parameters)
        eta0, _, _ = shape.peak_efficiency()
        scale = (1.0 / target - 1.0) / (1.0 / eta0 - 1.0)
        return replace(
            shape,
            copper_loss_at_peak_torque_w=shape.copper_loss_at_peak_torque_w * scale,
            iron_loss_at_base_speed_w=shape.iron_loss_at_base_speed_w * scale,
            friction_loss_at_max_speed_w=shape.friction_loss_at_max_speed_w * scale,
            windage_loss_at_max_speed_w=shape.windage_loss_at_max_speed_w * scale,
        )
