"""Reading the motion: Poincare sections, motion classification, the 0-1 test, spectra, sweeps and plots;
periodic orbits (shooting, Floquet), continuation, Lyapunov spectra, basins and regime maps.

``bifurcation_sweep`` and ``BifurcationResult`` (from :mod:`ecvt_gym.analysis.sweep`) and the plotting
functions (from :mod:`ecvt_gym.analysis.plots`, which imports matplotlib) load on first use, and so do the
signal helpers of :mod:`ecvt_gym.analysis.signals` (the environment imports only the classifier).
"""

from __future__ import annotations

import importlib

from ecvt_gym.analysis.classify import (
    CODE_CHAOS,
    CODE_QUASI_PERIODIC,
    CODE_UNRESOLVED,
    MotionClassification,
    classify_motion,
    code_to_label,
)
from ecvt_gym.analysis.zero_one import ZeroOneResult, zero_one_test

_LAZY = {
    "DTESpectrum": "ecvt_gym.analysis.signals",
    "PhasePortrait": "ecvt_gym.analysis.signals",
    "dominant_orders": "ecvt_gym.analysis.signals",
    "dte_spectrum": "ecvt_gym.analysis.signals",
    "phase_portrait": "ecvt_gym.analysis.signals",
    "poincare_points": "ecvt_gym.analysis.signals",
    "bifurcation_sweep": "ecvt_gym.analysis.sweep",
    "BifurcationResult": "ecvt_gym.analysis.sweep",
    "frequency_sweep": "ecvt_gym.analysis.single_dof_sweep",
    "plot_bifurcation": "ecvt_gym.analysis.plots",
    "plot_lyapunov": "ecvt_gym.analysis.plots",
    "plot_phase_portrait": "ecvt_gym.analysis.plots",
    "plot_spectrum": "ecvt_gym.analysis.plots",
    "plot_dte_trace": "ecvt_gym.analysis.plots",
    "PeriodicOrbit": "ecvt_gym.analysis.orbits",
    "find_periodic_orbit": "ecvt_gym.analysis.orbits",
    "OrbitBranch": "ecvt_gym.analysis.continuation",
    "continue_orbit": "ecvt_gym.analysis.continuation",
    "switch_branch": "ecvt_gym.analysis.continuation",
    "LyapunovSpectrum": "ecvt_gym.analysis.lyapunov_exponents",
    "lyapunov_spectrum": "ecvt_gym.analysis.lyapunov_exponents",
    "BasinResult": "ecvt_gym.analysis.basins",
    "basins_of_attraction": "ecvt_gym.analysis.basins",
    "RegimeMap": "ecvt_gym.analysis.regime_maps",
    "regime_map": "ecvt_gym.analysis.regime_maps",
    "plot_frequency_response": "ecvt_gym.analysis.orbit_plots",
}

__all__ = [
    "CODE_CHAOS",
    "CODE_QUASI_PERIODIC",
    "CODE_UNRESOLVED",
    "DTESpectrum",
    "MotionClassification",
    "PhasePortrait",
    "ZeroOneResult",
    "classify_motion",
    "code_to_label",
    "dominant_orders",
    "dte_spectrum",
    "phase_portrait",
    "poincare_points",
    "zero_one_test",
    *_LAZY,
]


def __getattr__(name: str) -> object:
    module_name = _LAZY.get(name)
    if module_name is None:
        raise AttributeError(f"module 'ecvt_gym.analysis' has no attribute {name!r}")
    value = getattr(importlib.import_module(module_name), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
