"""Numba kernel that evaluates a tabulated mesh stiffness k(mesh phase, |torque|, flank).

The table is built once per gear pair by :class:`ecvt_gym.gear.tvms.MeshStiffness` from the exact slice
integral; this kernel is what the RK4 right-hand side calls, so it is branch-light and allocation-free.

Table layout (the contract between the TVMS builder and every consumer):

* ``table[i, j]``: mesh stiffness along the tooth normal in N/m, at torque ``exp(ln_torque_grid[i])`` N m and
  mesh phase ``j / n_phase`` (mesh cycles, one cycle = one transverse base pitch of pinion rotation,
  ``j = 0 .. n_phase-1``, periodic), drive flank.
* ``ln_torque_grid``: strictly increasing natural logarithms of the torque magnitudes in N m.
* Torques below the first grid value use the first row, above the last the last row (documented clamps).
* The coast flank (negative transmitted load, contact on the back flank) of a symmetric tooth pair sees the
  drive-flank stiffness mirrored in phase: ``k_coast(phase) = k_drive(-phase)``.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, nogil=True, inline="always")
def torque_coordinate(ln_torque_grid, torque_abs_nm):
    """Lower table row ``i0`` and weight ``ft`` of a torque magnitude: linear in ln|T|, clamped at both ends.

    The one definition of the torque axis of the TVMS table, shared by :func:`mesh_stiffness_interp` and the
    dynamics kernels that tabulate rows per stretch.

    :param ln_torque_grid: float64 (n_torque,) increasing ln of torque magnitudes in N m.
    :param torque_abs_nm: torque magnitude in N m (>= 0; 0 reads the first row).
    :return: ``(i0, ft)``; the value is ``(1 - ft) row[i0] + ft row[i0 + 1]`` (``(0, 0.0)`` for one row).
    """
    n_torque = ln_torque_grid.shape[0]
    if n_torque == 1:
        return 0, 0.0
    lt = math.log(torque_abs_nm) if torque_abs_nm > 0.0 else ln_torque_grid[0]
    if lt <= ln_torque_grid[0]:
        return 0, 0.0
    if lt >= ln_torque_grid[n_torque - 1]:
        return n_torque - 2, 1.0
    # torque grids are short (tens of entries): a linear scan beats bisection here
    i0 = 0
    while ln_torque_grid[i0 + 1] < lt:
        i0 += 1
    return i0, (lt - ln_torque_grid[i0]) / (ln_torque_grid[i0 + 1] - ln_torque_grid[i0])


@njit(cache=True, nogil=True, inline="always")
def phase_cell(phase_cycles, n_phase, coast):
    """Table columns ``j0``, ``j1`` (periodic) and weight ``fp`` of a mesh phase: the one definition of the
    phase axis, shared by :func:`mesh_stiffness_interp` and the dynamics kernels that read both flanks.

    :param phase_cycles: mesh phase in mesh cycles (any real value; only its fractional part matters).
    :param n_phase: number of table columns.
    :param coast: True for the coast flank (phase mirrored).
    :return: ``(j0, j1, fp)``: the value is ``(1 - fp) row[j0] + fp row[j1]``.
    """
    p = -phase_cycles if coast else phase_cycles
    p = p - math.floor(p)
    xp = p * n_phase
    j0 = int(xp)
    if j0 >= n_phase:
        j0 = n_phase - 1
    fp = xp - j0
    j1 = j0 + 1
    if j1 >= n_phase:
        j1 = 0
    return j0, j1, fp


@njit(cache=True, nogil=True, inline="always")
def mesh_stiffness_interp(table, ln_torque_grid, phase_cycles, torque_abs_nm, coast):
    """Bilinear interpolation of the TVMS table: periodic-linear in phase, linear in ln|T| (clamped).

    :param table: float64 (n_torque, n_phase) stiffness in N/m along the tooth normal.
    :param ln_torque_grid: float64 (n_torque,) increasing ln of torque magnitudes in N m.
    :param phase_cycles: mesh phase in mesh cycles (any real value; only its fractional part matters).
    :param torque_abs_nm: torque magnitude in N m (>= 0).
    :param coast: True to read the coast flank (phase mirrored).
    :return: mesh stiffness in N/m.
    """
    n_torque = table.shape[0]
    j0, j1, fp = phase_cell(phase_cycles, table.shape[1], coast)
    # torque coordinate
    if n_torque == 1:
        return table[0, j0] * (1.0 - fp) + table[0, j1] * fp
    i0, ft = torque_coordinate(ln_torque_grid, torque_abs_nm)
    i1 = i0 + 1
    k00 = table[i0, j0]
    k01 = table[i0, j1]
    k10 = table[i1, j0]
    k11 = table[i1, j1]
    return (1.0 - ft) * ((1.0 - fp) * k00 + fp * k01) + ft * ((1.0 - fp) * k10 + fp * k11)
