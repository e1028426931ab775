"""Contact lines, potential-energy slice stiffness and torque-dependent TVMS, against independent numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _runs import pair_kwargs
from scipy.integrate import quad

from ecvt_gym.gear import HelicalGearPair, MeshStiffness, contact_line_lengths, iso6336_stiffness
from ecvt_gym.gear.tooth_stiffness import (
    SAINSOT_COEFFICIENTS,
    SEC_SIZE,
    fit_slice_stiffness,
    gauss_legendre,
    slice_compliance_components,
    slice_stiffness_n_per_m2,
)

# teeth z1/z2, normal module (mm), normal pressure angle (deg), helix angle (deg), face width (mm)
SPUR_20 = pair_kwargs(25, 68, 2.0, 20.0, 0.0, 20.0)
# Wu, Zuo & Parey (2008), J. Sound Vib. 317:608-624, after Tian (2004): 19/48 teeth, m 3.2 mm, 20 deg, 16 mm
SPUR_WU = pair_kwargs(19, 48, 3.2, 20.0, 0.0, 16.0)
HELICAL_15 = pair_kwargs(30, 60, 2.5, 20.0, 15.0, 25.0)
HELICAL_SHIFTED = pair_kwargs(
    20, 50, 3.0, 20.0, 20.0, 30.0, profile_shift_pinion=0.3, profile_shift_gear=-0.1
)


@pytest.fixture(scope="module")
def default_ms() -> MeshStiffness:
    return MeshStiffness(HelicalGearPair())


# ---------------------------------------------------------------- contact lines (MODEL.md section 3)
def test_contact_line_totals_match_model():
    gear = HelicalGearPair()
    phases = np.arange(20000) / 20000
    per_tooth, total = contact_line_lengths(gear, phases)
    assert total.mean() * 1e3 == pytest.approx(30.0441, abs=2e-4)
    assert total.min() * 1e3 == pytest.approx(27.9512, abs=2e-4)
    assert total.max() * 1e3 == pytest.approx(31.7926, abs=2e-4)
    # the mean is the area of the zone of action over the normal spacing of the lines
    geo = gear.geometry
    assert total.mean() == pytest.approx(
        geo.transverse_contact_ratio * geo.face_width_m / math.cos(geo.base_helix_angle_rad), rel=1e-4
    )
    assert np.allclose(per_tooth.sum(axis=1), total)


def test_pairs_in_contact_alternate_three_four():
    gear = HelicalGearPair()
    n = 20000
    per_tooth, _ = contact_line_lengths(gear, np.arange(n) / n)
    pairs = (per_tooth > 0).sum(axis=1)
    assert set(np.unique(pairs)) == {3, 4}
    assert (pairs == 4).mean() == pytest.approx(gear.geometry.total_contact_ratio - 3.0, abs=2.0 / n)


def test_single_tooth_contact_length_trapezoid():
    """W(u) against a direct clip of the inclined line to the zone of action (brute-force geometry)."""
    gear = HelicalGearPair()
    geo = gear.geometry
    tb = math.tan(geo.base_helix_angle_rad)
    y = np.linspace(0.0, geo.face_width_m, 200001)
    phases = np.array([0.05, 0.3, 0.9, 1.4, 1.7, 2.6, 3.05])
    per_tooth, _ = contact_line_lengths(gear, phases % 1.0)
    for phi, row in zip(phases, per_tooth, strict=True):
        k = int(phi)  # tooth slot k sits at u = (frac + k) p_bt
        u = phi * geo.transverse_base_pitch_m
        s = geo.s_contact_start_m + u - y * tb
        inside = (s >= geo.s_contact_start_m) & (s <= geo.s_contact_end_m)
        length = inside.sum() * (y[1] - y[0]) / math.cos(geo.base_helix_angle_rad)
        assert row[k] == pytest.approx(length, abs=2e-7)


# ---------------------------------------------------------------- slice stiffness (potential energy)
@pytest.mark.parametrize("radius_factor", [1.02, 1.05, 1.08, 1.12, 1.155])
def test_slice_components_against_published_alpha_integrals(radius_factor):
    """Bending, shear and axial-compression compliances of a spur tooth whose involute starts at the root
    (base circle = root circle) against the published closed-form alpha integrals of the potential-energy
    method (Tian 2004; Wu, Zuo & Parey 2008, J. Sound Vib. 317, eqs. for k_b, k_s, k_a), evaluated here with
    scipy quad in their own parameterisation, for the Wu et al. pinion (z 19, m 3.2 mm, 20 deg)."""
    e, nu, z, m = 2.068e11, 0.3, 19, 3.2e-3
    a0 = math.radians(20.0)
    rb = 0.5 * z * m * math.cos(a0)
    a2 = math.pi / (2 * z) + math.tan(a0) - a0  # half tooth angle on the base circle
    r = rb * radius_factor
    a1 = math.sqrt((r / rb) ** 2 - 1.0) - a2  # load angle

    def d(a):
        return math.sin(a) + (a2 - a) * math.cos(a)

    kb = quad(
        lambda a: (
            3
            * (1 + math.cos(a1) * ((a2 - a) * math.sin(a) - math.cos(a))) ** 2
            * (a2 - a)
            * math.cos(a)
            / (2 * e * d(a) ** 3)
        ),
        -a1,
        a2,
    )[0]
    ks = quad(lambda a: 1.2 * (1 + nu) * (a2 - a) * math.cos(a) * math.cos(a1) ** 2 / (e * d(a)), -a1, a2)[0]
    ka = quad(lambda a: (a2 - a) * math.cos(a) * math.sin(a1) ** 2 / (2 * e * d(a)), -a1, a2)[0]
    sec = np.zeros(SEC_SIZE)
    sec[:] = [rb, rb * (1 + 1e-12), 0.5 * rb, a2, e, e / (2 * (1 + nu)), e]
    gx, gw = gauss_legendre(40)
    out = np.empty(4)
    slice_compliance_components(r, sec, SAINSOT_COEFFICIENTS, gx, gw, out)
    assert out[0] == pytest.approx(kb, rel=1e-6)
    assert out[1] == pytest.approx(ks, rel=1e-6)
    assert out[2] == pytest.approx(ka, rel=1e-6)
    assert out[3] > 0.0


def test_slice_stiffness_falls_towards_the_tip_and_converges():
    gear = HelicalGearPair()
    geo = gear.geometry
    r = np.linspace(geo.start_active_radius_pinion_m, geo.tip_radius_pinion_m, 30)
    k = slice_stiffness_n_per_m2(gear, "pinion", r)
    assert np.all(np.diff(k) < 0)
    k_fine = slice_stiffness_n_per_m2(gear, "pinion", r, n_gauss=200)
    assert np.allclose(k, k_fine, rtol=1e-6)
    with pytest.raises(ValueError, match="radius_m"):
        slice_stiffness_n_per_m2(gear, "pinion", geo.base_radius_pinion_m * 0.99)


@pytest.mark.parametrize("kwargs", [{}, SPUR_20, SPUR_WU, HELICAL_15, HELICAL_SHIFTED])
def test_slice_fit_errors(kwargs):
    """The paper's single cubic in r fits to a few percent at worst (small spur pinions, where k(r) has a
    square-root point at the base circle); the kernel's roll-length spline to better than 0.1%."""
    gear = HelicalGearPair(**kwargs)
    for member in ("pinion", "gear"):
        fit = fit_slice_stiffness(gear, member)
        assert fit.max_relative_error < 0.05
        r = np.linspace(fit.radius_min_m, fit.radius_max_m, 17)
        k_pe = slice_stiffness_n_per_m2(gear, member, r)
        assert np.allclose(fit(r), k_pe, rtol=fit.max_relative_error + 1e-9)
        assert fit.spline_max_relative_error < 1e-3
        assert np.allclose(fit.piecewise(r), k_pe, rtol=1e-3)
    if not kwargs:  # default pair: even the single cubic is within 1%
        assert fit_slice_stiffness(gear, "pinion").max_relative_error < 0.01


