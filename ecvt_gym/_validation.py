"""Input validation shared by every public constructor and function.

Every check raises ``ValueError`` (or ``TypeError`` for a wrong kind of object) whose message names the
parameter, the value received and the allowed range, so that a user never meets a Numba stack trace or a
silent NaN.  Kernels never validate: the Python front end does it once, before calling them.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

__all__ = [
    "check_finite",
    "check_positive",
    "check_non_negative",
    "check_range",
    "check_int_range",
    "check_choice",
    "check_instance",
    "check_finite_array",
    "check_broadcast",
]


def _as_float(name: str, value: object) -> float:
    if isinstance(value, bool):
        raise TypeError(f"{name} must be a real number, got bool {value!r}")
    if isinstance(value, (str, bytes)):  # float("1.75") would pass: numbers are not parsed from text here
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}") from None
    return out


def check_finite(name: str, value: object) -> float:
    """Return ``value`` as float; refuse NaN and infinities."""
    out = _as_float(name, value)
    if not math.isfinite(out):
        raise ValueError(f"{name} must be finite, got {out!r}")
    return out


def check_positive(name: str, value: object, unit: str = "") -> float:
    """Return ``value`` as float; it must be finite and > 0."""
    out = check_finite(name, value)
    if out <= 0.0:
        raise ValueError(f"{name} must be > 0{(' ' + unit) if unit else ''}, got {out!r}")
    return out


def check_non_negative(name: str, value: object, unit: str = "") -> float:
    """Return ``value`` as float; it must be finite and >= 0."""
    out = check_finite(name, value)
    if out < 0.0:
        raise ValueError(f"{name} must be >= 0{(' ' + unit) if unit else ''}, got {out!r}")
    return out


def check_range(
    name: str,
    value: object,
    low: float,
    high: float,
    unit: str = "",
    low_inclusive: bool = True,
    high_inclusive: bool = True,
) -> float:
    """Return ``value`` as float; it must lie in the interval given (bounds inclusive unless told)."""
    out = check_finite(name, value)
    lo_ok = out >= low if low_inclusive else out > low
    hi_ok = out <= high if high_inclusive else out < high
    if not (lo_ok and hi_ok):
        lb = "[" if low_inclusive else "("
        hb = "]" if high_inclusive else ")"
        u = f" {unit}" if unit else ""
        raise ValueError(f"{name} must be in {lb}{low:g}, {high:g}{hb}{u}, got {out!r}")
    return out


def check_int_range(name: str, value: object, low: int, high: int | None = None) -> int:
    """Return ``value`` as int; it must be an integer in [low, high] (high None: no upper bound)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, (float, np.floating)) and float(value).is_integer():
            value = int(value)
        else:
            raise TypeError(f"{name} must be an integer, got {type(value).__name__} {value!r}")
    out = int(value)
    if out < low or (high is not None and out > high):
        rng = f"[{low}, {high}]" if high is not None else f">= {low}"
        raise ValueError(f"{name} must be an integer in {rng}, got {out}")
    return out


def check_choice(name: str, value: object, choices: Iterable[object]) -> object:
    """Return ``value`` if it is one of ``choices``."""
    options = list(choices)
    if value not in options:
        raise ValueError(f"{name} must be one of {options!r}, got {value!r}")
    return value


def check_instance(name: str, value: object, kind: type) -> object:
    """Return ``value`` if it is an instance of ``kind`` (TypeError naming both types otherwise)."""
    if not isinstance(value, kind):
        raise TypeError(f"{name} must be a {kind.__name__}, got {type(value).__name__}")
    return value


def check_broadcast(**arrays: np.ndarray) -> list[np.ndarray]:
    """Broadcast the named arrays together (contiguous); refuse shapes that do not, naming them and theirs."""
    try:
        out = np.broadcast_arrays(*arrays.values())
    except ValueError:
        names = ", ".join(arrays)
        shapes = ", ".join(str(np.shape(a)) for a in arrays.values())
        raise ValueError(f"{names} must broadcast together, got shapes {shapes}") from None
    return [np.ascontiguousarray(a) for a in out]


def check_finite_array(name: str, values: object, ndim: int | None = None, min_len: int = 1) -> np.ndarray:
    """Return a contiguous float64 copy of ``values``; refuse NaN/inf, wrong rank or too few entries."""
    try:
        arr = np.array(values, dtype=np.float64, copy=True)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be an array of real numbers") from None
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-dimensional, got shape {arr.shape}")
    if arr.size < min_len:
        raise ValueError(f"{name} must have at least {min_len} entries, got {arr.size}")
    # a short array's sum through a list is finite exactly when every entry is (a NaN or an infinity makes
    # it NaN or infinite; only an overflow of finite entries takes the full test below)
    short_and_finite = arr.size <= 64 and math.isfinite(sum(arr.ravel().tolist()))
    if not short_and_finite and not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero(~np.isfinite(arr.ravel()))[0])
        raise ValueError(f"{name} must be finite everywhere; entry {bad} is {arr.ravel()[bad]!r}")
    return np.ascontiguousarray(arr)
