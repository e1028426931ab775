"""The torque-dependent part of a stretch's packed parameters, and the statics it reads (compiled).

A stretch's parameter vector (``P_*`` of :mod:`ecvt_gym.dynamics._layout`) is the model's fixed vector with
two entries set from the stretch's torque breakpoints:

* ``P_C_MESH``, the mesh damping ``c_m = 2 zeta_m sqrt(k_mean(|T|) m_e) / cos(beta_b)`` at the mean |torque|,
  ``k_mean`` the phase-mean of the drive-flank table, linear in ln|T| and clamped at the table's ends;
* ``P_DIVERGENCE_BOUND``, 1000 times the largest static deflection scale: the excitation's bound (largest
  half backlash plus largest STE) plus the static |DTE| at the largest |torque| on the smallest tabulated
  stiffness, plus 1 um.

:func:`static_displacements` is the one static equilibrium of the model (:meth:`GearDynamics.static_state`
and the quasi-static windows read it too): the bearings' deflections under the normal mesh force
``F_n = T / (r_bp cos beta_b)`` and the DTE.  ``statics`` holds the constants it reads (``K_*`` of
:mod:`ecvt_gym.dynamics._layout`).
"""

from __future__ import annotations

import math

from numba import njit

from ..._jit import KERNEL
from .. import _layout as L


@njit(**KERNEL)
def static_displacements(torque_nm, k_mesh, ste_m, half_backlash_m, statics):
    """``(y_p, z_p, y_g, z_g, x)`` of the static equilibrium (m) at a pinion torque (N m), mesh stiffness
    (N/m), STE (m) and half backlash (m)."""
    sb, cb = statics[L.K_SIN_BETA_B], statics[L.K_COS_BETA_B]
    f_n = torque_nm / (statics[L.K_BASE_RADIUS_P] * cb)  # normal mesh force from m_e x'' = 0
    y_p = -f_n * sb / statics[L.K_K_Y_P]
    z_p = -f_n * cb / statics[L.K_K_Z_P]
    y_g = f_n * sb / statics[L.K_K_Y_G]
    z_g = f_n * cb / statics[L.K_K_Z_G]
    delta = math.copysign(half_backlash_m, torque_nm) + f_n / k_mesh if torque_nm != 0.0 else 0.0
    return y_p, z_p, y_g, z_g, (delta + ste_m - (z_p - z_g) * cb - (y_p - y_g) * sb) / cb


@njit(**KERNEL)
def mean_mesh_stiffness(torque_nm, row_means, ln_torque_grid):
    """Phase-mean drive-flank mesh stiffness (N/m) at |torque| (N m): linear in ln|T| between the grid's rows
    (``slope (ln|T| - ln T_j) + k_j``), clamped at the ends (0 reads the first row)."""
    n = row_means.size
    if n == 1:
        return row_means[0]
    t = abs(torque_nm)
    lt = math.log(t) if t > 0.0 else ln_torque_grid[0]
    if lt <= ln_torque_grid[0]:
        return row_means[0]
    if lt >= ln_torque_grid[n - 1]:
        return row_means[n - 1]
    # torque grids are short (tens of entries): a linear scan
    j = 0
    while ln_torque_grid[j + 1] <= lt:
        j += 1
    slope = (row_means[j + 1] - row_means[j]) / (ln_torque_grid[j + 1] - ln_torque_grid[j])
    return slope * (lt - ln_torque_grid[j]) + row_means[j]


@njit(**KERNEL)
def mesh_damping(torque_nm, row_means, ln_torque_grid, statics):
    """Mesh damping along the tooth normal (N s/m) at |torque| (N m): ``2 zeta_m sqrt(k_mean m_e) / cos(b)``
    (``b`` the base helix angle)."""
    k = mean_mesh_stiffness(torque_nm, row_means, ln_torque_grid)
    return (
        2.0 * statics[L.K_MESH_DAMPING_RATIO] * math.sqrt(k * statics[L.K_MASS_E]) / statics[L.K_COS_BETA_B]
    )


@njit(**KERNEL)
def pack_parameters(fixed, mean_abs_torque_nm, max_abs_torque_nm, row_means, ln_torque_grid, statics):
    """A stretch's parameter vector: ``fixed`` (N_PARAM,) with the mesh damping at the mean |torque| and the
    divergence bound at the largest |torque| (N m) set (see the module)."""
    v = fixed.copy()
    v[L.P_C_MESH] = mesh_damping(mean_abs_torque_nm, row_means, ln_torque_grid, statics)
    x_static = static_displacements(
        max_abs_torque_nm, statics[L.K_K_MIN], 0.0, statics[L.K_HALF_BACKLASH], statics
    )[4]
    v[L.P_DIVERGENCE_BOUND] = 1.0e3 * (statics[L.K_EXCITATION_BOUND] + abs(x_static) + 1e-6)
    return v
