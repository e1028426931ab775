"""Many constant-speed, constant-torque points integrated branch by branch: :meth:`GearDynamics.sweep`.

A branch is an ordered list of points; along it each point continues from the final state and mesh phase of
the one before (continuation), so an up-sweep and a down-sweep follow their own attractors.  Branches run in
parallel in one compiled call (Numba ``prange`` over branches); each point writes only its own output rows,
so the results never depend on the thread count.  The call can be cut into chunks of equal work so that a
progress bar moves between them; the carried states persist between the chunks.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .._validation import check_finite, check_finite_array, check_int_range
from ._compile_notice import announce_compile
from ._layout import N_PARAM, N_STAT, N_STATE, STATUS_NOT_RUN, STATUS_OK
from .jobs import PARALLEL_COMPILE_TIME
from .kernels import sweep_branches
from .results import reduce_stats

if TYPE_CHECKING:
    from .model import GearDynamics

__all__ = ["SweepPoints", "run_sweep_points"]


@dataclass(frozen=True)
class SweepPoints:
    """What :meth:`GearDynamics.sweep` gives, one row per point in the order the points were given.

    :param poincare_states: (n_points, n_record, N_STATE) states at the Poincare section (NaN where failed).
    :param final_states: (n_points, N_STATE) state at the end of each point (NaN where failed): the start of
        a continued sweep.
    :param statistics: the reduced statistics of :func:`ecvt_gym.dynamics.reduce_stats` per point
        (``dte_mean_m``, ``dte_rms_m``, ..., and ``lyapunov_per_s`` when asked), NaN where failed.
    :param status: (n_points,) kernel status (``STATUS_*``; 0 ok).
    :param steps_per_period: (n_points,) RK4 steps per mesh period used.
    """

    poincare_states: np.ndarray
    final_states: np.ndarray
    statistics: dict[str, np.ndarray]
    status: np.ndarray
    steps_per_period: np.ndarray

    @property
    def ok(self) -> np.ndarray:
        """(n_points,) True where the point integrated without failure."""
        return self.status == STATUS_OK


def _chunk_bounds(rows: list[np.ndarray], work: np.ndarray, n_chunks: int) -> np.ndarray:
    """Column boundaries (n_chunks + 1, n_branches) at equal shares of each branch's work."""
    bounds = np.zeros((n_chunks + 1, len(rows)), dtype=np.int64)
    for j, r in enumerate(rows):
        cum = np.cumsum(work[r])
        targets = cum[-1] * np.arange(1, n_chunks + 1) / n_chunks
        bounds[1:, j] = np.minimum(np.searchsorted(cum, targets - 1e-9 * cum[-1]) + 1, len(r))
        bounds[-1, j] = len(r)
    return np.maximum.accumulate(bounds, axis=0)


