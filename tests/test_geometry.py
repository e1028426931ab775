"""Gear-pair geometry: MODEL.md section 1 values, published worked examples, refusals of unsound gears."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest
from _runs import pair_kwargs

from ecvt_gym.gear import HelicalGearPair
from ecvt_gym.gear.geometry import inverse_involute, involute


def test_default_pair_matches_model_section_1():
    """MODEL.md section 1: the stand-in for the paper's Table 1 and its printed contact ratios."""
    geo = HelicalGearPair().geometry
    assert math.degrees(geo.transverse_pressure_angle_rad) == pytest.approx(20.7598, abs=1e-4)
    assert math.degrees(geo.base_helix_angle_rad) == pytest.approx(29.3294, abs=1e-4)
    assert geo.centre_distance_m * 1e3 == pytest.approx(94.9348, abs=1e-4)
    assert geo.base_radius_pinion_m * 1e3 == pytest.approx(23.8632, abs=1e-4)
    assert geo.base_radius_gear_m * 1e3 == pytest.approx(64.9079, abs=1e-4)
    assert geo.tip_radius_pinion_m * 1e3 == pytest.approx(27.2701, abs=1e-4)
    assert geo.tip_radius_gear_m * 1e3 == pytest.approx(71.1647, abs=1e-4)
    assert geo.transverse_base_pitch_m * 1e3 == pytest.approx(5.99748, abs=1e-5)
    # the paper's printed contact ratios, to the 4th decimal
    assert round(geo.transverse_contact_ratio, 4) == 1.4552
    assert round(geo.overlap_ratio, 4) == 1.6863
    assert round(geo.total_contact_ratio, 4) == 3.1414


def test_line_of_action_relations():
    """N1N2 = a' sin(alpha'_t); B1B2 = eps_alpha p_bt; L_b = B tan(beta_b) = eps_beta p_bt."""
    g = HelicalGearPair()
    geo = g.geometry
    assert geo.line_of_action_m == pytest.approx(
        math.sqrt(geo.centre_distance_m**2 - (geo.base_radius_pinion_m + geo.base_radius_gear_m) ** 2),
        rel=1e-12,
    )
    assert geo.length_b_m == pytest.approx(geo.face_width_m * math.tan(geo.base_helix_angle_rad), rel=1e-12)
    assert geo.normal_base_pitch_m == pytest.approx(
        math.pi * geo.normal_module_m * math.cos(geo.normal_pressure_angle_rad), rel=1e-12
    )


# KHK Gear Technical Reference, worked examples of profile-shifted pairs (m_n 3 mm, alpha_n 20 deg): the pair
# -> working transverse pressure angle (deg), centre distance (mm) and its tolerance
KHK_EXAMPLES = {
    "spur": (
        pair_kwargs(12, 24, 3.0, 20.0, 0.0, 20.0, profile_shift_pinion=0.6, profile_shift_gear=0.36),
        26.0886,
        56.4999,
        1e-4,
    ),
    "normal-system helical": (
        pair_kwargs(12, 60, 3.0, 20.0, 30.0, 30.0, profile_shift_pinion=0.09809, profile_shift_gear=0.0),
        23.1126,
        125.000,
        1e-3,
    ),
}


@pytest.mark.parametrize("example", KHK_EXAMPLES.values(), ids=KHK_EXAMPLES.keys())
def test_khk_profile_shifted_examples(example):
    pair, alpha_w_deg, centre_mm, centre_tol_mm = example
    geo = HelicalGearPair(**pair).geometry
    assert math.degrees(geo.working_pressure_angle_rad) == pytest.approx(alpha_w_deg, abs=1e-4)
    assert geo.centre_distance_m * 1e3 == pytest.approx(centre_mm, abs=centre_tol_mm)
    if pair["helix_angle_deg"] == 0.0:
        assert geo.overlap_ratio == 0.0


def test_inverse_involute_round_trip():
    for a in (1e-4, 0.1, 0.35, 0.6, 1.2):
        assert inverse_involute(involute(a)) == pytest.approx(a, rel=1e-12)


def test_spur_pair_is_first_class():
    g = HelicalGearPair(**pair_kwargs(20, 40, 2.0, 20.0, 0.0, 20.0))
    geo = g.geometry
    assert geo.base_helix_angle_rad == 0.0
    assert geo.overlap_ratio == 0.0
    assert geo.transverse_module_m == geo.normal_module_m
    # textbook standard spur pair: eps_alpha from the tip-circle formula (independent closed form)
    rb1, rb2 = 20.0 * math.cos(math.radians(20)), 40.0 * math.cos(math.radians(20))
    ra1, ra2 = 22.0, 42.0
    eps = (math.sqrt(ra1**2 - rb1**2) + math.sqrt(ra2**2 - rb2**2) - 60.0 * math.sin(math.radians(20))) / (
        math.pi * 2.0 * math.cos(math.radians(20))
    )
    assert geo.transverse_contact_ratio == pytest.approx(eps, rel=1e-12)


