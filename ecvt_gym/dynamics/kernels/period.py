"""The compiled period test of a Poincare section (the one definition of it) and the settling decision.

A sequence of section points has period n when every point returns within its coordinate's tolerance after n
sections: ``|x[k+n, j] - x[k, j]| / tol_j <= 1`` for every k and j (:func:`period_search`, with the
tolerance of :func:`return_tolerance_into`).  :func:`ecvt_gym.analysis.classify_motion` decides its periodic
case with these two; :func:`section_period` applies them to one coordinate (the Poincare DTE).

:func:`section_settled` is the settling rule of :class:`ecvt_gym.dynamics.Settling` (its vector,
``_layout.SE_*``): the recorded section has a period and each of its sub-sequences has stopped moving.  The
settling loop of :meth:`ecvt_gym.dynamics.StretchJob.run` reads it after every chunk, on the section of
:func:`forced_section_into` (both in one call: :func:`record_settled`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .. import _layout as L

#: the return test's default tolerances (``classify_motion``'s keywords of these names): relative to each
#: coordinate's peak-to-peak spread, relative to its largest magnitude (the rounding-level noise floor),
#: and the fewest full cycles of a period that the record must hold
DEFAULT_REL_TOL = 1e-3
DEFAULT_NOISE_REL_TOL = 1e-6
DEFAULT_MIN_REPEATS = 3


@njit(cache=True, nogil=True)
def period_search(points, tol, max_n):
    """Smallest period ``n <= max_n`` of a section sequence and the mismatch that decided it.

    :param points: float64 (n_points, d) section points, finite.
    :param tol: float64 (d,) return tolerance per coordinate (> 0).
    :param max_n: largest period tried (>= 0).
    :return: ``(period, mismatch)``: the period (0 if none) and the worst ``|x[k+n]-x[k]| / tol`` at it, or,
        with no period, the smallest such worst value over every n tried (inf when none was tried).
    """
    n_points, n_dim = points.shape
    best = math.inf
    for n in range(1, max_n + 1):
        worst = 0.0
        for k in range(n_points - n):
            for j in range(n_dim):
                r = abs(points[k + n, j] - points[k, j]) / tol[j]
                if r > worst:
                    worst = r
        if worst <= 1.0:
            return n, worst
        if worst < best:
            best = worst
    return 0, best


#: the smallest positive float64: the tolerance of an exactly constant coordinate
_TINY = 2.2250738585072014e-308


@njit(cache=True, nogil=True)
def return_tolerance_into(points, rel_tol, noise_rel_tol, abs_tol, level, out):
    """``out[j] = max(rel_tol * spread_j, noise_rel_tol * level_j, abs_tol_j)`` per coordinate.

    :param points: float64 (n_points, d) section points, finite.
    :param abs_tol: float64 (d,) absolute floors, or an empty array for none.
    :param level: float64 (d,) characteristic magnitudes, or an empty array for each coordinate's largest
        magnitude.
    :param out: float64 (d,) the tolerances; an exactly constant coordinate gets the smallest positive float.
    """
    n_points, n_dim = points.shape
    for j in range(n_dim):
        lo = points[0, j]
        hi = lo
        big = abs(lo)
        for k in range(1, n_points):
            x = points[k, j]
            lo = min(lo, x)
            hi = max(hi, x)
            big = max(big, abs(x))
        lev = level[j] if level.shape[0] > 0 else big
        t = max(rel_tol * (hi - lo), noise_rel_tol * lev)
        if abs_tol.shape[0] > 0:
            t = max(t, abs_tol[j])
        out[j] = t if t > 0.0 else _TINY


@njit(cache=True, nogil=True)
def section_period(section, abs_tol, rel_tol, noise_rel_tol, max_n):
    """Smallest period ``n <= max_n`` of contiguous float64 samples of one section coordinate (0: none),
    with the return tolerance ``max(rel_tol * range, noise_rel_tol * max |x|, abs_tol)``."""
    points = section.reshape((section.shape[0], 1))
    tol = np.empty(1)
    return_tolerance_into(points, rel_tol, noise_rel_tol, np.full(1, abs_tol), np.empty(0), tol)
    period, _ = period_search(points, tol, max_n)
    return period


@njit(cache=True, nogil=True)
def worst_subsequence_std(values, period):
    """The largest population standard deviation among the ``period`` sub-sequences ``values[j::period]``."""
    n_values = values.shape[0]
    worst = 0.0
    for j in range(min(period, n_values)):
        total = 0.0
        count = 0
        for k in range(j, n_values, period):
            total += values[k]
            count += 1
        mean = total / count
        squares = 0.0
        for k in range(j, n_values, period):
            squares += (values[k] - mean) ** 2
        worst = max(worst, math.sqrt(squares / count))
    return worst


@njit(cache=True, nogil=True)
def section_settled(section, dte_ptp, settle):
    """Whether the recorded section (float64, contiguous) has settled by the rule ``settle`` (``SE_*``).

    Settled: a DTE peak-to-peak at or below ``SE_PTP_FLOOR`` (nothing moves), or a period ``n`` of at most
    ``SE_MAX_N`` with the return tolerance ``max(rel_tol range, noise_rel_tol max|x|, SE_RETURN_TOL_SHARE
    dte_ptp)`` whose ``n`` sub-sequences each spread (twice their std) over less than ``SE_SPREAD_SHARE``
    of the DTE peak-to-peak.
    """
    if dte_ptp <= settle[L.SE_PTP_FLOOR]:
        return True
    period = section_period(
        section,
        settle[L.SE_RETURN_TOL_SHARE] * dte_ptp,
        settle[L.SE_REL_TOL],
        settle[L.SE_NOISE_REL_TOL],
        int(settle[L.SE_MAX_N]),
    )
    if period < 1:
        return False
    return 2.0 * worst_subsequence_std(section, period) < settle[L.SE_SPREAD_SHARE] * dte_ptp


@njit(cache=True, nogil=True)
def forced_section_into(poincare, pattern, n_before, out):
    """``out[k] = poincare[k, S_X] - pattern[(n_before + k + 1) % len(pattern)]`` (the samples alone for an
    empty pattern): the DTE of a record's section points relative to the forcing's pattern, where the
    record started ``n_before`` mesh periods after the pattern's phase origin (the stretch's start).

    With tooth errors the forcing repeats only after ``span`` mesh periods and a locked motion moves its
    section point from tooth pair to tooth pair; removing the quasi-static DTE of each sample's tooth pair
    leaves what the period test should see.
    """
    span = pattern.shape[0]
    for k in range(poincare.shape[0]):
        x = poincare[k, L.S_X]
        if span > 0:
            x -= pattern[(n_before + k + 1) % span]
        out[k] = x
    return out


@njit(cache=True, nogil=True)
def record_settled(poincare, pattern, n_before, dte_ptp, settle, out):
    """:func:`section_settled` on the section of a record (:func:`forced_section_into` into ``out``), in one
    call: the settling loop's test after each chunk (``out`` then holds the section it read)."""
    return section_settled(forced_section_into(poincare, pattern, n_before, out), dte_ptp, settle)
