"""Label a Poincare sequence as nT periodic, quasi-periodic or chaotic.

The classifier reads nothing but the sequence of section points (and, optionally, a largest Lyapunov
exponent), so it applies to the gear model and to any map with a known answer (logistic map, circle rotation,
torus maps).

Algorithm (tolerances in ``docs/motion_analysis.md``):

1. **Period.**  Each coordinate j of the points gets a tolerance

       tol_j = max(rel_tol * spread_j, noise_rel_tol * level_j, abs_tol_j)

   with ``spread_j`` the peak-to-peak range of the coordinate over the record and ``level_j`` its largest
   magnitude (or the ``scale`` given).  The period is the smallest n <= max_period with
   ``|x[k+n, j] - x[k, j]| <= tol_j`` for *every* k and j, provided the record holds at least ``min_repeats``
   full cycles of n.  Requiring every k (not most) is what keeps slow quasi-periodic drift from passing: a
   rotation by an irrational angle returns close to its start only after many steps and drifts away again.
   The ``noise_rel_tol`` floor makes a fixed point that only wobbles at rounding level read as 1T.
2. **Not periodic.**  If a Lyapunov exponent (per section period) is given, ``lambda > lyapunov_tol`` means
   chaos, ``|lambda| <= lyapunov_tol`` quasi-periodic, and ``lambda < -lyapunov_tol`` "unresolved"
   (contracting but with no period up to ``max_period``: a longer period or an unsettled transient).
   Otherwise the 0-1 test decides: ``K >= k_chaos`` chaos, else quasi-periodic.  Too short for the 0-1 test
   and no exponent: unresolved.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ecvt_gym._validation import check_finite, check_finite_array, check_int_range, check_range
from ecvt_gym.analysis.zero_one import ZERO_ONE_MIN_POINTS, zero_one_test
from ecvt_gym.dynamics.settling import (
    DEFAULT_MIN_REPEATS,
    DEFAULT_NOISE_REL_TOL,
    DEFAULT_REL_TOL,
    period_search,
    return_tolerance_into,
)

__all__ = [
    "CODE_CHAOS",
    "CODE_QUASI_PERIODIC",
    "CODE_UNRESOLVED",
    "MIN_POINTS",
    "MotionClassification",
    "classify_motion",
    "code_to_label",
    "return_tolerance",
    "aperiodic_code",
]

#: Integer codes used in arrays (sweeps): n >= 1 is nT periodic.
CODE_QUASI_PERIODIC = -1
CODE_CHAOS = -2
CODE_UNRESOLVED = 0

#: Fewest section points accepted by :func:`classify_motion`.
MIN_POINTS = 8

DEFAULT_K_CHAOS = 0.5
DEFAULT_LYAPUNOV_TOL = 0.01


def code_to_label(code: int) -> str:
    """Label of an integer motion code: ``n`` -> ``"nT"``, -1 -> ``"QP"``, -2 -> ``"chaos"``, 0 -> ``"?"``."""
    code = int(code)
    if code >= 1:
        return f"{code}T"
    return {CODE_QUASI_PERIODIC: "QP", CODE_CHAOS: "chaos"}.get(code, "?")


@dataclass(frozen=True)
class MotionClassification:
    """What :func:`classify_motion` found.

    :param kind: ``"periodic"``, ``"quasi-periodic"``, ``"chaotic"`` or ``"unresolved"``.
    :param period: n for nT periodic motion (1 .. max_period), else 0.
    :param label: ``"1T"``, ``"2T"``, ..., ``"QP"``, ``"chaos"`` or ``"?"``.
    :param code: n >= 1 periodic of period n; -1 quasi-periodic; -2 chaotic; 0 unresolved.
    :param zero_one_k: K of the 0-1 test (NaN when not computed: periodic, or too few points).
    :param lyapunov: the exponent supplied (per section period), or None.
    :param rel_tol: tolerance relative to each coordinate's spread that was used.
    :param noise_rel_tol: noise floor relative to each coordinate's level that was used.
    :param tolerance: float64 (d,) absolute tolerance per coordinate that was applied.
    :param mismatch: worst ``|x[k+n]-x[k]| / tol`` at the period found, or the smallest over all n tried
        (then > 1).
    :param max_period_tested: the largest n tried (limited by max_period and by n_points / min_repeats).
    :param n_points: number of section points.
    :param reason: one sentence on how the label was reached.
    """

    kind: str
    period: int
    label: str
    code: int
    zero_one_k: float
    lyapunov: float | None
    rel_tol: float
    noise_rel_tol: float
    tolerance: np.ndarray
    mismatch: float
    max_period_tested: int
    n_points: int
    reason: str

    @property
    def is_periodic(self) -> bool:
        """True for nT periodic motion."""
        return self.kind == "periodic"


def return_tolerance(
    points: np.ndarray,
    rel_tol: float,
    noise_rel_tol: float,
    abs_tol: np.ndarray | None,
    level: np.ndarray | None,
) -> np.ndarray:
    """Return tolerance per coordinate: ``max(rel_tol * spread, noise_rel_tol * level, abs_tol)`` (step 1).

    :param points: float64 (n, d) section points.
    :param rel_tol: share of each coordinate's peak-to-peak spread.
    :param noise_rel_tol: share of each coordinate's level (largest magnitude unless ``level`` is given).
    :param abs_tol: (d,) absolute floor, or None.
    :param level: (d,) characteristic magnitude, or None.
    :return: float64 (d,) tolerances; an exactly constant coordinate gets the smallest positive float.
    """
    out = np.empty(points.shape[1])
    none = np.empty(0)
    return_tolerance_into(
        points,
        rel_tol,
        noise_rel_tol,
        none if abs_tol is None else abs_tol,
        none if level is None else level,
        out,
    )
    return out


def aperiodic_code(
    max_n: int, lyapunov: float | None, zero_one_k: float, k_chaos: float, lyapunov_tol: float
) -> tuple[int, str]:
    """Step 2: the code and reason of a sequence with no period up to ``max_n``.

    The exponent decides when given (chaos above ``lyapunov_tol``, quasi-periodic within it, unresolved when
    contracting); else the 0-1 test's K when finite; else unresolved.
    """
    if lyapunov is not None:
        if lyapunov > lyapunov_tol:
            return (
                CODE_CHAOS,
                f"no period <= {max_n}; Lyapunov exponent {lyapunov:.3g} > {lyapunov_tol:g} per period",
            )
        if lyapunov >= -lyapunov_tol:
            return (
                CODE_QUASI_PERIODIC,
                f"no period <= {max_n}; Lyapunov exponent {lyapunov:.3g} within +-{lyapunov_tol:g}",
            )
        return (
            CODE_UNRESOLVED,
            f"no period <= {max_n} but contracting (Lyapunov {lyapunov:.3g} per period): "
            "a longer period or an unsettled transient",
        )
    if np.isfinite(zero_one_k):
        if zero_one_k >= k_chaos:
            return CODE_CHAOS, f"no period <= {max_n}; 0-1 test K = {zero_one_k:.3f} >= {k_chaos:g}"
        return CODE_QUASI_PERIODIC, f"no period <= {max_n}; 0-1 test K = {zero_one_k:.3f} < {k_chaos:g}"
    return (
        CODE_UNRESOLVED,
        f"no period <= {max_n}, too few points for the 0-1 test (needs {ZERO_ONE_MIN_POINTS}) and no "
        "Lyapunov exponent given",
    )


_KINDS = {CODE_CHAOS: "chaotic", CODE_QUASI_PERIODIC: "quasi-periodic", CODE_UNRESOLVED: "unresolved"}


def classify_motion(
    points: object,
    max_period: int = 32,
    rel_tol: float = DEFAULT_REL_TOL,
    lyapunov: float | None = None,
    *,
    noise_rel_tol: float = DEFAULT_NOISE_REL_TOL,
    abs_tol: object = None,
    scale: object = None,
    k_chaos: float = DEFAULT_K_CHAOS,
    lyapunov_tol: float = DEFAULT_LYAPUNOV_TOL,
    min_repeats: int = DEFAULT_MIN_REPEATS,
    observable: int = 0,
    n_c: int = 100,
    seed: int | None = 0,
) -> MotionClassification:
    """Classify a Poincare sequence as nT periodic, quasi-periodic, chaotic or unresolved.

    :param points: section points, shape (n,) or (n, d), n >= :data:`MIN_POINTS`, finite, in time order.
    :param max_period: largest period n looked for, in [1, 1024].
    :param rel_tol: return tolerance relative to each coordinate's peak-to-peak spread, in (0, 0.5).
    :param lyapunov: largest Lyapunov exponent in nats per section period (for the gear: lambda_per_s
        divided by the mesh frequency in Hz), or None to rely on the 0-1 test.
    :param noise_rel_tol: noise floor relative to each coordinate's level (largest magnitude or ``scale``),
        in [0, 0.01].
    :param abs_tol: optional absolute floor, scalar or (d,), in the units of the points (>= 0).
    :param scale: optional characteristic magnitude per coordinate, scalar or (d,) (> 0), replacing the
        largest magnitude as the level of the noise floor (use it for coordinates that hover around zero).
    :param k_chaos: 0-1 test threshold: K >= k_chaos reads as chaos, in (0, 1).
    :param lyapunov_tol: band |lambda| <= lyapunov_tol (per section period) read as zero, in (0, 1].
    :param min_repeats: a period n is accepted only if the record holds at least this many cycles,
        in [2, 100].
    :param observable: coordinate fed to the 0-1 test (0: the first, e.g. the DTE).
    :param n_c: number of random frequencies of the 0-1 test.
    :param seed: seed of the 0-1 test's frequencies (deterministic result for a given seed).
    :return: a :class:`MotionClassification`.
    :raises ValueError: on NaN/inf, too few points or a parameter outside its range.
    """
    arr = check_finite_array("points", points, min_len=MIN_POINTS)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise ValueError(f"points must have shape (n,) or (n, d), got {arr.shape}")
    n_points, n_dim = arr.shape
    if n_points < MIN_POINTS:
        raise ValueError(f"points must hold at least {MIN_POINTS} section points, got {n_points}")
    max_period = check_int_range("max_period", max_period, 1, 1024)
    rel_tol = check_range("rel_tol", rel_tol, 0.0, 0.5, low_inclusive=False, high_inclusive=False)
    noise_rel_tol = check_range("noise_rel_tol", noise_rel_tol, 0.0, 0.01)
    k_chaos = check_range("k_chaos", k_chaos, 0.0, 1.0, low_inclusive=False, high_inclusive=False)
    lyapunov_tol = check_range("lyapunov_tol", lyapunov_tol, 0.0, 1.0, low_inclusive=False)
    min_repeats = check_int_range("min_repeats", min_repeats, 2, 100)
    observable = check_int_range("observable", observable, 0, n_dim - 1)
    if lyapunov is not None:
        lyapunov = check_finite("lyapunov", lyapunov)

    level = None
    if scale is not None:
        level = np.broadcast_to(check_finite_array("scale", scale), (n_dim,)).copy()
        if np.any(level <= 0.0):
            raise ValueError(f"scale must be > 0 for every coordinate, got {level}")
    floor = None
    if abs_tol is not None:
        floor = np.broadcast_to(check_finite_array("abs_tol", abs_tol), (n_dim,)).copy()
        if np.any(floor < 0.0):
            raise ValueError(f"abs_tol must be >= 0 for every coordinate, got {floor}")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    tol = return_tolerance(arr, rel_tol, noise_rel_tol, floor, level)

    max_n = min(max_period, n_points // min_repeats)
    common = {
        "lyapunov": lyapunov,
        "rel_tol": rel_tol,
        "noise_rel_tol": noise_rel_tol,
        "tolerance": tol,
        "max_period_tested": max_n,
        "n_points": n_points,
    }
    period, mismatch = period_search(arr, tol, max_n)
    if period:
        return MotionClassification(
            kind="periodic",
            period=period,
            label=code_to_label(period),
            code=period,
            zero_one_k=float("nan"),
            mismatch=float(mismatch),
            reason=f"every point returns within tolerance after {period} section period(s)",
            **common,
        )
    zero_one_k = float("nan")
    if n_points >= ZERO_ONE_MIN_POINTS:
        zero_one_k = float(zero_one_test(arr[:, observable], n_c=n_c, seed=seed))
    code, reason = aperiodic_code(max_n, lyapunov, zero_one_k, k_chaos, lyapunov_tol)
    return MotionClassification(
        kind=_KINDS[code],
        period=0,
        label=code_to_label(code),
        code=code,
        zero_one_k=zero_one_k,
        mismatch=float(mismatch),
        reason=reason,
        **common,
    )
