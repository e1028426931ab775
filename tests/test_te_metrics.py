"""The honest transmission-error metrics of a stretch (contact deflection, mesh force, dynamic factor) against
hand statics and a linear frequency response computed here with numpy; and that they leave the raw DTE
statistics untouched."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _runs import integrate_from_static  # tests/ is on sys.path
from test_dynamics import BETA_B, GEAR, K_MESH, R_BP, linear_matrices, mesh_vector, smooth_table

from ecvt_gym.dynamics import MESH_STAT_NAMES, N_STATE, STAT_NAMES, DynamicParameters, GearDynamics
from ecvt_gym.dynamics.results import reduce_stats


@pytest.mark.parametrize("torque_nm", [150.0, -80.0])
def test_static_contact_deflection_is_force_over_stiffness(torque_nm: float) -> None:
    params = DynamicParameters(ste_amplitude_m=0.0)
    model = GearDynamics(gear=GEAR, params=params, stiffness=K_MESH)
    res = integrate_from_static(model, 600.0, torque_nm, n_periods=20)
    f_static = torque_nm / (R_BP * math.cos(BETA_B))  # hand statics, N
    assert res.static_mesh_force_n == pytest.approx(f_static, rel=1e-12)
    assert res.contact_deflection_mean_m == pytest.approx(f_static / K_MESH, rel=1e-9)
    assert res.contact_deflection_min_m == pytest.approx(f_static / K_MESH, rel=1e-9)
    assert res.contact_deflection_max_m == pytest.approx(f_static / K_MESH, rel=1e-9)
    # RMS from running sums: the cancellation floor is about 1e-6 of the mean
    assert res.contact_deflection_rms_m < 1e-6 * abs(res.contact_deflection_mean_m)
    assert res.mesh_force_mean_n == pytest.approx(f_static, rel=1e-9)
    assert res.mesh_force_max_n == pytest.approx(f_static, rel=1e-9)
    assert res.dynamic_factor == pytest.approx(1.0, abs=1e-9)
    # the raw DTE coordinate carries the backlash datum and the bearing deflections besides the mesh
    assert abs(res.dte_mean_m) > abs(res.contact_deflection_mean_m) / math.cos(BETA_B) + 49e-6


def test_linear_response_to_the_ste_matches_the_frequency_response() -> None:
    """Permanent contact (no backlash), constant stiffness, STE e = e_a sin(2 pi phase): the steady state is
    the linear response q = Re(Q exp(i w t)) of (-w^2 M + i w C + K) Q = g (k + i w c) e_a."""
    e_a, torque_nm, speed_rpm = 3.0e-6, 120.0, 4000.0
    params = DynamicParameters(half_backlash_m=0.0, ste_amplitude_m=e_a)
    model = GearDynamics(gear=GEAR, params=params, stiffness=K_MESH)
    res = integrate_from_static(model, speed_rpm, torque_nm, n_periods=50, n_transient=400)
    mass, stiffness, damping = linear_matrices(params, K_MESH)
    g = mesh_vector()
    c_mesh = 2.0 * params.mesh_damping_ratio * math.sqrt(K_MESH * mass[4, 4]) / math.cos(BETA_B)
    w = 2.0 * math.pi * 25 * speed_rpm / 60.0
    q = np.linalg.solve(-(w**2) * mass + 1j * w * damping + stiffness, g * (K_MESH + 1j * w * c_mesh) * e_a)
    # the STE is e_a sin(w t): its phasor is -i e_a in the convention Re(Q exp(i w t))
    q = -1j * q
    deflection = g @ q - (-1j * e_a)
    force = (K_MESH + 1j * w * c_mesh) * deflection
    f_static = torque_nm / (R_BP * math.cos(BETA_B))
    # the samples are n_steps equally spaced points per period: RMS exact, peaks within cos(pi / n_steps)
    assert res.contact_deflection_rms_m == pytest.approx(abs(deflection) / math.sqrt(2.0), rel=2e-4)
    assert res.contact_deflection_mean_m == pytest.approx(f_static / K_MESH, rel=1e-6)
    assert res.mesh_force_mean_n == pytest.approx(f_static, rel=1e-6)
    peak = f_static + abs(force)
    assert res.mesh_force_max_n == pytest.approx(peak, rel=2e-3 * abs(force) / f_static)
    assert res.mesh_force_min_n == pytest.approx(f_static - abs(force), rel=2e-3 * abs(force) / f_static)
    assert res.dynamic_factor == pytest.approx(peak / f_static, rel=2e-3 * abs(force) / f_static)
    assert res.dynamic_factor > 1.01  # the case is not trivially static


def test_impacts_give_zero_force_while_apart_and_a_factor_above_one() -> None:
    """Light load with backlash and a large STE: the teeth separate, the force drops to zero there."""
    params = DynamicParameters(ste_amplitude_m=20e-6)
    model = GearDynamics(gear=GEAR, params=params, stiffness=smooth_table())
    res = integrate_from_static(model, 6000.0, 25.0, n_periods=100)
    assert res.contact_loss_share > 0.0
    assert res.mesh_force_min_n <= 0.0 + 1e-9 or res.back_contact_share > 0.0
    assert res.contact_deflection_min_m <= 0.0
    assert res.dynamic_factor == pytest.approx(res.mesh_force_max_n / res.static_mesh_force_n, rel=1e-12)
    assert res.dynamic_factor > 1.0


def test_reduce_stats_names_and_zero_torque_factor_is_nan() -> None:
    model = GearDynamics(gear=GEAR, params=DynamicParameters(ste_amplitude_m=0.0), stiffness=K_MESH)
    job = model.job(np.zeros(N_STATE), speed_rpm=600.0, torque_nm=0.0, n_periods=5, n_transient=0)
    out = reduce_stats(job.run().stats)
    assert tuple(out) == STAT_NAMES
    assert set(MESH_STAT_NAMES) <= set(STAT_NAMES)
    assert math.isnan(float(out["dynamic_factor"]))
    assert float(out["static_mesh_force_n"]) == 0.0
    assert float(out["mesh_force_max_n"]) == 0.0


def test_sweep_points_carry_the_statistics_of_the_same_stretch() -> None:
    """A bifurcation sweep without continuation integrates each point as ``integrate`` does from the static
    state: its mesh statistics equal the stretch's, and the files keep them."""
    from ecvt_gym.analysis.sweep import bifurcation_sweep

    model = GearDynamics(gear=GEAR, stiffness=smooth_table())
    speeds = [4000.0, 7000.0]
    res = bifurcation_sweep(
        speeds, torque_nm=60.0, n_transient=40, n_record=16, continuation=False, model=model, progress=False
    )
    assert tuple(res.mesh_statistics) == MESH_STAT_NAMES
    for i, speed in enumerate(speeds):
        one = integrate_from_static(
            model, speed, 60.0, n_periods=16, n_transient=40, steps_per_period=int(res.steps_per_period[i])
        )
        for name in MESH_STAT_NAMES:
            assert res.mesh_statistics[name][i] == pytest.approx(getattr(one, name), rel=1e-12), name
    assert res.mesh_statistics["static_mesh_force_n"] == pytest.approx(60.0 / (R_BP * math.cos(BETA_B)))


