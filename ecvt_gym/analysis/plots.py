"""Plots of the motion: bifurcation diagrams coloured by class, Lyapunov exponent, phase portraits, spectra.

Every function draws into the ``ax`` given (or a new pyplot axes when None) and returns that axes; nothing
calls ``plt.show()``.  Without a display the non-interactive Agg backend is selected on import.  The command
line builds its figures with :class:`matplotlib.figure.Figure` directly (no pyplot state).

The array-level functions (``plot_bifurcation_points``, ``plot_lyapunov_curve``) take plain arrays, so they
can be used on any sweep; :func:`plot_bifurcation` and :func:`plot_lyapunov` read a
:class:`ecvt_gym.analysis.BifurcationResult`.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import matplotlib

if not os.environ.get("DISPLAY") and not os.environ.get("MPLBACKEND") and sys.platform.startswith("linux"):
    matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from ecvt_gym._validation import check_choice, check_finite_array, check_positive  # noqa: E402
from ecvt_gym.analysis.classify import (  # noqa: E402
    CODE_CHAOS,
    CODE_QUASI_PERIODIC,
    MotionClassification,
)
from ecvt_gym.analysis.signals import DTESpectrum, PhasePortrait  # noqa: E402

__all__ = [
    "CLASS_COLOURS",
    "SweepBranch",
    "class_colour",
    "class_group",
    "plot_bifurcation",
    "plot_bifurcation_points",
    "plot_dte_trace",
    "plot_lyapunov",
    "plot_lyapunov_curve",
    "plot_operating_point",
    "plot_phase_portrait",
    "plot_spectrum",
    "sweep_branches",
]

UM_PER_M = 1e6

#: Colour of each motion group in every plot (colour-blind-safe Okabe-Ito palette, grey for unresolved).
CLASS_COLOURS: dict[str, str] = {
    "1T": "#0072B2",  # blue
    "2T": "#009E73",  # green
    "3T": "#56B4E9",  # sky blue
    "4T": "#CC79A7",  # purple-pink
    "5-8T": "#E69F00",  # orange
    "9-32T": "#8B4513",  # brown
    "QP": "#000000",  # black (the palette's yellow is unreadable on white)
    "chaos": "#D55E00",  # vermillion
    "?": "#999999",  # grey
}
_GROUP_ORDER = tuple(CLASS_COLOURS)

#: Markers of the sweep directions: up solid dots, down hollow rings (the two branches stay readable where
#: they coincide and separate where hysteresis makes them differ).
_DIRECTION_STYLE = {
    "up": {"marker": "o", "filled": True},
    "down": {"marker": "o", "filled": False},
}


def class_group(code: int) -> str:
    """Plot group of a motion code: "1T" .. "4T", "5-8T", "9-32T" (and longer), "QP", "chaos", "?"."""
    code = int(code)
    if code >= 1:
        if code <= 4:
            return f"{code}T"
        return "5-8T" if code <= 8 else "9-32T"
    if code == CODE_QUASI_PERIODIC:
        return "QP"
    if code == CODE_CHAOS:
        return "chaos"
    return "?"


def class_colour(code: int) -> str:
    """Colour of a motion code (see :data:`CLASS_COLOURS`)."""
    return CLASS_COLOURS[class_group(code)]


def _axes(ax: Axes | None) -> Axes:
    if ax is None:
        _, ax = plt.subplots(figsize=(8.0, 4.5), layout="constrained")
    elif not isinstance(ax, Axes):
        raise TypeError(f"ax must be a matplotlib Axes or None, got {type(ax).__name__}")
    return ax


def _set_ylabel_and_title(ax: Axes, ylabel: str, title: str | None, **title_kwargs: object) -> None:
    """The y-axis label, and the title when one is given (``title_kwargs``: e.g. ``fontsize``)."""
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, **title_kwargs)


@dataclass(frozen=True)
class SweepBranch:
    """One direction of a speed sweep, as plain arrays.

    :param direction: "up" or "down".
    :param speeds_rpm: (n_s,) pinion speeds in rpm, in sweep order.
    :param poincare_dte_m: (n_s, n_record) Poincare DTE in m (NaN where a point failed).
    :param codes: (n_s,) motion codes (n >= 1 nT, -1 QP, -2 chaos, 0 unresolved).
    :param lyapunov_per_s: (n_s,) largest Lyapunov exponents in 1/s, or None.
    :param torque_nm: (n_s,) pinion torque at each speed in N m, or None.
    """

    direction: str
    speeds_rpm: np.ndarray
    poincare_dte_m: np.ndarray
    codes: np.ndarray
    lyapunov_per_s: np.ndarray | None = None
    torque_nm: np.ndarray | None = None


def _first_attr(obj: object, names: Sequence[str]) -> object:
    for name in names:
        value = getattr(obj, name, None)
        if value is not None:
            return value
    return None


def _branch_from(obj: object, direction: str) -> SweepBranch:
    speeds = _first_attr(obj, ("speeds_rpm", "speed_rpm"))
    dte = _first_attr(obj, ("poincare_dte_m",))
    codes = _first_attr(obj, ("codes", "motion_codes", "code"))
    if speeds is None or dte is None:
        raise TypeError(
            f"cannot read a sweep branch from {type(obj).__name__}: it needs speeds_rpm and poincare_dte_m"
        )
    speeds = np.asarray(speeds, dtype=np.float64)
    dte = np.asarray(dte, dtype=np.float64)
    if dte.ndim == 1:
        dte = dte[:, None]
    codes = np.zeros(speeds.shape[0], dtype=np.int64) if codes is None else np.asarray(codes, dtype=np.int64)
    lyap = _first_attr(obj, ("lyapunov_per_s",))
    torque = _first_attr(obj, ("torques_nm", "torque_nm"))
    torque_arr = None if torque is None else np.broadcast_to(np.asarray(torque, float), speeds.shape).copy()
    return SweepBranch(
        direction=direction,
        speeds_rpm=speeds,
        poincare_dte_m=dte,
        codes=codes,
        lyapunov_per_s=None if lyap is None else np.asarray(lyap, dtype=np.float64),
        torque_nm=torque_arr,
    )


def sweep_branches(result: object) -> list[SweepBranch]:
    """The sweep branches of a bifurcation result (one per direction swept), as :class:`SweepBranch` arrays.

    Reads ``result.branches`` / ``result.up`` and ``result.down`` when the result holds one object per
    direction, or the flat arrays ``result.speeds_rpm``, ``result.poincare_dte_m``, ``result.codes`` (with
    ``result.direction``) otherwise.
    """
    if isinstance(result, SweepBranch):
        return [result]
    if isinstance(result, Iterable) and not isinstance(result, (str, bytes, np.ndarray)):
        items = list(result)
        if items and all(isinstance(b, SweepBranch) for b in items):
            return items
    branches = getattr(result, "branches", None)
    if isinstance(branches, dict):
        return [_branch_from(b, str(d)) for d, b in branches.items()]
    if branches is not None and not callable(branches):
        return [_branch_from(b, str(getattr(b, "direction", "up"))) for b in branches]
    found = [(d, getattr(result, d, None)) for d in ("up", "down")]
    found = [(d, b) for d, b in found if b is not None and not callable(b)]
    if found:
        return [_branch_from(b, d) for d, b in found]
    return [_branch_from(result, str(getattr(result, "direction", "up")))]


def plot_bifurcation_points(
    branches: SweepBranch | Sequence[SweepBranch],
    ax: Axes | None = None,
    marker_size: float = 3.0,
    legend: bool = True,
    title: str | None = None,
) -> Axes:
    """Bifurcation diagram: Poincare DTE (um) against pinion speed, coloured by motion class.

    Up sweeps are solid dots, down sweeps hollow rings; the legend lists the classes present and the
    directions.

    :param branches: one :class:`SweepBranch` or several (up and down).
    :param ax: axes to draw into, or None for a new figure.
    :param marker_size: marker size in points^2 / 2.
    :param legend: draw the legend.
    :param title: axes title.
    """
    if isinstance(branches, SweepBranch):
        branches = [branches]
    ax = _axes(ax)
    marker_size = check_positive("marker_size", marker_size)
    present: list[str] = []
    directions: list[str] = []
    for br in branches:
        if not isinstance(br, SweepBranch):
            raise TypeError(f"branches must hold SweepBranch objects, got {type(br).__name__}")
        check_choice("direction", br.direction, tuple(_DIRECTION_STYLE))
        dte = np.asarray(br.poincare_dte_m, dtype=np.float64)
        speeds = np.asarray(br.speeds_rpm, dtype=np.float64)
        if dte.shape[0] != speeds.shape[0] or br.codes.shape[0] != speeds.shape[0]:
            raise ValueError(
                f"branch '{br.direction}': speeds ({speeds.shape[0]}), poincare_dte_m rows ({dte.shape[0]}) "
                f"and codes ({br.codes.shape[0]}) must match"
            )
        style = _DIRECTION_STYLE[br.direction]
        x = np.repeat(speeds, dte.shape[1])
        y = dte.ravel() * UM_PER_M
        groups = np.array([class_group(c) for c in br.codes])
        group_per_point = np.repeat(groups, dte.shape[1])
        for group in _GROUP_ORDER:
            sel = (group_per_point == group) & np.isfinite(y)
            if not np.any(sel):
                continue
            colour = CLASS_COLOURS[group]
            ax.scatter(
                x[sel],
                y[sel],
                s=marker_size,
                marker=style["marker"],
                c=colour if style["filled"] else "none",
                edgecolors=colour,
                linewidths=0.4 if not style["filled"] else 0.0,
                rasterized=True,
            )
            if group not in present:
                present.append(group)
        if br.direction not in directions:
            directions.append(br.direction)
    ax.set_xlabel("pinion speed (rpm)")
    _set_ylabel_and_title(ax, "Poincare DTE (um)", title)
    if legend and present:
        handles = [
            Line2D([], [], ls="", marker="s", color=CLASS_COLOURS[g], label=g)
            for g in _GROUP_ORDER
            if g in present
        ]
        if len(directions) > 1:
            handles += [
                Line2D([], [], ls="", marker="o", color="0.5", label="sweep up"),
                Line2D([], [], ls="", marker="o", mfc="none", color="0.5", label="sweep down"),
            ]
        ax.legend(handles=handles, fontsize=7, ncol=min(len(handles), 6), loc="best", framealpha=0.8)
    return ax


def _sweep_axis_label(result: object, ax: Axes) -> Axes:
    """Label the x axis with the sweep's own axis label (a parameter sweep's), where it has one."""
    axis_label = getattr(result, "axis_label", None)
    if isinstance(axis_label, str):
        ax.set_xlabel(axis_label)
    return ax


def plot_bifurcation(result: object, ax: Axes | None = None, **kwargs: object) -> Axes:
    """Bifurcation diagram of a :class:`ecvt_gym.analysis.BifurcationResult`.

    See :func:`plot_bifurcation_points` for what is drawn.

    :param result: the sweep result (or a :class:`SweepBranch` / list of them).
    :param ax: axes to draw into, or None for a new figure.
    :param kwargs: passed on to :func:`plot_bifurcation_points` (marker_size, legend, title).
    """
    ax = plot_bifurcation_points(sweep_branches(result), ax=ax, **kwargs)  # type: ignore[arg-type]
    return _sweep_axis_label(result, ax)


def plot_lyapunov_curve(
    branches: SweepBranch | Sequence[SweepBranch],
    ax: Axes | None = None,
    per_period: bool = False,
    teeth_pinion: int = 25,
    title: str | None = None,
) -> Axes:
    """Largest Lyapunov exponent against pinion speed, one line per sweep direction, points coloured by class.

    :param branches: one :class:`SweepBranch` or several, with ``lyapunov_per_s`` filled.
    :param ax: axes to draw into, or None for a new figure.
    :param per_period: plot nats per mesh period (lambda / f_mesh) instead of 1/s.
    :param teeth_pinion: pinion tooth count for the mesh frequency when ``per_period``.
    :param title: axes title.
    """
    if isinstance(branches, SweepBranch):
        branches = [branches]
    ax = _axes(ax)
    drew = False
    for br in branches:
        if br.lyapunov_per_s is None:
            continue
        speeds = np.asarray(br.speeds_rpm, dtype=np.float64)
        lam = np.asarray(br.lyapunov_per_s, dtype=np.float64)
        if per_period:
            lam = lam / (teeth_pinion * speeds / 60.0)
        ls = "-" if br.direction == "up" else "--"
        order = np.argsort(speeds)
        ax.plot(speeds[order], lam[order], ls=ls, color="0.4", lw=0.8, label=f"sweep {br.direction}")
        colours = [class_colour(c) for c in br.codes]
        ax.scatter(speeds, lam, s=8, c=colours, zorder=3)
        drew = True
    if not drew:
        raise ValueError("no branch holds Lyapunov exponents: run the sweep with lyapunov=True")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("pinion speed (rpm)")
    _set_ylabel_and_title(
        ax, "largest Lyapunov exponent " + ("(per mesh period)" if per_period else "(1/s)"), title
    )
    ax.legend(fontsize=7)
    return ax


def plot_lyapunov(result: object, ax: Axes | None = None, **kwargs: object) -> Axes:
    """Largest Lyapunov exponent against speed for a :class:`ecvt_gym.analysis.BifurcationResult`.

    :param result: the sweep result, computed with ``lyapunov=True``.
    :param ax: axes to draw into, or None for a new figure.
    :param kwargs: passed on to :func:`plot_lyapunov_curve` (per_period, teeth_pinion, title).
    """
    ax = plot_lyapunov_curve(sweep_branches(result), ax=ax, **kwargs)  # type: ignore[arg-type]
    return _sweep_axis_label(result, ax)


def plot_phase_portrait(
    portrait: PhasePortrait,
    ax: Axes | None = None,
    classification: MotionClassification | None = None,
    title: str | None = None,
    max_line_points: int = 200_000,
) -> Axes:
    """Phase portrait (DTE in um against DTE velocity in m/s) with the Poincare points overlaid.

    :param portrait: a :class:`ecvt_gym.analysis.PhasePortrait`.
    :param ax: axes to draw into, or None for a new figure.
    :param classification: optional class, written into the title.
    :param title: axes title (the class label is appended when given).
    :param max_line_points: the trajectory line is thinned to at most this many points.
    """
    if not isinstance(portrait, PhasePortrait):
        raise TypeError(f"portrait must be a PhasePortrait, got {type(portrait).__name__}")
    ax = _axes(ax)
    step = max(1, portrait.dte_m.shape[0] // int(max_line_points))
    ax.plot(
        portrait.dte_m[::step] * UM_PER_M,
        portrait.velocity_m_s[::step],
        lw=0.4,
        color="0.55",
        label="trajectory",
    )
    colour = class_colour(classification.code) if classification is not None else CLASS_COLOURS["chaos"]
    ax.scatter(
        portrait.poincare_dte_m * UM_PER_M,
        portrait.poincare_velocity_m_s,
        s=10,
        color=colour,
        edgecolors="k",
        linewidths=0.3,
        zorder=3,
        label="Poincare points",
    )
    ax.set_xlabel("DTE (um)")
    ax.set_ylabel("DTE velocity (m/s)")
    text = title or ""
    if classification is not None:
        text = f"{text}  [{classification.label}]" if text else classification.label
    if text:
        ax.set_title(text, fontsize=9)
    ax.legend(fontsize=7, loc="best")
    return ax


def plot_spectrum(
    spectrum: DTESpectrum,
    ax: Axes | None = None,
    mesh_frequency: float | None = None,
    max_order: float = 4.0,
    log: bool = True,
    title: str | None = None,
) -> Axes:
    """DTE amplitude spectrum in um, against mesh order (when the mesh frequency is given) or frequency in Hz.

    :param spectrum: a :class:`ecvt_gym.analysis.DTESpectrum` of a DTE in m.
    :param ax: axes to draw into, or None for a new figure.
    :param mesh_frequency: mesh frequency in Hz; with it the abscissa is f / f_mesh up to ``max_order``.
    :param max_order: largest order shown (> 0) when ``mesh_frequency`` is given.
    :param log: logarithmic amplitude axis.
    :param title: axes title.
    """
    if not isinstance(spectrum, DTESpectrum):
        raise TypeError(f"spectrum must be a DTESpectrum, got {type(spectrum).__name__}")
    ax = _axes(ax)
    amp = spectrum.amplitude * UM_PER_M
    if mesh_frequency is not None:
        x = spectrum.orders(mesh_frequency)
        max_order = check_positive("max_order", max_order)
        sel = (x > 0.0) & (x <= max_order)
        ax.set_xlabel("order of the mesh frequency (f / f_mesh)")
        for k in range(1, int(max_order) + 1):
            ax.axvline(k, color="0.85", lw=0.6, zorder=0)
    else:
        x = spectrum.frequency_hz
        sel = x > 0.0
        ax.set_xlabel("frequency (Hz)")
    ax.plot(x[sel], amp[sel], lw=0.7, color="#0072B2")
    if log:
        positive = amp[sel][amp[sel] > 0.0]
        if positive.size:
            ax.set_yscale("log")
            ax.set_ylim(max(float(positive.max()) * 1e-6, float(positive.min())), float(positive.max()) * 2.0)
    _set_ylabel_and_title(ax, f"DTE amplitude (um), {spectrum.window} window", title, fontsize=9)
    return ax


def plot_dte_trace(
    time_s: object,
    dte_m: object,
    ax: Axes | None = None,
    poincare_time_s: object = None,
    poincare_dte_m: object = None,
    title: str | None = None,
) -> Axes:
    """DTE (um) against time (ms), optionally with the Poincare samples marked.

    :param time_s: (m,) times in s.
    :param dte_m: (m,) DTE in m.
    :param ax: axes to draw into, or None for a new figure.
    :param poincare_time_s: optional (n,) section times in s.
    :param poincare_dte_m: optional (n,) section DTE in m.
    :param title: axes title.
    """
    t = check_finite_array("time_s", time_s, ndim=1, min_len=2)
    x = check_finite_array("dte_m", dte_m, ndim=1, min_len=2)
    if t.shape != x.shape:
        raise ValueError(f"time_s {t.shape} and dte_m {x.shape} must have the same shape")
    ax = _axes(ax)
    ax.plot(t * 1e3, x * UM_PER_M, lw=0.6, color="0.3")
    if poincare_time_s is not None and poincare_dte_m is not None:
        tp = check_finite_array("poincare_time_s", poincare_time_s, ndim=1)
        xp = check_finite_array("poincare_dte_m", poincare_dte_m, ndim=1)
        ax.scatter(tp * 1e3, xp * UM_PER_M, s=8, color=CLASS_COLOURS["chaos"], zorder=3, label="Poincare")
        ax.legend(fontsize=7)
    ax.set_xlabel("time (ms)")
    _set_ylabel_and_title(ax, "DTE (um)", title, fontsize=9)
    return ax


def plot_operating_point(
    portrait: PhasePortrait,
    spectrum: DTESpectrum,
    classification: MotionClassification,
    mesh_frequency: float,
    title: str = "",
    n_trace_periods: int = 20,
) -> Figure:
    """Three-panel figure of one operating point: DTE trace, phase portrait with Poincare points, spectrum.

    Built on :class:`matplotlib.figure.Figure` (no pyplot state): save it with ``fig.savefig(path)``.

    :param portrait: phase-portrait data of the recorded stretch.
    :param spectrum: DTE spectrum of the recorded stretch.
    :param classification: the motion class.
    :param mesh_frequency: mesh frequency in Hz.
    :param title: figure title.
    :param n_trace_periods: mesh periods shown in the trace panel (the last ones).
    """
    mesh_frequency = check_positive("mesh_frequency", mesh_frequency, "Hz")
    fig = Figure(figsize=(13.0, 4.0), layout="constrained")
    ax_trace, ax_phase, ax_spec = fig.subplots(1, 3)
    t = portrait.time_s
    t_start = t[-1] - n_trace_periods / mesh_frequency
    sel = t >= t_start
    plot_dte_trace(
        t[sel] - t_start, portrait.dte_m[sel], ax=ax_trace, title=f"last {n_trace_periods} mesh periods"
    )
    plot_phase_portrait(portrait, ax=ax_phase, classification=classification, title="phase portrait")
    plot_spectrum(spectrum, ax=ax_spec, mesh_frequency=mesh_frequency, title="DTE spectrum")
    if title:
        fig.suptitle(title, fontsize=10)
    return fig
