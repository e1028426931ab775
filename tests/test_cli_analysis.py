"""The simulate / bifurcation / reproduce subcommands, run through ``ecvt_gym.cli.main.main``, tiny grids."""

from __future__ import annotations

import json
import math

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402
from _runs import integrate_from_static  # tests/ is on sys.path

from ecvt_gym.cli.main import main  # noqa: E402

SIM_KEYS = {
    "speed_rpm",
    "torque_nm",
    "mesh_frequency_hz",
    "label",
    "kind",
    "period",
    "code",
    "zero_one_k",
    "lyapunov_per_s",
    "dte_mean_um",
    "dte_rms_um",
    "dte_min_um",
    "dte_max_um",
    "contact_loss_share",
    "dominant_orders",
    "steps_per_period",
    "figure",
}


def _run_json(capsys, argv: list[str]) -> dict:
    rc = main(argv)
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    return json.loads(captured.out)


def test_simulate_writes_panel_and_json(tmp_path, capsys) -> None:
    out = tmp_path / "sim"
    argv = ["simulate", "--speed-rpm", "6000", "--torque-nm", "100"]
    argv += ["--n-transient", "200", "--n-record", "64"]
    data = _run_json(capsys, [*argv, "--lyapunov", "--out", str(out), "--json"])
    assert SIM_KEYS <= set(data)
    assert data["mesh_frequency_hz"] == pytest.approx(25 * 6000 / 60)
    # the label is the classifier's reading of the same run repeated through the public API
    from ecvt_gym.analysis.signals import classify_stretch
    from ecvt_gym.dynamics import GearDynamics

    model = GearDynamics()
    res = integrate_from_static(
        model, 6000.0, 100.0, n_periods=64, n_transient=200, steps_per_period=data["steps_per_period"]
    )
    reading = classify_stretch(res, model.mesh_frequency_hz(6000.0), max_period=32, seed=0)
    assert (data["label"], data["code"], data["period"]) == (reading.label, reading.code, reading.period)
    assert data["dte_mean_um"] == pytest.approx(res.dte_mean_m * 1e6, rel=1e-9)
    # a known case: at 100 N m, 6000 rpm the pair settles on period-1 motion, as in the paper's 70 and 130 N m
    # panels near that speed (5965 and 6560 rpm)
    assert data["label"] == "1T"
    assert math.isfinite(data["lyapunov_per_s"])
    assert data["dte_min_um"] <= data["dte_mean_um"] <= data["dte_max_um"]
    assert (out / "simulate_6000rpm_100Nm.png").stat().st_size > 10_000
    on_disk = json.loads((out / "simulate_6000rpm_100Nm.json").read_text())
    assert on_disk["label"] == data["label"]


def test_simulate_quasi_static_point_matches_hand_statics(tmp_path, capsys) -> None:
    """Constant mesh stiffness, no STE, slow pinion: the DTE is the static deflection, computed here by hand.

    delta = b + F_n / k with F_n = T / (r_bp cos beta_b); bearings deflect by F_n cos/sin beta_b / k_bearing;
    x = (delta - (z_p - z_g) cos beta_b - (y_p - y_g) sin beta_b) / cos beta_b (MODEL.md section 5).
    """
    torque, k_mesh, b = 100.0, 3.0e8, 50e-6
    argv = ["simulate", "--speed-rpm", "300", "--torque-nm", f"{torque}", "--n-transient", "300"]
    argv += ["--n-record", "16", "--constant-stiffness-n-per-m", f"{k_mesh}", "--ste-um", "0"]
    argv += ["--half-backlash-um", "50", "--no-plot", "--out", str(tmp_path), "--json"]
    data = _run_json(capsys, argv)
    # MODEL.md section 1/2 defaults: r_bp = 23.8632 mm, beta_b = 29.3294 deg; bearings 4e8 axial, 6e8 radial
    r_bp = 23.8632e-3
    beta_b = math.radians(29.3294)
    cb, sb = math.cos(beta_b), math.sin(beta_b)
    f_n = torque / (r_bp * cb)
    z_p, z_g = -f_n * cb / 6e8, f_n * cb / 6e8
    y_p, y_g = -f_n * sb / 4e8, f_n * sb / 4e8
    x_static = (b + f_n / k_mesh - (z_p - z_g) * cb - (y_p - y_g) * sb) / cb
    assert data["label"] == "1T"
    assert data["dte_mean_um"] == pytest.approx(x_static * 1e6, rel=1e-4)
    assert data["dte_rms_um"] < 1e-3 * data["dte_mean_um"]
    assert data["contact_loss_share"] == 0.0


