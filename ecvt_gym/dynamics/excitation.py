"""The mesh excitation of the gear model: both flanks' stiffness, the static transmission error, the backlash.

Two sources, chosen by what :class:`ecvt_gym.dynamics.GearDynamics` is given as ``stiffness``:

* **the slice TVMS** (a :class:`ecvt_gym.gear.MeshStiffness`, a ``(table, ln_torque_grid)`` pair or a
  constant): perfect flanks, with the *imposed* sinusoidal static transmission error of
  :class:`DynamicParameters` (``ste_amplitude_m``, ``ste_phase_rad``) and the constant half backlash: the
  paper-style model, kept for comparison and for the bifurcation studies of the source paper;
* **the loaded tooth contact** (a :class:`ecvt_gym.gear.LoadedContact` with its tables): the excitation
  comes from the teeth.  Each flank's unloaded transmission error ``u_d``, ``u_c`` (micro-geometry and
  errors) sets the static transmission error and the phase-dependent half backlash,
  ``e = (u_d - u_c) / 2`` and ``b(phi) = b + (u_d + u_c) / 2`` (derivation in
  :mod:`ecvt_gym.dynamics.kernels.force_law`), and each flank's secant stiffness ``F_n / (LTE - u)`` is its
  mesh stiffness, so that the quasi-static approach at a torque is the loaded transmission error there and
  the excitation depends on the torque as the contact says.  ``ste_amplitude_m`` and ``ste_phase_rad`` do not
  act then.  Errors that repeat once per pinion or gear revolution (single pitch deviations, run-out) make
  the excitation span ``n_cycles`` mesh cycles (z_1, z_2 or the hunting period lcm(z_1, z_2)): the mesh
  phase carries the tooth index (tooth pair ``floor(phi) mod n_cycles``), so no state is added.  The
  stiffness is the mean of the secant over those cycles (the tooth-to-tooth change of a pitch error acts
  through the unloaded TE, which dominates it); the unloaded TE keeps every cycle.

The kernels read a stiffness table of both flanks (:mod:`ecvt_gym.dynamics.kernels.stages` layout) and an
excitation table of ``N_EXC_ROWS`` rows (:mod:`ecvt_gym.dynamics._layout`), held by :class:`MeshExcitation`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from .._validation import check_finite_array, check_range
from ._layout import EXC_HALF_BACKLASH, EXC_HALF_BACKLASH_RATE, EXC_STE, EXC_STE_RATE, N_EXC_ROWS

__all__ = ["MeshExcitation", "mesh_excitation"]


@dataclass(frozen=True, eq=False)
class MeshExcitation:
    """The excitation tables of one gear model (read-only arrays).

    :ivar kind: ``"sinusoid"`` (slice TVMS and the imposed STE) or ``"teeth"`` (loaded tooth contact).
    :ivar drive_table_n_per_m: (n_torque, n_phase) drive-flank mesh stiffness along the tooth normal (N/m).
    :ivar flank_table_n_per_m: (n_torque, 2 n_phase) both flanks as the kernels read them (coast mirrored).
    :ivar ln_torque_grid: (n_torque,) ln of the rows' torques (N m).
    :ivar table: (N_EXC_ROWS, n_cycles n_phase) STE, its rate, the widening of the half backlash, its rate
        (m, m per mesh cycle) over the error period; (N_EXC_ROWS, 1) zeros for the sinusoid (not read).  It
        does not depend on the model's parameters (the nominal half backlash is added where it is read).
    :ivar n_cycles: mesh cycles the table spans (0 for the sinusoid).
    """

    kind: str
    drive_table_n_per_m: np.ndarray
    flank_table_n_per_m: np.ndarray
    ln_torque_grid: np.ndarray
    table: np.ndarray
    n_cycles: int

    def ste_and_half_backlash_m(self, phase: Any, params: Any) -> tuple[Any, Any]:
        """The STE e and the half backlash b (m, along the tooth normal) at mesh phase(s) (cycles): floats
        for a float, arrays for an array."""
        p = np.asarray(phase, dtype=np.float64)
        if self.n_cycles == 0:
            e = params.ste_amplitude_m * np.sin(2.0 * math.pi * p + params.ste_phase_rad)
            b = np.full_like(e, params.half_backlash_m)
        else:
            columns, ste, widening = self._closed_rows
            x = np.mod(p / self.n_cycles, 1.0) * (columns.size - 1)
            e = np.interp(x, columns, ste)
            b = params.half_backlash_m + np.interp(x, columns, widening)
        if e.ndim == 0:
            return float(e), float(b)
        return e, b

    def stiffness_at(self, phase: Any, torque_nm: float) -> Any:
        """The loaded flank's mesh stiffness (the coast flank's for torque < 0) at mesh phase(s) (N/m): the
        table row at |T| by the kernels' torque coordinate, then periodic-linear in phase (the coast flank
        read at the mirrored phase, as the kernels do); a float for a float, an array for an array."""
        from ..gear._mesh_stiffness_kernel import torque_coordinate

        columns, closed_drive, closed_coast = self._closed_flanks
        n = columns.size - 1
        coast = torque_nm < 0.0
        table = closed_coast if coast else closed_drive
        i0, ft = torque_coordinate(self.ln_torque_grid, abs(float(torque_nm)))
        row = table[0] if table.shape[0] == 1 else (1.0 - ft) * table[i0] + ft * table[i0 + 1]
        p = np.asarray(phase, dtype=np.float64)
        x = np.mod(-p if coast else p, 1.0) * n
        value = np.interp(x, columns, row)
        return float(value) if value.ndim == 0 else value

    @cached_property
    def _closed_flanks(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Column numbers 0..n and each flank's table closed periodically (column n repeats column 0)."""
        flanks = self.flank_table_n_per_m
        n = flanks.shape[1] // 2
        return np.arange(n + 1, dtype=np.float64), _closed(flanks[:, :n]), _closed(flanks[:, n:])

    @cached_property
    def _closed_rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Column numbers 0..n and the STE and backlash-widening rows closed periodically (column n = 0)."""
        closed = _closed(self.table)
        columns = np.arange(self.table.shape[1] + 1, dtype=np.float64)
        return columns, closed[EXC_STE], closed[EXC_HALF_BACKLASH]

    def ste_bound_m(self, params: Any) -> float:
        """Largest |STE| (m)."""
        if self.n_cycles == 0:
            return float(params.ste_amplitude_m)
        return float(np.abs(self.table[EXC_STE]).max())

    def half_backlash_bound_m(self, params: Any) -> float:
        """Largest half backlash (m)."""
        if self.n_cycles == 0:
            return float(params.half_backlash_m)
        return float(params.half_backlash_m + self.table[EXC_HALF_BACKLASH].max())

    def check_backlash(self, params: Any) -> None:
        """Refuse a half backlash that the flanks' unloaded TE closes (the teeth would interfere)."""
        if self.n_cycles == 0:
            return
        least = params.half_backlash_m + float(self.table[EXC_HALF_BACKLASH].min())
        if least < 0.0:
            raise ValueError(
                f"half_backlash_m must be at least {-float(self.table[EXC_HALF_BACKLASH].min()):.6g} m with "
                f"this micro-geometry (the flanks' unloaded TE closes the backlash to {least * 1e6:.3g} um: "
                f"the teeth would interfere), got {params.half_backlash_m!r}"
            )


