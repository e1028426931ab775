"""Torque-dependent time-varying mesh stiffness (TVMS) of a helical pair by slice theory.

Model (every stiffness along the **tooth normal** unless said otherwise; see ``docs/gear_and_tvms.md``):

1. Each tooth in the zone of action touches along a straight contact line
   (:mod:`ecvt_gym.gear.contact_lines`).  The line is cut into transverse slices of axial width dy.  A
   slice of pinion and gear tooth, loaded at the radii where the line crosses it, has the potential-energy
   stiffnesses k_1'(r_1), k_2'(r_2) of :mod:`ecvt_gym.gear.tooth_stiffness` (transverse plane, per unit axial
   width; piecewise cubics in the roll length).  Seen along the tooth normal, a transverse stiffness is
   divided by cos^2(beta_b) (the transverse force is F_n cos beta_b and the transverse deflection
   delta_n / cos beta_b).
2. Contact (Hertzian) compliance: the load-dependent line-contact approach of Weber & Banaschek (1953), the
   law used for gear teeth because it measures the approach up to the tooth centre lines, where the beam
   model of the tooth takes over (Cornell 1981):
   ``delta_c = (2 w (1 - nu^2) / (pi E)) [ln(2 d_1 / b) + ln(2 d_2 / b) - nu / (1 - nu)]`` per unit contact
   length, w the normal line load, b the Hertz half width (b^2 = 8 w R (1 - nu^2) / (pi E), R the relative
   radius of curvature in the normal section, rho_n = rho_t / cos beta_b) and d_i the depth from the contact
   point to the tooth centre line along the load (transverse depth times cos beta_b).  Its secant stiffness
   grows with the line load (locally as w^(1/bracket), about w^0.15-0.2 at working loads).  w is taken
   uniform along each pair's contact line, w_i = F_i / L_i.
3. Slice by slice, pinion, gear and contact compliances add (series); the pair stiffness is the integral of
   the slice stiffness along the line (Gauss-Legendre); pairs act in parallel.  Load sharing: every pair in
   contact has the same normal approach (rigid bodies), so F_i = k_i(F_i) delta with sum F_i = F_n; the
   fixed point is iterated to machine precision (the F^0.1 law contracts fast).  k_m = sum k_i is a secant
   stiffness: F_n = k_m delta.
4. Torque: F_n = |T_pinion| / (r_b1 cos beta_b).  Below ``torque_min_nm`` (default 1 N m, also the lowest
   table row) the stiffness at ``torque_min_nm`` is used: the Hertz law has no finite stiffness at zero
   load, and an unloaded mesh is handled by the backlash function of the dynamics, not by k_m.  Negative
   torque loads the coast flank: for a symmetric tooth pair the coast mesh is the drive mesh run backwards,
   ``k_coast(phi, |T|) = k_drive(-phi, |T|)``.

:class:`MeshStiffness` builds the phase x ln|T| table used by the RK4 kernels
(:func:`ecvt_gym.gear._mesh_stiffness_kernel.mesh_stiffness_interp`) and evaluates the exact slice integral.
"""

from __future__ import annotations

import hashlib
import math
import zipfile
from dataclasses import dataclass, fields
from functools import lru_cache
from pathlib import Path

import numpy as np
from numba import njit

from ecvt_gym._validation import check_finite_array, check_int_range, check_positive
from ecvt_gym.gear._mesh_stiffness_kernel import mesh_stiffness_interp
from ecvt_gym.gear._slice_kernel import (
    MIN_CONTACT_BRACKET,
    SLICE_BRACKET,
    SLICE_ROWS,
    SLICE_TOOTH_COMPLIANCE,
    SLICE_WEIGHT,
    SV_CONTACT_FACTOR,
    SV_LN_HALFWIDTH,
    SV_POISSON_TERM,
    SV_PSI_B_GEAR,
    SV_PSI_B_PINION,
    SV_ROLL0_GEAR,
    SV_ROLL0_PINION,
    SV_SIZE,
    SV_STEP_GEAR,
    SV_STEP_PINION,
    SV_TORQUE_MIN,
    slot_slices,
)
from ecvt_gym.gear._table_cache import cached_table_paths, save_npz_atomically, source_digest
from ecvt_gym.gear.contact_lines import (
    MESH_BASE_PITCH,
    MESH_BASE_RADIUS_PINION,
    MESH_COS_BETA_B,
    MESH_N_TEETH,
    mesh_vector,
)
from ecvt_gym.gear.geometry import HelicalGearPair
from ecvt_gym.gear.tooth_stiffness import SliceStiffnessFit, fit_slice_stiffness, gauss_legendre

