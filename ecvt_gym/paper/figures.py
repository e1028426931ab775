"""The reproduction's figures; each writes one PNG and returns the numbers it drew.

TVMS curves use the exact slice integral of :class:`ecvt_gym.gear.MeshStiffness`; the phase panels and the
DTE figure integrate each point from its static state with
:func:`ecvt_gym.analysis.operating_point.simulate_point`; the overview pages draw the sweeps of
:func:`ecvt_gym.analysis.bifurcation_sweep`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ecvt_gym.analysis.operating_point import simulate_point
from ecvt_gym.paper import cases

__all__ = [
    "figure_dte_against_speed",
    "figure_lyapunov_overview",
    "figure_overview",
    "figure_tvms_constant",
    "figure_tvms_ramps",
    "phase_panels",
]


def _new_figure(width: float, height: float) -> Any:
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def figure_tvms_constant(ms: Any, path: Path, n_points: int) -> dict[str, Any]:
    """TVMS over three mesh cycles at the four torques; mean, min and max (N/m) per torque."""
    teeth = int(ms.gear.teeth_pinion)
    phase = np.linspace(0.0, 3.0, n_points)
    angle_deg = phase * 360.0 / teeth
    fig = _new_figure(8.0, 4.2)
    ax = fig.subplots()
    stats = {}
    for torque in cases.TORQUES_NM:
        k = np.asarray(ms.exact(phase, np.full(n_points, torque)))
        ax.plot(angle_deg, k * 1e-8, lw=1.2, label=f"{torque:g} N m")
        stats[f"{torque:g}"] = {
            "mean_n_per_m": float(np.mean(k[:-1])),
            "min_n_per_m": float(np.min(k)),
            "max_n_per_m": float(np.max(k)),
        }
    ax.set_xlabel("pinion rotation (deg)")
    ax.set_ylabel("mesh stiffness along the tooth normal (1e8 N/m)")
    ax.set_title("TVMS at constant torque (slice integral)", fontsize=10)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=130)
    return stats


def figure_tvms_ramps(ms: Any, path: Path, n_points: int) -> dict[str, Any]:
    """TVMS along the ramps 10 -> 190 and 190 -> 10 N m over one pinion revolution; end-eighth means."""
    fig = _new_figure(10.0, 4.0)
    axes = fig.subplots(1, 2, sharey=True)
    stats = {}
    for ax, (t0, t1) in zip(axes, ((10.0, 190.0), (190.0, 10.0)), strict=True):
        ramp = ms.ramp(t0, t1, pinion_revolutions=1.0, n_points=n_points, exact=True)
        ax.plot(ramp.pinion_angle_deg, ramp.stiffness_n_per_m * 1e-8, lw=0.8, color="#0072B2", label="TVMS")
        ax.set_xlabel("pinion rotation (deg)")
        ax.set_title(f"torque {t0:g} -> {t1:g} N m over one revolution", fontsize=9)
        twin = ax.twinx()
        twin.plot(ramp.pinion_angle_deg, ramp.torque_nm, ls="--", color="#D55E00", label="torque")
        twin.set_ylabel("pinion torque (N m)", color="#D55E00")
        k = ramp.stiffness_n_per_m
        n_q = max(len(k) // 8, 1)
        stats[f"{t0:g}_to_{t1:g}"] = {
            "mean_first_eighth_n_per_m": float(np.mean(k[:n_q])),
            "mean_last_eighth_n_per_m": float(np.mean(k[-n_q:])),
        }
    axes[0].set_ylabel("mesh stiffness along the tooth normal (1e8 N/m)")
    fig.savefig(path, dpi=130)
    return stats


def figure_overview(sweeps: dict[str, Any], path: Path) -> None:
    """The six bifurcation diagrams on one page."""
    from ecvt_gym.analysis.plots import plot_bifurcation

    fig = _new_figure(15.0, 8.5)
    axes = fig.subplots(2, 3, sharex=True).ravel()
    for i, (ax, case) in enumerate(zip(axes, cases.CASES, strict=True)):
        if case.key in sweeps:
            plot_bifurcation(sweeps[case.key], ax=ax, marker_size=1.5, legend=(i == 0), title=case.title)
    fig.savefig(path, dpi=110)


def figure_lyapunov_overview(sweeps: dict[str, Any], path: Path) -> None:
    """Largest Lyapunov exponent (per mesh period) against speed for the six cases."""
    from ecvt_gym.analysis.plots import plot_lyapunov

    fig = _new_figure(15.0, 7.0)
    axes = fig.subplots(2, 3, sharex=True, sharey=True).ravel()
    for ax, case in zip(axes, cases.CASES, strict=True):
        if case.key in sweeps:
            plot_lyapunov(sweeps[case.key], ax=ax, per_period=True, title=case.title)
    fig.savefig(path, dpi=110)


def phase_panels(
    model: Any, case: cases.Case, fid: cases.Fidelity, path: Path, seed: int = 0
) -> list[dict[str, Any]]:
    """Phase portraits with Poincare points at the paper's speeds for one case; one row per panel."""
    from ecvt_gym.analysis.plots import class_colour, plot_phase_portrait

    points = cases.PAPER_PHASE_POINTS[case.key]
    if fid.phase_points is not None:
        points = points[: fid.phase_points]
    n = len(points)
    n_cols = 4 if n > 6 else n
    n_rows = math.ceil(n / n_cols)
    fig = _new_figure(3.6 * n_cols, 3.1 * n_rows)
    axes = np.atleast_1d(fig.subplots(n_rows, n_cols)).ravel()
    rows = []
    for ax, (speed, paper_label) in zip(axes, points, strict=False):
        torque = case.torque_at(speed)
        point = simulate_point(
            model,
            float(speed),
            torque,
            n_transient=fid.phase_n_transient,
            n_record=fid.phase_n_record,
            lyapunov=fid.lyapunov,
            seed=seed,
        )
        c = point.classification
        title = f"{speed:g} rpm, {torque:.0f} N m\npaper: {paper_label or '-'} | here: {c.label}"
        plot_phase_portrait(point.portrait, ax=ax, classification=None, title=title)
        ax.get_legend().remove()
        ax.collections[0].set_color(class_colour(c.code))
        s = point.summary
        rows.append(
            {
                "speed_rpm": float(speed),
                "torque_nm": torque,
                "paper_label": paper_label,
                "label": c.label,
                "zero_one_k": s["zero_one_k"],
                "lyapunov_per_mesh_period": s["lyapunov_per_mesh_period"],
                "dte_rms_um": s["dte_rms_um"],
                "agrees": cases.labels_agree(paper_label, c.label),
            }
        )
    for ax in axes[n:]:
        ax.set_visible(False)
    fig.suptitle(f"{case.title}: phase portraits with Poincare points", fontsize=10)
    fig.savefig(path, dpi=110)
    return rows


