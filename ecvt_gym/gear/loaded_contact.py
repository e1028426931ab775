"""Loaded tooth contact of a helical pair with micro-geometry and errors: LTE and mesh stiffness tables.

:class:`LoadedContact` solves, at a mesh phase and torque, the normal approach of the two rigid bodies for
which the slices of the contact lines that touch carry the mesh force (the kernel's docstring,
:mod:`ecvt_gym.gear._loaded_contact_kernel`, states the model).  From it follow the **loaded transmission
error** LTE(phase, torque), the **secant** mesh stiffness about the unloaded contact, ``F_n / (LTE - unloaded
TE)``, and the **tangent** mesh stiffness ``dF_n / dLTE``.  With zero micro-geometry these are the slice TVMS
of :class:`ecvt_gym.gear.MeshStiffness` to round-off (LTE = F_n / k_m, secant = k_m).

Tables (:class:`LoadedContactTables`) are laid out like the TVMS table (phase x ln|T| rows, the same grids)
with two more leading axes: the flank (0 drive, 1 coast, both stored at the **actual** phase, the coast one
computed in the mirrored mesh) and the mesh cycle within the period after which the errors repeat (1 without
tooth-indexed errors; z1 or z2 cycles for a pitch pattern or run-out on one member; lcm(z1, z2), the hunting
period, on both).  They are cached per (gear, micro-geometry, grid) in memory and on disk like the TVMS table
(:func:`ecvt_gym.gear._table_cache.table_cache_dir`)."""

from __future__ import annotations

import hashlib
import zipfile
from dataclasses import dataclass, fields
from functools import lru_cache

import numpy as np

from ecvt_gym._validation import check_int_range
from ecvt_gym.gear._loaded_contact_kernel import (
    OUT_LOADED_FRACTION,
    OUT_LTE,
    OUT_SECANT,
    OUT_SIZE,
    OUT_TANGENT,
    OUT_UNLOADED_TE,
    build_loaded_tables,
    loaded_contact_many,
)
from ecvt_gym.gear._table_cache import cached_table_paths, save_npz_atomically, source_digest
from ecvt_gym.gear.contact_lines import MESH_BASE_RADIUS_PINION, MESH_COS_BETA_B
from ecvt_gym.gear.geometry import HelicalGearPair
from ecvt_gym.gear.micro_geometry import MeshMicroGeometry, pack_micro_geometry
from ecvt_gym.gear.tvms import MeshStiffness, broadcast_phase_torque

__all__ = [
    "LoadedContact",
    "LoadedContactState",
    "LoadedContactTables",
    "MAX_TABLE_ENTRIES",
    "TablesTooLarge",
]

#: most (flank x cycle x torque x phase) entries of one table (each of the four quantities)
MAX_TABLE_ENTRIES = 8_000_000


class TablesTooLarge(ValueError):
    """The loaded-contact tables of an error period would exceed :data:`MAX_TABLE_ENTRIES`.

    ``n_cycles``, ``n_torque``, ``n_phase``: the span in mesh cycles and the resolution that was asked for.
    """

    def __init__(self, message: str, n_cycles: int, n_torque: int, n_phase: int) -> None:
        super().__init__(message)
        self.n_cycles = n_cycles
        self.n_torque = n_torque
        self.n_phase = n_phase


_SOURCES = (
    "loaded_contact.py",
    "_loaded_contact_kernel.py",
    "micro_geometry.py",
    "_slice_kernel.py",
    "tvms.py",
    "tooth_stiffness.py",
    "contact_lines.py",
    "geometry.py",
)
_TABLE_NAMES = ("lte_m", "unloaded_te_m", "secant_n_per_m", "tangent_n_per_m")