__all__ = [
    "MeshStiffness",
    "TorqueRampTVMS",
    "PairState",
]

_MAX_SHARING_ITER = 60


@njit(cache=True)
def mesh_stiffness_exact(
    phase_cycles, torque_abs_nm, p, sv, spline, gl_x, gl_w, work, lengths, loads, k_pair
):
    """Exact slice integral of the mesh stiffness (N/m, tooth normal, drive flank) at one phase and torque.

    :param phase_cycles: mesh phase (mesh cycles).
    :param torque_abs_nm: pinion torque magnitude in N m (floored at ``sv[SV_TORQUE_MIN]``).
    :param p: plane-of-action vector (``MESH_*`` layout of :mod:`ecvt_gym.gear.contact_lines`).
    :param sv: stiffness vector (``SV_*`` layout).
    :param spline: float64 (2, n_segments, 4) piecewise-cubic slice stiffness of pinion (0) and gear (1) in
        the roll length (see :class:`ecvt_gym.gear.tooth_stiffness.SliceStiffnessFit`).
    :param gl_x: Gauss-Legendre nodes on [-1, 1] for the integral along a contact line.
    :param gl_w: matching weights.
    :param work: float64 (SLICE_ROWS, n_teeth, n_gauss) scratch filled by
        :func:`ecvt_gym.gear._slice_kernel.slot_slices`.
    :param lengths: out (n_teeth,): contact-line length of each tooth pair (m), 0 when out of contact.
    :param loads: out (n_teeth,): normal load of each pair (N).
    :param k_pair: out (n_teeth,): secant stiffness of each pair (N/m).
    :return: mesh stiffness k_m in N/m.
    """
    n_teeth = int(p[MESH_N_TEETH])
    n_g = gl_x.shape[0]
    cb = p[MESH_COS_BETA_B]
    rb1 = p[MESH_BASE_RADIUS_PINION]
    pbt = p[MESH_BASE_PITCH]
    c_w = sv[SV_CONTACT_FACTOR]
    torque = torque_abs_nm if torque_abs_nm > sv[SV_TORQUE_MIN] else sv[SV_TORQUE_MIN]
    f_n = torque / (rb1 * cb)
    frac = phase_cycles - math.floor(phase_cycles)
    k_tooth_sum = 0.0
    for k in range(n_teeth):
        u = (frac + k) * pbt
        loads[k] = 0.0
        lengths[k], k_pair[k] = slot_slices(u, k, p, sv, spline, gl_x, gl_w, work)
        k_tooth_sum += k_pair[k]
    if k_tooth_sum <= 0.0:
        return 0.0
    # initial load sharing by tooth stiffness, then the fixed point of uniform normal approach
    for k in range(n_teeth):
        loads[k] = f_n * k_pair[k] / k_tooth_sum
    k_m = 0.0
    for _it in range(_MAX_SHARING_ITER):
        k_m = 0.0
        for k in range(n_teeth):
            if lengths[k] <= 0.0:
                continue
            ln_w = math.log(loads[k] / lengths[k])
            kk = 0.0
            for j in range(n_g):
                bracket = work[SLICE_BRACKET, k, j] - ln_w
                if bracket < MIN_CONTACT_BRACKET:
                    bracket = MIN_CONTACT_BRACKET
                kk += work[SLICE_WEIGHT, k, j] / (work[SLICE_TOOTH_COMPLIANCE, k, j] + cb * c_w * bracket)
            k_pair[k] = kk
            k_m += kk
        delta = f_n / k_m
        change = 0.0
        for k in range(n_teeth):
            if lengths[k] <= 0.0:
                continue
            f_new = k_pair[k] * delta
            d = abs(f_new - loads[k])
            if d > change:
                change = d
            loads[k] = f_new
        if change <= 1e-13 * f_n:
            break
    return k_m


