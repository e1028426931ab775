"""Sliced-tooth stiffness by the potential-energy method, and its cubic fit per gear.

A helical tooth is cut into thin **transverse** slices (planes perpendicular to the axis).  Each slice is an
exact involute spur-tooth section of the transverse profile (base radius r_b, transverse half angle psi_b) and
is loaded in its plane by the transverse component of the tooth force, along the transverse line of action at
the loading radius r.  Its compliance per unit axial width (transverse plane: force along the transverse line
of action, deflection along that line) is the sum of

* bending, shear and axial compression of the tooth as a cantilever of variable thickness (Yang & Lin 1987;
  Tian 2004; Chen & Shao 2011): ``1/k_b = int (cos a1 (y_i - y))^2 / (E' I) dy``,
  ``1/k_s = int 1.2 cos^2 a1 / (G A) dy``, ``1/k_a = int sin^2 a1 / (E' A) dy`` with ``A = 2h``,
  ``I = (2h)^3 / 12`` per unit width, ``a1`` the angle of the force with the normal to the tooth centre
  line and ``y_i`` the point where the force line crosses the centre line.  Between the root circle and the
  base circle (when r_f < r_b) the flank is taken as a straight line parallel to the centre line (Chen &
  Shao 2011); when r_f >= r_b the involute is integrated from the root circle;
* gear-body (fillet-foundation) flexibility of Sainsot, Velex & Duverger (2004, J. Mech. Des. 126:748):
  ``1/k_f = cos^2 a1 / E [L* (u_f/S_f)^2 + M* (u_f/S_f) + P* (1 + Q* tan^2 a1)]``.

E' = E/(1 - nu^2) (plane strain: the slices of a wide tooth restrain each other axially), G = E/(2 (1 + nu));
the Sainsot term uses E as fitted by its authors.  The Hertzian contact compliance is load dependent and is
added per tooth pair in :mod:`ecvt_gym.gear.tvms`, not here.

The slice stiffness k(r) = 1/(sum of compliances) is fitted per gear by a cubic in X = r - r_ref (r_ref the
reference radius), K(X) = A0 + A1 X + A2 X^2 + A3 X^3: the source paper's curve-fitting technique, on a
verified base; it spans the active flank (start of active profile to tip) and its maximum relative error is
reported (0.3-0.5% for the default pair, up to ~5% for small spur pinions: in r the stiffness has a
square-root point at the base circle that no cubic in r follows).  The mesh kernel therefore evaluates a
second fitted form, a 16-segment cubic spline in the roll length s = sqrt(r^2 - r_b^2), in which k is smooth
(error below 0.05%); both are reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ecvt_gym._validation import check_int_range
from ecvt_gym.gear.geometry import HelicalGearPair

__all__ = [
    "SAINSOT_COEFFICIENTS",
    "SliceStiffnessFit",
    "slice_compliance_components",
    "slice_stiffness_n_per_m2",
    "fit_slice_stiffness",
    "tooth_section_parameters",
    "gauss_legendre",
]

#: Sainsot et al. (2004), Table 1: X* = A/theta_f^2 + B h_fi^2 + C h_fi/theta_f + D/theta_f + E h_fi + F for
#: X* in (L*, M*, P*, Q*); rows L, M, P, Q; columns A..F.
SAINSOT_COEFFICIENTS = np.array(
    [
        [-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045],
        [60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086],
        [-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236],
        [-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904],
    ],
    dtype=np.float64,
)

# indices of the tooth-section parameter vector
SEC_BASE_RADIUS = 0
SEC_ROOT_RADIUS = 1
SEC_BORE_RADIUS = 2
SEC_BASE_HALF_ANGLE = 3
SEC_E_PLANE = 4  # E / (1 - nu^2)
SEC_SHEAR_MODULUS = 5
SEC_E_FILLET = 6  # E
SEC_SIZE = 7

N_GAUSS_PROFILE = 40


def gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [-1, 1] (float64, contiguous)."""
    x, w = np.polynomial.legendre.leggauss(n)
    return np.ascontiguousarray(x, dtype=np.float64), np.ascontiguousarray(w, dtype=np.float64)