def figure_dte_against_speed(model: Any, fid: cases.Fidelity, path: Path) -> dict[str, Any]:
    """Mean contact deflection and alternating DTE (um) against speed at the four torques.

    The contact deflection is the mesh's own deflection (the normal approach less the backlash), without
    the DTE coordinate's constant backlash datum ``b / cos(beta_b)`` and without the bearing deflection, so
    its mean is what the teeth carry; the alternating DTE (RMS about the mean) is the vibration.  Each point
    starts from its static state.  The table also keeps the raw DTE coordinate's mean (``dte_mean_um``).
    """
    speeds = np.linspace(cases.SPEED_MIN_RPM, cases.SPEED_MAX_RPM, fid.dte_speeds)
    fig = _new_figure(10.0, 4.0)
    ax_mean, ax_rms = fig.subplots(1, 2, sharex=True)
    table: dict[str, Any] = {"speeds_rpm": speeds.tolist()}
    for torque in cases.TORQUES_NM:
        means, contact, rms = [], [], []
        for speed in speeds:
            s = simulate_point(
                model, float(speed), torque, n_transient=2 * fid.n_transient, n_record=fid.phase_n_record
            ).summary
            means.append(s["dte_mean_um"])
            contact.append(s["contact_deflection_mean_um"])
            rms.append(s["dte_rms_um"])
        ax_mean.plot(speeds, contact, marker=".", label=f"{torque:g} N m")
        ax_rms.plot(speeds, rms, marker=".", label=f"{torque:g} N m")
        table[f"{torque:g}"] = {
            "dte_mean_um": means,
            "contact_deflection_mean_um": contact,
            "dte_rms_um": rms,
        }
    ax_mean.set_ylabel("mean contact deflection (um)")
    ax_rms.set_ylabel("alternating DTE, RMS about the mean (um)")
    for ax in (ax_mean, ax_rms):
        ax.set_xlabel("pinion speed (rpm)")
        ax.legend(fontsize=7)
    fig.savefig(path, dpi=120)
    return table
