"""The action convention of ``ECVTGear-v0``: the commanded variator ratio, normalised or physical.

``action_type="normalized"`` (default): ``Box(-1, 1, (1,), float32)`` mapped affinely onto the variator
range, ``ratio = ratio_min + (a + 1) / 2 (ratio_max - ratio_min)``; ``action_type="ratio"``: the box is
``[ratio_min, ratio_max]`` and the action is the ratio.  A finite action outside the box is clipped into it
(and counted by the environment); a missing, non-numeric, NaN or infinite action, or one of the wrong shape,
is an agent bug and raises ``ValueError``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces

from ecvt_gym._validation import check_choice

__all__ = ["ACTION_TYPES", "RatioActions"]

#: The two action conventions: a box [-1, 1] mapped onto the variator range, or the physical ratio.
ACTION_TYPES = ("normalized", "ratio")


class RatioActions:
    """Conversions between actions and variator ratios for one action convention.

    :param action_type: ``"normalized"`` or ``"ratio"``.
    :param ratio_min: smallest variator ratio.
    :param ratio_max: largest variator ratio.
    """

    def __init__(self, action_type: str, ratio_min: float, ratio_max: float) -> None:
        self.action_type = str(check_choice("action_type", action_type, ACTION_TYPES))
        self.ratio_min = float(ratio_min)
        self.ratio_max = float(ratio_max)
        if self.action_type == "normalized":
            self.space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        else:
            self.space = spaces.Box(
                np.float32(self.ratio_min), np.float32(self.ratio_max), shape=(1,), dtype=np.float32
            )
        self._low = float(self.space.low[0])
        self._high = float(self.space.high[0])

    def to_ratio(self, action: Any) -> float | np.ndarray:
        """Ratio of an action (scalars and arrays; a shape-(1,) action gives a float); no clipping."""
        # the env's own call passes a float: the same float64 arithmetic without an array
        a = action if type(action) is float else np.asarray(action, dtype=np.float64)
        if self.action_type == "ratio":
            out = a
        else:
            out = self.ratio_min + 0.5 * (a + 1.0) * (self.ratio_max - self.ratio_min)
        if type(out) is float:
            return out
        return float(out.reshape(-1)[0]) if out.size == 1 else out

    def to_action(self, ratio: Any) -> np.ndarray:
        """Action (float32, shape (1,) for a scalar) that commands ``ratio``; no clipping."""
        r = np.asarray(ratio, dtype=np.float64)
        if self.action_type == "ratio":
            a = r
        else:
            a = 2.0 * (r - self.ratio_min) / (self.ratio_max - self.ratio_min) - 1.0
        a = a.astype(np.float32)
        return a.reshape(1) if a.size == 1 else a

    def command(self, action: Any) -> tuple[float, bool]:
        """``(commanded ratio, clipped)`` of an agent's action: the action clipped into the box, as a ratio.

        :raises ValueError: a missing, non-numeric, non-finite or wrongly shaped action.
        """
        if action is None:
            raise ValueError("action must be a numeric array of shape (1,) (one commanded ratio), got None")
        if isinstance(action, np.ndarray) and action.shape == (1,) and action.dtype.kind == "f":
            value = float(action[0])  # what agents pass: the general conversion below gives the same float
        else:
            try:
                a = np.asarray(action, dtype=np.float64)
            except (TypeError, ValueError):
                raise ValueError(f"action must be a numeric array of shape (1,), got {action!r}") from None
            if a.size != 1 or a.ndim > 1:
                raise ValueError(f"action must have shape (1,) (one commanded ratio), got shape {a.shape}")
            value = float(a.reshape(-1)[0])
        if not math.isfinite(value):
            raise ValueError(
                f"action must be finite, got {value!r}: a NaN or infinite action is an agent bug, not a ratio"
            )
        clipped = value < self._low or value > self._high
        value = min(max(value, self._low), self._high)
        ratio = value if self.action_type == "ratio" else self.to_ratio(value)
        return min(max(ratio, self.ratio_min), self.ratio_max), clipped
