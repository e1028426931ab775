"""Continuation against independent numbers: analytic grazing, brute-force sweeps' jumps and band edges.

On the single-DOF oscillator (F_m = 0.1, zeta = 0.05): the contact-loss grazing points of the no-impact
branch are the roots of the linear oscillator's amplitude = F_m; the fold that ends the impacting branch is
where a down-sweep (``bifurcation_sweep``) jumps off it; a period doubling is where an up-sweep turns 2T,
and one multiplier is -1 there.  On the 6-DOF gear at 100 N m the branch's folds bracket the up/down sweeps'
hysteresis interval and the branch overlays the sweeps outside it.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecvt_gym.analysis import bifurcation_sweep
from ecvt_gym.analysis.continuation import continue_orbit, switch_branch
from ecvt_gym.analysis.single_dof_sweep import frequency_sweep
from ecvt_gym.dynamics import GearDynamics
from ecvt_gym.dynamics.single_dof import SingleDofBacklash


@pytest.fixture(scope="module")
def impacting_oscillator() -> SingleDofBacklash:
    return SingleDofBacklash(damping_ratio=0.05, mean_force=0.1, alternating_force=0.1)


@pytest.fixture(scope="module")
def impacting_branch(impacting_oscillator):
    return continue_orbit(impacting_oscillator, "frequency_ratio", 0.45, 2.1)


def test_grazing_points_equal_the_linear_branch_result():
    osc = SingleDofBacklash(damping_ratio=0.05, mean_force=0.1, alternating_force=0.05)
    branch = continue_orbit(osc, "frequency_ratio", 0.5, 2.0)
    assert branch.settings["end"] == "left the parameter range" and branch.values[-1] > 2.0
    grazing = sorted(branch.points("contact_loss_grazing"))
    np.testing.assert_allclose(grazing, osc.grazing_frequency_ratios(), rtol=1e-5)
    folds = sorted(branch.points("fold"))
    assert len(folds) == 2 and grazing[0] < folds[1] < grazing[1]
    # the middle branch between the two folds is unstable (one multiplier beyond +1), the rest stable
    i_lo, i_hi = sorted(sp.index for sp in branch.special_points if sp.kind == "fold")
    middle = branch.orbits[i_lo + 2 : i_hi - 1]
    assert middle and all(o.n_unstable == 1 for o in middle)
    assert all(o.stable for o in branch.orbits[: i_lo - 1])


def test_fold_ending_the_impacting_branch_is_the_down_sweep_jump(impacting_oscillator, impacting_branch):
    lower_fold = min(impacting_branch.points("fold"))
    omegas = np.arange(0.55, 0.80, 0.005)  # from above the upper fold: only the impacting orbit there
    down = frequency_sweep(impacting_oscillator, omegas, "down")
    w = np.array([impacting_oscillator.frequency_ratio(v) for v in down.speeds_rpm])
    impacting = down.contact_loss_share > 0.0
    assert impacting[np.argmax(w)] and not impacting[np.argmin(w)]
    jump = w[~impacting].max()  # the highest Omega the down-sweep reaches off the impacting branch
    assert np.all(impacting[w > jump])
    assert jump < lower_fold < jump + 0.0051


def test_period_doubling_is_the_up_sweep_band_edge(impacting_oscillator, impacting_branch):
    pd = min(impacting_branch.points("period_doubling"))
    point = next(sp for sp in impacting_branch.special_points if sp.parameter_value == pd)
    assert np.min(np.abs(point.orbit.multipliers + 1.0)) < 1e-3  # one multiplier passes -1
    omegas = np.arange(1.15, 1.30, 0.005)
    up = frequency_sweep(impacting_oscillator, omegas, "up")
    w = np.array([impacting_oscillator.frequency_ratio(v) for v in up.speeds_rpm])
    order = np.argsort(w)
    w, codes = w[order], up.codes[order]
    first_2t = w[np.argmax(codes == 2)]
    last_1t = w[(codes == 1) & (w < first_2t)].max()
    assert np.all(codes[w <= last_1t] == 1)
    # the doubling lies in the sweep's band edge, which is 1 to 3 grid steps wide (right at the doubling the
    # multiplier near -1 slows the transient down and the sweep's classifier reads QP)
    assert last_1t < pd < first_2t and first_2t - last_1t < 0.016
    # beyond the doubling the 1T branch is unstable through a multiplier below -1
    after = [
        o for v, o in zip(impacting_branch.values, impacting_branch.orbits, strict=True) if pd < v < pd + 0.1
    ]
    assert after and all(o.multipliers[0].real < -1.0 for o in after)


def test_branch_switching_at_period_doubling(impacting_oscillator, impacting_branch):
    pd = min(impacting_branch.points("period_doubling"))
    point = next(sp for sp in impacting_branch.special_points if sp.parameter_value == pd)
    branch2 = switch_branch(impacting_branch, point, impacting_oscillator, stop=0.9, max_points=200)
    assert branch2.period == 2
    far = [o for v, o in zip(branch2.values, branch2.orbits, strict=True) if abs(v - pd) > 0.02]
    assert far
    for o in far:  # truly period 2: the two section points differ
        assert np.ptp(o.poincare_states[:, 4]) > 1e-3 * o.dte_ptp_m


def test_gear_branch_folds_bracket_the_sweep_hysteresis():
    model = GearDynamics()
    speeds = np.arange(10000.0, 12001.0, 100.0)
    sweep = bifurcation_sweep(speeds, 100.0, direction="both", n_transient=300, n_record=64, progress=False)
    hysteresis = sweep.summary()["hysteresis_axis_values"]
    assert hysteresis
    branch = continue_orbit(model, "speed_rpm", 10000.0, 12000.0, torque_nm=100.0)
    folds = sorted(branch.points("fold"))
    assert len(folds) == 2
    assert folds[0] < min(hysteresis) and max(hysteresis) < folds[1]
    # outside the fold interval the one stable 1T orbit is what both sweeps reach
    for d in ("up", "down"):
        view = sweep.branch(d)
        for speed, dte in zip(view.speeds_rpm, view.poincare_dte_m, strict=True):
            if folds[0] - 100 < speed < folds[1] + 100:
                continue
            near = np.argmin(np.abs(branch.values - speed))
            assert abs(branch.values[near] - speed) < 60.0
            assert branch.orbits[near].stable
            assert abs(branch.poincare_dte_m[near, 0] - np.nanmean(dte)) < 0.02 * np.ptp(
                branch.poincare_dte_m
            )


def test_bad_continuation_inputs(impacting_oscillator):
    with pytest.raises(ValueError, match="parameter"):
        continue_orbit(impacting_oscillator, "speed_rpm", 0.5, 1.0)
    with pytest.raises(ValueError, match="frequency_ratio"):
        continue_orbit(impacting_oscillator, "mean_force", 0.1, 0.2)
    with pytest.raises(ValueError, match="torque_nm"):
        continue_orbit(GearDynamics(), "speed_rpm", 4000.0, 5000.0)
    with pytest.raises(ValueError, match="start and stop"):
        continue_orbit(impacting_oscillator, "frequency_ratio", 0.5, 0.5)


def test_sweep_from_a_continued_state_follows_that_attractor(impacting_oscillator, impacting_branch):
    # inside the hysteresis interval the static start reaches the no-impact orbit; the sweep started from the
    # impacting orbit's section state stays on the impacting one
    osc = impacting_oscillator
    i = int(
        np.argmin(
            [
                abs(v - 0.65) + (0.0 if o.contact_loss_margin_m < 0 and o.stable else 9.0)
                for v, o in zip(impacting_branch.values, impacting_branch.orbits, strict=True)
            ]
        )
    )
    orbit = impacting_branch.orbits[i]
    assert orbit.stable and orbit.contact_loss_margin_m < 0.0
    omega = impacting_branch.values[i]
    plain = frequency_sweep(osc, [omega], "up")
    started = frequency_sweep(osc, [omega], "up", initial_state=orbit.state)
    assert plain.contact_loss_share[0] == 0.0 and started.contact_loss_share[0] > 0.0
    assert started.poincare_dte_m[0, -1] == pytest.approx(orbit.state[4], abs=1e-6 * orbit.dte_ptp_m)
    assert started.settings["initial_state"] == [float(v) for v in orbit.state]
    with pytest.raises(ValueError, match="initial_state"):
        bifurcation_sweep([1000.0], 10.0, progress=False, initial_state=np.zeros(3))


def test_continuation_in_a_dynamic_parameter_field():
    from ecvt_gym.analysis.orbits import find_periodic_orbit
    from ecvt_gym.dynamics import DynamicParameters

    model = GearDynamics(params=DynamicParameters(mesh_damping_ratio=0.05))
    branch = continue_orbit(
        model, "mesh_damping_ratio", 0.05, 0.03, speed_rpm=6000.0, torque_nm=100.0, step=0.1, max_step=0.3
    )
    assert branch.values[0] == pytest.approx(0.05) and branch.values[-1] <= 0.03
    mods = branch.max_multiplier_modulus
    assert np.all(np.diff(mods) > 0.0)  # less damping, multipliers closer to the unit circle
    # the last point is the orbit that shooting finds on a model built with that damping
    last = branch.orbits[-1]
    other = GearDynamics(
        params=DynamicParameters(mesh_damping_ratio=float(branch.values[-1])), stiffness=model.stiffness
    )
    ref = find_periodic_orbit(
        other, 6000.0, 100.0, initial_state=last.state, steps_per_period=last.steps_per_period
    )
    assert ref.newton_iterations <= 1
    np.testing.assert_allclose(ref.state, last.state, rtol=0, atol=1e-9 * np.abs(last.state).max())