def test_sweep_files_keep_the_mesh_statistics(tmp_path) -> None:
    import csv

    from ecvt_gym.analysis.sweep import BifurcationResult, bifurcation_sweep

    model = GearDynamics(gear=GEAR, stiffness=smooth_table())
    res = bifurcation_sweep(
        [5000.0, 8000.0], torque_nm=40.0, n_transient=20, n_record=8, model=model, progress=False
    )
    back = BifurcationResult.load_npz(res.save_npz(tmp_path / "s.npz"))
    for name in MESH_STAT_NAMES:
        np.testing.assert_array_equal(back.mesh_statistics[name], res.mesh_statistics[name])
    res.save_csv(tmp_path / "s.csv")
    with (tmp_path / "s.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert float(rows[1]["dynamic_factor"]) == res.mesh_statistics["dynamic_factor"][1]


def test_cli_simulate_json_reports_the_mesh_deflection_by_hand_statics(tmp_path, capsys) -> None:
    """Constant stiffness, no STE, slow pinion: contact deflection F_n / k, dynamic factor 1, while the raw
    DTE mean carries the 50 um backlash datum and the bearing deflections."""
    import json

    from ecvt_gym.cli.main import main

    torque, k_mesh = 100.0, 3.0e8
    argv = ["simulate", "--speed-rpm", "300", "--torque-nm", f"{torque}", "--n-transient", "300"]
    argv += ["--n-record", "16", "--constant-stiffness-n-per-m", f"{k_mesh}", "--ste-um", "0"]
    argv += ["--half-backlash-um", "50", "--no-plot", "--out", str(tmp_path), "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    f_n = torque / (23.8632e-3 * math.cos(math.radians(29.3294)))  # MODEL.md section 1 r_bp, beta_b
    assert data["static_mesh_force_n"] == pytest.approx(f_n, rel=1e-5)
    assert data["contact_deflection_mean_um"] == pytest.approx(f_n / k_mesh * 1e6, rel=1e-4)
    assert data["dynamic_factor"] == pytest.approx(1.0, abs=1e-4)
    assert data["dte_mean_um"] > data["contact_deflection_mean_um"] + 50.0