@njit(cache=True)
def _exact_many(phases, torques, coast, p, sv, spline, gl_x, gl_w, out):
    n_teeth = int(p[MESH_N_TEETH])
    work = np.empty((SLICE_ROWS, n_teeth, gl_x.shape[0]))
    lengths = np.empty(n_teeth)
    loads = np.empty(n_teeth)
    k_pair = np.empty(n_teeth)
    for i in range(phases.shape[0]):
        ph = -phases[i] if coast[i] else phases[i]
        out[i] = mesh_stiffness_exact(ph, torques[i], p, sv, spline, gl_x, gl_w, work, lengths, loads, k_pair)


@njit(cache=True)
def _build_table(ln_torque_grid, n_phase, p, sv, spline, gl_x, gl_w, table):
    """``table[i, j]``: :func:`_exact_many` at phase ``j / n_phase`` and torque ``exp(ln_torque_grid[i])``
    (drive flank), ``table`` C-contiguous (n_torque, n_phase)."""
    n = ln_torque_grid.shape[0] * n_phase
    phases = np.empty(n)
    torques = np.empty(n)
    for i in range(ln_torque_grid.shape[0]):
        torque = math.exp(ln_torque_grid[i])
        for j in range(n_phase):
            phases[i * n_phase + j] = j / n_phase
            torques[i * n_phase + j] = torque
    _exact_many(phases, torques, np.zeros(n, dtype=np.bool_), p, sv, spline, gl_x, gl_w, table.reshape(n))


@njit(cache=True)
def _interp_many(table, ln_torque_grid, phases, torques, out):
    for i in range(phases.shape[0]):
        t = torques[i]
        out[i] = mesh_stiffness_interp(table, ln_torque_grid, phases[i], abs(t), t < 0.0)


@njit(cache=True)
def _pair_state(phase, torque_abs, p, sv, spline, gl_x, gl_w, lengths, loads, k_pair):
    work = np.empty((SLICE_ROWS, int(p[MESH_N_TEETH]), gl_x.shape[0]))
    return mesh_stiffness_exact(phase, torque_abs, p, sv, spline, gl_x, gl_w, work, lengths, loads, k_pair)


def broadcast_phase_torque(
    phase_cycles: np.ndarray | float, torque_nm: np.ndarray | float
) -> tuple[np.ndarray, np.ndarray, tuple[int, ...], bool]:
    """Checked (phase, torque) pairs of a table or contact evaluation, broadcast together.

    :return: ``(phases, torques, shape, scalar)``: contiguous float64 1-D phases (mesh cycles) and torques
        (N m), the broadcast shape, and whether both inputs were scalars.
    """
    ph = check_finite_array("phase_cycles", np.atleast_1d(phase_cycles))
    tq = check_finite_array("torque_nm", np.atleast_1d(torque_nm))
    try:
        ph_b, tq_b = np.broadcast_arrays(ph, tq)
    except ValueError:
        raise ValueError(
            f"phase_cycles (shape {ph.shape}) and torque_nm (shape {tq.shape}) must broadcast together"
        ) from None
    scalar = np.ndim(phase_cycles) == 0 and np.ndim(torque_nm) == 0
    return np.ascontiguousarray(ph_b.ravel()), np.ascontiguousarray(tq_b.ravel()), ph_b.shape, scalar


def _stiffness_vector(gear: HelicalGearPair, fit1: SliceStiffnessFit, fit2: SliceStiffnessFit, t_min: float):
    geo = gear.geometry
    e, nu = gear.youngs_modulus_pa, gear.poisson_ratio
    sv = np.empty(SV_SIZE)
    sv[SV_ROLL0_PINION] = fit1.roll_start_m
    sv[SV_STEP_PINION] = fit1.roll_step_m
    sv[SV_ROLL0_GEAR] = fit2.roll_start_m
    sv[SV_STEP_GEAR] = fit2.roll_step_m
    sv[SV_CONTACT_FACTOR] = 2.0 * (1.0 - nu * nu) / (math.pi * e)
    sv[SV_LN_HALFWIDTH] = math.log(8.0 * (1.0 - nu * nu) / (math.pi * e))
    sv[SV_POISSON_TERM] = nu / (1.0 - nu)
    sv[SV_PSI_B_PINION] = geo.base_half_angle_pinion_rad
    sv[SV_PSI_B_GEAR] = geo.base_half_angle_gear_rad
    sv[SV_TORQUE_MIN] = t_min
    return sv


