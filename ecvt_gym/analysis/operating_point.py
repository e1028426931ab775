"""One operating point of the gear pair read as a whole: integrate, classify, portrait, spectrum, summary.

:func:`simulate_point` is the work behind ``ecvt-gym simulate`` and the phase panels of the paper
reproduction: it integrates a transient and a record at one pinion speed and torque, sampling the trajectory
:data:`SAMPLES_PER_PERIOD` times per mesh period (the RK4 step count is rounded up to a multiple of it, so the
samples and the Poincare section coincide and the spectrum's mesh orders fall on exact bins).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

from ecvt_gym._validation import check_int_range, check_range

__all__ = ["SAMPLES_PER_PERIOD", "OperatingPoint", "simulate_point"]

#: Trajectory samples kept per mesh period for the trace, the phase portrait and the spectrum.
SAMPLES_PER_PERIOD = 64


@dataclass(frozen=True)
class OperatingPoint:
    """What :func:`simulate_point` found at one speed and torque.

    :param result: the :class:`ecvt_gym.dynamics.StretchResult` of the recorded stretch.
    :param classification: its :class:`ecvt_gym.analysis.MotionClassification`.
    :param portrait: the :class:`ecvt_gym.analysis.PhasePortrait` (DTE against DTE rate, Poincare points).
    :param spectrum: the :class:`ecvt_gym.analysis.DTESpectrum` of the sampled DTE (Hann window).
    :param mesh_frequency_hz: the mesh frequency (Hz).
    :param summary: JSON-ready numbers: class, 0-1 K, Lyapunov exponent, DTE statistics (um), contact shares,
        dominant mesh orders, integration wall time (s).
    """

    result: Any
    classification: Any
    portrait: Any
    spectrum: Any
    mesh_frequency_hz: float
    summary: dict[str, Any]


def _micrometres(res: Any, quantity: str) -> dict[str, float]:
    """``<quantity>_{mean,rms,min,max}_um``: the four statistics of a length of ``res`` (m), in um."""
    return {
        f"{quantity}_{stat}_um": getattr(res, f"{quantity}_{stat}_m") * 1e6
        for stat in ("mean", "rms", "min", "max")
    }


def simulate_point(
    model: Any,
    speed_rpm: float,
    torque_nm: float,
    n_transient: int = 400,
    n_record: int = 200,
    lyapunov: bool = False,
    max_period: int = 32,
    seed: int = 0,
    state: Any = None,
) -> OperatingPoint:
    """Integrate one operating point and read its motion.

    :param model: a :class:`ecvt_gym.dynamics.GearDynamics`.
    :param speed_rpm: pinion speed (rpm), in (0, 100000].
    :param torque_nm: pinion torque (N m); negative: coast flank.
    :param n_transient: discarded mesh periods (>= 0).
    :param n_record: recorded mesh periods (>= 8).
    :param lyapunov: compute the largest Lyapunov exponent.
    :param max_period: largest period the classifier looks for.
    :param seed: seed of the 0-1 test.
    :param state: initial state (default: the static equilibrium at the torque).
    """
    from ecvt_gym.analysis.signals import classify_stretch, dominant_orders, dte_spectrum, phase_portrait

    speed_rpm = check_range("speed_rpm", speed_rpm, 0.0, 100_000.0, "rpm", low_inclusive=False)
    n_transient = check_int_range("n_transient", n_transient, 0)
    n_record = check_int_range("n_record", n_record, 8)
    f_mesh = model.mesh_frequency_hz(speed_rpm)
    n_steps = model.steps_for_speed(speed_rpm)
    n_steps = SAMPLES_PER_PERIOD * math.ceil(n_steps / SAMPLES_PER_PERIOD)
    x0 = model.static_state(torque_nm) if state is None else state
    t0 = time.perf_counter()
    res = model.integrate(
        x0,
        speed_rpm=speed_rpm,
        torque_nm=torque_nm,
        n_periods=n_record,
        n_transient=n_transient,
        trajectory_every=n_steps // SAMPLES_PER_PERIOD,
        lyapunov=bool(lyapunov),
        steps_per_period=n_steps,
    )
    wall = time.perf_counter() - t0
    cls = classify_stretch(res, f_mesh, max_period=max_period, seed=seed)
    portrait = phase_portrait(res)
    spectrum = dte_spectrum(portrait.dte_m, 1.0 / (f_mesh * SAMPLES_PER_PERIOD), window="hann")
    orders = dominant_orders(spectrum, f_mesh, n_peaks=6)
    summary = {
        "speed_rpm": speed_rpm,
        "torque_nm": float(torque_nm),
        "mesh_frequency_hz": f_mesh,
        "label": cls.label,
        "kind": cls.kind,
        "period": cls.period,
        "code": cls.code,
        "reason": cls.reason,
        "zero_one_k": None if math.isnan(cls.zero_one_k) else cls.zero_one_k,
        "lyapunov_per_s": res.lyapunov_per_s,
        "lyapunov_per_mesh_period": cls.lyapunov,
        **_micrometres(res, "dte"),
        "dte_peak_to_peak_um": (res.dte_max_m - res.dte_min_m) * 1e6,
        "contact_loss_share": res.contact_loss_share,
        "back_contact_share": res.back_contact_share,
        # the mesh itself (the DTE coordinate above carries the backlash datum and the bearing deflections)
        **_micrometres(res, "contact_deflection"),
        "mesh_force_mean_n": res.mesh_force_mean_n,
        "mesh_force_min_n": res.mesh_force_min_n,
        "mesh_force_max_n": res.mesh_force_max_n,
        "static_mesh_force_n": res.static_mesh_force_n,
        "dynamic_factor": None if math.isnan(res.dynamic_factor) else res.dynamic_factor,
        "dominant_orders": [{"order": o, "amplitude_um": a * 1e6} for o, a in orders],
        "n_transient": n_transient,
        "n_record": n_record,
        "steps_per_period": res.steps_per_period,
        "integration_wall_s": wall,
    }
    return OperatingPoint(res, cls, portrait, spectrum, f_mesh, summary)
