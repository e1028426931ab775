"""Flank micro-geometry and errors of a gear pair: modifications, deviations, ISO 1328-1 tolerances, presets.

Conventions (``docs/gear_and_tvms.md`` section 6):

* Every amount is in um, **in the transverse plane along the base tangent** (the direction in which ISO 1328-1
  measures profile and helix deviations and in which ISO 21771 states modifications); the slice model sees it
  along the tooth normal, times cos(beta_b).
* Modifications (relief, crowning) remove material: amounts >= 0.  Deviations (slopes, pitch, run-out) are
  signed *material excess*: positive makes the flank stand proud toward its mate (closes the gap).
* Profile positions are diameters (mm) or roll angles xi = tan(alpha_y) (deg) of the member's own involute;
  a tip relief grows from 0 at its start to its amount at the tip circle, a root relief from 0 at its start to
  its amount at the start of active profile (SAP), linearly or as a parabola.
* Axial position y runs from the face at which a contact line enters the zone of action (y = 0) to y = B;
  crowning removes ``C_beta (2 y / B - 1)^2``, a helix slope deviation adds ``f_Hbeta (y / B - 1/2)``, a mesh
  misalignment opens ``f_ma (y / B - 1/2)``.
* A profile slope deviation adds ``f_Halpha (s - s_mid) / L_alpha`` over the member's active profile (SAP to
  tip, roll length s, mid-point s_mid, length L_alpha): positive stands proud toward the tip.
* ``single_pitch_deviations_um[i]`` is f_pt,i of the flank: how much further toward the mate the flank of
  tooth i stands than that of tooth i - 1 (tooth 0 follows tooth z - 1).  They must sum to zero (a closed
  circle); the flank positions are their running sums, taken about their mean.
* Run-out: eccentricity e (um) at angle ``runout_phase_deg`` from the line of centres at mesh phase 0, in the
  member's rotation sense.  It moves the flanks along the drive line of action by ``e sin(theta + phase -
  alpha_wt)`` and along the coast one by ``-e sin(theta + phase + alpha_wt)``, theta the member's rotation;
  the centre-distance change it causes is neglected.
* Each gear has a drive and a coast flank description; the coast flank is evaluated in the mirrored mesh
  (``k_coast(phi) = mesh(-phi)``), and its axial coordinate is the one of that mirrored mesh.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ecvt_gym._validation import (
    check_choice,
    check_finite,
    check_instance,
    check_int_range,
    check_non_negative,
    check_positive,
    check_range,
)
from ecvt_gym.gear._loaded_contact_kernel import (
    MG_CROWNING,
    MG_FACE_WIDTH,
    MG_HELIX_SLOPE,
    MG_MEMBER_SIZE,
    MG_MISALIGNMENT,
    MG_PROFILE_LENGTH,
    MG_PROFILE_MID,
    MG_PROFILE_SLOPE,
    MG_ROOT_AMOUNT,
    MG_ROOT_END,
    MG_ROOT_EXPONENT,
    MG_ROOT_START,
    MG_RUNOUT_AMPLITUDE,
    MG_RUNOUT_PHASE,
    MG_SIZE,
    MG_TEETH,
    MG_TIP_AMOUNT,
    MG_TIP_END,
    MG_TIP_EXPONENT,
    MG_TIP_START,
)
from ecvt_gym.gear.geometry import HelicalGearPair

__all__ = [
    "RELIEF_SHAPES",
    "FlankMicroGeometry",
    "GearMicroGeometry",
    "MeshMicroGeometry",
    "Iso1328Tolerances",
    "iso1328_tolerances",
    "iso1328_errors",
    "random_single_pitch_deviations",
    "ev_micro_geometry",
    "harris_tip_relief_um",
    "hpstc_diameters_mm",
    "pack_micro_geometry",
]

#: relief shapes: amount times t (linear) or t^2 (parabolic), t the fraction of the relief length
RELIEF_SHAPES = ("linear", "parabolic")
_UM = 1e-6


@dataclass(frozen=True)
class FlankMicroGeometry:
    """Modifications and deviations of one flank of one gear (um, transverse plane; module docstring).

    :param tip_relief_um: tip relief C_a at the tip circle, >= 0.
    :param tip_relief_start_diameter_mm: diameter where the tip relief starts; or give
    :param tip_relief_start_roll_angle_deg: roll angle xi where it starts (one of the two when C_a > 0).
    :param tip_relief_shape: ``"linear"`` or ``"parabolic"``.
    :param root_relief_um: root relief C_f at the start of active profile, >= 0.
    :param root_relief_start_diameter_mm: diameter where the root relief starts (above the SAP); or give
    :param root_relief_start_roll_angle_deg: its roll angle (one of the two when C_f > 0).
    :param root_relief_shape: ``"linear"`` or ``"parabolic"``.
    :param lead_crowning_um: lead crowning C_beta (removed at each face end), >= 0.
    :param profile_slope_deviation_um: f_Halpha, signed excess toward the tip.
    :param helix_slope_deviation_um: f_Hbeta, signed excess toward y = B.
    :param single_pitch_deviations_um: f_pt,i for every tooth (length z, summing to 0), or empty for none.
    """

    tip_relief_um: float = 0.0
    tip_relief_start_diameter_mm: float | None = None
    tip_relief_start_roll_angle_deg: float | None = None
    tip_relief_shape: str = "linear"
    root_relief_um: float = 0.0
    root_relief_start_diameter_mm: float | None = None
    root_relief_start_roll_angle_deg: float | None = None
    root_relief_shape: str = "linear"
    lead_crowning_um: float = 0.0
    profile_slope_deviation_um: float = 0.0
    helix_slope_deviation_um: float = 0.0
    single_pitch_deviations_um: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in ("tip_relief_um", "root_relief_um", "lead_crowning_um"):
            set_(self, name, check_non_negative(name, getattr(self, name), "um"))
        for name in ("profile_slope_deviation_um", "helix_slope_deviation_um"):
            set_(self, name, check_finite(name, getattr(self, name)))
        for kind in ("tip", "root"):
            set_(
                self,
                f"{kind}_relief_shape",
                check_choice(f"{kind}_relief_shape", getattr(self, f"{kind}_relief_shape"), RELIEF_SHAPES),
            )
            diameter = getattr(self, f"{kind}_relief_start_diameter_mm")
            angle = getattr(self, f"{kind}_relief_start_roll_angle_deg")
            if diameter is not None and angle is not None:
                raise ValueError(
                    f"give {kind}_relief_start_diameter_mm or {kind}_relief_start_roll_angle_deg, not both"
                )
            if diameter is not None:
                set_(
                    self,
                    f"{kind}_relief_start_diameter_mm",
                    check_positive(f"{kind}_relief_start_diameter_mm", diameter, "mm"),
                )
            if angle is not None:
                set_(
                    self,
                    f"{kind}_relief_start_roll_angle_deg",
                    check_positive(f"{kind}_relief_start_roll_angle_deg", angle, "deg"),
                )
            if getattr(self, f"{kind}_relief_um") > 0.0 and diameter is None and angle is None:
                raise ValueError(
                    f"{kind}_relief_um > 0 needs its start: {kind}_relief_start_diameter_mm or "
                    f"{kind}_relief_start_roll_angle_deg"
                )
        pitch = tuple(
            check_finite(f"single_pitch_deviations_um[{i}]", v)
            for i, v in enumerate(self.single_pitch_deviations_um)
        )
        if pitch and abs(math.fsum(pitch)) > 1e-9 * (1.0 + max(abs(v) for v in pitch)):
            raise ValueError(
                "single_pitch_deviations_um must sum to 0 around the gear (a closed circle), got sum "
                f"{math.fsum(pitch):.6g} um; subtract their mean"
            )
        set_(self, "single_pitch_deviations_um", pitch)

    @property
    def is_zero(self) -> bool:
        """True when the flank is the perfect involute helicoid."""
        return (
            self.tip_relief_um == 0.0
            and self.root_relief_um == 0.0
            and self.lead_crowning_um == 0.0
            and self.profile_slope_deviation_um == 0.0
            and self.helix_slope_deviation_um == 0.0
            and not any(self.single_pitch_deviations_um)
        )


@dataclass(frozen=True)
class GearMicroGeometry:
    """Micro-geometry of one gear: its drive and coast flanks and its run-out.

    :param drive: the flank loaded when the pinion drives (positive torque).
    :param coast: the flank loaded in coast (negative torque).
    :param runout_eccentricity_um: eccentricity e of the toothing about the axis, >= 0 (run-out F_r ~ 2 e).
    :param runout_phase_deg: angle of the eccentricity from the line of centres at mesh phase 0 (deg).
    """

    drive: FlankMicroGeometry = field(default_factory=FlankMicroGeometry)
    coast: FlankMicroGeometry = field(default_factory=FlankMicroGeometry)
    runout_eccentricity_um: float = 0.0
    runout_phase_deg: float = 0.0

    def __post_init__(self) -> None:
        for name in ("drive", "coast"):
            check_instance(name, getattr(self, name), FlankMicroGeometry)
        object.__setattr__(
            self,
            "runout_eccentricity_um",
            check_non_negative("runout_eccentricity_um", self.runout_eccentricity_um),
        )
        object.__setattr__(self, "runout_phase_deg", check_finite("runout_phase_deg", self.runout_phase_deg))

    @property
    def tooth_indexed(self) -> bool:
        """True when the gear has errors that repeat once per revolution (pitch pattern or run-out)."""
        return (
            self.runout_eccentricity_um > 0.0
            or any(self.drive.single_pitch_deviations_um)
            or any(self.coast.single_pitch_deviations_um)
        )


@dataclass(frozen=True)
class MeshMicroGeometry:
    """Micro-geometry and errors of a gear pair (defaults: perfect flanks, aligned axes).

    :param pinion: the pinion's flanks and run-out.
    :param gear: the gear's.
    :param mesh_misalignment_um: f_ma, the equivalent misalignment in the drive plane of action (gap opening
        toward y = B), signed.
    :param coast_mesh_misalignment_um: the same in the coast plane of action; ``None``: the drive value.
    """

    pinion: GearMicroGeometry = field(default_factory=GearMicroGeometry)
    gear: GearMicroGeometry = field(default_factory=GearMicroGeometry)
    mesh_misalignment_um: float = 0.0
    coast_mesh_misalignment_um: float | None = None

    def __post_init__(self) -> None:
        for name in ("pinion", "gear"):
            check_instance(name, getattr(self, name), GearMicroGeometry)
        object.__setattr__(
            self, "mesh_misalignment_um", check_finite("mesh_misalignment_um", self.mesh_misalignment_um)
        )
        if self.coast_mesh_misalignment_um is not None:
            object.__setattr__(
                self,
                "coast_mesh_misalignment_um",
                check_finite("coast_mesh_misalignment_um", self.coast_mesh_misalignment_um),
            )

    @property
    def is_zero(self) -> bool:
        """True for perfect flanks and aligned axes (the loaded contact is then the slice TVMS)."""
        members = (self.pinion, self.gear)
        return (
            all(m.drive.is_zero and m.coast.is_zero and m.runout_eccentricity_um == 0.0 for m in members)
            and self.mesh_misalignment_um == 0.0
            and not self.coast_mesh_misalignment_um
        )

    def period_cycles(self, gear: HelicalGearPair) -> int:
        """Mesh cycles after which the errors repeat: 1, z1, z2 or lcm(z1, z2) (the hunting period)."""
        z1, z2 = gear.teeth_pinion, gear.teeth_gear
        p, g = self.pinion.tooth_indexed, self.gear.tooth_indexed
        if p and g:
            return math.lcm(z1, z2)
        return z1 if p else (z2 if g else 1)


# ---------------------------------------------------------------- packing for the kernels
def _roll_length(name: str, rb_m: float, diameter_mm: float | None, angle_deg: float | None) -> float:
    if diameter_mm is not None:
        r = 0.5e-3 * diameter_mm
        if r <= rb_m:
            raise ValueError(
                f"{name}: diameter {diameter_mm:g} mm lies inside the base circle ({2e3 * rb_m:.4f} mm)"
            )
        return math.sqrt(r * r - rb_m * rb_m)
    return rb_m * math.radians(angle_deg)  # type: ignore[arg-type]


def _pack_member(vec, o, gear, member, flank, flank_name, runout_um, runout_phase_deg, coast):
    geo = gear.geometry
    cb = math.cos(geo.base_helix_angle_rad)
    if member == "pinion":
        rb, z = geo.base_radius_pinion_m, gear.teeth_pinion
        s_tip, s_sap = geo.s_contact_end_m, geo.s_contact_start_m
    else:
        rb, z = geo.base_radius_gear_m, gear.teeth_gear
        s_tip, s_sap = (
            geo.line_of_action_m - geo.s_contact_start_m,
            geo.line_of_action_m - geo.s_contact_end_m,
        )
    where = f"{member}.{flank_name}"
    span = f"between the SAP roll {1e3 * s_sap:.4f} mm and the tip roll {1e3 * s_tip:.4f} mm"
    vec[o + MG_TIP_END] = s_tip
    vec[o + MG_ROOT_END] = s_sap
    vec[o + MG_TIP_START] = s_tip
    vec[o + MG_ROOT_START] = s_sap
    vec[o + MG_TIP_EXPONENT] = 1.0 if flank.tip_relief_shape == "linear" else 2.0
    vec[o + MG_ROOT_EXPONENT] = 1.0 if flank.root_relief_shape == "linear" else 2.0
    vec[o + MG_TIP_AMOUNT] = flank.tip_relief_um * _UM * cb
    vec[o + MG_ROOT_AMOUNT] = flank.root_relief_um * _UM * cb
    for kind, start in (("tip", MG_TIP_START), ("root", MG_ROOT_START)):
        if getattr(flank, f"{kind}_relief_um") > 0.0:
            s = _roll_length(
                f"{where}.{kind}_relief_start",
                rb,
                getattr(flank, f"{kind}_relief_start_diameter_mm"),
                getattr(flank, f"{kind}_relief_start_roll_angle_deg"),
            )
            # no relief of zero length: a tip relief may reach down to the SAP, a root relief up to the tip
            on_profile = s_sap <= s < s_tip if kind == "tip" else s_sap < s <= s_tip
            if not on_profile:
                raise ValueError(
                    f"{where}: the {kind} relief must start on the active profile ({span}), "
                    f"got {1e3 * s:.4f} mm"
                )
            vec[o + start] = s
    vec[o + MG_CROWNING] = flank.lead_crowning_um * _UM * cb
    vec[o + MG_PROFILE_SLOPE] = flank.profile_slope_deviation_um * _UM * cb
    vec[o + MG_PROFILE_MID] = 0.5 * (s_sap + s_tip)
    vec[o + MG_PROFILE_LENGTH] = s_tip - s_sap
    vec[o + MG_HELIX_SLOPE] = flank.helix_slope_deviation_um * _UM * cb
    alpha = geo.working_pressure_angle_rad
    vec[o + MG_RUNOUT_AMPLITUDE] = (-1.0 if coast else 1.0) * runout_um * _UM * cb
    vec[o + MG_RUNOUT_PHASE] = math.radians(runout_phase_deg) + (alpha if coast else -alpha)
    vec[o + MG_TEETH] = float(z)
    pitch = np.zeros(z)
    if flank.single_pitch_deviations_um:
        if len(flank.single_pitch_deviations_um) != z:
            raise ValueError(
                f"{where}.single_pitch_deviations_um needs one value per tooth ({z}), got "
                f"{len(flank.single_pitch_deviations_um)}"
            )
        position = np.cumsum(np.asarray(flank.single_pitch_deviations_um, dtype=np.float64))
        pitch = (position - position.mean()) * _UM * cb
    return pitch


def pack_micro_geometry(gear: HelicalGearPair, micro: MeshMicroGeometry) -> tuple[np.ndarray, ...]:
    """Kernel arrays of ``micro`` on ``gear``: ``(mg (2, MG_SIZE), pitch_pinion (2, z1), pitch_gear (2,
    z2))``, flank 0 drive, 1 coast (normal direction, m); validates what needs the geometry (relief starts
    on the active profile, one pitch deviation per tooth)."""
    check_instance("gear", gear, HelicalGearPair)
    check_instance("micro_geometry", micro, MeshMicroGeometry)
    cb = math.cos(gear.geometry.base_helix_angle_rad)
    mg = np.zeros((2, MG_SIZE))
    pitch1 = np.zeros((2, gear.teeth_pinion))
    pitch2 = np.zeros((2, gear.teeth_gear))
    misalign = (
        micro.mesh_misalignment_um,
        micro.mesh_misalignment_um
        if micro.coast_mesh_misalignment_um is None
        else micro.coast_mesh_misalignment_um,
    )
    for f, flank_name in enumerate(("drive", "coast")):
        for o, member, gm, out in (
            (0, "pinion", micro.pinion, pitch1),
            (MG_MEMBER_SIZE, "gear", micro.gear, pitch2),
        ):
            out[f] = _pack_member(
                mg[f],
                o,
                gear,
                member,
                getattr(gm, flank_name),
                flank_name,
                gm.runout_eccentricity_um,
                gm.runout_phase_deg,
                f == 1,
            )
        mg[f, MG_MISALIGNMENT] = misalign[f] * _UM * cb
        mg[f, MG_FACE_WIDTH] = gear.geometry.face_width_m
    return mg, pitch1, pitch2


# ---------------------------------------------------------------- ISO 1328-1:2013 tolerances
@dataclass(frozen=True)
class Iso1328Tolerances:
    """ISO 1328-1:2013 flank tolerances of one gear (um, unrounded).

    :ivar flank_tolerance_class: A, 1 (finest) .. 11.
    :ivar single_pitch_um: f_pT = (0.001 d + 0.4 m_n + 5) sqrt(2)^(A - 5).
    :ivar total_cumulative_pitch_um: F_pT = (0.002 d + 0.55 sqrt(d) + 0.7 m_n + 12) sqrt(2)^(A - 5).
    :ivar profile_slope_um: f_HalphaT = (0.4 m_n + 0.001 d + 4) sqrt(2)^(A - 5).
    :ivar profile_form_um: f_falphaT = (0.55 m_n + 5) sqrt(2)^(A - 5).
    :ivar total_profile_um: F_alphaT = sqrt(f_HalphaT^2 + f_falphaT^2).
    :ivar helix_slope_um: f_HbetaT = (0.05 sqrt(d) + 0.35 sqrt(b) + 4) sqrt(2)^(A - 5).
    :ivar helix_form_um: f_fbetaT = (0.07 sqrt(d) + 0.45 sqrt(b) + 4) sqrt(2)^(A - 5).
    :ivar total_helix_um: F_betaT = sqrt(f_HbetaT^2 + f_fbetaT^2).
    :ivar runout_um: F_rT = 0.9 F_pT.
    """

    flank_tolerance_class: int
    single_pitch_um: float
    total_cumulative_pitch_um: float
    profile_slope_um: float
    profile_form_um: float
    total_profile_um: float
    helix_slope_um: float
    helix_form_um: float
    total_helix_um: float
    runout_um: float


def iso1328_tolerances(gear: HelicalGearPair, member: str, flank_tolerance_class: int) -> Iso1328Tolerances:
    """ISO 1328-1:2013 tolerances of the ``member`` (``"pinion"`` or ``"gear"``) of ``gear`` (d the reference
    diameter, m_n, b the face width, all in mm); the standard rounds them, these are unrounded.

    :param flank_tolerance_class: A in [1, 11].
    """
    member = check_choice("member", member, ("pinion", "gear"))
    a = check_int_range("flank_tolerance_class", flank_tolerance_class, 1, 11)
    geo = gear.geometry
    d = 2e3 * (geo.reference_radius_pinion_m if member == "pinion" else geo.reference_radius_gear_m)
    mn, b = gear.normal_module_mm, gear.face_width_mm
    step = math.sqrt(2.0) ** (a - 5)
    f_pt = (0.001 * d + 0.4 * mn + 5.0) * step
    f_p = (0.002 * d + 0.55 * math.sqrt(d) + 0.7 * mn + 12.0) * step
    f_ha = (0.4 * mn + 0.001 * d + 4.0) * step
    f_fa = (0.55 * mn + 5.0) * step
    f_hb = (0.05 * math.sqrt(d) + 0.35 * math.sqrt(b) + 4.0) * step
    f_fb = (0.07 * math.sqrt(d) + 0.45 * math.sqrt(b) + 4.0) * step
    return Iso1328Tolerances(
        flank_tolerance_class=a,
        single_pitch_um=f_pt,
        total_cumulative_pitch_um=f_p,
        profile_slope_um=f_ha,
        profile_form_um=f_fa,
        total_profile_um=math.hypot(f_ha, f_fa),
        helix_slope_um=f_hb,
        helix_form_um=f_fb,
        total_helix_um=math.hypot(f_hb, f_fb),
        runout_um=0.9 * f_p,
    )


def random_single_pitch_deviations(
    n_teeth: int, single_pitch_um: float, seed: int, total_cumulative_pitch_um: float | None = None
) -> tuple[float, ...]:
    """A seeded random pattern of single pitch deviations: uniform in +-``single_pitch_um``, mean removed (so
    they close the circle), and scaled down, if needed, so the range of the flank positions (the cumulative
    pitch deviation) stays within ``total_cumulative_pitch_um``.

    :param n_teeth: z, >= 5.
    :param single_pitch_um: bound f_pT, >= 0.
    :param seed: seed of ``numpy.random.default_rng``.
    :param total_cumulative_pitch_um: bound F_pT, or None for no bound.
    """
    n = check_int_range("n_teeth", n_teeth, 5, 10000)
    bound = check_non_negative("single_pitch_um", single_pitch_um, "um")
    rng = np.random.default_rng(seed)
    f = rng.uniform(-bound, bound, n)
    f -= f.mean()
    if total_cumulative_pitch_um is not None:
        limit = check_non_negative("total_cumulative_pitch_um", total_cumulative_pitch_um, "um")
        spread = float(np.ptp(np.cumsum(f)))
        if spread > limit > 0.0:
            f *= limit / spread
    return tuple(float(v) for v in f - f.mean())


def iso1328_errors(
    gear: HelicalGearPair,
    member: str,
    flank_tolerance_class: int,
    seed: int,
    base: GearMicroGeometry | None = None,
) -> GearMicroGeometry:
    """Deviations of one gear at the limits of an ISO 1328-1:2013 flank tolerance class, on top of ``base``
    (its modifications are kept, its deviations replaced), on both flanks:

    * profile and helix slope deviations at their tolerances, +f_HalphaT and +f_HbetaT (the worst case of one
      sign: every tooth alike);
    * single pitch deviations: a seeded random pattern within +-f_pT whose cumulative range stays within F_pT
      (:func:`random_single_pitch_deviations`; the coast flank draws its own pattern with ``seed + 1``);
    * run-out: eccentricity F_rT / 2 (a ball probe reads twice the eccentricity), phase drawn from ``seed``.

    :param gear: the pair.
    :param member: ``"pinion"`` or ``"gear"``.
    :param flank_tolerance_class: A in [1, 11].
    :param seed: seed of the random draws.
    :param base: the gear's modifications (``None``: none).
    """
    base = GearMicroGeometry() if base is None else base
    if not isinstance(base, GearMicroGeometry):
        raise TypeError(f"base must be a GearMicroGeometry or None, got {type(base).__name__}")
    tol = iso1328_tolerances(gear, member, flank_tolerance_class)
    z = gear.teeth_pinion if member == "pinion" else gear.teeth_gear

    def flank(modified: FlankMicroGeometry, flank_seed: int) -> FlankMicroGeometry:
        pitch = random_single_pitch_deviations(
            z, tol.single_pitch_um, flank_seed, tol.total_cumulative_pitch_um
        )
        return replace(
            modified,
            profile_slope_deviation_um=tol.profile_slope_um,
            helix_slope_deviation_um=tol.helix_slope_um,
            single_pitch_deviations_um=pitch,
        )

    phase = float(np.random.default_rng(seed + 2).uniform(0.0, 360.0))
    return GearMicroGeometry(
        drive=flank(base.drive, seed),
        coast=flank(base.coast, seed + 1),
        runout_eccentricity_um=0.5 * tol.runout_um,
        runout_phase_deg=phase,
    )


def harris_tip_relief_um(gear: HelicalGearPair, design_torque_nm: float) -> float:
    """Harris's (1958) rule: the tip relief that minimises the LTE variation at a load is about the static
    tooth deflection there; here the mean slice-TVMS deflection at ``design_torque_nm`` (transverse, um).

    The mean stiffness is the phase mean of the TVMS table at the torque (linear in ln T; within 2e-5 of the
    exact slice integral's mean on the default pair), so the rule needs no kernel beyond the table.

    :param gear: the pair.
    :param design_torque_nm: pinion design torque, > 0 and within the table (2000 N m).
    """
    from ecvt_gym.gear.tvms import MeshStiffness

    torque = check_positive("design_torque_nm", design_torque_nm, "N m")
    ms = MeshStiffness(gear)
    torque = check_range("design_torque_nm", torque, 0.0, ms.torque_max_nm, unit="N m", low_inclusive=False)
    k_mean = float(np.interp(math.log(torque), ms.ln_torque_grid, ms.table_n_per_m.mean(axis=1)))
    geo = gear.geometry
    cb = math.cos(geo.base_helix_angle_rad)
    f_n = torque / (geo.base_radius_pinion_m * cb)
    return f_n / k_mean / cb * 1e6


def ev_micro_geometry(
    gear: HelicalGearPair | None = None, design_torque_nm: float = 100.0, lead_crowning_um: float = 3.0
) -> MeshMicroGeometry:
    """The documented default micro-geometry of a ground EV reduction pair (both flanks of both gears).

    * linear "long" tip relief on pinion and gear, from the diameter of the transverse section's highest point
      of single contact to the tip, of the amount of Harris's rule (:func:`harris_tip_relief_um`, rounded to
      0.5 um) at ``design_torque_nm`` (default 100 N m, about half the default pair's 190 N m peak: 14 um on
      the default pair);
    * lead crowning ``lead_crowning_um`` (default 3 um: half the ISO 1328-1 class 5 helix slope tolerance of
      the default pinion, f_HbetaT = 5.8 um, the usual rule of crowning that covers misalignment within
      tolerance);
    * no deviations (a perfect ground pair; add them from :func:`iso1328_tolerances`).

    The slice model's Harris map (docs/gear_and_tvms.md section 6) puts the LTE minimum of such a relief at
    the design torque, which is the point of the rule.

    :param gear: the pair (``None``: the default pair).
    :param design_torque_nm: pinion torque the relief is sized for, > 0.
    :param lead_crowning_um: crowning amount, >= 0.
    """
    gear = HelicalGearPair() if gear is None else gear
    amount = round(2.0 * harris_tip_relief_um(gear, design_torque_nm)) / 2.0
    crowning = check_non_negative("lead_crowning_um", lead_crowning_um, "um")
    d1, d2 = hpstc_diameters_mm(gear)

    def flank(d_start: float) -> FlankMicroGeometry:
        return FlankMicroGeometry(
            tip_relief_um=amount, tip_relief_start_diameter_mm=d_start, lead_crowning_um=crowning
        )

    return MeshMicroGeometry(
        pinion=GearMicroGeometry(drive=flank(d1), coast=flank(d1)),
        gear=GearMicroGeometry(drive=flank(d2), coast=flank(d2)),
    )


def hpstc_diameters_mm(gear: HelicalGearPair) -> tuple[float, float]:
    """Diameters of the highest point of single tooth contact (transverse section) of pinion and gear (mm):
    one transverse base pitch from the start of contact on each member's flank (a long relief's start)."""
    geo = gear.geometry
    s_pinion = geo.s_contact_start_m + geo.transverse_base_pitch_m
    s_gear = geo.line_of_action_m - (geo.s_contact_end_m - geo.transverse_base_pitch_m)
    return (
        2e3 * math.hypot(geo.base_radius_pinion_m, s_pinion),
        2e3 * math.hypot(geo.base_radius_gear_m, s_gear),
    )