@njit(cache=True)
def _involute(a):
    return math.tan(a) - a


@njit(cache=True)
def _sainsot_factor(sainsot, i, h_fi, theta_f):
    return (
        sainsot[i, 0] / (theta_f * theta_f)
        + sainsot[i, 1] * h_fi * h_fi
        + sainsot[i, 2] * h_fi / theta_f
        + sainsot[i, 3] / theta_f
        + sainsot[i, 4] * h_fi
        + sainsot[i, 5]
    )


@njit(cache=True)
def slice_compliance_components(r_load, sec, sainsot, gl_x, gl_w, out):
    """Compliances of one transverse tooth slice per unit axial width, loaded at radius ``r_load``.

    :param r_load: loading radius in m (must lie on the involute: r_b < r_load <= tip radius).
    :param sec: float64 (SEC_SIZE,) section parameters (see the ``SEC_*`` indices).
    :param sainsot: float64 (4, 6) Sainsot coefficient table.
    :param gl_x: Gauss-Legendre nodes on [-1, 1] for the involute integral.
    :param gl_w: matching weights.
    :param out: float64 (4,) receives bending, shear, axial, fillet compliances in m^2/N (1/(N/m per m)).
    """
    rb = sec[SEC_BASE_RADIUS]
    rf = sec[SEC_ROOT_RADIUS]
    r_int = sec[SEC_BORE_RADIUS]
    psi_b = sec[SEC_BASE_HALF_ANGLE]
    e_p = sec[SEC_E_PLANE]
    g_s = sec[SEC_SHEAR_MODULUS]
    e_f = sec[SEC_E_FILLET]

    # load point and force angle
    a_l = math.acos(rb / r_load)
    th_l = psi_b - _involute(a_l)
    h_l = r_load * math.sin(th_l)
    y_l = r_load * math.cos(th_l)
    a1 = a_l - th_l
    ca = math.cos(a1)
    sa = math.sin(a1)
    y_i = y_l - h_l * sa / ca  # force line crosses the centre line here; M = F cos(a1) (y_i - y)

    cb = 0.0
    cs = 0.0
    cax = 0.0
    if rf < rb:
        # straight flank parallel to the centre line between root and base circles
        h_b = rb * math.sin(psi_b)
        y_root = math.sqrt(rf * rf - h_b * h_b)
        y_b = rb * math.cos(psi_b)
        inertia = 2.0 * h_b * h_b * h_b / 3.0
        area = 2.0 * h_b
        d0 = y_i - y_root
        d1 = y_i - y_b
        cb += ca * ca * (d0 * d0 * d0 - d1 * d1 * d1) / (3.0 * e_p * inertia)
        cs += 1.2 * ca * ca * (y_b - y_root) / (g_s * area)
        cax += sa * sa * (y_b - y_root) / (e_p * area)
        a_start = 0.0
        theta_f = math.asin(h_b / rf)
    else:
        a_start = math.acos(rb / rf)
        th_f = psi_b - _involute(a_start)
        theta_f = th_f
        y_root = rf * math.cos(th_f)

    # involute part, integrated in the roll angle a from a_start to a_l
    half = 0.5 * (a_l - a_start)
    mid = 0.5 * (a_l + a_start)
    for k in range(gl_x.shape[0]):
        a = mid + half * gl_x[k]
        ca_ = math.cos(a)
        sa_ = math.sin(a)
        r = rb / ca_
        th = psi_b - (math.tan(a) - a)
        h = r * math.sin(th)
        y = r * math.cos(th)
        dy_da = (math.cos(th) + r * math.sin(th) * sa_ / rb) * rb * sa_ / (ca_ * ca_)
        wdy = gl_w[k] * half * dy_da
        inertia = 2.0 * h * h * h / 3.0
        area = 2.0 * h
        lever = y_i - y
        cb += wdy * ca * ca * lever * lever / (e_p * inertia)
        cs += wdy * 1.2 * ca * ca / (g_s * area)
        cax += wdy * sa * sa / (e_p * area)

    # fillet foundation (Sainsot 2004)
    h_fi = rf / r_int
    c_l = _sainsot_factor(sainsot, 0, h_fi, theta_f)
    c_m = _sainsot_factor(sainsot, 1, h_fi, theta_f)
    c_p = _sainsot_factor(sainsot, 2, h_fi, theta_f)
    c_q = _sainsot_factor(sainsot, 3, h_fi, theta_f)
    s_f = 2.0 * rf * theta_f
    u_f = y_i - rf * math.cos(theta_f)
    uu = u_f / s_f
    ta = sa / ca
    cf = ca * ca / e_f * (c_l * uu * uu + c_m * uu + c_p * (1.0 + c_q * ta * ta))
    out[0] = cb
    out[1] = cs
    out[2] = cax
    out[3] = cf