def test_simulate_text_output(tmp_path, capsys) -> None:
    argv = ["simulate", "--speed-rpm", "3000", "--torque-nm", "50", "--n-transient", "20", "--n-record", "16"]
    assert main([*argv, "--no-plot", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "motion:" in text and "DTE mean" in text


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (["--speed-rpm", "-5", "--torque-nm", "10"], "speed_rpm"),
        (["--speed-rpm", "5000", "--torque-nm", "10", "--n-record", "3"], "n_record"),
        (["--speed-rpm", "5000", "--torque-nm", "10", "--mesh-damping-ratio", "2"], "mesh_damping_ratio"),
        (["--speed-rpm", "5000", "--torque-nm", "10", "--constant-stiffness-n-per-m", "-1"], "stiffness"),
    ],
)
def test_simulate_bad_input_is_a_clear_error(tmp_path, capsys, extra, match) -> None:
    rc = main(["simulate", *extra, "--no-plot", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2
    assert match in err
    assert "Traceback" not in err


def test_bifurcation_sweep_files_and_json(tmp_path, capsys) -> None:
    pytest.importorskip("ecvt_gym.analysis.sweep")
    out = tmp_path / "bif"
    argv = ["bifurcation", "--speed-min", "3000", "--speed-max", "9000", "--n-speeds", "3"]
    argv += ["--torque-nm", "50"]
    argv += ["--direction", "both", "--n-transient", "20", "--n-record", "16", "--lyapunov", "--no-progress"]
    data = _run_json(capsys, [*argv, "--out", str(out), "--json"])
    assert {"class_counts", "files", "sweep", "wall_time_s", "n_speeds", "direction"} <= set(data)
    assert set(data["class_counts"]) == {"up", "down"}
    assert all(sum(c.values()) == 3 for c in data["class_counts"].values())
    for name in ("bifurcation.png", "bifurcation.npz", "bifurcation.csv", "bifurcation.json"):
        assert (out / name).stat().st_size > 0


def test_bifurcation_torque_ramp(tmp_path, capsys) -> None:
    pytest.importorskip("ecvt_gym.analysis.sweep")
    argv = ["bifurcation", "--speed-min", "2000", "--speed-max", "4000", "--n-speeds", "3"]
    argv += ["--torque-ramp", "190", "10", "--n-transient", "10", "--n-record", "16", "--no-progress"]
    data = _run_json(capsys, [*argv, "--out", str(tmp_path), "--json"])
    assert data["torque_ramp"] is True
    assert data["torque_nm"] == [190.0, 10.0]


def test_bifurcation_bad_range(tmp_path, capsys) -> None:
    rc = main(["bifurcation", "--speed-min", "9000", "--speed-max", "3000", "--out", str(tmp_path)])
    assert rc == 2
    assert "--speed-max" in capsys.readouterr().err


def test_reproduce_test_fidelity_writes_the_figure_set(tmp_path, capsys) -> None:
    pytest.importorskip("ecvt_gym.analysis.sweep")
    out = tmp_path / "rep"
    report = _run_json(capsys, ["reproduce", "--fidelity", "test", "--out", str(out), "--json"])
    assert {"figures", "trends", "class_counts", "phase_points", "fidelity", "wall_time_s"} <= set(report)
    files = {f["file"] for f in report["figures"]}
    expected = {"tvms_constant_torque.png", "tvms_torque_ramps.png", "bifurcation_overview.png"}
    expected |= {f"bifurcation_{k}.png" for k in ("10Nm", "70Nm", "130Nm", "190Nm")}
    expected |= {"bifurcation_ramp_190_to_10.png", "bifurcation_ramp_10_to_190.png", "dte_against_speed.png"}
    expected |= {f"phase_{k}.png" for k in ("10Nm", "70Nm", "130Nm", "190Nm")}
    assert expected <= files
    for name in files:
        assert (out / name).stat().st_size > 5_000
    index = (out / "index.html").read_text()
    for name in files:
        assert name in index
    assert "DTE rises with torque" in (out / "index.md").read_text()
    # the constant-torque TVMS rises with torque (the paper's Fig. 11 trend), read back from the report
    means = [report["tvms"]["constant"][f"{t:g}"]["mean_n_per_m"] for t in (10, 70, 130, 190)]
    assert means == sorted(means)
