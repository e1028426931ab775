"""Integration jobs: a prepared stretch (:class:`StretchJob`) and several run at once (:func:`run_jobs`).

:meth:`GearDynamics.job` validates a stretch's inputs, packs the parameters and allocates the outputs once;
the job then runs the compiled stretch kernel alone (:meth:`StretchJob.run`) or batched with other jobs
(:func:`run_jobs`: one compiled call that spreads the jobs over the cores with Numba ``prange``; the threads
spin briefly between calls, so a vector environment pays no thread wake-up per step), then, under a
:class:`Settling` rule, its settling chunks: one compiled call each, the rule's compiled test between them.
Each job writes only into its own arrays, so a batch gives the results of the jobs run one after the other,
whatever the thread count.  :meth:`StretchJob.result` reduces the outputs into a :class:`StretchResult` or
raises the job's :class:`IntegrationError`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ._compile_notice import announce_compile
from ._layout import S_X, SE_MAX_CHUNKS, ST_DTE_MAX, ST_DTE_MIN, ST_FINAL_PHASE, ST_FINAL_TIME, STATUS_OK
from .kernels import integrate_stretch, integrate_stretches
from .kernels.period import forced_section_into, record_settled
from .results import IntegrationError, StretchResult, reduce_stats

__all__ = ["StretchJob", "run_jobs"]

#: what the first compilation of the stretch kernel takes, as measured (benchmarks/bench_startup.py: the
#: first integrated env step on an empty cache, 15-17 s of CPU in all on the 2-core machine at load below
#: 1, more with a busy neighbour on the host; most of it this kernel's compile, after this notice)
STRETCH_COMPILE_TIME = "about 15 s"
#: the parallel drivers compile the prange loop and the stretch kernel (with the Lyapunov twin for a
#: Lyapunov sweep): the figure measured before the stretch kernel's compile was cut, not re-measured
PARALLEL_COMPILE_TIME = "about 45 s"


@dataclass(eq=False)
class StretchJob:
    """One stretch of the gear model, ready to integrate (made by :meth:`GearDynamics.job`).

    Inputs (SI units, mesh phase in cycles): ``state`` (N_STATE,), the start state, overwritten with the
    final state; ``phase0``, ``time0_s``; ``n_transient`` discarded and ``n_record`` recorded mesh periods;
    ``steps_per_period`` RK4 steps per mesh period; ``params`` the packed parameter vector (``P_*``);
    ``stiffness_table`` (n_torque, 2 n_phase) both flanks' mesh stiffness (N/m; the layout of
    :mod:`ecvt_gym.dynamics.kernels.stages`), ``ln_torque_grid`` (n_torque,) its torque rows; ``excitation``
    (N_EXC_ROWS, n) the teeth-driven STE and half backlash (not read with the sinusoidal STE);
    ``speed_bp_rpm`` and ``torque_bp_nm`` the breakpoints of pinion speed and torque spread uniformly in
    phase over the stretch; ``trajectory_every`` (0: no trajectory); ``lyapunov``; ``lyapunov_d0`` the twin
    distance.  Settling (:mod:`ecvt_gym.dynamics.settling`): ``settle`` (N_SETTLE,) the rule's vector
    (``SE_*``; no chunk when its ``SE_MAX_CHUNKS`` is 0), ``end_params`` the chunks' packed parameters (at
    the last torque breakpoint; the chunks run at the last speed and torque breakpoints),
    ``section_pattern`` (span,) the forcing's quasi-static section DTE per tooth pair, from the start phase
    on (m; empty with identical teeth).  Outputs: ``poincare`` (n_record, N_STATE), ``trajectory`` and
    ``trajectory_time_s``, ``stats`` (N_STAT,) of the last record; ``n_settling_chunks`` the chunks run;
    ``status`` is None until the job ran, then the kernel's ``STATUS_*`` code.
    ``failure_hint(job)`` makes the text saying what to change when the integration fails (the
    :class:`IntegrationError` hint, from the job's own inputs; called only then).
    """

    state: np.ndarray
    phase0: float
    time0_s: float
    n_transient: int
    n_record: int
    steps_per_period: int
    params: np.ndarray
    stiffness_table: np.ndarray
    ln_torque_grid: np.ndarray
    excitation: np.ndarray
    speed_bp_rpm: np.ndarray
    torque_bp_nm: np.ndarray
    trajectory_every: int
    lyapunov: bool
    lyapunov_d0: float
    poincare: np.ndarray
    trajectory: np.ndarray
    trajectory_time_s: np.ndarray
    stats: np.ndarray
    settle: np.ndarray
    end_params: np.ndarray
    section_pattern: np.ndarray
    failure_hint: Callable[[StretchJob], str] = lambda job: ""
    status: int | None = field(default=None)
    n_settling_chunks: int = 0
    #: the last record's (section, ptp) where the settling loop read it (None: read it on demand)
    _last_section: tuple[np.ndarray, float] | None = field(default=None, init=False, repr=False)

    def kernel_arguments(self) -> tuple:
        """The arguments of the compiled stretch kernel, in its order."""
        return (
            self.state,
            self.phase0,
            self.time0_s,
            self.n_transient,
            self.n_record,
            self.steps_per_period,
            self.params,
            self.stiffness_table,
            self.ln_torque_grid,
            self.excitation,
            self.speed_bp_rpm,
            self.torque_bp_nm,
            self.trajectory_every,
            self.lyapunov_d0 if self.lyapunov else None,  # None: the kernel compiled without the twin
            self.poincare,
            self.trajectory,
            self.trajectory_time_s,
            self.stats,
        )

    def run(self) -> StretchJob:
        """Integrate the stretch and its settling chunks (once; a second call does nothing); the job."""
        if self.status is None:
            announce_compile(integrate_stretch, "the gear kernel", STRETCH_COMPILE_TIME)
            self.status = int(integrate_stretch(*self.kernel_arguments()))
            self._settle()
        return self

    def _settle(self) -> None:
        """The settling chunks after the stretch ran: while the rule's test fails on the last record's
        section and chunks are left, ``n_record`` more periods from where it ended (state, phase and time
        carried, no transient) at the last speed and torque breakpoints (the kernel's arguments that
        :meth:`GearDynamics.continue_job` gives)."""
        self.n_settling_chunks = 0
        self._last_section = None
        max_chunks = int(self.settle[SE_MAX_CHUNKS])
        if max_chunks == 0 or self.status != STATUS_OK:
            return
        args = list(self.kernel_arguments())
        args[3], args[6], args[10], args[11] = (
            0,
            self.end_params,
            self.speed_bp_rpm[-1:],
            self.torque_bp_nm[-1:],
        )
        section = np.empty(self.n_record)
        while self.n_settling_chunks < max_chunks:
            ptp = self._dte_ptp()
            if record_settled(
                self.poincare, self.section_pattern, self._record_start(), ptp, self.settle, section
            ):
                self._last_section = section, ptp  # the record the result holds
                return
            self.n_settling_chunks += 1
            args[1], args[2] = self.stats.item(ST_FINAL_PHASE), self.stats.item(ST_FINAL_TIME)
            self.status = int(integrate_stretch(*args))
            if self.status != STATUS_OK:
                return

    @property
    def ok(self) -> bool:
        """True once the job ran without a failure."""
        return self.status == STATUS_OK

    def section_dte(self) -> tuple[np.ndarray, float]:
        """``(section_dte_m, dte_ptp_m)`` of a job that ran without a failure: the DTE at the Poincare
        section of the last record relative to :attr:`section_pattern` (the samples themselves with identical
        teeth: ``result().poincare_dte_m``), and the DTE peak-to-peak over the recorded steps (m): what the
        settling rule read last (the array it read, where it read the last record: do not modify it), and
        what motion indicators should read."""
        if self.status != STATUS_OK:
            raise RuntimeError("section_dte needs a job that ran without a failure")
        return self._last_section or self._section()

    def _section(self) -> tuple[np.ndarray, float]:
        """:meth:`section_dte` read from the record (where the settling loop did not read the last one)."""
        out = np.empty(self.n_record)
        section = forced_section_into(self.poincare, self.section_pattern, self._record_start(), out)
        return section, self._dte_ptp()

    def _record_start(self) -> int:
        """Mesh periods from the stretch's start to the last record's (the section pattern's phase)."""
        return self.n_transient + self.n_settling_chunks * self.n_record

    def _dte_ptp(self) -> float:
        """The DTE peak-to-peak over the last record's steps (m)."""
        stats = self.stats
        return max(stats.item(ST_DTE_MAX) - stats.item(ST_DTE_MIN), 0.0)

    @property
    def n_periods_integrated(self) -> int:
        """Mesh periods the job's last run integrated: its transient, its record and its settling chunks."""
        return self.n_transient + self.n_record * (1 + self.n_settling_chunks)

    @property
    def final_phase(self) -> float:
        """Mesh phase at the end of a job that ran (mesh cycles; where it failed, for a failure)."""
        if self.status is None:
            raise RuntimeError("final_phase needs a job that ran")
        return float(self.stats[ST_FINAL_PHASE])

    def result(self) -> StretchResult:
        """The integrated stretch (runs the job first if needed).

        :raises IntegrationError: the state became non-finite or divergent.
        """
        self.run()
        if self.status != STATUS_OK:
            raise IntegrationError.from_status(
                self.status,
                float(self.stats[ST_FINAL_PHASE]),
                float(self.stats[ST_FINAL_TIME]),
                self.failure_hint(self),
            )
        # the reduced floats are named as StretchResult's fields (lyapunov_per_s where it was integrated)
        fields = reduce_stats(self.stats, lyapunov=self.lyapunov)
        with_trajectory = self.trajectory_every > 0
        fields.update(
            final_state=self.state,
            final_phase=self.stats.item(ST_FINAL_PHASE),
            final_time_s=self.stats.item(ST_FINAL_TIME),
            poincare_states=self.poincare,
            poincare_dte_m=self.poincare[:, S_X].copy(),
            trajectory_time_s=self.trajectory_time_s if with_trajectory else None,
            trajectory=self.trajectory if with_trajectory else None,
            steps_per_period=int(self.steps_per_period),
        )
        if not self.lyapunov:
            fields["lyapunov_per_s"] = None
        return StretchResult._from_fields(fields)


# positions of the kernel's arguments (see StretchJob.kernel_arguments), by kind, for the batched call
_ARRAY_ARGS = (0, 6, 7, 8, 9, 10, 11, 14, 15, 16, 17)
_FLOAT_ARGS = (1, 2)
_INT_ARGS = (3, 4, 5, 12)
_SHARED_ARGS = (13,)  # one value for the whole batch (lyapunov_d0: None or the twin distance)
_N_ARGS = 18


def _array_kind(a: np.ndarray) -> tuple:
    return a.dtype, a.ndim, a.flags.c_contiguous, a.flags.writeable


def run_jobs(jobs: Sequence[StretchJob], n_slots: int | None = None) -> None:
    """Run the jobs that have not run, together, in one compiled call over the cores, then each job's settling
    chunks (:class:`Settling`).

    :param jobs: the stretches (no two jobs may share an output array: make each with
        :meth:`GearDynamics.job`).
    :param n_slots: pad the call to this many entries (at least ``len(jobs)``), so that a caller with ``n``
        jobs per call compiles the batched kernel once, for ``n`` (it is specialised on the count), whatever
        number of them needs running; default ``len(jobs)``.

    Jobs whose arrays differ in kind from the first job's (dtype, dimensions, layout, writability: the
    batched call needs one type per argument), or whose Lyapunov setting differs (the batch passes one),
    run one after the other instead.
    """
    todo = [job for job in jobs if job.status is None]
    if not todo:
        return
    if len(todo) == 1:
        todo[0].run()
        return
    args = [job.kernel_arguments() for job in todo]
    kinds = [_array_kind(args[0][i]) for i in _ARRAY_ARGS]
    shared = [args[0][i] for i in _SHARED_ARGS]
    batch, batch_args = [todo[0]], [args[0]]
    for job, a in zip(todo[1:], args[1:], strict=True):
        if all(_array_kind(a[i]) == kind for i, kind in zip(_ARRAY_ARGS, kinds, strict=True)) and all(
            a[i] == value for i, value in zip(_SHARED_ARGS, shared, strict=True)
        ):
            batch.append(job)
            batch_args.append(a)
        else:
            job.run()
    n = max(len(batch), n_slots or 0)
    # the compiled loop hands each thread a contiguous block of slots: spread the jobs evenly over the slots
    # (the others hold inactive copies of the first job, never integrated), so that padding does not pile
    # every job onto the first threads
    slots = [(k * n) // len(batch) for k in range(len(batch))]
    padded = [batch_args[0]] * n
    active = np.zeros(n, dtype=np.bool_)
    for slot, a in zip(slots, batch_args, strict=True):
        padded[slot] = a
        active[slot] = True
    columns = list(zip(*padded, strict=True))
    packed: list = [None] * _N_ARGS
    for i in _ARRAY_ARGS:
        packed[i] = columns[i]
    for i in _FLOAT_ARGS:
        packed[i] = np.array(columns[i], dtype=np.float64)
    for i in _INT_ARGS:
        packed[i] = np.array(columns[i], dtype=np.int64)
    for i, value in zip(_SHARED_ARGS, shared, strict=True):
        packed[i] = value
    status = np.zeros(n, dtype=np.int64)
    announce_compile(integrate_stretches, f"the batched gear kernel for {n} jobs", PARALLEL_COMPILE_TIME)
    integrate_stretches(active, *packed, status)
    codes = status.tolist()
    for slot, job in zip(slots, batch, strict=True):
        job.status = int(codes[slot])
        job._settle()