@dataclass(frozen=True)
class LoadedContactState:
    """Loaded contact at given phases and torques (arrays of the broadcast shape; negative torque: coast).

    :ivar lte_m: loaded transmission error along the tooth normal (m): the approach of the rigid bodies from
        the position where perfect flanks touch.
    :ivar unloaded_te_m: the approach at which the first slice touches (the unloaded, kinematic TE; m).
    :ivar secant_stiffness_n_per_m: F_n / (LTE - unloaded TE), along the tooth normal.
    :ivar tangent_stiffness_n_per_m: dF_n / dLTE at fixed phase, along the tooth normal.
    :ivar loaded_fraction: loaded share of the total contact-line length (1: full contact pattern).
    :ivar normal_force_n: F_n = |T| / (r_b1 cos beta_b) (T floored at the table's lowest torque).
    :ivar cos_base_helix: cos(beta_b), to convert the normal values to the transverse plane.
    """

    lte_m: np.ndarray
    unloaded_te_m: np.ndarray
    secant_stiffness_n_per_m: np.ndarray
    tangent_stiffness_n_per_m: np.ndarray
    loaded_fraction: np.ndarray
    normal_force_n: np.ndarray
    cos_base_helix: float

    @property
    def lte_transverse_m(self) -> np.ndarray:
        """LTE along the transverse line of action (m): the normal value over cos(beta_b)."""
        return self.lte_m / self.cos_base_helix


@dataclass(frozen=True)
class LoadedContactTables:
    """Tabulated loaded contact: ``X[flank, cycle, i, j]`` at torque ``exp(ln_torque_grid[i])`` N m and actual
    mesh phase ``cycle + j / n_phase`` (flank 0 drive, 1 coast); read-only arrays.

    :ivar lte_m: (2, n_cycles, n_torque, n_phase) loaded TE along the normal (m).
    :ivar unloaded_te_m: (2, n_cycles, n_phase) unloaded TE (m; torque-independent).
    :ivar secant_n_per_m: (2, n_cycles, n_torque, n_phase) F_n / (LTE - unloaded TE).
    :ivar tangent_n_per_m: (2, n_cycles, n_torque, n_phase) dF_n / dLTE.
    :ivar ln_torque_grid: (n_torque,) ln of the torque rows (N m), the TVMS table's grid.
    :ivar normal_force_n: (n_torque,) F_n of each row (N).
    :ivar n_phase: columns per mesh cycle.
    :ivar n_cycles: mesh cycles in the period (the cycle of actual phase phi is ``floor(phi) mod n_cycles``).
    """

    lte_m: np.ndarray
    unloaded_te_m: np.ndarray
    secant_n_per_m: np.ndarray
    tangent_n_per_m: np.ndarray
    ln_torque_grid: np.ndarray
    normal_force_n: np.ndarray
    n_phase: int
    n_cycles: int


def _cache_key(gear, micro, n_phase, n_torque, t_min, t_max, n_gauss) -> str:
    gear_fields = tuple((f.name, getattr(gear, f.name)) for f in fields(gear) if f.init)
    text = repr(
        (
            source_digest(_SOURCES),
            gear_fields,
            repr(micro),
            n_phase,
            n_torque,
            t_min.hex(),
            t_max.hex(),
            n_gauss,
        )
    )
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def _load(path, shapes):
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {name: np.ascontiguousarray(npz[name], dtype=np.float64) for name in _TABLE_NAMES}
    except (OSError, KeyError, ValueError, TypeError, EOFError, zipfile.BadZipFile):
        return None
    if any(
        arrays[name].shape != shapes[name] or not np.all(np.isfinite(arrays[name])) for name in _TABLE_NAMES
    ):
        return None
    return arrays


