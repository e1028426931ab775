"""The results store of the benchmark table (:mod:`.benchmark`) and the statistics of its rows.

The store (``docs/benchmark.json`` beside ``docs/benchmark.md``) keeps one entry per episode the table is made
of: cycle, policy, the policy's settings (oracle candidates, DP grid, a learned model's file hash) and draw,
with the episode's return and per-term sums, and per cycle the DP schedule itself (its ratios and the seconds
it took).  Every entry carries the physics fingerprint of the ``ecvt_gym`` package that computed it
(:func:`physics_fingerprint`: a hash of what the physics computes on a probe, not of the source, so a
refactoring that keeps the results bit for bit keeps the store); an entry of another fingerprint is ignored,
so a physics change recomputes everything and a policy added later costs only its own episodes.  The file is
rewritten atomically after each new entry (a killed run keeps what it finished).

Statistics (all 95 %, Student t):

- one policy, ``D`` paired draws: the mean of the per-draw differences ``x_d`` and ``t(D-1) s / sqrt(D)``;
- a learned policy over ``S`` training seeds x ``D`` draws (the draws shared by all seeds and policies):
  ``x_sd``, the grand mean and a conservative two-way interval ``t(min(S, D) - 1) sqrt(s_seed^2 / S +
  s_draw^2 / D)`` with ``s_seed`` the spread of the seed means and ``s_draw`` that of the draw means (each
  holds the interaction once more, so the interval is wider than the exact crossed-design one);
- a ratio to the DP-to-rule gap ``G +- H`` taken from a reference table (when the DP was not re-run): the
  delta method, ``se^2 = (se_x / G)^2 + (x se_G / G^2)^2``, with the smaller of the two degrees of freedom.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from .run_record import write_json_atomic

__all__ = [
    "STORE_FORMAT",
    "Estimate",
    "ResultStore",
    "file_hash",
    "mean_ci",
    "physics_fingerprint",
    "ratio_ci",
    "two_way_ci",
]

STORE_FORMAT = 1


#: the fingerprint's probe: steps from the start of each held-out cycle, ratio commands cycled through
PROBE_STEPS = 80
PROBE_RATIOS = (1.0, 1.8, 2.4, 0.7, 1.3)


def physics_fingerprint() -> str:
    """``<version>+<sha256 prefix>`` of what the environment computes on a probe: the first
    :data:`PROBE_STEPS` steps of each held-out US cycle from ``reset(seed=1)`` with the evaluation draws'
    gear randomisation, ratio commands cycled through :data:`PROBE_RATIOS`; every observation, reward and
    numeric ``info`` value hashed to the bit (the gear integrates in most of these steps: the teeth-driven
    mesh, the settling window, the indicators, the drivetrain and every cost term).

    A change of the physics changes it; a refactoring that keeps every result bit for bit does not (the
    source is not hashed).  A change that acts only where the probe does not reach (another cycle's speed
    range, say) is not seen: bump the package version or delete the store then.  About 0.3 s once compiled.
    """
    import ecvt_gym
    from ecvt_gym.envs import ECVTGearEnv

    from .benchmark import EVAL_RANDOMIZATION

    digest = hashlib.sha256()
    for cycle in ("udds", "hwfet", "us06"):
        env = ECVTGearEnv(cycle=cycle, action_type="ratio", gear_randomization=EVAL_RANDOMIZATION)
        obs, _ = env.reset(seed=1)
        digest.update(np.asarray(obs, dtype=np.float64).tobytes())
        for k in range(PROBE_STEPS):
            obs, reward, terminated, truncated, info = env.step(
                np.array([PROBE_RATIOS[k % len(PROBE_RATIOS)]], dtype=np.float32)
            )
            digest.update(np.asarray(obs, dtype=np.float64).tobytes())
            digest.update(float(reward).hex().encode())
            for name in sorted(info):
                value = info[name]
                if isinstance(value, (bool, int, float, np.floating, np.integer)):
                    digest.update(f"{name}={float(value).hex()}".encode())
            if terminated or truncated:
                break
        env.close()
    return f"{ecvt_gym.__version__}+{digest.hexdigest()[:16]}"


def file_hash(path: str | Path) -> str:
    """The first 16 hex digits of a file's sha256 (a learned model's identity in the store)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


