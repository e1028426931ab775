"""The replaceable parts of ``ECVTGear-v0`` and how the environment builds them from its keywords.

Each keyword accepts the ready object or a dict of its constructor arguments (the form a YAML hyperparameter
file can hold), or ``None`` for the defaults: ``cycle`` (reference), ``vehicle`` / ``motor`` / ``variator``
(the drivetrain), ``gear`` / ``dynamics`` (the gear core).  Everything is validated by the parts' own
constructors, so a bad value is refused with their message before any kernel runs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ecvt_gym._validation import check_choice, check_range
from ecvt_gym.envs.observation import ObservationScales

__all__ = [
    "resolve_cycles",
    "build_drivetrain",
    "build_dynamics",
    "observation_scales",
    "randomized_dynamics",
    "check_gear_randomization",
    "DEFAULT_ROTOR_INERTIA_KG_M2",
    "GEAR_RANDOMIZATION_FIELDS",
]

# the wheel-speed scale of the observation: vehicle speed that maps to 1
_TOP_SPEED_SCALE_KMH = 200.0

#: Rotor inertia of the environment's default motor, kg m^2: rotor, shaft and pinion of an 80 kW interior-PM
#: machine (a 9 kg rotor of about 70 mm radius); ``motor=dict(...)`` fields are applied over it.
DEFAULT_ROTOR_INERTIA_KG_M2 = 0.03

#: Gear parameters that ``gear_randomization`` may perturb, and the ``DynamicParameters`` fields each scales.
GEAR_RANDOMIZATION_FIELDS: dict[str, tuple[str, ...]] = {
    "bearing_stiffness": (
        "pinion_bearing_axial_stiffness_n_per_m",
        "pinion_bearing_radial_stiffness_n_per_m",
        "gear_bearing_axial_stiffness_n_per_m",
        "gear_bearing_radial_stiffness_n_per_m",
    ),
    "damping": ("bearing_damping_ratio", "mesh_damping_ratio"),
    "backlash": ("half_backlash_m",),
    "ste_amplitude": ("ste_amplitude_m",),
}


def _build(kind: type, value: Any, name: str) -> Any:
    if value is None:
        return kind()
    if isinstance(value, kind):
        return value
    if isinstance(value, dict):
        return kind(**value)
    raise TypeError(
        f"{name} must be a {kind.__name__}, a dict of its arguments or None, got {type(value).__name__}"
    )


def _over(defaults: dict[str, Any], value: Any) -> Any:
    """``value`` with ``defaults`` under it when it is a dict or None (a ready object is kept as it is)."""
    if value is None:
        return dict(defaults)
    if isinstance(value, dict):
        return {**defaults, **value}
    return value


def _push_belt(value: Any) -> Any:
    from ecvt_gym.drivetrain import Variator

    if value is None:
        return Variator.push_belt()
    if isinstance(value, dict):
        return Variator.push_belt(**value)
    raise TypeError(
        f"variator must be a Variator, a dict of its arguments or None, got {type(value).__name__}"
    )


def randomized_dynamics(nominal: Any, spreads: dict[str, float], rng: np.random.Generator) -> Any:
    """A ``GearDynamics`` with gear parameters drawn around ``nominal``'s (its stiffness table reused).

    Each entry of ``spreads`` (a key of :data:`GEAR_RANDOMIZATION_FIELDS`) scales its fields by one factor
    drawn uniformly from ``[1 - w, 1 + w]`` (``w`` the entry's value), in the order of that table.
    """
    from dataclasses import replace

    from ecvt_gym.dynamics import GearDynamics

    changes = {}
    for key, names in GEAR_RANDOMIZATION_FIELDS.items():
        if key in spreads:
            factor = 1.0 + spreads[key] * float(rng.uniform(-1.0, 1.0))
            for name in names:
                changes[name] = getattr(nominal.params, name) * factor
    return GearDynamics(
        gear=nominal.gear,
        params=replace(nominal.params, **changes),
        stiffness=nominal.stiffness,
        steps_per_period=nominal.steps_per_period,
    )


def check_gear_randomization(value: Any) -> dict[str, float]:
    """``gear_randomization``: None or a dict of :data:`GEAR_RANDOMIZATION_FIELDS` keys to spreads in
    [0, 0.5]."""
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise TypeError(
            f"gear_randomization must be a dict (keys {list(GEAR_RANDOMIZATION_FIELDS)}) or None, "
            f"got {value!r}"
        )
    unknown = sorted(set(value) - set(GEAR_RANDOMIZATION_FIELDS))
    if unknown:
        raise ValueError(
            f"gear_randomization has unknown keys {unknown}; allowed: {list(GEAR_RANDOMIZATION_FIELDS)}"
        )
    return {k: check_range(f"gear_randomization[{k!r}]", v, 0.0, 0.5) for k, v in value.items()}


def resolve_cycles(cycle: Any) -> list[Any]:
    """The list of drive cycles an environment draws its episodes from.

    :param cycle: a cycle name, a ``DriveCycle``, or a non-empty sequence of them (one drawn per episode).
    """
    from ecvt_gym.drivetrain.cycles import DriveCycle, load_cycle

    items = list(cycle) if isinstance(cycle, Sequence) and not isinstance(cycle, str) else [cycle]
    if not items:
        raise ValueError("cycle must name at least one drive cycle")
    out = []
    for item in items:
        if isinstance(item, DriveCycle):
            out.append(item)
        elif isinstance(item, str):
            out.append(load_cycle(item))
        else:
            hint = ""
            if isinstance(item, (np.ndarray, Sequence, int, float, np.number)):
                hint = (
                    "; build a cycle from arrays with DriveCycle.from_arrays(time_s, speed_mps, name=...) "
                    "(ecvt_gym.drivetrain)"
                )
            raise TypeError(
                f"cycle must be a cycle name, a DriveCycle or a list of them, got {type(item).__name__}{hint}"
            )
    for c in out:
        if c.n_intervals < 2:
            raise ValueError(f"cycle {c.name!r} must have at least 2 intervals, got {c.n_intervals}")
    return out


def build_drivetrain(vehicle: Any, motor: Any, variator: Any, driveline: Any) -> Any:
    """The :class:`ecvt_gym.drivetrain.Drivetrain` (wheel demand + ratio -> motor operating point).

    ``vehicle`` may also be a ready ``Drivetrain``, used as it is (the other three must then be None).  The
    environment's defaults are physical: a push-belt variator (:meth:`Variator.push_belt`: ratio- and
    torque-dependent loss, lagged and rate-limited ratio) and a motor with a rotor inertia of
    :data:`DEFAULT_ROTOR_INERTIA_KG_M2`; a dict for ``variator`` or ``motor`` is applied over those defaults,
    a ready object is used as it is.
    """
    from ecvt_gym.drivetrain import (
        DrivelineParameters,
        Drivetrain,
        TractionMotor,
        Variator,
        VehicleParameters,
    )

    if isinstance(vehicle, Drivetrain):
        if any(v is not None for v in (motor, variator, driveline)):
            raise ValueError("vehicle is a ready Drivetrain: motor, variator and driveline must then be None")
        return vehicle
    return Drivetrain(
        vehicle=_build(VehicleParameters, vehicle, "vehicle"),
        motor=_build(
            TractionMotor, _over({"rotor_inertia_kg_m2": DEFAULT_ROTOR_INERTIA_KG_M2}, motor), "motor"
        ),
        variator=variator if isinstance(variator, Variator) else _push_belt(variator),
        driveline=_build(DrivelineParameters, driveline, "driveline"),
    )


def build_dynamics(
    gear: Any,
    dynamics: Any,
    mesh_stiffness: float | None = None,
    excitation: str = "teeth",
    micro_geometry: Any = None,
) -> Any:
    """The ``GearDynamics`` of the gear pair (its stiffness tables are built here, once per environment).

    :param gear: ``HelicalGearPair``, dict of its fields, or None.
    :param dynamics: ``DynamicParameters``, dict of its fields, or None.
    :param mesh_stiffness: None (the torque-dependent stiffness of the gear) or a constant mesh stiffness
        along the tooth normal in N/m (for studies that switch the parametric excitation off; sinusoid only).
    :param excitation: ``"sinusoid"`` (slice TVMS and the imposed STE of ``dynamics``) or ``"teeth"`` (the
        loaded contact of ``micro_geometry`` drives stiffness, STE and backlash).
    :param micro_geometry: a ``MeshMicroGeometry`` for ``"teeth"`` (None: ``ev_micro_geometry(gear)``).
    """
    from ecvt_gym.dynamics import DynamicParameters, GearDynamics
    from ecvt_gym.gear.geometry import HelicalGearPair

    excitation = check_choice("excitation", excitation, ("sinusoid", "teeth"))
    pair = _build(HelicalGearPair, gear, "gear")
    params = _build(DynamicParameters, dynamics, "dynamics")
    if excitation == "teeth":
        defaults = DynamicParameters()
        for name in ("ste_amplitude_m", "ste_phase_rad"):
            if getattr(params, name) != getattr(defaults, name):
                raise ValueError(
                    f"dynamics.{name} acts only with excitation='sinusoid' (with excitation='teeth' the "
                    "micro-geometry sets the transmission error)"
                )
    stiffness = None
    if mesh_stiffness is not None:
        if excitation == "teeth":
            raise ValueError(
                "mesh_stiffness needs excitation='sinusoid' (with excitation='teeth' the loaded contact "
                "sets the stiffness)"
            )
        stiffness = check_range("mesh_stiffness", mesh_stiffness, 1e5, 1e12, "N/m")
    if excitation == "teeth":
        from ecvt_gym.gear import LoadedContact, MeshMicroGeometry, ev_micro_geometry
        from ecvt_gym.gear.loaded_contact import MAX_TABLE_ENTRIES, TablesTooLarge

        if micro_geometry is None:
            micro_geometry = ev_micro_geometry(pair)
        elif not isinstance(micro_geometry, MeshMicroGeometry):
            raise TypeError(
                f"micro_geometry must be a MeshMicroGeometry or None, got {type(micro_geometry).__name__}"
            )
        try:
            stiffness = LoadedContact(pair, micro_geometry)
        except TablesTooLarge as exc:  # reworded: the env does not take LoadedContact's resolution keywords
            raise ValueError(
                f"micro_geometry: errors on both gears repeat over the hunting period, {exc.n_cycles} mesh "
                f"cycles (lcm of {pair.teeth_pinion} and {pair.teeth_gear} teeth), too long for the "
                f"environment's loaded-contact tables ({exc.n_torque} torques x {exc.n_phase} phases per "
                f"cycle, at most {MAX_TABLE_ENTRIES} entries); put the run-out and pitch deviations on one "
                "gear (a span of z_1 or z_2 cycles), or study the pair with GearDynamics and a coarser "
                "LoadedContact"
            ) from None
    elif micro_geometry is not None:
        raise ValueError("micro_geometry acts only with excitation='teeth'")
    return GearDynamics(gear=pair, params=params, stiffness=stiffness)


def observation_scales(drivetrain: Any, dynamics: Any, max_ratio_rate_per_s: float) -> ObservationScales:
    """Fixed observation scales of a drivetrain and gear pair (independent of the cycle)."""
    motor = drivetrain.motor
    vehicle = drivetrain.vehicle
    wheel_speed = _TOP_SPEED_SCALE_KMH / 3.6 / vehicle.wheel_radius_m
    wheel_torque = motor.peak_torque_nm * drivetrain.total_ratio(drivetrain.variator.ratio_max)
    return ObservationScales(
        wheel_speed_rad_s=wheel_speed,
        wheel_torque_nm=wheel_torque,
        motor_speed_rad_s=motor.max_speed_rad_s,
        motor_torque_nm=motor.peak_torque_nm,
        motor_loss_w=0.1 * motor.peak_power_kw * 1000.0,
        backlash_m=max(dynamics.params.half_backlash_m, 1e-6),
        max_ratio_rate_per_s=max_ratio_rate_per_s if math.isfinite(max_ratio_rate_per_s) else 1.0,
    )
