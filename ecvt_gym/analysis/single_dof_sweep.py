"""A bifurcation sweep of the single-DOF backlash oscillator over its frequency ratio Omega.

:class:`ecvt_gym.dynamics.SingleDofBacklash` runs on the 6-DOF core at the speed that gives each Omega and
at the torque of its mean load; :func:`frequency_sweep` turns the Omega grid into those speeds and sweeps
them with :func:`ecvt_gym.analysis.bifurcation_sweep` (the result's axis is the pinion speed:
``oscillator.frequency_ratio(speed)`` maps it back).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .bifurcation_result import BifurcationResult
from .sweep import bifurcation_sweep

__all__ = ["frequency_sweep"]


def frequency_sweep(
    oscillator: Any,
    frequency_ratios: Sequence[float] | np.ndarray,
    direction: str = "up",
    n_transient: int = 300,
    n_record: int = 64,
    **sweep_kwargs: Any,
) -> BifurcationResult:
    """:func:`bifurcation_sweep` of ``oscillator`` over ``frequency_ratios`` (no progress bar unless asked).

    :param oscillator: a :class:`ecvt_gym.dynamics.SingleDofBacklash`.
    :param frequency_ratios: the Omega values, in sweep order.
    :param direction: ``"up"``, ``"down"`` or ``"both"``.
    :param n_transient: discarded mesh periods per point; ``n_record``: recorded ones.
    :param sweep_kwargs: further keywords of :func:`bifurcation_sweep` (``initial_state``, ``lyapunov``, ...).
    """
    sweep_kwargs.setdefault("progress", False)
    return bifurcation_sweep(
        [oscillator.speed_rpm(w) for w in frequency_ratios],
        oscillator.torque_nm(),
        direction=direction,
        n_transient=n_transient,
        n_record=n_record,
        model=oscillator.model,
        **sweep_kwargs,
    )
