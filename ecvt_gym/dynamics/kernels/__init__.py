"""Numba kernels of the 6-DOF backlash gear model (MODEL.md section 5), by concern.

* :mod:`.force_law`: the mesh deflection, the contact zones, the backlash force law and the equations of
  motion (the one right-hand side);
* :mod:`.stages`: the speed and torque ramps, the STE and TVMS on the RK4 half-step grid, the per-period
  values and the stage blocks the right-hand side reads;
* :mod:`.step`: the RK4 step on stage blocks and its split at a contact event;
* :mod:`.stretch`: one whole stretch in one call (step loop, statistics, Lyapunov twin);
* :mod:`.period`: the period test of a Poincare section, the section relative to the forcing's pattern and
  the settling rule (read between the chunks of a settled stretch);
* :mod:`.packing`: the torque-dependent entries of a stretch's parameter vector, the model's statics and
  mesh damping (called from :class:`ecvt_gym.dynamics.GearDynamics`, once per stretch);
* :mod:`.batch`: the ``prange`` drivers (independent stretches, sweep branches).

Only :mod:`ecvt_gym.dynamics` calls them; the layouts of their arrays are in :mod:`ecvt_gym.dynamics._layout`.
Every kernel is compiled with ``cache=True``; Numba's cache checks only the source file of the function it
compiled, not the files of the kernels it inlined, so after editing one of these modules clear the cache
(``NUMBA_CACHE_DIR``) before trusting a cached result of the others.
"""

from __future__ import annotations

from .batch import integrate_stretches, sweep_branches
from .step import hermite_crossing
from .stretch import integrate_stretch

__all__ = ["hermite_crossing", "integrate_stretch", "integrate_stretches", "sweep_branches"]