# ---------------------------------------------------------------- ISO 6336-1 anchor
def test_iso6336_default_pair_values():
    """ISO 6336-1 method B by hand for the default pair (z_n = z / (cos^2 beta_b cos beta), Table 9)."""
    iso = iso6336_stiffness(HelicalGearPair())
    beta = math.radians(31)
    beta_b = math.atan(math.tan(beta) * math.cos(math.atan(math.tan(math.radians(18)) / math.cos(beta))))
    zn1, zn2 = (z / (math.cos(beta_b) ** 2 * math.cos(beta)) for z in (25, 68))
    q = 0.04723 + 0.15551 / zn1 + 0.25791 / zn2
    c_b = (1 + 0.5 * (1.2 - 1.25)) * (1 - 0.02 * (20 - 18))
    c_single = (1 / q) * 0.8 * c_b * math.cos(beta)
    assert iso.single_stiffness_n_per_mm_um == pytest.approx(c_single, rel=1e-12)
    assert iso.mean_mesh_stiffness_transverse_n_per_m == pytest.approx(
        c_single * (0.75 * 1.455167 + 0.25) * 18 * 1e6, rel=1e-5
    )
    assert 2.5e8 < iso.mean_mesh_stiffness_transverse_n_per_m < 3.5e8  # "of the order of 3e8 N/m"


