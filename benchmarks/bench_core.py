"""Core benchmark: one RK4 step of the full model against plain Python, solve_ivp and the latency limit.

Run ``python -m benchmarks.bench_core [--quick]``.  Measures, per operating point:

* ns per RK4 step of :meth:`GearDynamics.integrate` (full model: TVMS table, backlash, STE, event split,
  statistics) over one trajectory of 100 mesh periods, best of 41 short runs;
* the same model in plain Python (:class:`benchmarks.reference_models.PythonGearModel`): ratio;
* accuracy: the DTE error of the default RK4 over a stretch against a reference (RK4 at 32x the steps,
  checked against DOP853 at rtol 1e-12), then ``solve_ivp`` RK45 and DOP853 with the loosest rtol (atol
  scaled per state entry) whose DTE error is no larger than RK4's: time per simulated mesh period, ratio;
* the latency limit: critical-path cycles of one step from operation counts and latencies measured here,
  and empirical floors (the linear system alone; the full model with STE and TVMS tabulated per stretch).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ecvt_gym.dynamics import GearDynamics

from ._common import Measure, best_time, load_average, run_script
from .latency_floor import (
    CRITICAL_PATH_OPS,
    CRITICAL_PATH_OPS_AS_WRITTEN,
    CRITICAL_PATH_OPS_LINEAR,
    blended_row,
    critical_path_cycles,
    linear_floor_stretch,
    measure_latencies_cycles,
    needed_work_stretch,
)
from .reference_models import PythonGearModel, kernel_dte_samples, solve_ivp_stretch

SECTION = "core"


@dataclass(frozen=True)
class OperatingPoint:
    """A constant pinion speed and torque."""

    label: str
    speed_rpm: float
    torque_nm: float


#: permanent drive-flank contact (the integrate() defaults), and a light load where the teeth separate
OPERATING_POINTS = (
    OperatingPoint("contact 6000 rpm 100 N m", 6000.0, 100.0),
    OperatingPoint("impacts 12000 rpm 10 N m", 12000.0, 10.0),
)
#: refinement factor of the reference RK4 solution
REFERENCE_REFINEMENT = 32
#: half-decade rtol ladder scanned for solve_ivp, loosest first
RTOL_LADDER = tuple(10.0 ** (-3.0 - 0.5 * k) for k in range(20))


def kernel_ns_per_step(model: GearDynamics, op: OperatingPoint, n_periods: int, repeats: int) -> float:
    """Best wall time per RK4 step (ns) of one ``integrate`` call over ``n_periods`` (no transient split)."""
    x0 = model.static_state(op.torque_nm)
    n_steps = model.steps_for_speed(op.speed_rpm)

    def run() -> None:
        model.integrate(x0, op.speed_rpm, op.torque_nm, n_periods=n_periods, n_transient=0)

    run()
    return best_time(run, repeats) / (n_periods * n_steps) * 1e9


def ablation_ns_per_step(
    model: GearDynamics, op: OperatingPoint, n_periods: int, repeats: int
) -> dict[str, float]:
    """ns per step of the floors and of the production kernel fed a pre-blended one-row table."""
    x0 = model.static_state(op.torque_nm)
    n_steps = model.steps_for_speed(op.speed_rpm)
    k_mean = model.mean_mesh_stiffness_n_per_m(op.torque_nm)
    row = blended_row(model, op.torque_nm)[:-1]
    one_row = GearDynamics(gear=model.gear, params=model.params, stiffness=(row[None, :].copy(), np.zeros(1)))
    runs = {
        "linear floor": lambda n: linear_floor_stretch(
            model, x0, op.speed_rpm, op.torque_nm, k_mean, n, n_steps
        ),
        "tabulated STE+TVMS": lambda n: needed_work_stretch(
            model, x0, op.speed_rpm, op.torque_nm, n, n_steps, tabulated=True
        ),
        "on-the-fly sin/cos, row blended once": lambda n: needed_work_stretch(
            model, x0, op.speed_rpm, op.torque_nm, n, n_steps
        ),
        "production, one-row table": lambda n: one_row.integrate(
            x0, op.speed_rpm, op.torque_nm, n_periods=n, n_transient=0, steps_per_period=n_steps
        ),
    }
    out = {}
    for name, fn in runs.items():
        fn(1)
        out[name] = best_time(lambda fn=fn: fn(n_periods), repeats) / (n_periods * n_steps) * 1e9
    return out


def python_us_per_step(model: GearDynamics, op: OperatingPoint, n_periods: int, repeats: int) -> float:
    """Best wall time per RK4 step (us) of the plain-Python reference over ``n_periods``."""
    x0 = model.static_state(op.torque_nm)
    n_steps = model.steps_for_speed(op.speed_rpm)
    ref = PythonGearModel(model, op.speed_rpm, op.torque_nm)
    return best_time(lambda: ref.integrate(x0, n_periods, n_steps), repeats) / (n_periods * n_steps) * 1e6


@dataclass
class AccuracyStudy:
    """The equal-accuracy comparison at one operating point."""

    n_periods: int
    steps_per_period: int
    dte_ptp_m: float
    rk4_error_m: float
    reference_check_m: float | None
    kernel_s_per_period: float
    solve_ivp: dict[str, dict]


def accuracy_study(
    model: GearDynamics,
    op: OperatingPoint,
    n_periods: int,
    kernel_repeats: int,
    check_reference: bool,
    python_rhs: bool,
    rtol_ladder: tuple[float, ...] = RTOL_LADDER,
) -> AccuracyStudy:
    """DTE error of the default RK4, and solve_ivp tuned to the same error, timed per mesh period."""
    x0 = model.static_state(op.torque_nm)
    n_steps = model.steps_for_speed(op.speed_rpm)
    phases, dte_rk4 = kernel_dte_samples(model, x0, op.speed_rpm, op.torque_nm, n_periods, n_steps)
    fine = model.integrate(
        x0,
        op.speed_rpm,
        op.torque_nm,
        n_periods=n_periods,
        n_transient=0,
        trajectory_every=REFERENCE_REFINEMENT,
        steps_per_period=REFERENCE_REFINEMENT * n_steps,
    )
    ref_states = fine.trajectory
    dte_ref = ref_states[:, 4]
    rk4_error = float(np.max(np.abs(dte_rk4 - dte_ref)))
    # per-entry scale of the state for atol: its largest magnitude along the reference (floored), and time
    scale = np.max(np.abs(ref_states), axis=0)
    scale[:5] = np.maximum(scale[:5], 1e-3 * scale[:5].max())
    scale[5:] = np.maximum(scale[5:], 1e-3 * scale[5:].max())
    time_scale = n_periods * 60.0 / (model.pinion_teeth * op.speed_rpm)
    scale = np.append(scale, time_scale)
    reference_check = None
    if check_reference:
        tight = solve_ivp_stretch(
            model, x0, op.speed_rpm, op.torque_nm, n_periods, phases, "DOP853", 1e-12, 1e-12 * scale
        )
        reference_check = float(np.max(np.abs(tight.dte_m - dte_ref)))

    def kernel_run() -> None:
        model.integrate(x0, op.speed_rpm, op.torque_nm, n_periods=n_periods, n_transient=0)

    kernel_run()
    kernel_s = best_time(kernel_run, kernel_repeats) / n_periods
    results: dict[str, dict] = {}
    for method in ("RK45", "DOP853"):
        scan = []
        chosen = None
        for rtol in rtol_ladder:
            t0 = time.perf_counter()
            sol = solve_ivp_stretch(
                model, x0, op.speed_rpm, op.torque_nm, n_periods, phases, method, rtol, rtol * scale
            )
            elapsed = time.perf_counter() - t0
            err = float(np.max(np.abs(sol.dte_m - dte_ref))) if sol.success else math.inf
            scan.append(
                {"rtol": rtol, "error_m": err, "s_per_period": elapsed / n_periods, "nfev": sol.n_rhs_calls}
            )
            if err <= rk4_error:
                chosen = scan[-1]
                break
        entry = {"scan": scan, "chosen": chosen}
        if chosen is not None and python_rhs:
            t0 = time.perf_counter()
            sol = solve_ivp_stretch(
                model,
                x0,
                op.speed_rpm,
                op.torque_nm,
                n_periods,
                phases,
                method,
                chosen["rtol"],
                chosen["rtol"] * scale,
                rhs="python",
            )
            entry["python_rhs_s_per_period"] = (time.perf_counter() - t0) / n_periods
        results[method] = entry
    return AccuracyStudy(
        n_periods=n_periods,
        steps_per_period=n_steps,
        dte_ptp_m=float(np.ptp(dte_ref)),
        rk4_error_m=rk4_error,
        reference_check_m=reference_check,
        kernel_s_per_period=kernel_s,
        solve_ivp=results,
    )


def run(quick: bool = False) -> list[Measure]:
    """All core measures (``quick``: short runs, coarse rtol ladder, no python-RHS solve_ivp)."""
    model = GearDynamics()
    # short runs (a few ms) repeated many times: on a shared core the best run is an unpreempted one
    n_long = 20 if quick else 100
    repeats = 3 if quick else 41
    n_python = 1 if quick else 2
    n_acc = 4 if quick else 20
    ladder = RTOL_LADDER[::2] if quick else RTOL_LADDER
    out: list[Measure] = []
    lat = measure_latencies_cycles(repeats=21 if quick else 151)
    clock = lat["clock_ghz"]
    limit_cycles = critical_path_cycles(lat, CRITICAL_PATH_OPS)
    limit_linear_cycles = critical_path_cycles(lat, CRITICAL_PATH_OPS_LINEAR)
    written_cycles = critical_path_cycles(lat, CRITICAL_PATH_OPS_AS_WRITTEN)
    limit_ns = limit_cycles / clock
    out.append(
        Measure(
            SECTION,
            "clock (4-cycle multiply chain)",
            clock,
            "GHz",
            note=(
                f"latencies measured as chains: add {lat['add']:.2f}, div {lat['div']:.1f}, dead-zone clip "
                f"{lat['clip']:.1f} cycles; load average {load_average()[0]:.2f} at this point"
            ),
        )
    )
    out.append(
        Measure(
            SECTION,
            "latency limit of one RK4 step (critical path)",
            limit_ns,
            "ns",
            note=(
                f"{limit_cycles:.0f} cycles = ops on the dependency chain {CRITICAL_PATH_OPS} x measured "
                f"latencies, mass divisions folded into per-stretch factors (with the 4 divisions as "
                f"written: {written_cycles:.0f} cycles = {written_cycles / clock:.0f} ns; the linear system "
                f"alone: {limit_linear_cycles:.0f} cycles = {limit_linear_cycles / clock:.0f} ns); "
                "docs/performance.md has the count"
            ),
        )
    )
    ratios_vs_scipy: list[float] = []
    for op in OPERATING_POINTS:
        ns_step = kernel_ns_per_step(model, op, n_long, repeats)
        n_steps = model.steps_for_speed(op.speed_rpm)
        ab = ablation_ns_per_step(model, op, n_long, repeats)
        out.append(
            Measure(
                SECTION,
                f"RK4 step, full model [{op.label}]",
                ns_step,
                "ns",
                reference=f"latency limit {limit_ns:.0f} ns",
                ratio=ns_step / limit_ns,
                target="<= ~2x the latency limit",
                met=ns_step <= 2.0 * limit_ns,
                note=(
                    f"{n_steps} steps/mesh period, {ns_step * n_steps / 1e3:.1f} us per mesh period; ratio = "
                    "times the limit; floors (ns/step): " + ", ".join(f"{k} {v:.0f}" for k, v in ab.items())
                ),
            )
        )
        py_us = python_us_per_step(model, op, n_python, 1 if quick else 5)
        out.append(
            Measure(
                SECTION,
                f"RK4 step, plain Python [{op.label}]",
                py_us * 1e3,
                "ns",
                reference="Numba kernel",
                ratio=py_us * 1e3 / ns_step,
                note="same algorithm and TVMS lookup in pure Python floats; ratio = times slower than Numba",
            )
        )
        acc = accuracy_study(
            model, op, n_acc, repeats, check_reference=not quick, python_rhs=not quick, rtol_ladder=ladder
        )
        check = (
            ""
            if acc.reference_check_m is None
            else f", DOP853 rtol 1e-12 vs it {acc.reference_check_m:.2e} m"
        )
        out.append(
            Measure(
                SECTION,
                f"RK4 DTE error, default steps [{op.label}]",
                acc.rk4_error_m,
                "m",
                reference=f"RK4 x{REFERENCE_REFINEMENT} steps",
                note=(
                    f"max over every step of {acc.n_periods} mesh periods from the static state; DTE range "
                    f"{acc.dte_ptp_m:.3e} m (relative {acc.rk4_error_m / acc.dte_ptp_m:.1e}){check}"
                ),
            )
        )
        for method, entry in acc.solve_ivp.items():
            chosen = entry["chosen"]
            scan_text = "; ".join(f"rtol {s['rtol']:.0e}: {s['error_m']:.1e} m" for s in entry["scan"][-3:])
            if chosen is None:
                out.append(
                    Measure(
                        SECTION,
                        f"solve_ivp {method} at RK4 accuracy [{op.label}]",
                        math.nan,
                        "s/mesh period",
                        target=">= 200x slower than RK4",
                        met=False,
                        note=f"no rtol down to {ladder[-1]:.0e} reached the RK4 error ({scan_text})",
                    )
                )
                continue
            ratio = chosen["s_per_period"] / acc.kernel_s_per_period
            ratios_vs_scipy.append(ratio)
            py_text = ""
            if "python_rhs_s_per_period" in entry:
                py_text = (
                    f"; with a plain-Python RHS {entry['python_rhs_s_per_period'] * 1e3:.1f} ms/period "
                    f"({entry['python_rhs_s_per_period'] / acc.kernel_s_per_period:,.0f}x)"
                )
            out.append(
                Measure(
                    SECTION,
                    f"solve_ivp {method} at RK4 accuracy [{op.label}]",
                    chosen["s_per_period"] * 1e3,
                    "ms/mesh period",
                    reference=f"RK4 kernel {acc.kernel_s_per_period * 1e6:.1f} us/period",
                    ratio=ratio,
                    target=">= 200x slower than RK4",
                    met=ratio >= 200.0,
                    note=(
                        f"rtol {chosen['rtol']:.1e} (atol = rtol x state scale): DTE error "
                        f"{chosen['error_m']:.2e} m vs RK4 {acc.rk4_error_m:.2e} m, "
                        f"{chosen['nfev']} RHS calls "
                        f"(compiled rhs_phase called from Python){py_text}; scan: {scan_text}"
                    ),
                )
            )
    return out


if __name__ == "__main__":
    run_script(run, __doc__, "core: one trajectory, references, latency limit")