# ---------------------------------------------------------------- on-disk cache of the table
# the sources whose code decides the table's numbers: an edit to any of them invalidates every cached table
_SOURCES = (
    "tvms.py",
    "_slice_kernel.py",
    "tooth_stiffness.py",
    "contact_lines.py",
    "geometry.py",
    "_mesh_stiffness_kernel.py",
)
_FIT_FLOATS = (
    "base_radius_m",
    "reference_radius_m",
    "radius_min_m",
    "radius_max_m",
    "max_relative_error",
    "rms_relative_error",
    "roll_start_m",
    "roll_step_m",
    "spline_max_relative_error",
)


def _cache_key(gear: HelicalGearPair, n_phase: int, n_torque: int, t_min: float, t_max: float, n_gauss: int):
    gear_fields = tuple((f.name, getattr(gear, f.name)) for f in fields(gear) if f.init)
    text = repr(
        (
            source_digest(_SOURCES),
            gear_fields,
            n_phase,
            n_torque,
            float(t_min).hex(),
            float(t_max).hex(),
            n_gauss,
        )
    )
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def _fit_to_arrays(prefix: str, fit: SliceStiffnessFit) -> dict[str, np.ndarray]:
    out = {f"{prefix}_{name}": np.float64(getattr(fit, name)) for name in _FIT_FLOATS}
    out[f"{prefix}_coefficients"] = np.asarray(fit.coefficients, dtype=np.float64)
    out[f"{prefix}_spline_coefficients"] = np.asarray(fit.spline_coefficients, dtype=np.float64)
    return out


def _fit_from_arrays(prefix: str, member: str, data: dict[str, np.ndarray]) -> SliceStiffnessFit:
    values = {name: float(data[f"{prefix}_{name}"]) for name in _FIT_FLOATS}
    return SliceStiffnessFit(
        member=member,
        coefficients=tuple(float(c) for c in data[f"{prefix}_coefficients"]),  # type: ignore[arg-type]
        spline_coefficients=np.ascontiguousarray(data[f"{prefix}_spline_coefficients"]),
        **values,
    )


def _load_cached(path: Path, n_phase: int, n_torque: int) -> tuple | None:
    """The cached fits, grid and table, or None when missing, unreadable or of the wrong shape."""
    try:
        with np.load(path, allow_pickle=False) as npz:
            data = {k: npz[k] for k in npz.files}
        table = np.ascontiguousarray(data["table"], dtype=np.float64)
        ln_grid = np.ascontiguousarray(data["ln_grid"], dtype=np.float64)
        if table.shape != (n_torque, n_phase) or ln_grid.shape != (n_torque,):
            return None
        if not (np.all(np.isfinite(table)) and np.all(table > 0.0)):
            return None
        return (
            _fit_from_arrays("pinion", "pinion", data),
            _fit_from_arrays("gear", "gear", data),
            ln_grid,
            table,
        )
    except (OSError, KeyError, ValueError, TypeError, EOFError, zipfile.BadZipFile):  # absent/broken: rebuild
        return None


def _store_cached(path: Path, fit1: SliceStiffnessFit, fit2: SliceStiffnessFit, ln_grid, table) -> None:
    save_npz_atomically(
        path,
        {
            "table": table,
            "ln_grid": ln_grid,
            **_fit_to_arrays("pinion", fit1),
            **_fit_to_arrays("gear", fit2),
        },
    )


