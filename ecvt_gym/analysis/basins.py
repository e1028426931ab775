"""Basins of attraction at one operating point: a grid of initial conditions, each labelled by its attractor.

Two state coordinates span the grid (the DTE and its rate by default; for the single-DOF oscillator its
nondimensional ``x`` and ``x'``), the others stay at a reference state (the static state, or a periodic
orbit's section state).  Every grid point is integrated independently in parallel
(:func:`.regime_map.run_grid_points`: ``prange``, or a distributed ``backend``); after the transient its
Poincare points are classified (:func:`classify_motion`) and matched to the attractors found so far: a
periodic attractor by its n section states (compared up to a cyclic shift, in the scaled coordinates of
:func:`ecvt_gym.dynamics.tangent.state_scales`, to ``match_tolerance``), a quasi-periodic or chaotic one by
its class and the range of its section DTE.  The result holds the label grid, the attractors and their basin
fractions, and draws itself.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import check_finite_array, check_int_range, check_positive
from ..distributed import Backend
from ..dynamics import GearDynamics
from ..dynamics._layout import N_STATE, S_X, STATE_NAMES
from ..dynamics.single_dof import SingleDofBacklash
from ..dynamics.tangent import state_scales
from ._npz import save_compressed_npz
from .classify import code_to_label
from .regime_maps import classify_points, run_grid_points

__all__ = ["Attractor", "BasinResult", "basins_of_attraction"]

#: label of grid points whose integration failed (diverged) or whose motion was not resolved
UNRESOLVED = -1


@dataclass(frozen=True)
class Attractor:
    """One attractor found on the grid.

    :param label: ``"1T"``, ``"2T"``, ..., ``"QP"``, ``"chaos"``.
    :param code: the motion code.
    :param poincare_states: (n, N_STATE) a representative's last section states (the n of an nT orbit).
    :param fraction: the share of the grid in its basin.
    """

    label: str
    code: int
    poincare_states: np.ndarray
    fraction: float

    @property
    def dte_range_m(self) -> tuple[float, float]:
        dte = self.poincare_states[:, S_X]
        return float(dte.min()), float(dte.max())


@dataclass(frozen=True)
class BasinResult:
    """Basins over a grid of two coordinates (rows: the second coordinate, columns: the first).

    :param axis_names: the two coordinates' names; ``axis_values``: their grid values.
    :param labels: (n_second, n_first) attractor index per grid point (``UNRESOLVED`` = -1: failed or
        unresolved).
    :param attractors: the attractors, by index.
    :param seconds: wall time of the integration (s).
    """

    axis_names: tuple[str, str]
    axis_values: tuple[np.ndarray, np.ndarray]
    labels: np.ndarray
    attractors: list[Attractor]
    seconds: float
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def unresolved_fraction(self) -> float:
        return float(np.mean(self.labels == UNRESOLVED))

    def summary(self) -> dict[str, Any]:
        return {
            "axes": list(self.axis_names),
            "shape": list(self.labels.shape),
            "attractors": [
                {"label": a.label, "fraction": a.fraction, "dte_range_m": list(a.dte_range_m)}
                for a in self.attractors
            ],
            "unresolved_fraction": self.unresolved_fraction,
            "seconds": self.seconds,
            "settings": self.settings,
        }

    def save_npz(self, path: str | Path) -> Path:
        """The label grid, its axes, the attractors and the summary (JSON); returns the file written."""
        return save_compressed_npz(
            path,
            labels=self.labels,
            first=self.axis_values[0],
            second=self.axis_values[1],
            axis_names=np.array(self.axis_names),
            attractor_labels=np.array([a.label for a in self.attractors], dtype="U8"),
            attractor_fractions=np.array([a.fraction for a in self.attractors]),
            summary_json=np.array(json.dumps(self.summary())),
        )

    def plot(self, ax: Any = None) -> Any:
        import matplotlib.pyplot as plt
        from matplotlib.colors import ListedColormap
        from matplotlib.patches import Patch

        if ax is None:
            _, ax = plt.subplots(figsize=(6, 5), constrained_layout=True)
        palette = ["#d9d9d9", "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2"]
        n = len(self.attractors)
        colours = [palette[0]] + [palette[1 + (i % (len(palette) - 1))] for i in range(n)]
        x, y = self.axis_values
        ax.imshow(
            self.labels + 1,
            origin="lower",
            aspect="auto",
            extent=(x[0], x[-1], y[0], y[-1]),
            cmap=ListedColormap(colours),
            vmin=-0.5,
            vmax=n + 0.5,
            interpolation="nearest",
        )
        handles = [
            Patch(color=colours[i + 1], label=f"{a.label} {100 * a.fraction:.1f}%")
            for i, a in enumerate(self.attractors)
        ]
        if self.unresolved_fraction > 0:
            handles.append(Patch(color=colours[0], label=f"unresolved {100 * self.unresolved_fraction:.1f}%"))
        ax.legend(handles=handles, loc="upper right", fontsize=8)
        ax.set_xlabel(self.axis_names[0])
        ax.set_ylabel(self.axis_names[1])
        ax.set_title("basins of attraction")
        return ax


def _signature(poincare: np.ndarray, period: int, scale: np.ndarray) -> np.ndarray:
    """The last ``period`` section states, scaled, rotated to start at the smallest DTE."""
    pts = poincare[-period:] / scale
    k = int(np.argmin(pts[:, S_X]))
    return np.roll(pts, -k, axis=0)


def basins_of_attraction(
    system: GearDynamics | SingleDofBacklash,
    first_values: np.ndarray,
    second_values: np.ndarray,
    speed_rpm: float | None = None,
    torque_nm: float | None = None,
    frequency_ratio: float | None = None,
    coordinates: tuple[str, str] = ("dte_m", "v_dte_m_s"),
    reference_state: np.ndarray | None = None,
    n_transient: int = 300,
    n_record: int = 32,
    phase0: float = 0.0,
    steps_per_period: int | None = None,
    match_tolerance: float = 1.0e-3,
    max_period: int = 16,
    backend: Backend | str | None = None,
) -> BasinResult:
    """Label a grid of initial conditions by the attractor each reaches.

    :param system: a :class:`GearDynamics` (give ``speed_rpm`` and ``torque_nm``) or a
        :class:`SingleDofBacklash` (give ``frequency_ratio``; the grid is then over its nondimensional
        ``x`` and ``x'`` and ``coordinates`` is ignored).
    :param first_values, second_values: the grid values of the two coordinates (SI units of the state).
    :param coordinates: two names of :data:`ecvt_gym.dynamics.STATE_NAMES`.
    :param reference_state: (N_STATE,) the other coordinates' values (None: the static state).
    :param n_transient: discarded mesh periods per point; ``n_record``: recorded (>= 8).
    :param match_tolerance: two periodic attractors are one when their scaled section states differ by less.
    :param max_period: largest period the classifier looks for.
    :param backend: where the grid runs (:mod:`ecvt_gym.distributed`; None: this machine).
    """
    a = check_finite_array("first_values", first_values, ndim=1)
    b = check_finite_array("second_values", second_values, ndim=1)
    tol = check_positive("match_tolerance", match_tolerance)
    check_int_range("n_record", n_record, 8)
    if isinstance(system, SingleDofBacklash):
        if frequency_ratio is None:
            raise ValueError("frequency_ratio must be given for a SingleDofBacklash")
        model = system.model
        speed, torque = system.speed_rpm(frequency_ratio), system.torque_nm()
        names = ("x", "x'")
        grid = np.array([[system.state(x, v, frequency_ratio, phase0) for x in a] for v in b])
    elif isinstance(system, GearDynamics):
        if speed_rpm is None or torque_nm is None:
            raise ValueError("speed_rpm and torque_nm must be given for a GearDynamics")
        model, speed, torque = system, float(speed_rpm), float(torque_nm)
        for name in coordinates:
            if name not in STATE_NAMES:
                raise ValueError(f"coordinates must be names of {STATE_NAMES}, got {name!r}")
        names = tuple(coordinates)
        ref = (
            model.static_state(torque)
            if reference_state is None
            else check_finite_array("reference_state", reference_state)
        )
        if ref.shape != (N_STATE,):
            raise ValueError(f"reference_state must have shape ({N_STATE},), got {ref.shape}")
        i, j = STATE_NAMES.index(names[0]), STATE_NAMES.index(names[1])
        grid = np.broadcast_to(ref, (b.size, a.size, N_STATE)).copy()
        grid[:, :, i] = a[None, :]
        grid[:, :, j] = b[:, None]
    else:
        raise TypeError(f"system must be a GearDynamics or a SingleDofBacklash, got {type(system).__name__}")
    n = a.size * b.size
    t0 = time.perf_counter()
    points = run_grid_points(
        model,
        speeds_rpm=np.full(n, speed),
        torques_nm=np.full(n, torque),
        initial_states=grid.reshape(n, N_STATE),
        n_transient=n_transient,
        n_record=n_record,
        phase0=phase0,
        steps_per_period=steps_per_period,
        backend=backend,
    )
    seconds = time.perf_counter() - t0
    codes = classify_points(points, np.full(n, model.mesh_frequency_hz(speed)), max_period=max_period)
    scale = state_scales(model, speed)
    labels = np.full(n, UNRESOLVED, dtype=np.int64)
    found: list[tuple[int, np.ndarray, np.ndarray]] = []  # (code, signature or DTE range, states)
    for k in np.flatnonzero(codes != 0):
        code = int(codes[k])
        poincare = points.poincare_states[k]
        if code >= 1:
            sig = _signature(poincare, code, scale)
        else:
            dte = poincare[:, S_X] / scale[S_X]
            sig = np.array([dte.min(), dte.max()])
        for idx, (c, s, _) in enumerate(found):
            if c == code and s.shape == sig.shape:
                width = 1.0 if code >= 1 else max(1.0, float(np.ptp(s)))
                if np.max(np.abs(s - sig)) < (tol if code >= 1 else 0.25) * width:
                    labels[k] = idx
                    break
        else:
            found.append((code, sig, poincare[-max(code, 1) :].copy()))
            labels[k] = len(found) - 1
    attractors = [
        Attractor(code_to_label(c), c, states, float(np.mean(labels == idx)))
        for idx, (c, _, states) in enumerate(found)
    ]
    return BasinResult(
        axis_names=(names[0], names[1]),
        axis_values=(a, b),
        labels=labels.reshape(b.size, a.size),
        attractors=attractors,
        seconds=seconds,
        settings={
            "speed_rpm": speed,
            "torque_nm": torque,
            "n_transient": n_transient,
            "n_record": n_record,
            "phase0": phase0,
            "steps_per_period": steps_per_period,
            "match_tolerance": tol,
        },
    )
