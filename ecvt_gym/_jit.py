"""The Numba compile options of the dynamics, drivetrain and window kernels, in one place.

``KERNEL``: a kernel called from Python: cached on disk, the GIL released, and ``error_model="numpy"``: a
division by zero gives inf or nan, which the kernels report by their status codes or the Python front ends
refuse (every input is validated before a kernel runs), instead of an exception branch per division.

``HELPER``: a kernel called only from other kernels, its arguments the work arrays of the stretch loop: the
same, without the CPython and C-callable wrappers that Numba otherwise builds for every compiled function
(about half of a small helper's compile time on a first run).  A HELPER has no entry point from Python:
called from Python it would crash the interpreter, so only such internals are HELPERs (a test checks that
no Python code calls one); the force law and everything else a user may call keeps ``KERNEL``.
"""

from __future__ import annotations

KERNEL = {"cache": True, "nogil": True, "error_model": "numpy"}
HELPER = {**KERNEL, "no_cpython_wrapper": True, "no_cfunc_wrapper": True}