def _line_load_torque(gear: HelicalGearPair, line_load_n_per_mm: float) -> float:
    geo = gear.geometry
    return line_load_n_per_mm * 1e3 * geo.face_width_m * geo.base_radius_pinion_m


@pytest.mark.parametrize("kwargs", [{}, SPUR_20, SPUR_WU, HELICAL_15, HELICAL_SHIFTED])
def test_mean_mesh_stiffness_within_20_percent_of_iso(kwargs):
    """Like with like: the model's normal-direction k_m times cos^2(beta_b) is the transverse-plane stiffness
    that ISO's c_gamma_alpha * b describes; compared at a transverse line load of 300 N/mm (ISO's values hold
    above 100 N/mm)."""
    gear = HelicalGearPair(**kwargs)
    ms = MeshStiffness(gear)
    iso = iso6336_stiffness(gear)
    k_transverse = (
        ms.mean_n_per_m(_line_load_torque(gear, 300.0)) * math.cos(gear.geometry.base_helix_angle_rad) ** 2
    )
    assert k_transverse / iso.mean_mesh_stiffness_transverse_n_per_m == pytest.approx(1.0, abs=0.2)


@pytest.mark.parametrize("kwargs", [SPUR_20, SPUR_WU])
def test_spur_single_pair_stiffness_against_iso_single_stiffness(kwargs):
    """Largest single-pair stiffness (single contact zone) against ISO's c' * b, within 20%."""
    gear = HelicalGearPair(**kwargs)
    ms = MeshStiffness(gear)
    torque = _line_load_torque(gear, 300.0)
    best = 0.0
    for phase in np.linspace(0.0, 1.0, 200, endpoint=False):
        state = ms.pair_state(phase, torque)
        if np.count_nonzero(state.load_n) == 1:
            best = max(best, state.mesh_stiffness_n_per_m)
    c_single = iso6336_stiffness(gear).single_stiffness_n_per_mm_um * gear.face_width_mm * 1e6
    assert best / c_single == pytest.approx(1.0, abs=0.2)


# ---------------------------------------------------------------- TVMS behaviour
def test_tvms_periodic_with_one_base_pitch(default_ms):
    gear = default_ms.gear
    n = 600
    angle_deg = np.linspace(0.0, 3 * 360.0 / gear.teeth_pinion, 3 * n, endpoint=False)
    phase = angle_deg / (360.0 / gear.teeth_pinion)
    k = default_ms.exact(phase, 130.0)
    assert np.allclose(k[:n], k[n : 2 * n], rtol=1e-12) and np.allclose(k[:n], k[2 * n :], rtol=1e-12)
    spectrum = np.abs(np.fft.rfft(k - k.mean()))
    assert np.argmax(spectrum) == 3  # mesh frequency: three cycles in the window
    assert spectrum[1:3].max() < 1e-9 * spectrum[3]
    assert 0.03 < (k.max() - k.min()) / k.mean() < 0.3  # visible 3/4-pair ripple


def test_four_pair_share(default_ms):
    n = 800
    counts = np.array([np.count_nonzero(default_ms.pair_state(p, 190.0).load_n) for p in np.arange(n) / n])
    assert set(np.unique(counts)) == {3, 4}
    assert (counts == 4).mean() == pytest.approx(default_ms.gear.geometry.total_contact_ratio - 3, abs=2 / n)


def test_load_sharing_statics(default_ms):
    """F_n = T / (r_b1 cos beta_b) = 9.13 kN at 190 N m (MODEL.md section 5); equal normal approach."""
    state = default_ms.pair_state(0.37, 190.0)
    assert state.normal_force_n == pytest.approx(9.13e3, rel=1e-3)
    assert state.load_n.sum() == pytest.approx(state.normal_force_n, rel=1e-12)
    on = state.load_n > 0
    approach = state.load_n[on] / state.stiffness_n_per_m[on]
    assert np.allclose(approach, approach[0], rtol=1e-10)
    assert state.mesh_stiffness_n_per_m == pytest.approx(default_ms.exact(0.37, 190.0), rel=1e-12)


