"""Settling: a stretch integrated on at its end point until its Poincare section has converged to a period.

A stretch that ramps into an operating point records, after a short transient, motion that may still drift
toward its attractor.  With a :class:`Settling` rule, :meth:`GearDynamics.job` prepares a stretch that, once
integrated, goes on in chunks of ``n_periods`` mesh periods at the end point's constant speed and torque
(state, phase and time carried) while the recorded section has not settled, until the stretch would exceed
``max_periods``; the outputs are those of the last chunk, and :attr:`StretchJob.n_settling_chunks` says
how many ran.  :meth:`StretchJob.run` runs the chunks, each one call of the compiled stretch kernel with the
arguments :meth:`GearDynamics.continue_job` would give it, the test between them compiled too.  The loop
stays in Python because a compiled caller would compile the stretch kernel again as its callee (about 9 s
more of first compilation) for no speed measurable in an env step.

The section is settled when the DTE peak-to-peak is at most ``ptp_floor_m`` (nothing moves), or when the
Poincare DTE samples have a period ``n <= max_period`` (each returns after ``n`` sections within
``max(rel_tol range, noise_rel_tol max|x|, return_tol_share ptp)``, the record holding ``min_repeats``
cycles: the test of :func:`ecvt_gym.analysis.classify_motion`) and each of the ``n`` sub-sequences spreads
(twice its std) over less than ``spread_share`` of the DTE peak-to-peak: a period found within tolerance is
not enough, since a transient that still drifts passes the period test period by period.  With tooth errors
(``GearDynamics.excitation_span > 1``) the samples are read relative to the quasi-static DTE of each
sample's tooth pair (:attr:`StretchJob.section_pattern`).

The period test itself (compiled, called from Python or from kernels) is defined once here and read by the
motion classifier too: :func:`period_search` with the tolerances of :func:`return_tolerance_into` (the
defaults ``DEFAULT_*``), :func:`section_period` on one coordinate, :func:`worst_subsequence_std` the largest
spread of its sub-sequences.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ecvt_gym._validation import check_finite_array, check_int_range, check_range

from . import _layout as L
from .kernels.period import (
    DEFAULT_MIN_REPEATS,
    DEFAULT_NOISE_REL_TOL,
    DEFAULT_REL_TOL,
    period_search,
    return_tolerance_into,
    section_period,
    section_settled,
    worst_subsequence_std,
)

__all__ = [
    "Settling",
    "PTP_FLOOR_M",
    "RETURN_TOL_SHARE",
    "SPREAD_SHARE",
    "MAX_SETTLING_PERIOD",
    "DEFAULT_REL_TOL",
    "DEFAULT_NOISE_REL_TOL",
    "DEFAULT_MIN_REPEATS",
    "period_search",
    "return_tolerance_into",
    "section_period",
    "worst_subsequence_std",
]

#: Below this DTE peak-to-peak (m) nothing moves: the section counts as settled (and spreads over 0).
PTP_FLOOR_M = 1e-9
#: Two Poincare samples count as the same point when they differ by less than this share of the DTE range.
RETURN_TOL_SHARE = 0.02
#: Settled: every sub-sequence of the period spreads over less than this share of the DTE peak-to-peak.
SPREAD_SHARE = 0.01
#: Largest period a settling rule looks for.
MAX_SETTLING_PERIOD = 64


@dataclass(frozen=True)
class Settling:
    """The settling rule of a stretch (see the module).

    :param max_periods: the stretch's largest length in mesh periods, transient and chunks included
        (0 .. 1e7; at or below the stretch's own ``n_transient + n_periods``: no chunk).
    :param max_period: largest period looked for (1 .. 64).
    :param return_tol_share: absolute return tolerance as a share of the DTE peak-to-peak, [0, 0.5].
    :param spread_share: largest spread of a settled sub-sequence, as a share of the peak-to-peak, (0, 1].
    :param ptp_floor_m: DTE peak-to-peak (m) at or below which the section is settled, [0, 1e-3].
    :param rel_tol: return tolerance relative to the section's range, (0, 0.5).
    :param noise_rel_tol: return tolerance relative to the section's largest magnitude, [0, 0.01].
    :param min_repeats: fewest full cycles of a period in a record, 2 .. 100.
    """

    max_periods: int
    max_period: int = 3
    return_tol_share: float = RETURN_TOL_SHARE
    spread_share: float = SPREAD_SHARE
    ptp_floor_m: float = PTP_FLOOR_M
    rel_tol: float = DEFAULT_REL_TOL
    noise_rel_tol: float = DEFAULT_NOISE_REL_TOL
    min_repeats: int = DEFAULT_MIN_REPEATS

    def __post_init__(self) -> None:
        checked = {
            "max_periods": check_int_range("max_periods", self.max_periods, 0, 10_000_000),
            "max_period": check_int_range("max_period", self.max_period, 1, MAX_SETTLING_PERIOD),
            "return_tol_share": check_range("return_tol_share", self.return_tol_share, 0.0, 0.5),
            "spread_share": check_range("spread_share", self.spread_share, 0.0, 1.0, low_inclusive=False),
            "ptp_floor_m": check_range("ptp_floor_m", self.ptp_floor_m, 0.0, 1e-3, unit="m"),
            "rel_tol": check_range(
                "rel_tol", self.rel_tol, 0.0, 0.5, low_inclusive=False, high_inclusive=False
            ),
            "noise_rel_tol": check_range("noise_rel_tol", self.noise_rel_tol, 0.0, 0.01),
            "min_repeats": check_int_range("min_repeats", self.min_repeats, 2, 100),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)
        # the compiled test's vector but the two entries that depend on the stretch (chunks, largest period)
        v = np.zeros(L.N_SETTLE)
        indices = [L.SE_PTP_FLOOR, L.SE_RETURN_TOL_SHARE, L.SE_REL_TOL, L.SE_NOISE_REL_TOL, L.SE_SPREAD_SHARE]
        v[indices] = [
            self.ptp_floor_m,
            self.return_tol_share,
            self.rel_tol,
            self.noise_rel_tol,
            self.spread_share,
        ]
        object.__setattr__(self, "_base_vector", v)

    def chunks_for(self, n_transient: int, n_periods: int) -> int:
        """Settling chunks of ``n_periods`` allowed after a stretch of ``n_transient + n_periods``."""
        return max(0, (self.max_periods - n_transient - n_periods) // n_periods)

    def vector(self, n_transient: int, n_periods: int) -> np.ndarray:
        """The compiled test's float64 (N_SETTLE,) rule for a stretch of ``n_transient + n_periods``
        periods (a new array each call: a job owns its arrays)."""
        v = self._base_vector.copy()
        v[L.SE_MAX_CHUNKS] = self.chunks_for(n_transient, n_periods)
        v[L.SE_MAX_N] = min(self.max_period, n_periods // self.min_repeats)
        return v

    def settled(self, section_dte_m: np.ndarray, dte_ptp_m: float) -> bool:
        """Whether a recorded section has settled by this rule (the test :meth:`StretchJob.run` applies
        between chunks).

        :param section_dte_m: the Poincare DTE samples of one record, in time order (m), at least 2.
        :param dte_ptp_m: the DTE peak-to-peak over the record (m, >= 0): the scale of the motion.
        """
        section = check_finite_array("section_dte_m", section_dte_m, ndim=1, min_len=2)  # contiguous float64
        ptp = check_range("dte_ptp_m", dte_ptp_m, 0.0, math.inf, unit="m", high_inclusive=False)
        return bool(section_settled(section, ptp, self.vector(0, section.size)))