@lru_cache(maxsize=16)
def _cached_tables(gear, micro, n_phase, n_torque, t_min, t_max, n_gauss):
    ms = MeshStiffness(gear, n_phase, n_torque, t_min, t_max, n_gauss)
    mg, pitch1, pitch2 = pack_micro_geometry(gear, micro)
    n_cycles = micro.period_cycles(gear)
    shapes = {
        "lte_m": (2, n_cycles, n_torque, n_phase),
        "unloaded_te_m": (2, n_cycles, n_phase),
        "secant_n_per_m": (2, n_cycles, n_torque, n_phase),
        "tangent_n_per_m": (2, n_cycles, n_torque, n_phase),
    }
    key = _cache_key(gear, micro, n_phase, n_torque, t_min, t_max, n_gauss)
    path, reads = cached_table_paths(f"ltca-{key}.npz")
    arrays = None
    for candidate in reads:
        arrays = _load(candidate, shapes)
        if arrays is not None:
            break
    if arrays is None:
        out = np.empty((2, n_cycles, n_torque, n_phase, OUT_SIZE))
        build_loaded_tables(
            ms.ln_torque_grid, n_phase, n_cycles, ms.mesh_vector, ms.stiffness_vector, ms._spline, ms._gl_x,
            ms._gl_w, mg, pitch1, pitch2, out,
        )  # fmt: skip
        arrays = {
            "lte_m": np.ascontiguousarray(out[..., OUT_LTE]),
            "unloaded_te_m": np.ascontiguousarray(out[:, :, 0, :, OUT_UNLOADED_TE]),
            "secant_n_per_m": np.ascontiguousarray(out[..., OUT_SECANT]),
            "tangent_n_per_m": np.ascontiguousarray(out[..., OUT_TANGENT]),
        }
        if path is not None:
            save_npz_atomically(path, arrays)
    for arr in (*arrays.values(), mg, pitch1, pitch2):
        arr.setflags(write=False)
    p = ms.mesh_vector
    f_n = np.exp(ms.ln_torque_grid) / (p[MESH_BASE_RADIUS_PINION] * p[MESH_COS_BETA_B])
    f_n.setflags(write=False)
    tables = LoadedContactTables(
        **arrays, ln_torque_grid=ms.ln_torque_grid, normal_force_n=f_n, n_phase=n_phase, n_cycles=n_cycles
    )
    return ms, mg, pitch1, pitch2, tables