def test_tvms_rises_monotonically_with_torque(default_ms):
    torques = np.array([1.0, 5.0, 10.0, 40.0, 70.0, 130.0, 190.0, 500.0, 2000.0])
    phases = np.linspace(0, 1, 37)
    k = np.array([default_ms.exact(phases, t) for t in torques])
    assert np.all(np.diff(k, axis=0) > 0)
    means = [default_ms.mean_n_per_m(t) for t in (10.0, 70.0, 130.0, 190.0)]
    assert np.all(np.diff(means) > 0)
    assert 1.02 < means[-1] / means[0] < 1.5  # weak (logarithmic) contact-stiffening law


def test_zero_and_negative_torque(default_ms):
    phases = np.array([0.1, 0.45, 0.8])
    k0 = default_ms.exact(phases, 0.0)
    assert np.all(np.isfinite(k0)) and np.all(k0 > 0)
    assert np.allclose(k0, default_ms.exact(phases, default_ms.torque_min_nm))
    # coast flank: phase-mirrored drive mesh, table and exact alike
    assert np.allclose(default_ms.exact(phases, -70.0), default_ms.exact(-phases, 70.0), rtol=1e-12)
    assert np.allclose(default_ms(phases, -70.0), default_ms(-phases, 70.0), rtol=1e-12)
    assert default_ms(0.3, 0.0) == pytest.approx(default_ms(0.3, 1e-9))


def test_table_matches_exact_on_grid_and_off_grid(default_ms):
    ms = default_ms
    # on the grid nodes the table is the integral itself
    i = 7
    t = float(np.exp(ms.ln_torque_grid[i]))
    assert np.allclose(ms(ms.phase_grid_cycles, t), ms.exact(ms.phase_grid_cycles, t), rtol=1e-12)
    # off-grid: random phases and torques
    assert ms.table_error(n_check=3000, seed=1) < 0.005
    assert ms.table_n_per_m.shape == (ms.ln_torque_grid.size, ms.n_phase)
    assert not ms.table_n_per_m.flags.writeable


def test_spur_table_error_outside_the_engagement_jumps():
    """Spur pairs jump when a tooth enters (phase 0) or leaves (phase frac(eps_alpha)); only the table cells
    holding a jump may exceed 0.5%."""
    gear = HelicalGearPair(**SPUR_20)
    ms = MeshStiffness(gear)
    rng = np.random.default_rng(3)
    phases = rng.random(3000)
    torques = np.exp(rng.uniform(ms.ln_torque_grid[0], ms.ln_torque_grid[-1], phases.size))
    err = np.abs(ms(phases, torques) / ms.exact(phases, torques) - 1.0)
    jumps = np.array([0.0, gear.geometry.transverse_contact_ratio % 1.0])
    dist = np.min(np.abs(((phases[:, None] - jumps[None, :]) + 0.5) % 1.0 - 0.5), axis=1)
    assert err[dist > 1.0 / ms.n_phase].max() < 0.005


def test_table_is_cached_per_gear():
    a = MeshStiffness(HelicalGearPair())
    b = MeshStiffness(HelicalGearPair())
    assert a.table_n_per_m is b.table_n_per_m


def test_torque_ramp_follows_the_torque(default_ms):
    z = default_ms.gear.teeth_pinion
    up = default_ms.ramp(10.0, 190.0, pinion_revolutions=1.0, n_points=z * 64 + 1)
    down = default_ms.ramp(190.0, 10.0, pinion_revolutions=1.0, n_points=z * 64 + 1)
    assert up.torque_nm[0] == 10.0 and up.torque_nm[-1] == pytest.approx(190.0)
    # mean over each mesh cycle follows the torque
    up_means = up.stiffness_n_per_m[:-1].reshape(z, 64).mean(axis=1)
    down_means = down.stiffness_n_per_m[:-1].reshape(z, 64).mean(axis=1)
    assert np.all(np.diff(up_means) > 0) and np.all(np.diff(down_means) < 0)
    # at each instant the ramp equals the constant-torque TVMS at that phase and torque
    j = 500
    assert up.stiffness_n_per_m[j] == pytest.approx(default_ms.exact(up.phase_cycles[j], up.torque_nm[j]))
    table_ramp = default_ms.ramp(10.0, 190.0, n_points=z * 64 + 1, exact=False)
    assert np.max(np.abs(table_ramp.stiffness_n_per_m / up.stiffness_n_per_m - 1)) < 0.005