def _read_only(*arrays: np.ndarray) -> None:
    for a in arrays:
        a.flags.writeable = False


def _mirrored(table: np.ndarray) -> np.ndarray:
    """Columns at the mirrored phase: ``out[:, j] = table[:, (-j) mod n]`` (the coast flank's read)."""
    n = table.shape[1]
    return table[:, (-np.arange(n)) % n]


def _tvms_table(stiffness: Any) -> tuple[np.ndarray, np.ndarray]:
    """(table, ln_torque_grid) from a MeshStiffness, a (table_n_per_m, ln_torque_grid) pair or a constant."""
    if hasattr(stiffness, "table_n_per_m") and hasattr(stiffness, "ln_torque_grid"):
        table = np.asarray(stiffness.table_n_per_m, dtype=np.float64)
        grid = np.asarray(stiffness.ln_torque_grid, dtype=np.float64)
    elif isinstance(stiffness, tuple) and len(stiffness) == 2:
        table = check_finite_array("stiffness table", stiffness[0], ndim=2)
        grid = check_finite_array("stiffness ln_torque_grid", stiffness[1], ndim=1)
    elif isinstance(stiffness, (int, float, np.floating, np.integer)) and not isinstance(stiffness, bool):
        k = check_range("stiffness", stiffness, 1.0e6, 1.0e11, unit="N/m", low_inclusive=False)
        table = np.full((1, 1), k)
        grid = np.zeros(1)
    else:
        raise TypeError(
            "stiffness must be a MeshStiffness, a LoadedContact, a (table_n_per_m, ln_torque_grid) pair or a "
            f"constant mesh stiffness in N/m, got {type(stiffness).__name__}"
        )
    table = np.ascontiguousarray(table, dtype=np.float64)
    grid = np.ascontiguousarray(grid, dtype=np.float64)
    if table.ndim != 2 or table.shape[1] < 1:
        raise ValueError(f"stiffness table must be 2-D (n_torque, n_phase), got shape {table.shape}")
    if grid.shape != (table.shape[0],):
        raise ValueError(
            f"ln_torque_grid must have {table.shape[0]} entries (one per table row), got {grid.shape}"
        )
    if not np.all(np.isfinite(table)) or np.any(table <= 0.0):
        raise ValueError("stiffness table must be finite and > 0 N/m everywhere")
    if grid.size > 1 and np.any(np.diff(grid) <= 0.0):
        raise ValueError("ln_torque_grid must be strictly increasing")
    return table, grid