@njit(cache=True)
def _slice_stiffness_many(radii, sec, sainsot, gl_x, gl_w, out):
    comp = np.empty(4)
    for i in range(radii.shape[0]):
        slice_compliance_components(radii[i], sec, sainsot, gl_x, gl_w, comp)
        out[i] = 1.0 / (comp[0] + comp[1] + comp[2] + comp[3])


def tooth_section_parameters(gear: HelicalGearPair, member: str) -> np.ndarray:
    """Section parameter vector (``SEC_*`` layout) of the pinion or gear transverse tooth section.

    :param gear: the gear pair.
    :param member: ``"pinion"`` or ``"gear"``.
    """
    geo = gear.geometry
    e = gear.youngs_modulus_pa
    nu = gear.poisson_ratio
    sec = np.empty(SEC_SIZE)
    if member == "pinion":
        sec[SEC_BASE_RADIUS] = geo.base_radius_pinion_m
        sec[SEC_ROOT_RADIUS] = geo.root_radius_pinion_m
        sec[SEC_BORE_RADIUS] = geo.bore_radius_pinion_m
        sec[SEC_BASE_HALF_ANGLE] = geo.base_half_angle_pinion_rad
    elif member == "gear":
        sec[SEC_BASE_RADIUS] = geo.base_radius_gear_m
        sec[SEC_ROOT_RADIUS] = geo.root_radius_gear_m
        sec[SEC_BORE_RADIUS] = geo.bore_radius_gear_m
        sec[SEC_BASE_HALF_ANGLE] = geo.base_half_angle_gear_rad
    else:
        raise ValueError(f"member must be one of ['pinion', 'gear'], got {member!r}")
    sec[SEC_E_PLANE] = e / (1.0 - nu * nu)
    sec[SEC_SHEAR_MODULUS] = e / (2.0 * (1.0 + nu))
    sec[SEC_E_FILLET] = e
    return sec


def slice_stiffness_n_per_m2(
    gear: HelicalGearPair, member: str, radius_m: np.ndarray | float, n_gauss: int = N_GAUSS_PROFILE
) -> np.ndarray:
    """Potential-energy stiffness of a transverse tooth slice per unit axial width (N/m per m), no Hertz.

    Transverse plane: force along the transverse line of action over the deflection along it.

    :param gear: the gear pair.
    :param member: ``"pinion"`` or ``"gear"``.
    :param radius_m: loading radius (radii) in m, each in (r_b, r_a].
    :param n_gauss: Gauss-Legendre points of the involute integral.
    """
    geo = gear.geometry
    n_gauss = check_int_range("n_gauss", n_gauss, 4, 400)
    radii = np.atleast_1d(np.asarray(radius_m, dtype=np.float64)).ravel().copy()
    rb = geo.base_radius_pinion_m if member == "pinion" else geo.base_radius_gear_m
    ra = geo.tip_radius_pinion_m if member == "pinion" else geo.tip_radius_gear_m
    sec = tooth_section_parameters(gear, member)
    if not np.all(np.isfinite(radii)) or np.any(radii <= rb) or np.any(radii > ra * (1 + 1e-12)):
        raise ValueError(
            f"radius_m must lie on the {member} involute, in ({rb:.6g}, {ra:.6g}] m; got range "
            f"[{radii.min():.6g}, {radii.max():.6g}]"
        )
    gl_x, gl_w = gauss_legendre(n_gauss)
    out = np.empty_like(radii)
    _slice_stiffness_many(radii, sec, SAINSOT_COEFFICIENTS, gl_x, gl_w, out)
    return out