def test_bad_input_is_refused(default_ms):
    with pytest.raises(ValueError, match="torque_nm"):
        default_ms(0.1, float("nan"))
    with pytest.raises(ValueError, match="phase_cycles"):
        default_ms.exact([0.1, float("inf")], 10.0)
    with pytest.raises(ValueError, match="n_phase"):
        MeshStiffness(n_phase=4)
    with pytest.raises(ValueError, match="torque_max_nm"):
        MeshStiffness(torque_min_nm=10.0, torque_max_nm=5.0)
    with pytest.raises(TypeError, match="gear"):
        MeshStiffness(gear="default")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="pinion_revolutions"):
        default_ms.ramp(10.0, 190.0, pinion_revolutions=0.0)
    with pytest.raises(ValueError, match="broadcast"):
        default_ms(np.zeros(3), np.zeros(2))


def test_vectorised_shapes(default_ms):
    k = default_ms(np.zeros((2, 3)), 50.0)
    assert k.shape == (2, 3)
    assert isinstance(default_ms(0.2, 50.0), float)
    assert isinstance(default_ms.exact(0.2, 50.0), float)


# ---------------------------------------------------------------- on-disk table cache
def test_disk_cache_returns_the_identical_table_and_survives_a_corrupt_file(tmp_path, monkeypatch) -> None:
    """A table loaded from the disk cache equals a fresh build bit for bit (table, grid and both slice fits);
    a truncated cache file is rebuilt, not trusted; an unwritable folder only costs the rebuild."""
    from ecvt_gym.gear import _table_cache, tvms

    settings = {"n_phase": 32, "n_torque": 4, "torque_max_nm": 900.0}
    monkeypatch.setenv(_table_cache.CACHE_DIR_ENV, "off")
    tvms._cached_build.cache_clear()
    fresh = tvms.MeshStiffness(**settings)

    monkeypatch.setenv(_table_cache.CACHE_DIR_ENV, str(tmp_path))
    tvms._cached_build.cache_clear()
    tvms.MeshStiffness(**settings)  # builds and stores
    files = list(tmp_path.glob("tvms-*.npz"))
    assert len(files) == 1
    tvms._cached_build.cache_clear()
    loaded = tvms.MeshStiffness(**settings)  # loads
    assert loaded.table_n_per_m.tobytes() == fresh.table_n_per_m.tobytes()
    assert loaded.ln_torque_grid.tobytes() == fresh.ln_torque_grid.tobytes()
    for a, b in ((loaded.fit_pinion, fresh.fit_pinion), (loaded.fit_gear, fresh.fit_gear)):
        assert a.member == b.member and a.coefficients == b.coefficients
        assert a.spline_coefficients.tobytes() == b.spline_coefficients.tobytes()
        assert (a.roll_start_m, a.roll_step_m, a.base_radius_m) == (
            b.roll_start_m,
            b.roll_step_m,
            b.base_radius_m,
        )
    # another gear or another grid is another key
    tvms._cached_build.cache_clear()
    tvms.MeshStiffness(**{**settings, "n_torque": 5})
    assert len(list(tmp_path.glob("tvms-*.npz"))) == 2

    files[0].write_bytes(files[0].read_bytes()[:100])  # truncated by a crash
    tvms._cached_build.cache_clear()
    rebuilt = tvms.MeshStiffness(**settings)
    assert rebuilt.table_n_per_m.tobytes() == fresh.table_n_per_m.tobytes()

    monkeypatch.setattr(_table_cache, "CACHE_MAX_FILES", 2)  # the oldest table goes when a third is written
    tvms._cached_build.cache_clear()
    tvms.MeshStiffness(**{**settings, "n_torque": 6})
    assert len(list(tmp_path.glob("tvms-*.npz"))) == 2

    blocker = tmp_path / "not_a_folder"
    blocker.write_text("x")
    monkeypatch.setenv(_table_cache.CACHE_DIR_ENV, str(blocker / "sub"))
    tvms._cached_build.cache_clear()
    assert tvms.MeshStiffness(**settings).table_n_per_m.tobytes() == fresh.table_n_per_m.tobytes()
    tvms._cached_build.cache_clear()
