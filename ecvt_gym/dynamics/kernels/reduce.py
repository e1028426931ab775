"""The one reduction of a stretch's running sums into its physical statistics (compiled).

Row ``i`` of ``out`` receives, in the order of :data:`ecvt_gym.dynamics.results.REDUCED_NAMES`: the DTE
coordinate's mean, RMS about the mean, min and max; the contact-loss and back-contact shares; the contact
deflection's mean, RMS about the mean, min and max; the dynamic mesh force's mean, min and max; the mean
static mesh force; the dynamic factor (NaN without load); the largest Lyapunov exponent (the twin sum over
its time).
Sums are taken about the DTE at the start of the recording, so the variance loses no digits to the datum.
"""

from __future__ import annotations

import math

from numba import njit

from ..._jit import KERNEL
from .. import _layout as L

#: columns of the reduced row
N_REDUCED = 16


@njit(**KERNEL)
def reduce_statistics(stats, out):
    """Reduce every row of ``stats`` (n, N_STAT) into the same row of ``out`` (n, N_REDUCED)."""
    for i in range(stats.shape[0]):
        st = stats[i]
        n = st[L.ST_N_SAMPLES]
        mean_shift = st[L.ST_DTE_SUM] / n
        out[i, 0] = st[L.ST_DTE_SHIFT] + mean_shift
        out[i, 1] = math.sqrt(max(st[L.ST_DTE_SQSUM] / n - mean_shift * mean_shift, 0.0))
        out[i, 2] = st[L.ST_DTE_MIN]
        out[i, 3] = st[L.ST_DTE_MAX]
        out[i, 4] = st[L.ST_N_SEPARATED] / n
        out[i, 5] = st[L.ST_N_BACK] / n
        defl_mean = st[L.ST_CONTACT_DEFLECTION_SUM] / n
        out[i, 6] = defl_mean
        out[i, 7] = math.sqrt(max(st[L.ST_CONTACT_DEFLECTION_SQSUM] / n - defl_mean * defl_mean, 0.0))
        out[i, 8] = st[L.ST_CONTACT_DEFLECTION_MIN]
        out[i, 9] = st[L.ST_CONTACT_DEFLECTION_MAX]
        out[i, 10] = st[L.ST_MESH_FORCE_SUM] / n
        force_min = st[L.ST_MESH_FORCE_MIN]
        force_max = st[L.ST_MESH_FORCE_MAX]
        out[i, 11] = force_min
        out[i, 12] = force_max
        static_force = st[L.ST_STATIC_FORCE_SUM] / n
        out[i, 13] = static_force
        if static_force != 0.0:
            out[i, 14] = max(force_max / static_force, force_min / static_force)
        else:
            out[i, 14] = math.nan
        out[i, 15] = st[L.ST_LYAP_LOG_SUM] / st[L.ST_LYAP_TIME]