@dataclass(frozen=True)
class SliceStiffnessFit:
    """Cubic fit K(X) = A0 + A1 X + A2 X^2 + A3 X^3 of the slice stiffness of one member, X = r - r_ref.

    :ivar member: ``"pinion"`` or ``"gear"``.
    :ivar base_radius_m: base radius r_b.
    :ivar reference_radius_m: r_ref (the reference circle radius).
    :ivar radius_min_m: lower end of the fitted range (start of the active profile, minus a margin).
    :ivar radius_max_m: upper end (tip radius).
    :ivar coefficients: (A0, A1, A2, A3) in SI: N/m^2, N/m^3, N/m^4, N/m^5 (X in m).
    :ivar max_relative_error: max |fit - PE| / PE over 201 points of the range.
    :ivar rms_relative_error: rms of the same.
    :ivar roll_start_m: first knot of the piecewise-cubic form, as roll length from the base-circle tangent
        point (s = sqrt(r^2 - r_b^2)).
    :ivar roll_step_m: knot spacing of the piecewise-cubic form.
    :ivar spline_coefficients: (n_segments, 4) coefficients c0..c3 of each segment in (s - s_i), N/m^2 / m^i:
        a not-a-knot cubic spline of the potential-energy stiffness in the roll length, the form the mesh
        kernel evaluates (k(s) is smooth in s, while in r it has a square-root point at the base circle).
    :ivar spline_max_relative_error: max relative error of that form over 401 points of the range.
    """

    member: str
    base_radius_m: float
    reference_radius_m: float
    radius_min_m: float
    radius_max_m: float
    coefficients: tuple[float, float, float, float]
    max_relative_error: float
    rms_relative_error: float
    roll_start_m: float
    roll_step_m: float
    spline_coefficients: np.ndarray
    spline_max_relative_error: float

    def piecewise(self, radius_m: np.ndarray | float) -> np.ndarray:
        """Piecewise-cubic (roll-length spline) slice stiffness at the radii given (N/m per m)."""
        r = np.asarray(radius_m, dtype=np.float64)
        s = np.sqrt(np.maximum(r * r - self.base_radius_m**2, 0.0))
        n = self.spline_coefficients.shape[0]
        i = np.clip(((s - self.roll_start_m) / self.roll_step_m).astype(int), 0, n - 1)
        x = s - (self.roll_start_m + i * self.roll_step_m)
        c = self.spline_coefficients[i]
        return c[..., 0] + x * (c[..., 1] + x * (c[..., 2] + x * c[..., 3]))

    def __call__(self, radius_m: np.ndarray | float) -> np.ndarray:
        """Fitted slice stiffness (N/m per m of axial width, transverse plane) at the radii given."""
        x = np.asarray(radius_m, dtype=np.float64) - self.reference_radius_m
        a0, a1, a2, a3 = self.coefficients
        return a0 + x * (a1 + x * (a2 + x * a3))

    def coefficients_paper_units(self) -> tuple[float, float, float, float]:
        """(A0..A3) in the paper's units: N/(um mm) with X in mm."""
        a0, a1, a2, a3 = self.coefficients
        # N/m^2 -> N/(um mm) = 1e9 N/m^2; X in mm: A_i (mm) = A_i (m) * 1e-3^i
        return (a0 * 1e-9, a1 * 1e-12, a2 * 1e-15, a3 * 1e-18)


