"""Beyond brute-force sweeps: shooting, continuation, Lyapunov spectra, basins and regime maps (issue 13).

``python -m benchmarks.bench_orbits`` prints the table and writes ``benchmarks/RESULTS_orbits.md``
(``--quick``: a smoke run on small grids, written to the temporary folder).  Each cost is given as wall time
and as process CPU time over the Numba threads (what the wall time is when every thread has a core to itself:
the machine is shared, so the wall time alone mixes in the other work), with the load average beside it.
The accuracy measures compare located points with independent numbers (the analytic grazing of the
single-DOF oscillator, the sweeps' jumps and band edges).
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

from ecvt_gym.analysis import bifurcation_sweep
from ecvt_gym.analysis.basins import basins_of_attraction
from ecvt_gym.analysis.continuation import continue_orbit
from ecvt_gym.analysis.lyapunov_exponents import lyapunov_spectrum
from ecvt_gym.analysis.orbits import find_periodic_orbit
from ecvt_gym.analysis.regime_maps import regime_map
from ecvt_gym.analysis.single_dof_sweep import frequency_sweep
from ecvt_gym.dynamics import GearDynamics
from ecvt_gym.dynamics._layout import S_X
from ecvt_gym.dynamics.single_dof import SingleDofBacklash
from ecvt_gym.dynamics.tangent import tangent_map

from ._common import Measure, load_average, machine_info, markdown_table, print_table, quick_parser

OUTPUT = Path(__file__).resolve().parent / "RESULTS_orbits.md"


def _timed(fn):
    """(result, wall s, CPU s of the process over the Numba threads, load average at the start)."""
    load = load_average()[0]
    c0, t0 = time.process_time(), time.perf_counter()
    out = fn()
    wall = time.perf_counter() - t0
    cpu = (time.process_time() - c0) / numba.get_num_threads()
    return out, wall, cpu, load


def run(quick: bool = False) -> list[Measure]:
    out: list[Measure] = []
    gear = GearDynamics()
    # warm the kernels (compile or cache load) outside the timings
    find_periodic_orbit(gear, 6000.0, 100.0, n_transient=5)
    gear.sweep(
        np.array([6000.0]),
        np.array([100.0]),
        [[0]],
        1,
        8,
        continuation=False,
        lyapunov=True,
        initial_states=gear.static_state(100.0)[None, :],
    )

    # ----- one Newton step: the map with its Jacobian against the map alone --------------------------------
    s = gear.integrate(gear.static_state(100.0), 6000.0, 100.0, n_periods=1, n_transient=50).final_state
    n_rep = 20 if quick else 200
    t_tan = min(_timed(lambda: tangent_map(gear, s, 6000.0, 100.0))[1] for _ in range(n_rep))
    t_map = min(
        _timed(lambda: gear.integrate(s, 6000.0, 100.0, n_periods=1, n_transient=0))[1] for _ in range(n_rep)
    )
    out.append(
        Measure(
            "orbits",
            "map + variational Jacobian, one mesh period [6000 rpm 100 N m]",
            t_tan * 1e3,
            "ms",
            f"map alone {t_map * 1e3:.3f} ms",
            t_tan / t_map,
            "",
            None,
            f"{gear.steps_for_speed(6000.0)} RK4 steps; 10 columns beside the state, best of {n_rep}",
        )
    )

    # ----- shooting ---------------------------------------------------------------------------------------
    orbit, wall, _, load = _timed(lambda: find_periodic_orbit(gear, 12000.0, 10.0))
    out.append(
        Measure(
            "orbits",
            "shooting, 1T saddle with impacts [12000 rpm 10 N m]",
            wall,
            "s",
            "",
            None,
            "",
            None,
            f"{orbit.newton_iterations} Newton iterations after 200 transient periods, residual "
            f"{orbit.residual:.1e}, |mu| {abs(orbit.multipliers[0]):.4f} (unstable), "
            f"{orbit.n_events} contact events per orbit; load {load:.2f}",
        )
    )

    # ----- the 6-DOF 1T branch over the paper's range ------------------------------------------------------
    lo, hi = (9000.0, 12000.0) if quick else (2000.0, 16000.0)
    branch, wall, cpu, load = _timed(lambda: continue_orbit(gear, "speed_rpm", lo, hi, torque_nm=100.0))
    folds = sorted(branch.points("fold"))
    out.append(
        Measure(
            "orbits",
            f"1T branch {lo:g}-{hi:g} rpm at 100 N m with detection",
            wall,
            "s",
            "",
            None,
            "< 10 s on 2 cores",
            wall < 10.0,
            f"{len(branch.orbits)} points, {branch.newton_iterations.mean():.2f} corrector iterations "
            f"per point, {branch.settings['steps_per_period']} RK4 steps per period; folds at "
            f"{', '.join(f'{v:.1f}' for v in folds)} rpm; CPU/thread {cpu:.2f} s; load {load:.2f}",
        )
    )
    speeds = np.arange(10000.0, 12001.0, 100.0)
    sweep = bifurcation_sweep(speeds, 100.0, direction="both", n_transient=300, n_record=64, progress=False)
    hyst = sweep.summary()["hysteresis_axis_values"]
    bracket = bool(folds) and len(folds) >= 2 and folds[0] < min(hyst) and max(hyst) < folds[-1]
    out.append(
        Measure(
            "orbits",
            "folds bracket the sweeps' hysteresis [100 N m]",
            float(len(hyst)),
            "points",
            f"folds {folds[0]:.1f} .. {folds[-1]:.1f} rpm" if len(folds) >= 2 else "",
            None,
            "folds bracket it",
            bracket,
            f"up/down sweeps at 100 rpm steps differ at {min(hyst):g} .. {max(hyst):g} rpm",
        )
    )

    # ----- the single-DOF oscillator: located points against independent numbers ---------------------------
    osc = SingleDofBacklash(damping_ratio=0.05, mean_force=0.1, alternating_force=0.05)
    b1, wall, _, _ = _timed(lambda: continue_orbit(osc, "frequency_ratio", 0.5, 2.0))
    graze = np.array(sorted(b1.points("contact_loss_grazing")))
    exact = osc.grazing_frequency_ratios()
    err = float(np.max(np.abs(graze - exact) / exact)) if graze.size == exact.size else math.nan
    out.append(
        Measure(
            "orbits",
            "single DOF: grazing vs analytic linear branch",
            err,
            "relative",
            f"Omega {', '.join(f'{v:.6f}' for v in exact)}",
            None,
            "equal",
            err < 1e-5,
            f"located {', '.join(f'{v:.6f}' for v in graze)}; branch {len(b1.orbits)} points in "
            f"{wall:.2f} s (zeta 0.05, F_m 0.1, F_a 0.05)",
        )
    )
    osc2 = SingleDofBacklash(damping_ratio=0.05, mean_force=0.1, alternating_force=0.1)
    b2 = continue_orbit(osc2, "frequency_ratio", 0.45, 2.1)
    fold = min(b2.points("fold"))
    pd = min(b2.points("period_doubling"))
    pd_point = next(sp for sp in b2.special_points if sp.parameter_value == pd)
    omegas = np.arange(0.55, 0.80, 0.005)
    down = frequency_sweep(osc2, omegas, "down")
    w = np.array([osc2.frequency_ratio(v) for v in down.speeds_rpm])
    jump = float(w[down.contact_loss_share == 0.0].max())
    out.append(
        Measure(
            "orbits",
            "single DOF: fold ending the impacting branch vs down-sweep jump",
            fold,
            "Omega",
            f"down-sweep leaves it between {jump:.3f} and {jump + 0.005:.3f}",
            None,
            "inside",
            jump < fold < jump + 0.0051,
            "F_a 0.1; sweep step 0.005",
        )
    )
    up_w = np.arange(1.15, 1.30, 0.005)
    up = frequency_sweep(osc2, up_w, "up")
    first_2t = float(up_w[np.argmax(up.codes == 2)])
    mu = pd_point.orbit.multipliers[np.argmin(np.abs(pd_point.orbit.multipliers + 1.0))]
    out.append(
        Measure(
            "orbits",
            "single DOF: period doubling vs up-sweep 2T band edge",
            pd,
            "Omega",
            f"first 2T point {first_2t:.3f}",
            None,
            "within the edge",
            first_2t - 0.016 < pd < first_2t,
            f"multiplier at the point {mu.real:.6f}{mu.imag:+.1e}j; second doubling at "
            f"{max(b2.points('period_doubling')):.4f}",
        )
    )

    # ----- Lyapunov spectrum --------------------------------------------------------------------------------
    n_sp = 300 if quick else 2000
    spec, wall, _, _ = _timed(lambda: lyapunov_spectrum(gear, 12000.0, 10.0, n_periods=n_sp))
    twin = gear.integrate(
        gear.static_state(10.0), 12000.0, 10.0, n_periods=n_sp, n_transient=200, lyapunov=True
    )
    out.append(
        Measure(
            "orbits",
            "Lyapunov spectrum [12000 rpm 10 N m]",
            spec.largest_per_s,
            "1/s",
            f"twin {twin.lyapunov_per_s:.1f} 1/s",
            spec.largest_per_s / twin.lyapunov_per_s,
            "",
            None,
            f"{n_sp} periods in {wall:.2f} s; sum {spec.sum_per_s:.2f} vs mean trace "
            f"{spec.trace_rate_per_s:.2f} 1/s "
            f"(relative {abs(spec.sum_per_s / spec.trace_rate_per_s - 1):.1e}); "
            f"Kaplan-Yorke dimension {spec.kaplan_yorke_dimension():.2f}",
        )
    )

    # ----- basins and regime maps ---------------------------------------------------------------------------
    n_b = 30 if quick else 200
    x0 = gear.static_state(100.0)[S_X]
    basins, wall, cpu, load = _timed(
        lambda: basins_of_attraction(
            gear,
            x0 + np.linspace(-30e-6, 30e-6, n_b),
            np.linspace(-0.3, 0.3, n_b),
            speed_rpm=10900.0,
            torque_nm=100.0,
            n_transient=150,
            n_record=32,
        )
    )
    fr = ", ".join(f"{a.label} {100 * a.fraction:.1f}%" for a in basins.attractors)
    out.append(
        Measure(
            "orbits",
            f"basins {n_b}x{n_b} [10900 rpm 100 N m]",
            wall,
            "s",
            "",
            None,
            "< 60 s (200 x 200)",
            (wall < 60.0) if not quick else None,
            f"{n_b * n_b} points x 182 periods x {gear.steps_for_speed(10900.0)} steps; attractors {fr}; "
            f"CPU/thread {cpu:.1f} s; load {load:.2f}",
        )
    )
    n_s, n_t = (20, 5) if quick else (200, 50)
    rmap, wall, cpu, load = _timed(
        lambda: regime_map(
            np.linspace(2000, 16000, n_s), np.linspace(10, 190, n_t), model=gear, n_transient=150, n_record=48
        )
    )
    shares = ", ".join(
        f"{k} {100 * v:.1f}%" for k, v in sorted(rmap.shares().items(), key=lambda kv: -kv[1])[:5]
    )
    out.append(
        Measure(
            "orbits",
            f"regime map {n_s} speeds x {n_t} torques with Lyapunov",
            wall,
            "s",
            "",
            None,
            "< 60 s (200 x 50)",
            (wall < 60.0) if not quick else None,
            f"150+48 periods per point, twin Lyapunov; classification included; shares {shares}; "
            f"CPU/thread {cpu:.1f} s; load {load:.2f}",
        )
    )
    return out


def main() -> None:
    args = quick_parser(__doc__.splitlines()[0]).parse_args()
    measures = run(quick=args.quick)
    print_table(measures, "orbits: shooting, continuation, spectra, basins, regime maps")
    info = machine_info()
    path = Path(tempfile.gettempdir()) / "ecvt_gym_RESULTS_orbits_quick.md" if args.quick else OUTPUT
    path.write_text(
        "# Periodic orbits, continuation, spectra, basins and regime maps (issue 13)\n\n"
        "Written by `python -m benchmarks.bench_orbits` on "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
        f"commit `{info['commit']}`, {info['cpu']} ({info['logical_cpus']} logical CPUs), "
        f"{numba.get_num_threads()} Numba threads, load average at the end "
        f"{' / '.join(f'{v:.2f}' for v in load_average())}.\n\n" + markdown_table(measures) + "\n"
    )
    print(f"written {path}")


if __name__ == "__main__":
    main()
