"""6-DOF backlash gear dynamics (MODEL.md section 5): parameters, the one front door, results, jobs.

Quick use::

    from ecvt_gym.dynamics import GearDynamics
    model = GearDynamics()
    res = model.integrate(model.static_state(100.0), speed_rpm=6000.0, torque_nm=100.0)
    res.poincare_dte_m, res.dte_rms_m

:class:`GearDynamics` is the only caller of the compiled kernels (:mod:`ecvt_gym.dynamics.kernels`):
``integrate`` (one stretch), ``job`` (a prepared stretch for :func:`run_jobs`, the batched path of the vector
environment) and ``sweep`` (points along branches with continuation, in parallel).
"""

from __future__ import annotations

from ._layout import N_STATE, STATE_NAMES
from .jobs import StretchJob, run_jobs
from .model import GearDynamics
from .parameters import DynamicParameters
from .results import MESH_STAT_NAMES, STAT_NAMES, IntegrationError, StretchResult, reduce_stats
from .settling import Settling
from .sweep_points import SweepPoints

# imported on first use (the variational kernel's module is only needed by the orbit tools)
_LAZY = {
    "SingleDofBacklash": ".single_dof",
    "tabulated_stiffness": ".stiffness_table",
    "TangentResult": ".tangent",
    "tangent_map": ".tangent",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "DynamicParameters",
    "GearDynamics",
    "IntegrationError",
    "StretchResult",
    "StretchJob",
    "Settling",
    "SweepPoints",
    "SingleDofBacklash",
    "TangentResult",
    "tangent_map",
    "tabulated_stiffness",
    "run_jobs",
    "reduce_stats",
    "STAT_NAMES",
    "MESH_STAT_NAMES",
    "N_STATE",
    "STATE_NAMES",
]
