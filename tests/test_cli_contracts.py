"""What every ``ecvt-gym`` subcommand promises: output folders checked before the work, staged files, one line
and exit 130 on Ctrl-C, its own parser for its own options, ``out/<command>`` defaults, ``--version``,
``python -m ecvt_gym``, the gear options on every gear command, the ``[train]`` extra named when missing."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
from importlib import metadata
from pathlib import Path

import pytest

from ecvt_gym.cli import _common, _output
from ecvt_gym.cli._output import CommandInterrupted, OutputFolder, staged_output
from ecvt_gym.cli.main import SUBCOMMANDS, build_parser, main

ROOT = Path(__file__).resolve().parents[1]

# every subcommand that writes files: its smallest argv (without --out) and the library call doing its work
WRITERS = {
    "tvms": (["--no-ramp", "--points-per-period", "16"], "ecvt_gym.gear.stiffness_report.tvms_cases"),
    "simulate": (
        ["--speed-rpm", "3000", "--torque-nm", "50", "--n-transient", "10", "--n-record", "8"],
        "ecvt_gym.analysis.operating_point.simulate_point",
    ),
    "bifurcation": (["--n-speeds", "2", "--n-record", "8"], "ecvt_gym.analysis.bifurcation_sweep"),
    "reproduce": (["--fidelity", "test"], "ecvt_gym.paper.reproduce"),
    "demo": (["--steps", "2"], "ecvt_gym.envs.demo.run_demo"),
    "evaluate": (["--policies", "fixed", "--max-steps", "2"], None),  # patched through the agents module
    "orbit": (["--single-dof"], "ecvt_gym.analysis.orbits.find_periodic_orbit"),
    "continue": (["--single-dof"], "ecvt_gym.analysis.continuation.continue_orbit"),
    "basins": (["--single-dof", "--resolution", "4"], "ecvt_gym.analysis.basins.basins_of_attraction"),
    "map": (["--n-speeds", "2"], "ecvt_gym.analysis.regime_maps.regime_map"),
}


def _forbid_work(monkeypatch, command: str) -> None:
    def work_started(*args, **kwargs):
        raise AssertionError(f"{command} started its work before checking --out")

    target = WRITERS[command][1]
    if target is None:
        module = _common.agents_module("evaluate")
        monkeypatch.setattr(module, "evaluate", work_started)
    else:
        monkeypatch.setattr(target, work_started)


def _only_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


# ----- output folders ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("command", sorted(WRITERS))
def test_out_naming_a_file_is_refused_before_the_work(command, tmp_path, capsys, monkeypatch) -> None:
    _forbid_work(monkeypatch, command)
    target = tmp_path / "taken"
    target.write_text("a file")
    assert main([command, *WRITERS[command][0], "--out", str(target)]) == 2
    line = _only_line(capsys.readouterr().err)
    assert line == f"ecvt-gym {command}: error: --out {target}: is a file, not a folder"
    assert target.read_text() == "a file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]


@pytest.mark.parametrize("command", sorted(WRITERS))
def test_out_below_a_file_is_refused_before_the_work(command, tmp_path, capsys, monkeypatch) -> None:
    _forbid_work(monkeypatch, command)
    blocker = tmp_path / "blocker"
    blocker.write_text("")
    target = blocker / "sub" / "dir"
    assert main([command, *WRITERS[command][0], "--out", str(target)]) == 2
    line = _only_line(capsys.readouterr().err)
    assert line == f"ecvt-gym {command}: error: --out {target}: cannot create the folder: {blocker} is a file"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
@pytest.mark.parametrize("command", sorted(WRITERS))
def test_read_only_out_is_refused_before_the_work(command, tmp_path, capsys, monkeypatch) -> None:
    _forbid_work(monkeypatch, command)
    target = tmp_path / "ro"
    target.mkdir()
    target.chmod(0o555)
    try:
        assert main([command, *WRITERS[command][0], "--out", str(target)]) == 2
    finally:
        target.chmod(0o755)
    line = _only_line(capsys.readouterr().err)
    assert line.startswith(f"ecvt-gym {command}: error: --out {target}: cannot write into the folder: ")


@pytest.mark.parametrize("command", sorted(WRITERS))
def test_read_only_file_system_is_refused_before_the_work(command, tmp_path, capsys, monkeypatch) -> None:
    """A folder on a read-only mount: every write into it fails with EROFS (simulated: root sees it too)."""
    import errno
    import tempfile

    _forbid_work(monkeypatch, command)
    target = tmp_path / "mounted_ro"
    target.mkdir()
    real = tempfile.TemporaryFile

    def read_only(*args, dir=None, **kwargs):  # noqa: A002  (tempfile's own keyword)
        if dir is not None and Path(dir) == target:
            raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(target))
        return real(*args, dir=dir, **kwargs)

    monkeypatch.setattr(tempfile, "TemporaryFile", read_only)
    assert main([command, *WRITERS[command][0], "--out", str(target)]) == 2
    line = _only_line(capsys.readouterr().err)
    assert (
        line
        == f"ecvt-gym {command}: error: --out {target}: cannot write into the folder: Read-only file system"
    )


def test_train_log_dir_naming_a_file_is_refused(tmp_path, capsys) -> None:
    target = tmp_path / "taken"
    target.write_text("")
    assert main(["train", "--log-dir", str(target), "--n-timesteps", "8"]) == 2
    err = capsys.readouterr().err
    assert "log_dir" in err and "is a file" in err and "Traceback" not in err


def test_staged_files_replace_the_previous_run_only_on_success(tmp_path) -> None:
    target = tmp_path / "out"
    target.mkdir()
    (target / "index.md").write_text("previous")
    (target / "other.txt").write_text("previous, another name")
    with staged_output(target) as out:
        assert out.staging.parent == tmp_path and out.staging.name.startswith("out.partial-")
        out.path("index.md").write_text("new")
        out.path("fig.png").write_text("new figure")
        assert (target / "index.md").read_text() == "previous"  # nothing moved before the end
    assert (target / "index.md").read_text() == "new"
    assert (target / "fig.png").read_text() == "new figure"
    assert (target / "other.txt").read_text() == "previous, another name"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # the staging folder is gone


def test_interrupted_run_keeps_the_previous_files_and_says_where_its_own_are(tmp_path) -> None:
    target = tmp_path / "out"
    target.mkdir()
    (target / "index.md").write_text("previous")
    with pytest.raises(CommandInterrupted) as info, staged_output(target) as out:
        out.path("index.md").write_text("half")
        staging = out.staging
        raise KeyboardInterrupt
    assert info.value.args[0] == f"interrupted; partial results in {staging}"
    assert (target / "index.md").read_text() == "previous"
    assert (staging / "index.md").read_text() == "half"


def test_interrupted_before_any_file_leaves_nothing(tmp_path) -> None:
    target = tmp_path / "new" / "out"
    with pytest.raises(CommandInterrupted, match="^interrupted; nothing written$"), staged_output(target):
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []  # the folders this run created are removed again


def test_failed_run_removes_its_staging_folder(tmp_path) -> None:
    target = tmp_path / "out"
    with pytest.raises(ValueError, match="bad"), staged_output(target) as out:
        out.path("a.txt").write_text("x")
        raise ValueError("bad")
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_staging_falls_back_inside_the_target_when_its_parent_is_not_writable(tmp_path, monkeypatch) -> None:
    target = tmp_path / "out"
    target.mkdir()
    real_mkdir = Path.mkdir

    def refuse_beside(self, *args, **kwargs):
        if self.parent == tmp_path and self.name.startswith("out.partial-"):
            raise PermissionError(13, "Permission denied", str(self))
        return real_mkdir(self, *args, **kwargs)

    monkeypatch.setattr(Path, "mkdir", refuse_beside)
    folder = OutputFolder(target)
    assert folder.staging == target / f".partial-{os.getpid()}"
    folder.path("a.txt").write_text("x")
    folder.commit()
    assert sorted(p.name for p in target.iterdir()) == ["a.txt"]


def test_ctrl_c_during_reproduce_leaves_the_previous_report(tmp_path, capsys, monkeypatch) -> None:
    target = tmp_path / "rep"
    target.mkdir()
    (target / "index.html").write_text("previous report")

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("ecvt_gym.paper.reproduction.figure_tvms_ramps", interrupted)
    assert main(["reproduce", "--fidelity", "test", "--out", str(target), "--no-progress"]) == 130
    err = capsys.readouterr().err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    staging = tmp_path / f"rep.partial-{os.getpid()}"
    assert last == f"ecvt-gym reproduce: interrupted; partial results in {staging}"
    assert (target / "index.html").read_text() == "previous report"
    assert sorted(p.name for p in target.iterdir()) == ["index.html"]
    assert (staging / "tvms_constant_torque.png").stat().st_size > 1000  # the stage that finished


def test_a_file_system_failure_during_the_run_is_one_line_exit_1(tmp_path, capsys, monkeypatch) -> None:
    def disk_full(src, dst):
        raise OSError(28, "No space left on device", str(dst))

    monkeypatch.setattr(_output.os, "replace", disk_full)
    argv = ["tvms", "--no-ramp", "--points-per-period", "16", "--no-plot", "--formats", "csv"]
    assert main([*argv, "--out", str(tmp_path / "tv")]) == 1
    line = _only_line(capsys.readouterr().err)
    assert line == f"ecvt-gym tvms: error: {tmp_path / 'tv' / 'tvms.csv'}: No space left on device"


def _read_until(fd: int, marker: str, times: int, seen: list[str], found: threading.Event) -> None:
    """Collect what the process writes on ``fd`` (progress bars end lines with \\r, not \\n); set ``found``
    once ``marker`` has appeared ``times`` times."""
    while chunk := os.read(fd, 4096):
        seen.append(chunk.decode(errors="replace"))
        if "".join(seen).count(marker) >= times:
            found.set()
    found.set()


def test_sigint_to_a_running_sweep_exits_130_with_one_line(tmp_path) -> None:
    out = tmp_path / "bif"
    # about a minute of sweep on two cores, drawn in 50 chunks: the bar moves within seconds
    argv = [sys.executable, "-m", "ecvt_gym", "bifurcation", "--n-speeds", "1000", "--n-transient", "4000"]
    argv += ["--n-record", "100", "--torque-nm", "10", "--out", str(out)]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    seen: list[str] = []
    started = threading.Event()
    # tqdm draws the sweep's bar on stderr when the sweep starts and redraws it as chunks of speeds finish
    reader = threading.Thread(
        target=_read_until, args=(proc.stderr.fileno(), "sweep speed_rpm", 2, seen, started), daemon=True
    )
    reader.start()
    try:
        assert started.wait(timeout=300), "the sweep never started"
        assert proc.poll() is None, "".join(seen)
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    reader.join(timeout=10)
    err = "".join(seen)
    assert rc == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    messages = [line for line in err.replace("\r", "\n").splitlines() if line.startswith("ecvt-gym")]
    assert messages == ["ecvt-gym bifurcation: interrupted; nothing written"], err
    assert not out.exists()  # created for the run, empty, removed again
    assert not list(tmp_path.glob("bif.partial-*"))


# ----- parsers ---------------------------------------------------------------------------------------------


def test_version(capsys) -> None:
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip() == f"ecvt-gym {metadata.version('ecvt-gym')}"


def test_python_dash_m_runs_the_command_line() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "ecvt_gym", "geometry", "--json"], cwd=ROOT, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    assert '"teeth_pinion": 25' in done.stdout


@pytest.mark.parametrize("command", sorted(SUBCOMMANDS))
def test_unknown_option_is_reported_by_the_subcommand(command, capsys) -> None:
    with pytest.raises(SystemExit) as info:
        main([command, *WRITERS.get(command, ([], None))[0], "--no-such-option"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith(f"usage: ecvt-gym {command} ")
    assert "--no-such-option" in err


def test_unknown_option_before_the_command_is_the_top_level_parser(capsys) -> None:
    with pytest.raises(SystemExit):
        main(["--no-such-option", "geometry"])
    assert capsys.readouterr().err.startswith("usage: ecvt-gym [-h]")


@pytest.mark.parametrize("command", sorted(WRITERS))
def test_default_output_folder_is_out_slash_command(command) -> None:
    _, parser = build_parser(command)
    args = parser.parse_args(WRITERS[command][0])
    assert Path(args.out) == Path("out") / command
    assert f"out/{command}" in parser.format_help()


def test_train_default_log_dir_is_out_slash_train() -> None:
    _, parser = build_parser("train")
    assert Path(parser.parse_args([]).log_dir) == Path("out/train")
    assert "out/train" in parser.format_help()


def test_missing_train_extra_is_one_line_naming_it(capsys, monkeypatch) -> None:
    for name in ("ecvt_gym_agents", "ecvt_gym_agents.train"):
        monkeypatch.setitem(sys.modules, name, None)
    assert main(["train", "--n-timesteps", "8"]) == 2
    line = _only_line(capsys.readouterr().err)
    assert line.startswith("ecvt-gym train: error: needs the [train] extra (pip install 'ecvt-gym[train]')")


def test_missing_train_dependency_at_run_time_names_the_extra(tmp_path, capsys, monkeypatch) -> None:
    def no_sb3(*args, **kwargs):
        raise ModuleNotFoundError("No module named 'stable_baselines3'", name="stable_baselines3")

    monkeypatch.setattr(_common.agents_module("evaluate"), "evaluate", no_sb3)
    assert main(["evaluate", "--policies", "fixed", "--out", str(tmp_path / "ev")]) == 2
    line = _only_line(capsys.readouterr().err)
    assert "[train] extra" in line and "stable_baselines3" in line
    assert not (tmp_path / "ev").exists()


# ----- gear options on every gear command ------------------------------------------------------------------


def test_gear_options_reach_the_simulated_pair(tmp_path, capsys) -> None:
    """30 pinion teeth: the mesh frequency is z_1 n / 60 = 30 x 6000 / 60 Hz (25 teeth by default)."""
    import json

    argv = [
        "simulate",
        "--speed-rpm",
        "6000",
        "--torque-nm",
        "50",
        "--teeth-pinion",
        "30",
        "--teeth-gear",
        "81",
    ]
    argv += ["--constant-stiffness-n-per-m", "3e8", "--n-transient", "10", "--n-record", "8", "--no-plot"]
    assert main([*argv, "--out", str(tmp_path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["mesh_frequency_hz"] == pytest.approx(30 * 6000 / 60)


@pytest.mark.parametrize("command", ["simulate", "bifurcation", "reproduce", "demo"])
def test_every_gear_command_builds_the_gear_pair_of_its_options(command) -> None:
    _, parser = build_parser(command)
    args = parser.parse_args([*WRITERS[command][0], "--teeth-pinion", "30", "--helix-angle-deg", "20"])
    gear = _common.gear_from_args(args)
    assert (gear.teeth_pinion, gear.helix_angle_deg) == (30, 20.0)


def test_demo_passes_gear_and_model_options_to_the_environment() -> None:
    from ecvt_gym.cli.demo_cmd import _env_kwargs

    _, parser = build_parser("demo")
    assert _env_kwargs(parser.parse_args([])) == {}  # the environment's own defaults
    args = parser.parse_args(["--teeth-pinion", "30", "--half-backlash-um", "40", "--ste-um", "0"])
    with pytest.raises(ValueError, match="--ste-um acts only with --excitation sinusoid"):
        _env_kwargs(args)  # the environment's mesh is driven by the teeth by default
    args = parser.parse_args(
        ["--teeth-pinion", "30", "--half-backlash-um", "40", "--ste-um", "0", "--excitation", "sinusoid"]
    )
    kwargs = _env_kwargs(args)
    assert kwargs["gear"].teeth_pinion == 30 and kwargs["excitation"] == "sinusoid"
    assert kwargs["dynamics"] == {"half_backlash_m": pytest.approx(40e-6), "ste_amplitude_m": 0.0}