class LoadedContact:
    """Loaded tooth contact of a gear pair with flank micro-geometry and errors (slice model).

    ``lc.evaluate(phase, torque)`` solves the contact (compiled, no table); ``lc.tables`` holds the tabulated
    LTE and mesh stiffnesses over flank x cycle x torque x phase for the dynamics (built at construction,
    cached in memory and on disk like :class:`ecvt_gym.gear.MeshStiffness`).  All values are along the tooth
    normal; negative torque loads the coast flank.

    :param gear: the gear pair; ``None``: :class:`HelicalGearPair` defaults.
    :param micro_geometry: flank micro-geometry and errors; ``None``: perfect flanks (the slice TVMS).
    :param n_phase: phase samples per mesh cycle, [16, 4096].
    :param n_torque: torque samples (log spaced, the TVMS grid), [2, 256].
    :param torque_min_nm: lowest table torque and the zero-torque floor.
    :param torque_max_nm: highest table torque.
    :param n_gauss: Gauss-Legendre slices along each contact line, [2, 64]; 32 by default (the slice TVMS uses
        16: the contact edges of a modified flank need finer slices; with perfect flanks the two agree to
        5e-8).
    :param build_tables: False to skip the tables (only :meth:`evaluate` then); ``lc.tables`` is then None.
    :raises ValueError: for a micro-geometry that does not fit the pair, or tables above
        :data:`MAX_TABLE_ENTRIES` entries (lower ``n_phase`` / ``n_torque`` for a long hunting period).
    """

    def __init__(
        self,
        gear: HelicalGearPair | None = None,
        micro_geometry: MeshMicroGeometry | None = None,
        n_phase: int = 256,
        n_torque: int = 32,
        torque_min_nm: float = 1.0,
        torque_max_nm: float = 2000.0,
        n_gauss: int = 32,
        build_tables: bool = True,
    ) -> None:
        gear = HelicalGearPair() if gear is None else gear
        micro = MeshMicroGeometry() if micro_geometry is None else micro_geometry
        ms = MeshStiffness(gear, n_phase, n_torque, torque_min_nm, torque_max_nm, n_gauss)  # validates
        mg, pitch1, pitch2 = pack_micro_geometry(gear, micro)  # validates against the geometry
        n_cycles = micro.period_cycles(gear)
        entries = 2 * n_cycles * ms.ln_torque_grid.size * ms.n_phase
        self.tables: LoadedContactTables | None = None
        if build_tables:
            if entries > MAX_TABLE_ENTRIES:
                raise TablesTooLarge(
                    f"the loaded-contact tables would hold {entries} entries (2 flanks x {n_cycles} mesh "
                    f"cycles x {ms.ln_torque_grid.size} torques x {ms.n_phase} phases) > "
                    f"{MAX_TABLE_ENTRIES}; lower n_phase or n_torque, or pass build_tables=False",
                    n_cycles,
                    int(ms.ln_torque_grid.size),
                    int(ms.n_phase),
                )
            ms, mg, pitch1, pitch2, self.tables = _cached_tables(
                gear,
                micro,
                ms.n_phase,
                ms.ln_torque_grid.size,
                ms.torque_min_nm,
                ms.torque_max_nm,
                ms.n_gauss,
            )
        self.gear = gear
        self.micro_geometry = micro
        self.mesh_stiffness = ms
        self.n_cycles = n_cycles
        self._mg, self._pitch1, self._pitch2 = mg, pitch1, pitch2

    def evaluate(self, phase_cycles: np.ndarray | float, torque_nm: np.ndarray | float) -> LoadedContactState:
        """Solve the loaded contact at each (phase, torque) pair (broadcast); torque < 0: the coast flank.

        :param phase_cycles: actual mesh phase(s) in mesh cycles (the integer part selects the tooth pairs).
        :param torque_nm: pinion torque(s) in N m.
        """
        phases, torques, shape, scalar = broadcast_phase_torque(phase_cycles, torque_nm)
        if scalar:
            shape = ()
        out = np.empty((phases.size, OUT_SIZE))
        ms = self.mesh_stiffness
        loaded_contact_many(
            phases, np.abs(torques), torques < 0.0, ms.mesh_vector, ms.stiffness_vector, ms._spline, ms._gl_x,
            ms._gl_w, self._mg, self._pitch1, self._pitch2, out,
        )  # fmt: skip
        p = ms.mesh_vector
        f_n = np.maximum(np.abs(torques), ms.torque_min_nm) / (
            p[MESH_BASE_RADIUS_PINION] * p[MESH_COS_BETA_B]
        )
        return LoadedContactState(
            lte_m=out[:, OUT_LTE].reshape(shape),
            unloaded_te_m=out[:, OUT_UNLOADED_TE].reshape(shape),
            secant_stiffness_n_per_m=out[:, OUT_SECANT].reshape(shape),
            tangent_stiffness_n_per_m=out[:, OUT_TANGENT].reshape(shape),
            loaded_fraction=out[:, OUT_LOADED_FRACTION].reshape(shape),
            normal_force_n=f_n.reshape(shape),
            cos_base_helix=float(p[MESH_COS_BETA_B]),
        )

    def lte_peak_to_peak_m(self, torque_nm: float, n_phase: int = 256, transverse: bool = False) -> float:
        """Peak-to-peak LTE over the whole error period (``n_cycles`` mesh cycles) at one torque (m).

        :param torque_nm: pinion torque (N m; < 0: coast).
        :param n_phase: phase samples per mesh cycle, [8, 100000].
        :param transverse: True for the transverse line of action (normal value / cos beta_b).
        """
        n_phase = check_int_range("n_phase", n_phase, 8, 100000)
        phases = np.arange(self.n_cycles * n_phase) / n_phase
        state = self.evaluate(phases, float(torque_nm))
        lte = state.lte_transverse_m if transverse else state.lte_m
        return float(np.ptp(lte))

    def __repr__(self) -> str:
        g = self.gear
        return (
            f"LoadedContact(gear=HelicalGearPair(z={g.teeth_pinion}/{g.teeth_gear}, "
            f"beta={g.helix_angle_deg:g} deg), zero_micro_geometry={self.micro_geometry.is_zero}, "
            f"n_cycles={self.n_cycles})"
        )
