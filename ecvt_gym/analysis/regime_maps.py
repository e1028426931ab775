"""Regime maps: a grid over two operating parameters, each point classified and with its largest Lyapunov
exponent, integrated in parallel.

Every grid point is an independent stretch (no continuation) from its own initial state (the static state at
its torque unless given), run through :meth:`GearDynamics.sweep` (``prange`` over groups of points) and, for
studies beyond one machine, through :func:`ecvt_gym.distributed.map_chunks` with a ``backend``: the points are
cut into chunks of about equal work and gathered back, the numbers the same on every backend.
:func:`run_grid_points` is that door, shared with :mod:`.basins`.  Each point is classified from its Poincare
points (:func:`classify_motion`, the twin-trajectory exponent feeding the chaos test).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numba
import numpy as np

from .._validation import check_finite_array, check_int_range
from ..distributed import Backend, map_chunks, resolve_backend
from ..distributed.sweep_chunks import gather_points
from ..dynamics import GearDynamics, SweepPoints
from ..dynamics._layout import N_STATE, S_V_X, S_X
from ._npz import save_compressed_npz
from .classify import classify_motion, code_to_label

__all__ = ["RegimeMap", "regime_map", "run_grid_points", "classify_points"]


@dataclass(frozen=True, eq=False)
class _GridChunk:
    """Independent points of one chunk (picklable: what a Ray task runs)."""

    model: GearDynamics
    speeds_rpm: np.ndarray
    torques_nm: np.ndarray
    initial_states: np.ndarray
    n_transient: int
    n_record: int
    lyapunov: bool
    phase0: float
    steps_per_period: int | None

    def __call__(self, points: np.ndarray) -> tuple[np.ndarray, SweepPoints]:
        groups = np.array_split(np.arange(points.size), min(points.size, 8 * numba.config.NUMBA_NUM_THREADS))
        result = self.model.sweep(
            self.speeds_rpm[points],
            self.torques_nm[points],
            [g for g in groups if g.size],
            n_transient=self.n_transient,
            n_record=self.n_record,
            continuation=False,
            lyapunov=self.lyapunov,
            phase0=self.phase0,
            steps_per_period=self.steps_per_period,
            initial_states=self.initial_states[points],
        )
        return points, result


def run_grid_points(
    model: GearDynamics,
    speeds_rpm: np.ndarray,
    torques_nm: np.ndarray,
    initial_states: np.ndarray,
    n_transient: int,
    n_record: int,
    lyapunov: bool = False,
    phase0: float = 0.0,
    steps_per_period: int | None = None,
    backend: Backend | str | None = None,
    n_chunks: int | None = None,
) -> SweepPoints:
    """Integrate independent points (each from its own initial state) and gather them in the given order.

    :param backend: :func:`ecvt_gym.distributed.resolve_backend` (None: this machine, every core).
    :param n_chunks: chunks the points are cut into (None: 1 locally, 2 per worker otherwise).
    """
    be = resolve_backend(backend)
    n = int(np.asarray(speeds_rpm).size)
    if n_chunks is None:
        n_chunks = 1 if be.n_workers == 1 else 2 * be.n_workers
    chunks = [c for c in np.array_split(np.arange(n), min(n, n_chunks)) if c.size]
    task = _GridChunk(
        model,
        np.asarray(speeds_rpm, float),
        np.asarray(torques_nm, float),
        np.asarray(initial_states, float),
        n_transient,
        n_record,
        bool(lyapunov),
        float(phase0),
        steps_per_period,
    )
    return gather_points(n, map_chunks(task, chunks, be))


def classify_points(points: SweepPoints, mesh_frequency_hz: np.ndarray, max_period: int = 32) -> np.ndarray:
    """Motion codes of every point (0 where it failed), the Lyapunov exponent (when computed) per mesh
    period feeding the classifier."""
    lyap = points.statistics.get("lyapunov_per_s")
    codes = np.zeros(points.status.size, dtype=np.int64)
    for i in np.flatnonzero(points.ok):
        lam = None if lyap is None else float(lyap[i] / mesh_frequency_hz[i])
        codes[i] = classify_motion(
            points.poincare_states[i][:, [S_X, S_V_X]], max_period=max_period, lyapunov=lam
        ).code
    return codes


@dataclass(frozen=True)
class RegimeMap:
    """Motion over a speed x torque grid (rows: torques, columns: speeds).

    :param speeds_rpm: (n_speed,); ``torques_nm``: (n_torque,).
    :param codes: (n_torque, n_speed) motion codes (n >= 1 nT, -1 QP, -2 chaos, 0 unresolved or failed).
    :param lyapunov_per_s: (n_torque, n_speed) largest Lyapunov exponent (1/s), NaN where failed or not run.
    :param dte_rms_m: (n_torque, n_speed) alternating DTE (m); ``contact_loss_share`` likewise.
    :param seconds: wall time of the integration (s).
    """

    speeds_rpm: np.ndarray
    torques_nm: np.ndarray
    codes: np.ndarray
    lyapunov_per_s: np.ndarray
    dte_rms_m: np.ndarray
    contact_loss_share: np.ndarray
    seconds: float
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def labels(self) -> np.ndarray:
        return np.vectorize(code_to_label, otypes=[object])(self.codes)

    def shares(self) -> dict[str, float]:
        """Share of the grid per motion label."""
        labels, counts = np.unique(self.labels.astype(str), return_counts=True)
        return {str(k): float(c) / self.codes.size for k, c in zip(labels, counts, strict=True)}

    def summary(self) -> dict[str, Any]:
        return {
            "shape": list(self.codes.shape),
            "shares": self.shares(),
            "seconds": self.seconds,
            "lyapunov_max_per_s": float(np.nanmax(self.lyapunov_per_s))
            if np.isfinite(self.lyapunov_per_s).any()
            else None,
            "settings": self.settings,
        }

    def save_npz(self, path: str | Path) -> Path:
        """The grid's arrays and the settings (JSON); returns the file written."""
        return save_compressed_npz(
            path,
            speeds_rpm=self.speeds_rpm,
            torques_nm=self.torques_nm,
            codes=self.codes,
            lyapunov_per_s=self.lyapunov_per_s,
            dte_rms_m=self.dte_rms_m,
            contact_loss_share=self.contact_loss_share,
            settings_json=np.array(json.dumps(self.settings)),
        )

    def plot(self, axes: Any = None) -> Any:
        """Two panels: the motion class per point and the largest Lyapunov exponent."""
        import matplotlib.pyplot as plt

        from .plots import class_colour

        if axes is None:
            _, axes = plt.subplots(1, 2, figsize=(12, 4.5), constrained_layout=True)
        ax0, ax1 = axes
        colours = np.zeros((*self.codes.shape, 3))
        from matplotlib.colors import to_rgb

        for code in np.unique(self.codes):
            colours[self.codes == code] = to_rgb(class_colour(int(code)))
        extent = (self.speeds_rpm[0], self.speeds_rpm[-1], self.torques_nm[0], self.torques_nm[-1])
        ax0.imshow(colours, origin="lower", aspect="auto", extent=extent, interpolation="nearest")
        ax0.set_xlabel("pinion speed (rpm)")
        ax0.set_ylabel("pinion torque (N m)")
        ax0.set_title("motion: " + ", ".join(f"{k} {100 * v:.0f}%" for k, v in self.shares().items()))
        im = ax1.imshow(
            self.lyapunov_per_s,
            origin="lower",
            aspect="auto",
            extent=extent,
            cmap="coolwarm",
            vmin=-np.nanmax(np.abs(self.lyapunov_per_s)),
            vmax=np.nanmax(np.abs(self.lyapunov_per_s)),
        )
        ax1.set_xlabel("pinion speed (rpm)")
        ax1.set_title("largest Lyapunov exponent (1/s)")
        plt.colorbar(im, ax=ax1)
        return axes