def fit_slice_stiffness(
    gear: HelicalGearPair, member: str, n_fit: int = 41, n_segments: int = 16
) -> SliceStiffnessFit:
    """Fit the slice stiffness of ``member`` over its active flank.

    Two forms: the paper's single cubic in the loading radius (least squares on n_fit Chebyshev-spaced radii;
    reported, with its error) and the piecewise cubic in the roll length that the mesh kernel evaluates.

    :param gear: the gear pair.
    :param member: ``"pinion"`` or ``"gear"``.
    :param n_fit: number of potential-energy evaluations used by the single cubic, >= 8.
    :param n_segments: segments of the piecewise-cubic form, [2, 256].
    """
    n_fit = check_int_range("n_fit", n_fit, 8, 2000)
    n_segments = check_int_range("n_segments", n_segments, 2, 256)
    geo = gear.geometry
    if member == "pinion":
        r_ref, rb = geo.reference_radius_pinion_m, geo.base_radius_pinion_m
        r_lo, r_hi = geo.start_active_radius_pinion_m, geo.tip_radius_pinion_m
    elif member == "gear":
        r_ref, rb = geo.reference_radius_gear_m, geo.base_radius_gear_m
        r_lo, r_hi = geo.start_active_radius_gear_m, geo.tip_radius_gear_m
    else:
        raise ValueError(f"member must be one of ['pinion', 'gear'], got {member!r}")
    # small margin below the start of active profile (never below the base circle)
    r_lo = max(rb * (1.0 + 1e-6), r_lo - 0.02 * (r_hi - r_lo))
    t = 0.5 * (1.0 - np.cos(np.pi * (np.arange(n_fit) + 0.5) / n_fit))
    radii = r_lo + (r_hi - r_lo) * t
    k = slice_stiffness_n_per_m2(gear, member, radii)
    scale = r_hi - r_lo
    xs = (radii - r_ref) / scale
    coeffs_scaled = np.polynomial.polynomial.polyfit(xs, k, 3)
    coeffs = tuple(float(c / scale**i) for i, c in enumerate(coeffs_scaled))
    r_chk = np.linspace(r_lo, r_hi, 201)
    k_chk = slice_stiffness_n_per_m2(gear, member, r_chk)
    x = r_chk - r_ref
    k_fit = coeffs[0] + x * (coeffs[1] + x * (coeffs[2] + x * coeffs[3]))
    rel = np.abs(k_fit - k_chk) / k_chk
    # piecewise-cubic form in the roll length, used by the mesh kernel
    s_lo = math.sqrt(r_lo * r_lo - rb * rb)
    s_hi = math.sqrt(r_hi * r_hi - rb * rb)
    knots = np.linspace(s_lo, s_hi, n_segments + 1)
    from scipy.interpolate import CubicSpline  # on use: scipy.interpolate is 0.5 s of the package's import

    spline = CubicSpline(knots, slice_stiffness_n_per_m2(gear, member, np.hypot(rb, knots)))
    coeffs_sp = np.ascontiguousarray(spline.c[::-1].T)  # (n_seg, 4), ascending powers of (s - s_i)
    s_chk = np.linspace(s_lo, s_hi, 401)
    k_sp_ref = slice_stiffness_n_per_m2(gear, member, np.hypot(rb, s_chk))
    sp_err = float(np.max(np.abs(spline(s_chk) / k_sp_ref - 1.0)))
    coeffs_sp.setflags(write=False)
    return SliceStiffnessFit(
        member=member,
        base_radius_m=rb,
        roll_start_m=s_lo,
        roll_step_m=(s_hi - s_lo) / n_segments,
        spline_coefficients=coeffs_sp,
        spline_max_relative_error=sp_err,
        reference_radius_m=r_ref,
        radius_min_m=r_lo,
        radius_max_m=r_hi,
        coefficients=coeffs,  # type: ignore[arg-type]
        max_relative_error=float(rel.max()),
        rms_relative_error=float(np.sqrt(np.mean(rel**2))),
    )