def run_sweep_points(
    model: GearDynamics,
    speeds_rpm: np.ndarray,
    torques_nm: np.ndarray,
    branches: Sequence[Sequence[int]],
    n_transient: int,
    n_record: int,
    continuation: bool = True,
    lyapunov: bool = False,
    phase0: float = 0.0,
    steps_per_period: int | None = None,
    initial_states: np.ndarray | None = None,
    point_models: Sequence[GearDynamics] | None = None,
    n_chunks: int = 1,
    on_chunk: Callable[[int], None] | None = None,
) -> SweepPoints:
    """Integrate many constant-speed, constant-torque points, branch by branch, branches in parallel.

    This is :meth:`GearDynamics.sweep` (the method is this function; ``model`` is its ``self``).

    Along a branch each point starts from the final state and mesh phase of the point before it
    (``continuation``), unless that point failed; the first point of a branch (and every point without
    continuation) starts from its ``initial_states`` row at ``phase0``.

    :param speeds_rpm: (n_points,) pinion speed of each point (rpm).
    :param torques_nm: (n_points,) pinion torque of each point (N m).
    :param branches: the point indices of each branch, in integration order (each point in one branch).
    :param n_transient: discarded mesh periods per point.
    :param n_record: recorded mesh periods per point.
    :param continuation: carry the state along a branch.
    :param lyapunov: largest Lyapunov exponent at every point.
    :param phase0: mesh phase of the starts (cycles): the Poincare section's phase.
    :param steps_per_period: fixed RK4 steps per mesh period (None: each point's model's rule).
    :param initial_states: (n_points, N_STATE) start states (None: each point's static equilibrium).
    :param point_models: one :class:`GearDynamics` per point (a parameter sweep); they must share this
        model's stiffness table.  None: this model everywhere.
    :param n_chunks: cut each branch into this many calls of equal work (a progress bar moves between).
    :param on_chunk: called after each call with the number of points it integrated.
    :return: :class:`SweepPoints` (Poincare states, reduced statistics, status per point).
    """
    from .model import LYAPUNOV_D0, MAX_SPEED_RPM, MAX_STEPS_PER_MESH_PERIOD

    speeds = check_finite_array("speeds_rpm", speeds_rpm, ndim=1)
    torques = check_finite_array("torques_nm", torques_nm, ndim=1)
    n_points = speeds.size
    if torques.shape != (n_points,):
        raise ValueError(f"torques_nm must have one value per point ({n_points}), got shape {torques.shape}")
    if speeds.min() <= 0.0 or speeds.max() > MAX_SPEED_RPM:
        raise ValueError(
            f"speeds_rpm must be in (0, {MAX_SPEED_RPM:g}] rpm, got {speeds.min():g}..{speeds.max():g}"
        )
    n_transient = check_int_range("n_transient", n_transient, 0, 10_000_000)
    n_record = check_int_range("n_record", n_record, 1, 10_000_000)
    phase0 = check_finite("phase0", phase0)
    n_chunks = check_int_range("n_chunks", n_chunks, 1, 100_000)
    models = [model] * n_points if point_models is None else list(point_models)
    if len(models) != n_points:
        raise ValueError(f"point_models must hold one model per point ({n_points}), got {len(models)}")
    ex = model.excitation
    for m in models:
        other = m.excitation
        if other is not ex and not (
            np.array_equal(other.flank_table_n_per_m, ex.flank_table_n_per_m)
            and np.array_equal(other.table, ex.table)
            and other.n_cycles == ex.n_cycles
        ):
            raise ValueError(
                "point_models must share the sweeping model's mesh stiffness table and excitation"
            )
    rows = [np.asarray(b, dtype=np.int64).ravel() for b in branches]
    if not rows or any(r.size == 0 for r in rows):
        raise ValueError("branches must be a non-empty list of non-empty point index lists")
    every = np.sort(np.concatenate(rows))
    if not np.array_equal(every, np.arange(n_points)):
        raise ValueError(f"branches must hold every point index 0..{n_points - 1} exactly once")

    params = np.empty((n_points, N_PARAM))
    n_steps = np.empty(n_points, dtype=np.int64)
    for i, m in enumerate(models):
        t = m._check_torque("torques_nm", torques[i])
        params[i] = m.packed_parameters(t)
        if steps_per_period is None:
            n_steps[i] = m.steps_for_speed(float(speeds[i]))
        else:
            n_steps[i] = check_int_range("steps_per_period", steps_per_period, 4, MAX_STEPS_PER_MESH_PERIOD)
    if initial_states is None:
        initial = np.array([m.static_state(float(t)) for m, t in zip(models, torques, strict=True)])
    else:
        initial = check_finite_array("initial_states", initial_states, ndim=2)
        if initial.shape != (n_points, N_STATE):
            raise ValueError(f"initial_states must have shape ({n_points}, {N_STATE}), got {initial.shape}")
        initial = np.ascontiguousarray(initial)

    width = max(r.size for r in rows)
    branch_points = np.full((len(rows), width), -1, dtype=np.int64)
    for j, r in enumerate(rows):
        branch_points[j, : r.size] = r
    work = n_steps.astype(np.float64) * (n_transient + n_record)  # RK4 steps per point
    bounds = _chunk_bounds(rows, work, max(1, min(n_chunks, width)))

    poincare = np.full((n_points, n_record, N_STATE), np.nan)
    stats = np.zeros((n_points, N_STAT))
    status = np.full(n_points, STATUS_NOT_RUN, dtype=np.int64)
    branch_states = np.zeros((len(rows), N_STATE))
    branch_phases = np.full(len(rows), phase0)
    branch_valid = np.zeros(len(rows), dtype=np.int64)
    point_speeds = np.ascontiguousarray(speeds[:, None])
    point_torques = np.ascontiguousarray(torques[:, None])
    transient = np.full(n_points, n_transient, dtype=np.int64)
    for k in range(bounds.shape[0] - 1):
        col_start = np.ascontiguousarray(bounds[k])
        col_end = np.ascontiguousarray(bounds[k + 1])
        if not np.any(col_end > col_start):
            continue
        announce_compile(sweep_branches, "the parallel sweep kernel", PARALLEL_COMPILE_TIME)
        sweep_branches(
            branch_points,
            col_start,
            col_end,
            branch_states,
            branch_phases,
            branch_valid,
            initial,
            phase0,
            params,
            point_speeds,
            point_torques,
            n_steps,
            transient,
            n_record,
            bool(continuation),
            ex.flank_table_n_per_m,
            model.ln_torque_grid,
            ex.table,
            LYAPUNOV_D0 if lyapunov else None,  # None: the kernel compiled without the twin
            poincare,
            stats,
            status,
        )
        if on_chunk is not None:
            on_chunk(int(np.sum(col_end - col_start)))
    ok = status == STATUS_OK
    poincare[~ok] = np.nan
    reduced = reduce_stats(np.where(ok[:, None], stats, np.nan), lyapunov=bool(lyapunov))
    return SweepPoints(
        poincare_states=poincare,
        final_states=poincare[:, -1, :].copy(),  # the section at the end of the last recorded period
        statistics=reduced,
        status=status,
        steps_per_period=n_steps,
    )