class ResultStore:
    """Per-episode results keyed by ``cycle|policy|settings|draw``, valid for one physics fingerprint.

    :param path: the JSON file (read if it exists; ``None``: in memory only).
    :param physics: the fingerprint entries must carry to be used (default: this process's package).
    """

    def __init__(self, path: str | Path | None, physics: str | None = None) -> None:
        self.path = None if path is None else Path(path)
        self.physics = physics_fingerprint() if physics is None else physics
        self.entries: dict[str, dict[str, Any]] = {}
        if self.path is not None and self.path.is_file():
            data = json.loads(self.path.read_text(encoding="utf-8"))
            if data.get("format") != STORE_FORMAT:
                raise ValueError(
                    f"{str(self.path)!r}: store format {data.get('format')!r}, need {STORE_FORMAT}"
                )
            self.entries = data["entries"]

    @staticmethod
    def key(cycle: str, policy: str, settings: str, draw: int | str) -> str:
        return f"{cycle}|{policy}|{settings}|{draw}"

    def get(self, key: str) -> Any | None:
        """The stored value of ``key`` if it was computed with this physics, else ``None``."""
        entry = self.entries.get(key)
        if entry is None or entry.get("physics") != self.physics:
            return None
        return entry["value"]

    def put(self, key: str, value: Any) -> None:
        """Store ``value`` (JSON-able) under ``key`` and rewrite the file."""
        self.entries[key] = {"physics": self.physics, "value": value}
        if self.path is not None:
            write_json_atomic(
                self.path, {"format": STORE_FORMAT, "entries": dict(sorted(self.entries.items()))}
            )


class Estimate(tuple):
    """``(mean, half-width)`` of a 95 % interval, with its standard error and degrees of freedom."""

    def __new__(cls, mean: float, half: float, se: float, df: int) -> Estimate:
        obj = super().__new__(cls, (float(mean), float(half)))
        obj.se = float(se)
        obj.df = int(df)
        return obj


def _t(df: int) -> float:
    from scipy import stats

    return float(stats.t.ppf(0.975, df)) if df >= 1 else math.nan


def mean_ci(values: np.ndarray) -> Estimate:
    """Mean of ``D`` paired per-draw values and its Student-t half-width."""
    values = np.asarray(values, dtype=float)
    n = values.size
    if n < 2:
        return Estimate(values.mean(), math.nan, math.nan, 0)
    se = values.std(ddof=1) / math.sqrt(n)
    return Estimate(values.mean(), _t(n - 1) * se, se, n - 1)


def two_way_ci(values: np.ndarray) -> Estimate:
    """Grand mean of an ``(S seeds, D draws)`` array and its conservative two-way half-width (module)."""
    values = np.asarray(values, dtype=float)
    n_seeds, n_draws = values.shape
    if n_seeds < 2 or n_draws < 2:
        return (
            mean_ci(values.reshape(-1)) if values.size > 1 else Estimate(values.mean(), math.nan, math.nan, 0)
        )
    var = values.mean(axis=1).var(ddof=1) / n_seeds + values.mean(axis=0).var(ddof=1) / n_draws
    df = min(n_seeds, n_draws) - 1
    return Estimate(values.mean(), _t(df) * math.sqrt(var), math.sqrt(var), df)


def ratio_ci(x: Estimate, gap: float, gap_half: float, gap_df: int) -> Estimate:
    """``x / gap`` with the gap's own interval (``gap +- gap_half``, ``gap_df`` degrees of freedom) propagated
    by the delta method (module)."""
    if gap == 0.0 or not math.isfinite(gap):
        return Estimate(math.nan, math.nan, math.nan, 0)
    se_gap = gap_half / _t(gap_df) if gap_half > 0.0 else 0.0
    se = math.hypot(x.se / gap, x[0] * se_gap / gap**2)
    df = min(x.df, gap_df) if gap_half > 0.0 else x.df
    return Estimate(x[0] / gap, _t(df) * se, se, df)
