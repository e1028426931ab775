"""The result of a bifurcation sweep: :class:`BifurcationResult` (views, summary, plots, NPZ/CSV files).

One row per sweep point, in sweep order (the up branch, then the down branch): the Poincare section, the
motion class, the Lyapunov exponent, the statistics of the DTE coordinate and of the mesh (the deflection
without the backlash datum, the dynamic mesh force), the kernel status.
:func:`ecvt_gym.analysis.bifurcation_sweep` makes it; :meth:`BifurcationResult.load_npz` reads one back.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import check_choice
from ..dynamics import MESH_STAT_NAMES, STAT_NAMES
from ..dynamics._layout import STATUS_OK, STATUS_TEXT
from ._npz import save_compressed_npz

__all__ = ["BifurcationResult", "SweepBranchView", "MOTION_STAT_NAMES"]

#: The per-point statistics of the DTE coordinate (DTE mean, RMS, min, max; contact-loss and back-contact
#: shares): the statistics of :data:`ecvt_gym.dynamics.STAT_NAMES` that are not the mesh's own.
MOTION_STAT_NAMES = tuple(name for name in STAT_NAMES if name not in MESH_STAT_NAMES)


@dataclass(frozen=True)
class SweepBranchView:
    """One sweep direction of a :class:`BifurcationResult`, in sweep order (what the plots read).

    :param direction: "up" or "down".
    :param speeds_rpm: (n,) pinion speed (rpm) -- or the swept parameter's value for parameter sweeps.
    :param poincare_dte_m: (n, n_record) Poincare DTE (m), NaN where a point failed.
    :param codes: (n,) motion codes (n >= 1 nT, -1 QP, -2 chaos, 0 unresolved).
    :param lyapunov_per_s: (n,) largest Lyapunov exponents (1/s) or None.
    :param torques_nm: (n,) pinion torque (N m).
    """

    direction: str
    speeds_rpm: np.ndarray
    poincare_dte_m: np.ndarray
    codes: np.ndarray
    lyapunov_per_s: np.ndarray | None
    torques_nm: np.ndarray


@dataclass
class BifurcationResult:
    """Result of :func:`bifurcation_sweep`: one row per sweep point, in sweep order (up branch, then down).

    :param axis_name: what was swept: ``"speed_rpm"``, ``"torque_nm"`` or a :class:`DynamicParameters` field.
    :param axis_values: (n,) value of the swept quantity at each point.
    :param directions: (n,) ``"up"`` or ``"down"``.
    :param speeds_rpm: (n,) pinion speed (rpm).
    :param torques_nm: (n,) pinion torque (N m).
    :param poincare_dte_m: (n, n_record) DTE at the Poincare section, once per mesh period (m).
    :param poincare_dte_velocity_m_s: (n, n_record) DTE rate at the section (m/s).
    :param codes: (n,) motion codes from :func:`ecvt_gym.analysis.classify_motion` (0 where a point failed).
    :param labels: (n,) labels ("1T", "2T", ..., "QP", "chaos", "?").
    :param lyapunov_per_s: (n,) largest Lyapunov exponent (1/s), or None when not computed.
    :param dte_mean_m: (n,) mean DTE over every recorded RK4 step (m); also ``dte_rms_m`` (RMS about the
        mean), ``dte_min_m``, ``dte_max_m``, ``contact_loss_share``, ``back_contact_share``.
    :param status: (n,) kernel status per point (0 ok, see ``ecvt_gym.dynamics._layout``).
    :param steps_per_period: (n,) RK4 steps per mesh period used.
    :param mesh_frequency_hz: (n,) mesh frequency (Hz).
    :param settings: how the sweep was run (JSON-serialisable).
    :param mesh_statistics: the mesh's own statistics per point, (n,) arrays keyed by
        :data:`ecvt_gym.dynamics.MESH_STAT_NAMES`: the contact deflection without the backlash datum, the
        dynamic mesh force, the static mesh force and the dynamic factor (see
        :func:`ecvt_gym.dynamics.reduce_stats`).  The ``dte_*`` arrays are the raw DTE coordinate, which
        carries the backlash datum ``b / cos(beta_b)`` and the bearing deflections.
    """

    axis_name: str
    axis_values: np.ndarray
    directions: np.ndarray
    speeds_rpm: np.ndarray
    torques_nm: np.ndarray
    poincare_dte_m: np.ndarray
    poincare_dte_velocity_m_s: np.ndarray
    codes: np.ndarray
    labels: np.ndarray
    lyapunov_per_s: np.ndarray | None
    dte_mean_m: np.ndarray
    dte_rms_m: np.ndarray
    dte_min_m: np.ndarray
    dte_max_m: np.ndarray
    contact_loss_share: np.ndarray
    back_contact_share: np.ndarray
    status: np.ndarray
    steps_per_period: np.ndarray
    mesh_frequency_hz: np.ndarray
    settings: dict[str, Any] = field(default_factory=dict)
    mesh_statistics: dict[str, np.ndarray] = field(default_factory=dict)

    _ARRAYS = (
        "axis_values",
        "directions",
        "speeds_rpm",
        "torques_nm",
        "poincare_dte_m",
        "poincare_dte_velocity_m_s",
        "codes",
        "labels",
        *MOTION_STAT_NAMES,
        "status",
        "steps_per_period",
        "mesh_frequency_hz",
    )

    def __len__(self) -> int:
        return int(self.axis_values.shape[0])

    # ----- views ------------------------------------------------------------------------------------------
    def branch(self, direction: str) -> SweepBranchView:
        """The points of one direction, in sweep order.

        :param direction: "up" or "down".
        :raises ValueError: if that direction was not swept.
        """
        check_choice("direction", direction, ("up", "down"))
        idx = np.flatnonzero(self.directions == direction)
        if idx.size == 0:
            raise ValueError(f"direction {direction!r} was not swept (swept: {sorted(set(self.directions))})")
        return SweepBranchView(
            direction=direction,
            speeds_rpm=self.axis_values[idx],
            poincare_dte_m=self.poincare_dte_m[idx],
            codes=self.codes[idx],
            lyapunov_per_s=None if self.lyapunov_per_s is None else self.lyapunov_per_s[idx],
            torques_nm=self.torques_nm[idx],
        )

    @property
    def branches(self) -> dict[str, SweepBranchView]:
        """Every direction swept, by name (``"up"``, ``"down"``)."""
        return {d: self.branch(d) for d in ("up", "down") if np.any(self.directions == d)}

    @property
    def axis_label(self) -> str:
        """Axis label of the swept quantity, with its unit."""
        return {"speed_rpm": "pinion speed (rpm)", "torque_nm": "pinion torque (N m)"}.get(
            self.axis_name, self.axis_name
        )

    # ----- plots ------------------------------------------------------------------------------------------
    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """Bifurcation diagram (Poincare DTE against the swept quantity, coloured by motion class).

        :param ax: matplotlib axes, or None for a new figure.
        :param kwargs: passed to :func:`ecvt_gym.analysis.plots.plot_bifurcation`.
        :return: the axes.
        """
        from .plots import plot_bifurcation

        ax = plot_bifurcation(self, ax=ax, **kwargs)
        ax.set_xlabel(self.axis_label)
        return ax

    def plot_lyapunov(self, ax: Any = None, **kwargs: Any) -> Any:
        """Largest Lyapunov exponent against the swept quantity (needs ``lyapunov=True``).

        :param ax: matplotlib axes, or None for a new figure.
        :param kwargs: passed to :func:`ecvt_gym.analysis.plots.plot_lyapunov`.
        """
        from .plots import plot_lyapunov

        ax = plot_lyapunov(self, ax=ax, **kwargs)
        ax.set_xlabel(self.axis_label)
        return ax

    # ----- summaries and files ----------------------------------------------------------------------------
    def summary(self) -> dict[str, Any]:
        """Counts per motion label and direction, failures, and where up and down sweeps disagree.

        ``hysteresis_axis_values`` lists the swept values at which the up and the down branch reached
        different motions (different labels, or 1T orbits whose Poincare DTE differs by more than 1% of the
        sweep's DTE range): the coexisting attractors that continuation exposes.
        """
        out: dict[str, Any] = {
            "axis": self.axis_name,
            "n_points": len(self),
            "n_failed": int(np.sum(self.status != STATUS_OK)),
            "settings": dict(self.settings),
        }
        for d in self.branches:
            labels = self.labels[self.directions == d].astype(str)
            uniq, counts = np.unique(labels, return_counts=True)
            out[f"labels_{d}"] = {str(u): int(c) for u, c in zip(uniq, counts, strict=True)}
        out["hysteresis_axis_values"] = []
        if set(self.branches) == {"up", "down"}:
            up, down = self.branch("up"), self.branch("down")
            order_up = np.argsort(up.speeds_rpm)
            order_down = np.argsort(down.speeds_rpm)
            if np.array_equal(up.speeds_rpm[order_up], down.speeds_rpm[order_down]):
                dte = self.poincare_dte_m[np.isfinite(self.poincare_dte_m)]
                tol = 0.01 * (np.ptp(dte) if dte.size else 0.0)
                mu = np.nanmean(up.poincare_dte_m, axis=1)[order_up]
                md = np.nanmean(down.poincare_dte_m, axis=1)[order_down]
                cu, cd = up.codes[order_up], down.codes[order_down]
                differ = (cu != cd) | ((cu == 1) & (np.abs(mu - md) > tol))
                out["hysteresis_axis_values"] = [float(v) for v in up.speeds_rpm[order_up][differ]]
        if self.lyapunov_per_s is not None:
            lam = self.lyapunov_per_s[np.isfinite(self.lyapunov_per_s)]
            out["lyapunov_max_per_s"] = float(lam.max()) if lam.size else float("nan")
            out["n_positive_lyapunov"] = int(np.sum(lam > 0.0))
        return out

    def save_npz(self, path: str | Path) -> Path:
        """Save every array and the settings to a compressed ``.npz`` file; returns the path written."""
        arrays = {name: getattr(self, name) for name in self._ARRAYS}
        arrays["directions"] = arrays["directions"].astype("U4")
        arrays["labels"] = arrays["labels"].astype("U8")
        if self.lyapunov_per_s is not None:
            arrays["lyapunov_per_s"] = self.lyapunov_per_s
        arrays["axis_name"] = np.array(self.axis_name)
        arrays["settings_json"] = np.array(json.dumps(self.settings))
        for name, values in self.mesh_statistics.items():
            arrays[name] = values
        return save_compressed_npz(path, **arrays)

    @classmethod
    def load_npz(cls, path: str | Path) -> BifurcationResult:
        """Read a result written by :meth:`save_npz`."""
        with np.load(Path(path), allow_pickle=False) as data:
            kwargs = {name: data[name] for name in cls._ARRAYS}
            lyap = data["lyapunov_per_s"] if "lyapunov_per_s" in data.files else None
            axis_name = str(data["axis_name"])
            settings = json.loads(str(data["settings_json"]))
            mesh_statistics = {name: data[name] for name in MESH_STAT_NAMES if name in data.files}
        kwargs["directions"] = kwargs["directions"].astype(object)
        kwargs["labels"] = kwargs["labels"].astype(object)
        return cls(
            axis_name=axis_name,
            lyapunov_per_s=lyap,
            settings=settings,
            mesh_statistics=mesh_statistics,
            **kwargs,
        )

    def save_csv(self, path: str | Path, poincare: bool = False) -> Path:
        """Write a CSV file: one row per sweep point (default) or one row per Poincare sample.

        :param path: file to write.
        :param poincare: False: per-point summary (direction, speed, torque, swept value, label, code,
            Lyapunov exponent, DTE statistics, status); True: long format, one row per section point
            (direction, speed, torque, swept value, sample index, DTE, DTE rate, label).
        """
        path = Path(path)
        lyap = self.lyapunov_per_s if self.lyapunov_per_s is not None else np.full(len(self), np.nan)
        with path.open("w", newline="") as fh:
            writer = csv.writer(fh)
            if not poincare:
                writer.writerow(
                    [
                        "direction",
                        "speed_rpm",
                        "torque_nm",
                        self.axis_name if self.axis_name not in ("speed_rpm", "torque_nm") else "axis_value",
                        "label",
                        "code",
                        "lyapunov_per_s",
                        *MOTION_STAT_NAMES,
                        "steps_per_period",
                        "status",
                        *self.mesh_statistics,
                    ]
                )
                for i in range(len(self)):
                    writer.writerow(
                        [
                            self.directions[i],
                            repr(float(self.speeds_rpm[i])),
                            repr(float(self.torques_nm[i])),
                            repr(float(self.axis_values[i])),
                            self.labels[i],
                            int(self.codes[i]),
                            repr(float(lyap[i])),
                            *(repr(float(getattr(self, name)[i])) for name in MOTION_STAT_NAMES),
                            int(self.steps_per_period[i]),
                            STATUS_TEXT.get(int(self.status[i]), str(int(self.status[i]))),
                            *(repr(float(v[i])) for v in self.mesh_statistics.values()),
                        ]
                    )
            else:
                writer.writerow(
                    [
                        "direction",
                        "speed_rpm",
                        "torque_nm",
                        "axis_value",
                        "sample",
                        "dte_m",
                        "dte_rate_m_s",
                        "label",
                    ]
                )
                for i in range(len(self)):
                    for k in range(self.poincare_dte_m.shape[1]):
                        writer.writerow(
                            [
                                self.directions[i],
                                repr(float(self.speeds_rpm[i])),
                                repr(float(self.torques_nm[i])),
                                repr(float(self.axis_values[i])),
                                k,
                                repr(float(self.poincare_dte_m[i, k])),
                                repr(float(self.poincare_dte_velocity_m_s[i, k])),
                                self.labels[i],
                            ]
                        )
        return path
