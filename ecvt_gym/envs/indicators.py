"""Cheap per-step indicators of the gear motion, read from one integration window (a ``StretchResult``).

These are what the environment can afford every control interval (a few tens of recorded mesh periods):

* **alternating DTE rms** ``sqrt(rms^2 - mean^2)``: the fluctuation of the DTE about its mean, which is what
  excites the housing (the mean is the static deflection plus the backlash and carries no vibration);
* **DTE peak-to-peak** over the recorded part;
* **Poincare spread**: twice the standard deviation of the once-per-mesh-period DTE samples divided by the DTE
  peak-to-peak.  A 1T-periodic motion puts every sample on one point (spread 0); nT motion puts them on n
  points; chaotic motion scatters them over the whole range.  The standard deviation of values inside an
  interval of width ``ptp`` is at most ``ptp / 2``, so the spread lies in ``[0, 1]``; below a peak-to-peak
  floor (a motion too small to resolve) it is 0;
* **aperiodicity** from :func:`ecvt_gym.analysis.classify_motion` on the Poincare DTE samples with a small
  ``max_period`` and a return tolerance of :data:`PERIOD_TOL_SHARE` of the DTE peak-to-peak: 0 for 1T,
  ``(n - 1) / max_period`` for nT, 1 for quasi-periodic, chaotic or unresolved;
* **contact-loss share** straight from the integration.

The classification of a 20-point Poincare sequence is coarse (a short window cannot separate long periods from
chaos, and the 0-1 test needs more points): it is a penalty signal, not a bifurcation study;
``ecvt-gym bifurcation`` is the tool for that.
"""

from __future__ import annotations

import math

import numpy as np

from ecvt_gym.analysis.classify import (
    DEFAULT_K_CHAOS,
    DEFAULT_LYAPUNOV_TOL,
    DEFAULT_MIN_REPEATS,
    DEFAULT_NOISE_REL_TOL,
    DEFAULT_REL_TOL,
    MIN_POINTS,
    aperiodic_code,
    classify_motion,
)
from ecvt_gym.analysis.zero_one import ZERO_ONE_MIN_POINTS
from ecvt_gym.dynamics.settling import PTP_FLOOR_M, section_period
from ecvt_gym.dynamics.settling import RETURN_TOL_SHARE as PERIOD_TOL_SHARE

__all__ = ["PTP_FLOOR_M", "PERIOD_TOL_SHARE", "poincare_spread", "std_of", "motion_code", "aperiodicity"]

# PTP_FLOOR_M: below this DTE peak-to-peak (m) the Poincare spread is reported as 0 (the motion is too small
# to resolve); PERIOD_TOL_SHARE: two Poincare samples count as the same point when they differ by less than
# this share of the DTE range.  Both are the settling rule's (ecvt_gym.dynamics.settling).


def poincare_spread(poincare_dte_m: np.ndarray, dte_ptp_m: float) -> float:
    """``2 std(Poincare DTE) / DTE peak-to-peak``, in ``[0, 1]`` (0 for 1T motion).

    :param poincare_dte_m: DTE at the Poincare section, once per recorded mesh period, m.
    :param dte_ptp_m: DTE peak-to-peak over the recorded part, m (the scale of the motion).
    """
    if poincare_dte_m.size < 2 or dte_ptp_m <= PTP_FLOOR_M:
        return 0.0
    return min(2.0 * std_of(poincare_dte_m.tolist()) / dte_ptp_m, 1.0)


def std_of(values: list[float]) -> float:
    """Population standard deviation of a few tens of floats (plain floats beat numpy's call overhead)."""
    mean = math.fsum(values) / len(values)
    return math.sqrt(math.fsum([(v - mean) ** 2 for v in values]) / len(values))


def motion_code(
    poincare_dte_m: np.ndarray, dte_ptp_m: float, max_period: int, lyapunov_per_period: float | None
) -> int:
    """Motion code of the recorded Poincare DTE samples (``n >= 1``: nT; -1 QP; -2 chaos; 0 unresolved).

    :func:`ecvt_gym.analysis.classify_motion` on the samples with a return tolerance of
    :data:`PERIOD_TOL_SHARE` of the DTE peak-to-peak, through its parts (tolerance and period search in one
    compiled call, :func:`ecvt_gym.dynamics.settling.section_period`; the aperiodic decision) without its
    input checks, which a window's finite samples do not need; a record long enough for the 0-1 test goes
    through the classifier itself.  A motion smaller than :data:`PTP_FLOOR_M` reads as 1T (nothing moves);
    fewer than the classifier's minimum number of points reads as unresolved.

    :param poincare_dte_m: DTE at the Poincare section, m.
    :param dte_ptp_m: DTE peak-to-peak over the recorded part, m.
    :param max_period: largest period looked for.
    :param lyapunov_per_period: largest Lyapunov exponent per mesh period, or None.
    """
    if dte_ptp_m <= PTP_FLOOR_M:
        return 1
    n_points = poincare_dte_m.size
    if n_points < MIN_POINTS:
        return 0
    abs_tol = PERIOD_TOL_SHARE * dte_ptp_m
    if n_points >= ZERO_ONE_MIN_POINTS:
        return int(
            classify_motion(
                poincare_dte_m, max_period=max_period, lyapunov=lyapunov_per_period, abs_tol=abs_tol
            ).code
        )
    max_n = min(int(max_period), n_points // DEFAULT_MIN_REPEATS)
    samples = np.ascontiguousarray(poincare_dte_m, dtype=np.float64)
    period = section_period(samples, abs_tol, DEFAULT_REL_TOL, DEFAULT_NOISE_REL_TOL, max_n)
    if period:
        return int(period)
    lyap = lyapunov_per_period if lyapunov_per_period is None or math.isfinite(lyapunov_per_period) else None
    code, _ = aperiodic_code(max_n, lyap, float("nan"), DEFAULT_K_CHAOS, DEFAULT_LYAPUNOV_TOL)
    return int(code)


def aperiodicity(code: int, max_period: int) -> float:
    """Map a motion code onto ``[0, 1]``: 0 for 1T, ``(n-1)/max_period`` for nT, 1 otherwise.

    :param code: ``n >= 1`` periodic with period n; ``-1`` quasi-periodic; ``-2`` chaos; ``0`` unresolved.
    :param max_period: the largest period the classifier was allowed to report.
    """
    if code >= 1:
        return min((code - 1) / max_period, 1.0)
    return 1.0
