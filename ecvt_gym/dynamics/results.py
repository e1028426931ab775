"""What an integration returns: :class:`StretchResult`, :class:`IntegrationError` and the one reduction.

The compiled stretch loop accumulates running sums of the recorded part into a statistics vector
(``ST_*`` layout of :mod:`ecvt_gym.dynamics._layout`); :func:`reduce_stats` turns one such vector, or a stack
of them (a sweep, a batch), into the physical statistics.  Every consumer (``GearDynamics.integrate``, the
environment's gear window, a bifurcation sweep) reads them through this function, so the definitions of
mean, alternating RMS, extremes and contact shares exist once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._layout import STATUS_TEXT
from .kernels.reduce import N_REDUCED, reduce_statistics

__all__ = ["StretchResult", "IntegrationError", "reduce_stats", "STAT_NAMES", "MESH_STAT_NAMES"]

#: The statistics of the mesh itself (contact deflection, mesh force, dynamic factor), SI units.
MESH_STAT_NAMES = (
    "contact_deflection_mean_m",
    "contact_deflection_rms_m",
    "contact_deflection_min_m",
    "contact_deflection_max_m",
    "mesh_force_mean_n",
    "mesh_force_min_n",
    "mesh_force_max_n",
    "static_mesh_force_n",
    "dynamic_factor",
)

#: The statistics :func:`reduce_stats` returns (and :class:`StretchResult` carries), SI units.
STAT_NAMES = (
    "dte_mean_m",
    "dte_rms_m",
    "dte_min_m",
    "dte_max_m",
    "contact_loss_share",
    "back_contact_share",
) + MESH_STAT_NAMES
#: the columns of the compiled reduction (:func:`ecvt_gym.dynamics.kernels.reduce.reduce_statistics`)
REDUCED_NAMES = STAT_NAMES + ("lyapunov_per_s",)


def reduce_stats(stats: np.ndarray, lyapunov: bool = False) -> dict[str, np.ndarray]:
    """Physical statistics of the recorded part from kernel statistics vectors.

    :param stats: float64 ``(N_STAT,)`` or ``(n, N_STAT)``: the kernel's running sums (``ST_*`` layout).
    :param lyapunov: also return ``lyapunov_per_s`` (the twin-trajectory sum over its time).
    :return: floats for one vector, arrays of the leading shape for a stack: ``dte_mean_m`` (mean DTE over
        every recorded RK4 step, m), ``dte_rms_m`` (RMS about that mean: the alternating part, m),
        ``dte_min_m``, ``dte_max_m`` (m), ``contact_loss_share`` (share of steps with the teeth apart,
        ``|delta| <= b``), ``back_contact_share`` (``delta < -b``), and with ``lyapunov`` the largest
        Lyapunov exponent ``lyapunov_per_s`` (1/s).  The sums are taken about the DTE at the start of the
        recording (``ST_DTE_SHIFT``) so that the variance loses no digits to the backlash datum.  One
        compiled reduction (:func:`ecvt_gym.dynamics.kernels.reduce.reduce_statistics`) serves both.

        The DTE coordinate ``x = r_bp theta_p - r_bg theta_g`` carries the backlash datum ``b / cos(beta_b)``
        and the bearing deflections besides the mesh deflection, so its mean is no transmission-error
        magnitude; its alternating part (``dte_rms_m``, peak-to-peak ``dte_max_m - dte_min_m``) is.  The
        honest mesh quantities, from the force law at the end of every recorded step:

        * ``contact_deflection_mean_m``, ``_rms_m`` (about the mean), ``_min_m``, ``_max_m``: the elastic
          approach of the flanks ``f(delta) = delta - b`` in drive, ``delta + b`` in coast, 0 with the
          teeth apart (m; negative in coast);
        * ``mesh_force_mean_n``, ``_min_n``, ``_max_n``: the dynamic normal mesh force ``F_n`` (N, negative
          on the coast flank, damping included);
        * ``static_mesh_force_n``: the mean static normal force ``T / (r_bp cos beta_b)`` over the same
          steps (N, signed like the torque);
        * ``dynamic_factor``: peak dynamic over static mesh force, ``max(F_max, F_min) / F_static`` after
          the sign of ``F_static`` (1 for a constant force at steady state); NaN where the static force
          is 0 (no load: no factor).
    """
    st = np.asarray(stats, dtype=np.float64)
    rows = np.ascontiguousarray(st.reshape(-1, st.shape[-1]))
    out = np.empty((rows.shape[0], N_REDUCED))
    reduce_statistics(rows, out)
    names = REDUCED_NAMES if lyapunov else STAT_NAMES
    if st.ndim == 1:
        return dict(zip(names, out[0].tolist(), strict=False))
    shape = st.shape[:-1]
    return {name: out[:, j].reshape(shape) for j, name in enumerate(names)}


class IntegrationError(RuntimeError):
    """The integrated state became non-finite or divergent (or the speed left the allowed range).

    Attributes: ``status`` (kernel code, ``STATUS_*``), ``phase_cycles`` and ``time_s`` where it happened,
    ``hint`` (what to change).
    """

    def __init__(self, message: str, status: int, phase_cycles: float, time_s: float, hint: str) -> None:
        super().__init__(f"{message} at mesh phase {phase_cycles:.6g} cycles, t = {time_s:.6g} s. {hint}")
        self.status = status
        self.phase_cycles = phase_cycles
        self.time_s = time_s
        self.hint = hint

    @classmethod
    def from_status(cls, status: int, phase_cycles: float, time_s: float, hint: str) -> IntegrationError:
        """The error for a kernel status code (``STATUS_*``)."""
        return cls(
            f"integration failed: {STATUS_TEXT.get(int(status), status)}",
            int(status),
            phase_cycles,
            time_s,
            hint,
        )


@dataclass(frozen=True)
class StretchResult:
    """What one integrated stretch gives (SI units).

    :param final_state: state at the end of the stretch (N_STATE,).
    :param final_phase: mesh phase at the end (mesh cycles).
    :param final_time_s: time at the end (s).
    :param poincare_states: states once per mesh period of the recorded part, at the end of each period
        (n_periods, N_STATE).
    :param poincare_dte_m: DTE at the Poincare section (n_periods,).
    :param dte_mean_m: mean of the raw DTE coordinate over every RK4 step of the recorded part (m); it
        carries the backlash datum ``b / cos(beta_b)`` and the bearing deflections, so it is no
        transmission-error magnitude (``contact_deflection_mean_m`` is the mesh's own deflection).
    :param dte_rms_m: root mean square of the DTE fluctuation about its mean (m) (the alternating part).
    :param dte_min_m: smallest DTE over the recorded steps (m).
    :param dte_max_m: largest DTE over the recorded steps (m).
    :param contact_loss_share: share of recorded steps with the teeth apart (|delta| <= b).
    :param back_contact_share: share of recorded steps in back-flank contact (delta < -b).
    :param lyapunov_per_s: largest Lyapunov exponent (1/s), or None when not asked for.
    :param contact_deflection_mean_m: mean elastic approach of the flanks in contact, the mesh deflection
        without the backlash datum (``delta - b`` in drive, ``delta + b`` in coast, 0 apart) (m).
    :param contact_deflection_rms_m: its RMS about the mean (m).
    :param contact_deflection_min_m: its minimum (m).
    :param contact_deflection_max_m: its maximum (m).
    :param mesh_force_mean_n: mean dynamic normal mesh force (N).
    :param mesh_force_min_n: smallest dynamic normal mesh force (N).
    :param mesh_force_max_n: largest dynamic normal mesh force (N).
    :param static_mesh_force_n: mean static normal mesh force ``T / (r_bp cos beta_b)`` (N).
    :param dynamic_factor: peak dynamic over static mesh force (NaN at zero torque); see
        :func:`reduce_stats`.
    :param trajectory_time_s: times of the trajectory samples (s), or None.
    :param trajectory: every k-th state of the recorded part (n_samples, N_STATE), or None.
    :param steps_per_period: RK4 steps per mesh period used.
    """

    final_state: np.ndarray
    final_phase: float
    final_time_s: float
    poincare_states: np.ndarray
    poincare_dte_m: np.ndarray
    dte_mean_m: float
    dte_rms_m: float
    dte_min_m: float
    dte_max_m: float
    contact_loss_share: float
    back_contact_share: float
    lyapunov_per_s: float | None
    trajectory_time_s: np.ndarray | None
    trajectory: np.ndarray | None
    steps_per_period: int
    contact_deflection_mean_m: float
    contact_deflection_rms_m: float
    contact_deflection_min_m: float
    contact_deflection_max_m: float
    mesh_force_mean_n: float
    mesh_force_min_n: float
    mesh_force_max_n: float
    static_mesh_force_n: float
    dynamic_factor: float

    @classmethod
    def _from_fields(cls, fields: dict) -> StretchResult:
        """The result holding ``fields`` (every field by name, as :meth:`StretchJob.result` gives them), all
        set at once: a frozen dataclass's ``__init__`` sets each through ``object.__setattr__``, about 8 us
        for these 24 in a step loop."""
        record = object.__new__(cls)
        record.__dict__.update(fields)
        return record

    @property
    def dte_ptp_m(self) -> float:
        """Peak-to-peak DTE over the recorded steps (m): the alternating DTE, free of the backlash datum."""
        return max(self.dte_max_m - self.dte_min_m, 0.0)