def test_frozen_and_replace():
    g = HelicalGearPair()
    with pytest.raises(dataclasses.FrozenInstanceError):
        g.teeth_pinion = 30  # type: ignore[misc]
    g2 = g.replace(face_width_mm=20.0)
    assert g2.face_width_mm == 20.0 and g.face_width_mm == 18.0
    assert g == HelicalGearPair() and hash(g) == hash(HelicalGearPair())


def test_report_has_units_and_is_json():
    rep = HelicalGearPair().report()
    text = json.dumps(rep)
    assert "transverse_contact_ratio" in text
    for name, row in rep.items():
        assert set(row) == {"value", "unit", "description"}, name
        assert math.isfinite(row["value"]), name
    assert rep["centre_distance"]["unit"] == "mm"
    assert rep["total_contact_ratio"]["value"] == pytest.approx(3.1414, abs=5e-5)
    for key in (
        "line_of_action_N1N2",
        "contact_path_B1B2",
        "transverse_base_pitch",
        "working_pressure_angle",
        "root_radius_pinion",
        "base_radius_gear",
        "tip_radius_gear",
        "overlap_ratio",
    ):
        assert key in rep


@pytest.mark.parametrize(
    ("kwargs", "name", "error"),
    [
        ({"face_width_mm": 0.0}, "face_width_mm", ValueError),
        ({"face_width_mm": -5.0}, "face_width_mm", ValueError),
        ({"normal_module_mm": float("nan")}, "normal_module_mm", ValueError),
        ({"normal_module_mm": 0.0}, "normal_module_mm", ValueError),
        ({"helix_angle_deg": 50.0}, "helix_angle_deg", ValueError),
        ({"helix_angle_deg": -1.0}, "helix_angle_deg", ValueError),
        ({"teeth_pinion": 3}, "teeth_pinion", ValueError),
        ({"teeth_pinion": 25.5}, "teeth_pinion", TypeError),
        ({"youngs_modulus_pa": -1.0}, "youngs_modulus_pa", ValueError),
        ({"poisson_ratio": 0.5}, "poisson_ratio", ValueError),
        ({"normal_pressure_angle_deg": 5.0}, "normal_pressure_angle_deg", ValueError),
        ({"bore_diameter_pinion_mm": 45.0}, "bore_diameter_pinion_mm", ValueError),
    ],
)
def test_bad_parameters_refused(kwargs, name, error):
    with pytest.raises(error, match=name):
        HelicalGearPair(**kwargs)


def test_undercut_refused_with_the_limit():
    # 10-tooth 20 deg spur pinion: no-undercut limit x >= 1 - 10 sin^2(20 deg) / 2 = 0.4151
    with pytest.raises(ValueError, match=r"profile_shift_pinion.*undercut.*0\.4151"):
        HelicalGearPair(teeth_pinion=10, normal_pressure_angle_deg=20.0, helix_angle_deg=0.0)
    # the same pinion with enough profile shift is sound
    HelicalGearPair(
        teeth_pinion=10, normal_pressure_angle_deg=20.0, helix_angle_deg=0.0, profile_shift_pinion=0.45
    )


def test_pointed_tip_refused():
    with pytest.raises(ValueError, match=r"profile_shift_pinion.*pointed.*0\.2 m_n"):
        HelicalGearPair(
            teeth_pinion=12,
            teeth_gear=30,
            profile_shift_pinion=1.2,
            helix_angle_deg=0.0,
            normal_pressure_angle_deg=20.0,
        )


def test_contact_ratio_below_one_refused():
    with pytest.raises(ValueError, match=r"eps_alpha = 0\.9\d+ < 1"):
        HelicalGearPair(addendum_factor=0.5, helix_angle_deg=0.0)


def test_interference_refused():
    # an enlarged gear tip (drawing value) reaches below the pinion's form circle
    with pytest.raises(ValueError, match=r"interference on the pinion.*tip_diameter_gear_mm"):
        HelicalGearPair(tip_diameter_gear_mm=142.8)
    HelicalGearPair(tip_diameter_gear_mm=142.5)  # still above the form circle


def test_tip_root_collision_refused():
    # zero bottom clearance and a pinion tip 0.01 mm above standard: the tip cuts the gear's root circle
    with pytest.raises(ValueError, match="clearance_factor"):
        HelicalGearPair(clearance_factor=0.0, tip_diameter_pinion_mm=2 * 27.270106 + 0.02)
    HelicalGearPair(clearance_factor=0.0)  # zero clearance itself is legal
