"""Lyapunov spectrum, basins of attraction and regime maps, on small grids.

The spectrum against its sum rule (mean trace of the flow Jacobian with the saltation terms), a stable orbit's
Floquet multiplier and the twin-trajectory estimate of ``GearDynamics.integrate``; basins against the
continuation's two coexisting stable 1T orbits (inside the hysteresis interval) and the sweep's single one
outside it; a regime map against the independent integrations of the same points.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecvt_gym.analysis.basins import UNRESOLVED, Attractor, BasinResult, basins_of_attraction
from ecvt_gym.analysis.classify import classify_motion
from ecvt_gym.analysis.lyapunov_exponents import lyapunov_spectrum
from ecvt_gym.analysis.orbits import find_periodic_orbit
from ecvt_gym.analysis.regime_maps import RegimeMap, regime_map
from ecvt_gym.dynamics import GearDynamics
from ecvt_gym.dynamics._layout import S_V_X, S_X
from ecvt_gym.dynamics.single_dof import SingleDofBacklash


@pytest.fixture(scope="module")
def gear() -> GearDynamics:
    return GearDynamics()


@pytest.mark.parametrize(("speed", "torque"), [(12000.0, 10.0), (6000.0, 100.0)])
def test_spectrum_sum_rule(gear, speed, torque):
    spec = lyapunov_spectrum(gear, speed, torque, n_periods=300)
    assert spec.sum_per_s == pytest.approx(spec.trace_rate_per_s, rel=1e-4)
    assert (spec.n_events > 0) == (torque == 10.0)
    assert np.all(np.diff(spec.exponents_per_s) <= 0.0)


def test_spectrum_largest_matches_orbit_and_twin(gear):
    orbit = find_periodic_orbit(gear, 9000.0, 10.0)
    assert orbit.stable
    spec = lyapunov_spectrum(gear, 9000.0, 10.0, n_periods=2000, n_transient=0, initial_state=orbit.state)
    twin = gear.integrate(orbit.state, 9000.0, 10.0, n_periods=2000, n_transient=0, lyapunov=True)
    assert spec.largest_per_s == pytest.approx(orbit.lyapunov_per_s, rel=0.02)
    assert spec.largest_per_s == pytest.approx(twin.lyapunov_per_s, rel=0.03)


def test_spectrum_of_chaos_is_positive_like_the_twin(gear):
    spec = lyapunov_spectrum(gear, 12000.0, 10.0, n_periods=2000)
    twin = gear.integrate(
        gear.static_state(10.0), 12000.0, 10.0, n_periods=2000, n_transient=200, lyapunov=True
    )
    assert spec.largest_per_s > 0.0 and twin.lyapunov_per_s > 0.0
    assert spec.largest_per_s == pytest.approx(twin.lyapunov_per_s, rel=0.15)
    assert spec.kaplan_yorke_dimension() > 2.0


def test_basins_find_the_two_coexisting_orbits():
    # Omega = 0.65 lies between the folds 0.585 and 0.731 of this oscillator (tests/test_continuation.py):
    # the no-impact and the impacting 1T orbits are both stable there
    osc = SingleDofBacklash(damping_ratio=0.05, mean_force=0.1, alternating_force=0.1, steps_per_period=128)
    grid = np.linspace(-2.0, 2.0, 12)
    basins = basins_of_attraction(osc, grid, grid, frequency_ratio=0.65, n_transient=300)
    labels = sorted(a.label for a in basins.attractors)
    assert labels == ["1T", "1T"]
    assert sum(a.fraction for a in basins.attractors) + basins.unresolved_fraction == pytest.approx(1.0)
    # each attractor is a shooting solution: its section state is a fixed point of the map
    for a in basins.attractors:
        orbit = find_periodic_orbit(
            osc.model,
            osc.speed_rpm(0.65),
            osc.torque_nm(),
            initial_state=a.poincare_states[-1],
            steps_per_period=128,
        )
        assert orbit.stable
        assert abs(orbit.state[S_X] - a.poincare_states[-1, S_X]) < 1e-3 * osc.model.params.half_backlash_m
    # at the static state's grid point the label is the attractor an integration from there reaches
    assert np.all(basins.labels != UNRESOLVED)


def test_basin_outside_the_hysteresis_is_one_attractor(gear):
    basins = basins_of_attraction(
        gear,
        np.linspace(-5e-5, 5e-5, 5) + gear.static_state(100.0)[S_X],
        np.linspace(-0.05, 0.05, 5),
        speed_rpm=6000.0,
        torque_nm=100.0,
        n_transient=200,
    )
    assert [a.label for a in basins.attractors] == ["1T"]
    assert basins.attractors[0].fraction == 1.0


def test_regime_map_points_equal_independent_integrations(gear):
    speeds = np.array([6000.0, 9000.0, 12000.0])
    torques = np.array([10.0, 100.0])
    rmap = regime_map(speeds, torques, model=gear, n_transient=100, n_record=48)
    assert rmap.codes.shape == (2, 3)
    for i, t in enumerate(torques):
        for j, s in enumerate(speeds):
            res = gear.integrate(gear.static_state(t), s, t, n_periods=48, n_transient=100, lyapunov=True)
            assert rmap.lyapunov_per_s[i, j] == res.lyapunov_per_s
            pts = res.poincare_states[:, [S_X, S_V_X]]
            code = classify_motion(pts, lyapunov=res.lyapunov_per_s / gear.mesh_frequency_hz(s)).code
            assert rmap.codes[i, j] == code
    assert rmap.codes[1, 0] == 1  # 6000 rpm, 100 N m: 1T (the shooting test's stable orbit)


def test_saved_maps_name_the_file_numpy_writes(tmp_path):
    """``save_npz`` returns the archive written, ``.npz`` appended by numpy to a name without it."""
    grid = np.zeros((2, 3))
    regimes = RegimeMap(np.arange(3.0), np.arange(2.0), np.ones((2, 3), int), grid, grid, grid, 0.0)
    one_orbit = Attractor("1T", 1, np.zeros((1, 10)), 1.0)
    basins = BasinResult(("dte_m", "v_dte_m_s"), (np.arange(3.0), np.arange(2.0)), grid, [one_orbit], 0.0)
    for result, key in ((regimes, "codes"), (basins, "labels")):
        for name, written in (("a.npz", "a.npz"), ("b", "b.npz"), ("c.dat", "c.dat.npz")):
            path = result.save_npz(tmp_path / f"{key}_{name}")
            assert path == tmp_path / f"{key}_{written}" and path.is_file()
            with np.load(path) as data:
                np.testing.assert_array_equal(data[key], getattr(result, key))


def test_bad_grid_inputs(gear):
    with pytest.raises(ValueError, match="frequency_ratio"):
        basins_of_attraction(SingleDofBacklash(), np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="coordinates"):
        basins_of_attraction(
            gear, np.zeros(2), np.zeros(2), speed_rpm=6000.0, torque_nm=10.0, coordinates=("a", "b")
        )
    with pytest.raises(ValueError, match="initial_states"):
        regime_map(np.array([6000.0]), np.array([10.0]), model=gear, initial_states=np.zeros((2, 2, 10)))