def _periodic_rate(values: np.ndarray, n_phase: int) -> np.ndarray:
    """d(values)/dphase (per mesh cycle) by periodic central differences on ``n_phase`` columns per cycle."""
    return (np.roll(values, -1) - np.roll(values, 1)) * (0.5 * n_phase)


def _closed(table: np.ndarray) -> np.ndarray:
    """``table`` with its first column repeated after the last (one period closed, for ``np.interp``)."""
    return np.concatenate([table, table[:, :1]], axis=1)


def mesh_excitation(stiffness: Any) -> MeshExcitation:
    """The excitation tables of a stiffness source (see the module docstring).

    :param stiffness: a :class:`ecvt_gym.gear.LoadedContact` (teeth-driven), or what the slice-TVMS model
        takes: a :class:`ecvt_gym.gear.MeshStiffness`, a ``(table_n_per_m, ln_torque_grid)`` pair or a
        constant in N/m.
    """
    lc_tables = getattr(stiffness, "tables", None) if hasattr(stiffness, "micro_geometry") else None
    if hasattr(stiffness, "micro_geometry") and lc_tables is None:
        raise ValueError(
            "a LoadedContact drives the gear model through its tables: build it with build_tables=True"
        )
    if lc_tables is None:
        table, grid = _tvms_table(stiffness)
        flank = np.ascontiguousarray(np.hstack([table, table]))
        exc = np.zeros((N_EXC_ROWS, 1))
        _read_only(flank, exc)
        return MeshExcitation("sinusoid", table, flank, grid, exc, 0)
    n_phase = int(lc_tables.n_phase)
    n_cycles = int(lc_tables.n_cycles)
    secant = np.asarray(lc_tables.secant_n_per_m, dtype=np.float64)  # (2, n_cycles, n_torque, n_phase)
    drive = np.ascontiguousarray(secant[0].mean(axis=0))
    coast = np.ascontiguousarray(secant[1].mean(axis=0))
    flank = np.ascontiguousarray(np.hstack([drive, _mirrored(coast)]))
    u = np.asarray(lc_tables.unloaded_te_m, dtype=np.float64)  # (2, n_cycles, n_phase), actual phase
    u_drive = u[0].reshape(-1)
    u_coast = u[1].reshape(-1)
    exc = np.empty((N_EXC_ROWS, n_cycles * n_phase))
    exc[EXC_STE] = 0.5 * (u_drive - u_coast)
    exc[EXC_HALF_BACKLASH] = 0.5 * (u_drive + u_coast)
    exc[EXC_STE_RATE] = _periodic_rate(exc[EXC_STE], n_phase)
    exc[EXC_HALF_BACKLASH_RATE] = _periodic_rate(exc[EXC_HALF_BACKLASH], n_phase)
    if not (np.all(np.isfinite(flank)) and np.all(flank > 0.0) and np.all(np.isfinite(exc))):
        raise ValueError(
            "the loaded-contact tables must be finite with a positive secant stiffness everywhere"
        )
    grid = np.ascontiguousarray(lc_tables.ln_torque_grid, dtype=np.float64)
    _read_only(drive, flank, grid, exc)
    return MeshExcitation("teeth", drive, flank, grid, exc, n_cycles)