def regime_map(
    speeds_rpm: np.ndarray,
    torques_nm: np.ndarray,
    model: GearDynamics | None = None,
    n_transient: int = 200,
    n_record: int = 64,
    lyapunov: bool = True,
    initial_states: np.ndarray | None = None,
    phase0: float = 0.0,
    steps_per_period: int | None = None,
    max_period: int = 32,
    backend: Backend | str | None = None,
) -> RegimeMap:
    """Classify the motion (and its largest Lyapunov exponent) on a speed x torque grid.

    :param speeds_rpm: (n_speed,) pinion speeds (rpm); ``torques_nm``: (n_torque,) pinion torques (N m).
    :param model: the :class:`GearDynamics` (default ``GearDynamics()``).
    :param n_transient: discarded mesh periods per point; ``n_record``: recorded ones (>= 8).
    :param lyapunov: compute the twin-trajectory largest Lyapunov exponent at every point.
    :param initial_states: (n_torque, n_speed, N_STATE) start states (None: the static state at each torque).
    :param phase0: mesh phase of the starts and of the section (cycles).
    :param steps_per_period: fixed RK4 steps per mesh period (None: each speed's own count).
    :param backend: where the points run (:mod:`ecvt_gym.distributed`; None: this machine).
    """
    import time

    speeds = check_finite_array("speeds_rpm", speeds_rpm, ndim=1)
    torques = check_finite_array("torques_nm", torques_nm, ndim=1)
    model = GearDynamics() if model is None else model
    if not isinstance(model, GearDynamics):
        raise TypeError(f"model must be a GearDynamics, got {type(model).__name__}")
    check_int_range("n_record", n_record, 8)
    grid_s, grid_t = np.meshgrid(speeds, torques)
    if initial_states is None:
        starts = np.array([model.static_state(t) for t in torques])[:, None, :].repeat(speeds.size, axis=1)
    else:
        starts = check_finite_array("initial_states", initial_states, ndim=3)
        if starts.shape != (torques.size, speeds.size, N_STATE):
            raise ValueError(
                f"initial_states must have shape ({torques.size}, {speeds.size}, {N_STATE}), "
                f"got {starts.shape}"
            )
    t0 = time.perf_counter()
    points = run_grid_points(
        model,
        grid_s.ravel(),
        grid_t.ravel(),
        starts.reshape(-1, N_STATE),
        n_transient,
        n_record,
        lyapunov=lyapunov,
        phase0=phase0,
        steps_per_period=steps_per_period,
        backend=backend,
    )
    seconds = time.perf_counter() - t0
    f_mesh = np.array([model.mesh_frequency_hz(s) for s in grid_s.ravel()])
    codes = classify_points(points, f_mesh, max_period=max_period)
    shape = grid_s.shape
    lyap = points.statistics.get("lyapunov_per_s", np.full(codes.size, np.nan))
    return RegimeMap(
        speeds_rpm=speeds,
        torques_nm=torques,
        codes=codes.reshape(shape),
        lyapunov_per_s=np.where(points.ok, lyap, np.nan).reshape(shape),
        dte_rms_m=points.statistics["dte_rms_m"].reshape(shape),
        contact_loss_share=points.statistics["contact_loss_share"].reshape(shape),
        seconds=seconds,
        settings={
            "n_transient": n_transient,
            "n_record": n_record,
            "lyapunov": bool(lyapunov),
            "phase0": phase0,
            "steps_per_period": steps_per_period,
            "backend": repr(backend),
        },
    )