@lru_cache(maxsize=32)
def _cached_build(
    gear: HelicalGearPair, n_phase: int, n_torque: int, t_min: float, t_max: float, n_gauss: int
):
    path, reads = cached_table_paths(f"tvms-{_cache_key(gear, n_phase, n_torque, t_min, t_max, n_gauss)}.npz")
    cached = None
    for candidate in reads:
        cached = _load_cached(candidate, n_phase, n_torque)
        if cached is not None:
            break
    if cached is not None:
        fit1, fit2, ln_grid, table = cached
    else:
        fit1 = fit_slice_stiffness(gear, "pinion")
        fit2 = fit_slice_stiffness(gear, "gear")
        ln_grid = table = None
    p = mesh_vector(gear)
    sv = _stiffness_vector(gear, fit1, fit2, t_min)
    spline = np.ascontiguousarray(np.stack([fit1.spline_coefficients, fit2.spline_coefficients]))
    gl_x, gl_w = gauss_legendre(n_gauss)
    if table is None:
        ln_grid = np.linspace(math.log(t_min), math.log(t_max), n_torque)
        table = np.empty((n_torque, n_phase))
        _build_table(ln_grid, n_phase, p, sv, spline, gl_x, gl_w, table)
        if path is not None:
            _store_cached(path, fit1, fit2, ln_grid, table)
    for arr in (p, sv, spline, gl_x, gl_w, ln_grid, table):
        arr.setflags(write=False)
    return fit1, fit2, p, sv, spline, gl_x, gl_w, ln_grid, table


@dataclass(frozen=True)
class PairState:
    """Tooth pairs at one mesh phase and torque (exact slice integral).

    :ivar contact_length_m: (n_teeth,) contact-line length of each slot (0: not in contact).
    :ivar load_n: (n_teeth,) normal load per pair (sums to F_n).
    :ivar stiffness_n_per_m: (n_teeth,) secant stiffness per pair along the tooth normal.
    :ivar load_share: (n_teeth,) load / F_n.
    :ivar normal_force_n: F_n.
    :ivar mesh_stiffness_n_per_m: sum of the pair stiffnesses.
    """

    contact_length_m: np.ndarray
    load_n: np.ndarray
    stiffness_n_per_m: np.ndarray
    load_share: np.ndarray
    normal_force_n: float
    mesh_stiffness_n_per_m: float


@dataclass(frozen=True)
class TorqueRampTVMS:
    """TVMS along a torque that varies linearly with pinion rotation.

    :ivar pinion_angle_deg: (n,) pinion rotation from the start of the ramp.
    :ivar phase_cycles: (n,) mesh phase.
    :ivar torque_nm: (n,) pinion torque.
    :ivar stiffness_n_per_m: (n,) mesh stiffness along the tooth normal.
    """

    pinion_angle_deg: np.ndarray
    phase_cycles: np.ndarray
    torque_nm: np.ndarray
    stiffness_n_per_m: np.ndarray


