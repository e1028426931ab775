"""A user's mistakes with ``ECVTGear-v0`` get one clear error naming what is wrong (issue 15, item 8)."""

from __future__ import annotations

import numpy as np
import pytest

import ecvt_gym  # noqa: F401  (registers ECVTGear-v0)
from ecvt_gym.envs import ECVTGearEnv


@pytest.fixture(scope="module")
def env() -> ECVTGearEnv:
    return ECVTGearEnv(cycle="udds", segment_s=5)


@pytest.mark.parametrize("options", [{"unknown": 1}, {"cycle": "udds"}, {"start_s": 3, "seed": 1}])
def test_reset_refuses_unknown_options_by_name(env: ECVTGearEnv, options: dict) -> None:
    # they were silently ignored (a typo of start_s ran a random segment)
    with pytest.raises(ValueError, match="not understood; allowed: \\['start_s', 'ratio'\\]"):
        env.reset(seed=0, options=options)


def test_reset_refuses_options_that_are_not_a_dict(env: ECVTGearEnv) -> None:
    # it failed with "dictionary update sequence element #0 has length 1"
    with pytest.raises(TypeError, match="options must be a dict"):
        env.reset(seed=0, options="notadict")


def test_a_missing_action_is_named_as_missing(env: ECVTGearEnv) -> None:
    # None read as NaN: "action must be finite, got nan"
    env.reset(seed=0, options={"start_s": 10})
    with pytest.raises(ValueError, match="got None"):
        env.step(None)
    obs, *_ = env.step(np.zeros(1, np.float32))  # the env is still usable
    assert np.all(np.isfinite(obs))


def test_a_raw_array_as_cycle_points_to_from_arrays() -> None:
    with pytest.raises(TypeError, match="DriveCycle.from_arrays"):
        ECVTGearEnv(cycle=np.linspace(0.0, 20.0, 100))


def test_human_rendering_without_a_display_prints_the_summary(capsys) -> None:
    # under the Agg backend no window can appear: it used to do nothing, silently
    env = ECVTGearEnv(cycle="udds", segment_s=3, render_mode="human")
    env.reset(seed=0)
    env.step(np.zeros(1, np.float32))
    out = capsys.readouterr().out
    assert out.count("without a display") == 1 and "rgb_array" in out
    assert out.count("ratio ") == 2  # one summary per render: reset and step
    env.close()


@pytest.mark.parametrize("field", ["normal_module_mm", "face_width_mm", "teeth_pinion"])
def test_numbers_given_as_text_are_refused_alike(field: str) -> None:
    # normal_module_mm="1.75" was accepted (float() parses text) while teeth_pinion="25" was refused
    from ecvt_gym.gear import HelicalGearPair

    with pytest.raises(TypeError, match=f"{field} must be .*got str"):
        HelicalGearPair(**{field: "25"})


def test_torques_beyond_the_stiffness_table_are_refused_with_the_limit() -> None:
    # they were clamped to the table's top row silently: integrate at 1e5 N m reported a 33 mm mean DTE
    from ecvt_gym.dynamics import GearDynamics
    from ecvt_gym.gear import MeshStiffness

    ms = MeshStiffness()
    with pytest.raises(ValueError, match="2000 N m"):
        ms(0.3, 5000.0)
    with pytest.raises(ValueError, match="2000 N m"):
        ms.exact(0.3, -1e9)
    model = GearDynamics(stiffness=ms)
    assert model.max_torque_nm == pytest.approx(2000.0)
    with pytest.raises(ValueError, match="torque_nm must be in \\[-2000, 2000\\] N m"):
        model.integrate(model.static_state(100.0), speed_rpm=6000.0, torque_nm=1e5, n_periods=2)
    with pytest.raises(ValueError, match="torque_nm"):
        model.static_state(1e5)


def test_tvms_command_refuses_an_absurd_torque(capsys, tmp_path) -> None:
    # `ecvt-gym tvms --torques 1e9` printed a stiffness
    from ecvt_gym.cli.main import main

    assert main(["tvms", "--torques", "1e9", "--out", str(tmp_path / "tv")]) == 2
    err = capsys.readouterr().err
    assert "torque_max_nm" in err and "1e+09" in err


def test_a_first_compilation_is_announced_once_and_a_cached_load_is_not(capsys) -> None:
    # an empty Numba cache made the first integrated step take about a minute with nothing printed
    from types import SimpleNamespace

    from ecvt_gym.dynamics._compile_notice import announce_compile

    def dispatcher(cached: bool, compiled: bool):
        index = {("sig",): "entry"} if cached else {}
        cache_file = SimpleNamespace(_load_index=lambda: index)
        return SimpleNamespace(
            signatures=["sig"] if compiled else [], _cache=SimpleNamespace(_cache_file=cache_file)
        )

    cold = dispatcher(cached=False, compiled=False)
    announce_compile(cold, "the gear kernel", "about 40 s")
    announce_compile(cold, "the gear kernel", "about 40 s")  # once per process
    err = capsys.readouterr().err
    assert err.count("ecvt-gym: compiling the gear kernel (about 40 s") == 1
    announce_compile(dispatcher(cached=True, compiled=False), "x", "1 s")
    announce_compile(dispatcher(cached=False, compiled=True), "y", "1 s")
    assert capsys.readouterr().err == ""


def test_every_lazy_export_is_the_object_not_a_module_of_the_same_name() -> None:
    # `from ecvt_gym.analysis import regime_map` gave the module once ecvt_gym.analysis.regime_map was
    # imported (a submodule import binds its name on the package, over the lazy export)
    import importlib
    import pkgutil
    import types

    import ecvt_gym.analysis as analysis
    import ecvt_gym.dynamics as dynamics

    for package in (analysis, dynamics):
        for info in pkgutil.iter_modules(package.__path__):
            importlib.import_module(f"{package.__name__}.{info.name}")
        for name in package._LAZY:
            assert not isinstance(getattr(package, name), types.ModuleType), f"{package.__name__}.{name}"


def test_errors_on_both_gears_are_refused_with_the_span_and_what_to_do() -> None:
    # run-out on pinion and gear: the hunting period lcm(z1, z2) is too long for the env's contact tables,
    # refused in one line naming micro_geometry, the span and the way out (not LoadedContact's own keywords)
    import math

    from ecvt_gym.gear import GearMicroGeometry, HelicalGearPair, MeshMicroGeometry

    pair = HelicalGearPair()
    runout = GearMicroGeometry(runout_eccentricity_um=5.0)
    both = MeshMicroGeometry(pinion=runout, gear=runout)
    span = math.lcm(pair.teeth_pinion, pair.teeth_gear)
    with pytest.raises(ValueError, match=rf"^micro_geometry: .*{span} mesh cycles.*on one gear") as err:
        ECVTGearEnv(micro_geometry=both)
    assert "\n" not in str(err.value)