class MeshStiffness:
    """Torque-dependent TVMS of a gear pair: exact slice integral and its phase x ln|T| table.

    ``ms(phase, torque)`` reads the table (bilinear: periodic-linear in phase, linear in ln|T|, clamped to the
    torque grid; the same kernel the dynamics calls); ``ms.exact(phase, torque)`` evaluates the slice
    integral.
    Stiffness is along the tooth normal (the direction of the dynamic model's k_m); multiply by
    cos^2(beta_b) for the transverse-plane value that ISO 6336's c_gamma * b describes.

    Tables are cached per (gear, grid) so that building a second ``MeshStiffness`` of the same gear is free,
    and on disk (:func:`table_cache_dir`, keyed by a hash of the gear's fields, the grid settings and the
    source of the modules that compute the table) so that a new process loads the identical table instead of
    rebuilding it; ``ECVT_GYM_CACHE_DIR=off`` disables the disk cache.

    :param gear: the gear pair; ``None``: :class:`HelicalGearPair` defaults.
    :param n_phase: phase samples per mesh cycle, [16, 4096].
    :param n_torque: torque samples (log spaced), [2, 256].
    :param torque_min_nm: lowest table torque and the zero-torque floor, (0, torque_max_nm).
    :param torque_max_nm: highest table torque.
    :param n_gauss: Gauss-Legendre points along each contact line, [2, 64].
    """

    def __init__(
        self,
        gear: HelicalGearPair | None = None,
        n_phase: int = 256,
        n_torque: int = 32,
        torque_min_nm: float = 1.0,
        torque_max_nm: float = 2000.0,
        n_gauss: int = 16,
    ) -> None:
        if gear is None:
            gear = HelicalGearPair()
        if not isinstance(gear, HelicalGearPair):
            raise TypeError(f"gear must be a HelicalGearPair or None, got {type(gear).__name__}")
        n_phase = check_int_range("n_phase", n_phase, 16, 4096)
        n_torque = check_int_range("n_torque", n_torque, 2, 256)
        t_min = check_positive("torque_min_nm", torque_min_nm, "N m")
        t_max = check_positive("torque_max_nm", torque_max_nm, "N m")
        if t_max <= t_min:
            raise ValueError(f"torque_max_nm must be > torque_min_nm = {t_min:g} N m, got {t_max:g}")
        n_gauss = check_int_range("n_gauss", n_gauss, 2, 64)
        self.gear = gear
        (
            self.fit_pinion,
            self.fit_gear,
            self._mesh,
            self._sv,
            self._spline,
            self._gl_x,
            self._gl_w,
            self.ln_torque_grid,
            self.table_n_per_m,
        ) = _cached_build(gear, n_phase, n_torque, t_min, t_max, n_gauss)
        self.n_phase = n_phase
        self.torque_min_nm = t_min
        self.torque_max_nm = t_max
        self.n_gauss = n_gauss

    # ------------------------------------------------------------------ grids
    @property
    def torque_grid_nm(self) -> np.ndarray:
        """Torque magnitudes of the table rows (N m)."""
        return np.exp(self.ln_torque_grid)

    @property
    def phase_grid_cycles(self) -> np.ndarray:
        """Mesh phases of the table columns (mesh cycles)."""
        return np.arange(self.n_phase) / self.n_phase

    @property
    def mesh_vector(self) -> np.ndarray:
        """Plane-of-action vector handed to the kernels (read-only)."""
        return self._mesh

    @property
    def stiffness_vector(self) -> np.ndarray:
        """Slice-fit and contact-law vector handed to the kernels (read-only)."""
        return self._sv

    # ------------------------------------------------------------------ evaluation
    def __call__(self, phase_cycles: np.ndarray | float, torque_nm: np.ndarray | float) -> np.ndarray | float:
        """Mesh stiffness from the table (N/m, tooth normal); negative torque reads the coast flank.

        :param phase_cycles: mesh phase(s) in mesh cycles.
        :param torque_nm: pinion torque(s) in N m (broadcast against the phases), ``|torque|`` at most
            ``torque_max_nm`` (the table's top; below ``torque_min_nm`` the table holds its lowest row, the
            zero-torque floor).
        :raises ValueError: a torque beyond the table (use :meth:`exact`, or a table with a larger
            ``torque_max_nm``).
        """
        ph, tq, shape, scalar = broadcast_phase_torque(phase_cycles, torque_nm)
        self._check_in_table(tq)
        out = np.empty(ph.size)
        _interp_many(self.table_n_per_m, self.ln_torque_grid, ph, tq, out)
        return float(out[0]) if scalar else out.reshape(shape)

    def _check_in_table(self, torque_nm: np.ndarray) -> None:
        worst = float(np.max(np.abs(torque_nm))) if torque_nm.size else 0.0
        if worst > self.torque_max_nm * (1.0 + 1e-12):
            raise ValueError(
                f"torque_nm must be within +-{self.torque_max_nm:g} N m (torque_max_nm, the range this model "
                f"was built for), got {worst:g}; build MeshStiffness(..., torque_max_nm=...) larger"
            )

    def exact(self, phase_cycles: np.ndarray | float, torque_nm: np.ndarray | float) -> np.ndarray | float:
        """Mesh stiffness by the slice integral, no table (N/m, tooth normal); torque < 0: coast flank.

        ``|torque|`` at most ``torque_max_nm``, the range the model was built for (ValueError beyond).
        """
        ph, tq, shape, scalar = broadcast_phase_torque(phase_cycles, torque_nm)
        self._check_in_table(tq)
        out = np.empty(ph.size)
        _exact_many(ph, np.abs(tq), tq < 0.0, self._mesh, self._sv, self._spline, self._gl_x, self._gl_w, out)
        return float(out[0]) if scalar else out.reshape(shape)

    def mean_n_per_m(self, torque_nm: float, n_phase: int = 512) -> float:
        """Mean of the exact mesh stiffness over one mesh cycle (N/m, tooth normal)."""
        n_phase = check_int_range("n_phase", n_phase, 8, 100000)
        phases = np.arange(n_phase) / n_phase
        return float(np.mean(self.exact(phases, np.full(n_phase, float(torque_nm)))))

    def pair_state(self, phase_cycles: float, torque_nm: float) -> PairState:
        """Contact lengths, load sharing and stiffness of every tooth pair at one phase and torque."""
        ph, tq, _, _ = broadcast_phase_torque(phase_cycles, torque_nm)
        if ph.size != 1:
            raise ValueError("pair_state takes one phase and one torque")
        phase = -ph[0] if tq[0] < 0.0 else ph[0]
        n = int(self._mesh[MESH_N_TEETH])
        lengths, loads, k_pair = np.zeros(n), np.zeros(n), np.zeros(n)
        k_m = _pair_state(
            phase,
            abs(tq[0]),
            self._mesh,
            self._sv,
            self._spline,
            self._gl_x,
            self._gl_w,
            lengths,
            loads,
            k_pair,
        )
        t_eff = max(abs(float(tq[0])), self.torque_min_nm)
        f_n = t_eff / (self._mesh[MESH_BASE_RADIUS_PINION] * self._mesh[MESH_COS_BETA_B])
        return PairState(lengths, loads, k_pair, loads / f_n, float(f_n), float(k_m))

    def ramp(
        self,
        torque_start_nm: float,
        torque_end_nm: float,
        pinion_revolutions: float = 1.0,
        n_points: int = 2048,
        phase0_cycles: float = 0.0,
        exact: bool = True,
    ) -> TorqueRampTVMS:
        """TVMS while the torque changes linearly from ``torque_start_nm`` to ``torque_end_nm`` over
        ``pinion_revolutions`` of pinion rotation (the paper's 10 -> 190 and 190 -> 10 N m cases).

        :param torque_start_nm: torque at the start (N m).
        :param torque_end_nm: torque at the end (N m).
        :param pinion_revolutions: rotation span of the ramp (> 0).
        :param n_points: samples along it (>= 2).
        :param phase0_cycles: mesh phase at the start.
        :param exact: True: slice integral; False: table.
        """
        t0 = check_finite_array("torque_start_nm", [torque_start_nm])[0]
        t1 = check_finite_array("torque_end_nm", [torque_end_nm])[0]
        revs = check_positive("pinion_revolutions", pinion_revolutions)
        n_points = check_int_range("n_points", n_points, 2, 10_000_000)
        angle = np.linspace(0.0, 360.0 * revs, n_points)
        phase = phase0_cycles + angle / 360.0 * self.gear.teeth_pinion
        torque = t0 + (t1 - t0) * angle / angle[-1]
        k = self.exact(phase, torque) if exact else self(phase, torque)
        return TorqueRampTVMS(angle, phase, torque, np.asarray(k))

    def table_error(self, n_check: int = 2000, seed: int = 0) -> float:
        """Max relative error of the table against the exact integral at random off-grid points inside it."""
        n_check = check_int_range("n_check", n_check, 1, 10_000_000)
        rng = np.random.default_rng(seed)
        phases = rng.random(n_check)
        torques = np.exp(rng.uniform(self.ln_torque_grid[0], self.ln_torque_grid[-1], n_check))
        k_tab = self(phases, torques)
        k_ex = self.exact(phases, torques)
        return float(np.max(np.abs(k_tab - k_ex) / k_ex))

    def __repr__(self) -> str:
        return (
            f"MeshStiffness(gear=HelicalGearPair(z={self.gear.teeth_pinion}/{self.gear.teeth_gear}, "
            f"beta={self.gear.helix_angle_deg:g} deg), n_phase={self.n_phase}, "
            f"n_torque={self.ln_torque_grid.size}, "
            f"torque={self.torque_min_nm:g}..{self.torque_max_nm:g} N m)"
        )
