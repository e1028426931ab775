"""``ECVTGear-v0`` as a native Gymnasium vector env: the gear windows of n environments in one compiled call.

``gymnasium.make_vec("ECVTGear-v0", num_envs=n)`` builds :class:`ECVTGearVectorEnv` (the registered
``vector_entry_point``).  It is :class:`gymnasium.vector.SyncVectorEnv` (its autoreset modes, info batching,
seeding, ``call``/``get_attr``, inherited, not re-implemented) with one phase added in front of every step:

1. every environment that will step this call prepares its step up to its gear window
   (:meth:`ECVTGearEnv.begin_step`: variator, drivetrain ramp, the window's
   :class:`ecvt_gym.dynamics.StretchJob`);
2. :class:`GearWindowBatch` integrates the jobs, in one compiled ``prange`` call over the cores
   (:func:`ecvt_gym.dynamics.run_jobs`) or one after the other, whichever is faster now (below);
3. ``SyncVectorEnv.step`` steps every environment as usual; ``env.step(action)`` finds its window already
   integrated and finishes the step (costs, reward, observation).

Each window writes only its own environment's arrays, so the results are those of ``SyncVectorEnv`` over
the same environments, bit for bit, whichever way phase 2 runs (``tests/test_vector_env.py``).

**Threads or not.**  A ``prange`` call lasts as long as its slowest thread: while another process keeps a core
busy, one thread waits for that core and the batch can take longer than the windows one after the other.  With
``parallel="auto"`` (default) :class:`GearWindowBatch` measures both: it times the windows' integration per
RK4 step, keeps a running mean of the way chosen, and now and then (an interval that doubles while the choice
holds, up to every 1024 steps) runs a step the other way, so it follows a machine whose load changes.  The
choice changes timing only, never the numbers.  ``"threads"`` or ``"sequential"`` fix it.

The SB3 adapter (``ecvt_gym_agents.vec_env.BatchedVecEnv``) is ``DummyVecEnv`` with the same
:class:`GearWindowBatch` in front of its ``step_wait``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numba
import numpy as np
from gymnasium.vector import AutoresetMode, SyncVectorEnv

from ecvt_gym._validation import check_choice, check_int_range
from ecvt_gym.dynamics import StretchJob, run_jobs

__all__ = [
    "ECVTGearVectorEnv",
    "GearWindowBatch",
    "PARALLEL_MODES",
    "PASS_THROUGH_WRAPPERS",
    "make_from_config",
]

#: how phase 2 runs the windows: measured choice, always one ``prange`` call, always one after the other
PARALLEL_MODES = ("auto", "threads", "sequential")

#: Gymnasium wrappers whose ``step`` hands the action to the inner env unchanged (bookkeeping and checks
#: only): an env wrapped only in these may have its step begun on the unwrapped env and finished through them
PASS_THROUGH_WRAPPERS: tuple[type, ...] = (
    gym.wrappers.OrderEnforcing,
    gym.wrappers.PassiveEnvChecker,
    gym.wrappers.TimeLimit,
)

#: steps between two trials of the way not chosen: first and largest interval
_PROBE_FIRST, _PROBE_MAX = 4, 1024
#: weight of a new measurement in the running mean of a way's cost
_COST_WEIGHT = 0.25
#: the other way must be this much cheaper to be chosen (against noise)
_SWITCH_MARGIN = 0.9


def splittable_core(env: gym.Env, pass_through: tuple[type, ...] = PASS_THROUGH_WRAPPERS) -> Any:
    """The unwrapped env when its step can be begun there and finished through ``env``, else ``None``."""
    layer = env
    while isinstance(layer, gym.Wrapper):
        if not isinstance(layer, pass_through):
            return None
        layer = layer.env
    return layer if callable(getattr(layer, "begin_step", None)) else None


def _window_work(job: StretchJob) -> int:
    """RK4 steps of a gear window that ran, its settling chunks included (its cost, up to a factor)."""
    return job.steps_per_period * job.n_periods_integrated * (2 if job.lyapunov else 1)


class GearWindowBatch:
    """Phase 2 of a batched vector step: the gear windows of several environments integrated together.

    :param envs: the environments (each possibly wrapped); those whose wrappers all pass the action through
        (``pass_through``) and that have ``begin_step`` are batched, the others are stepped whole by the
        vector env as usual.
    :param parallel: ``"auto"`` (measure and pick the faster way, see the module docstring), ``"threads"``
        (one ``prange`` call over the cores) or ``"sequential"``.
    :param n_threads: Numba threads of the ``prange`` call (1 .. ``NUMBA_NUM_THREADS``; None: Numba's
        current count).
    :param pass_through: wrapper classes known to pass the action through unchanged.
    :param clock: the timer of ``"auto"`` (seconds).
    """

    def __init__(
        self,
        envs: Sequence[gym.Env],
        parallel: str = "auto",
        n_threads: int | None = None,
        pass_through: tuple[type, ...] = PASS_THROUGH_WRAPPERS,
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        self.parallel = str(check_choice("parallel", parallel, PARALLEL_MODES))
        self.n_threads = (
            None
            if n_threads is None
            else check_int_range("n_threads", n_threads, 1, numba.config.NUMBA_NUM_THREADS)
        )
        self.cores = [splittable_core(env, pass_through) for env in envs]
        self.n_batched = sum(core is not None for core in self.cores)
        self._clock = clock
        self._cost = {"threads": None, "sequential": None}  # running mean, seconds per RK4 step
        self._chosen = "threads" if self.parallel == "auto" else self.parallel
        self._interval = _PROBE_FIRST
        self._count = 0
        self._next_probe = 1
        #: the way the last step ran (``"threads"`` or ``"sequential"``)
        self.last_mode = self._chosen
        #: how many steps ran each way (``"threads"``, ``"sequential"``)
        self.steps_by_mode = {"threads": 0, "sequential": 0}

    @property
    def chosen(self) -> str:
        """The way the windows run now (``"threads"`` or ``"sequential"``)."""
        return self._chosen

    def begin(self, actions: Sequence[Any], stepping: Sequence[bool] | None = None) -> None:
        """Prepare the steps of the batched envs that step (``stepping[i]``) and integrate their windows.

        The caller then steps every env through its wrappers with the same actions, which finishes the
        prepared steps.
        """
        jobs = []
        for i, core in enumerate(self.cores):
            if core is not None and (stepping is None or stepping[i]):
                job = core.begin_step(actions[i])
                if job is not None:
                    jobs.append(job)
        timed = self.parallel == "auto" and len(jobs) > 1
        mode = self.last_mode = self._mode(timed)
        start = self._clock() if timed else 0.0
        if mode == "threads":
            previous = numba.get_num_threads()
            if self.n_threads is not None:
                numba.set_num_threads(self.n_threads)
            try:
                run_jobs(jobs, n_slots=self.n_batched)  # padded: one compiled variant
            finally:
                numba.set_num_threads(previous)
        else:
            for job in jobs:
                job.run()
        if timed:
            elapsed = self._clock() - start
            self._record(mode, elapsed / sum(_window_work(job) for job in jobs))
        self.steps_by_mode[mode] += 1

    def _record(self, mode: str, cost: float) -> None:
        """Take one measured cost (seconds per RK4 step) of ``mode``; after a trial, choose."""
        old = self._cost[mode]
        if mode == self._chosen and old is not None:
            self._cost[mode] = old + _COST_WEIGHT * (cost - old)
        else:  # a trial of the other way: its last value is stale, the machine's load may have changed
            self._cost[mode] = cost
        if mode != self._chosen:
            other = self._cost[self._chosen]
            if other is None or self._cost[mode] < _SWITCH_MARGIN * other:
                self._chosen = mode
                self._interval = _PROBE_FIRST
            else:
                self._interval = min(2 * self._interval, _PROBE_MAX)
            self._next_probe = self._count + self._interval

    def _mode(self, timed: bool) -> str:
        """The way this step runs; only a timed step (two windows or more) may be a trial of the other way."""
        if self.parallel != "auto":
            return self.parallel
        if not timed:
            return self._chosen
        self._count += 1
        if self._count == self._next_probe:
            return "sequential" if self._chosen == "threads" else "threads"
        return self._chosen


def _make_env(env_kwargs: dict[str, Any], max_episode_steps: int | None) -> gym.Env:
    from ecvt_gym.envs.ecvt_gear import ECVTGearEnv

    env = ECVTGearEnv(**env_kwargs)
    return env if max_episode_steps is None else gym.wrappers.TimeLimit(env, max_episode_steps)


class ECVTGearVectorEnv(SyncVectorEnv):
    """``num_envs`` copies of ``ECVTGear-v0`` stepped together; their gear windows in one compiled call.

    :param num_envs: number of environments (1 .. 4096).
    :param max_episode_steps: the ``TimeLimit`` of each env (``make_vec`` passes the registered 3600);
        None: no limit.
    :param autoreset_mode: Gymnasium's :class:`gymnasium.vector.AutoresetMode` (default ``NEXT_STEP``: the
        step after an episode's end resets that env, returning its first observation, reward 0).
    :param parallel: how the windows run, see :class:`GearWindowBatch` (``"auto"``, ``"threads"``,
        ``"sequential"``).
    :param n_threads: Numba threads of the batched call (None: Numba's count).
    :param copy: return copies of the observations (as ``SyncVectorEnv``).
    :param env_kwargs: the keywords of :class:`ecvt_gym.envs.ECVTGearEnv`, the same for every env.

    :meth:`from_env_fns` builds one over environments made elsewhere (different keywords per env, wrappers).
    """

    def __init__(
        self,
        num_envs: int = 1,
        *,
        max_episode_steps: int | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        parallel: str = "auto",
        n_threads: int | None = None,
        copy: bool = True,
        env_fns: Sequence[Callable[[], gym.Env]] | None = None,
        **env_kwargs: Any,
    ) -> None:
        if env_fns is None:
            num_envs = check_int_range("num_envs", num_envs, 1, 4096)
            if max_episode_steps is not None:
                max_episode_steps = check_int_range("max_episode_steps", max_episode_steps, 1, 10**9)
            env_fns = [lambda: _make_env(env_kwargs, max_episode_steps)] * num_envs
        elif env_kwargs or max_episode_steps is not None:
            raise TypeError("env_fns builds the envs: pass no env keywords or max_episode_steps with it")
        super().__init__(env_fns, copy=copy, autoreset_mode=autoreset_mode)
        self.windows = GearWindowBatch(self.envs, parallel=parallel, n_threads=n_threads)

    @classmethod
    def from_env_fns(
        cls,
        env_fns: Sequence[Callable[[], gym.Env]],
        *,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        parallel: str = "auto",
        n_threads: int | None = None,
        copy: bool = True,
    ) -> ECVTGearVectorEnv:
        """A vector env over envs built by ``env_fns`` (as ``SyncVectorEnv(env_fns)``); envs whose wrappers
        are not all in :data:`PASS_THROUGH_WRAPPERS` are stepped whole."""
        return cls(
            autoreset_mode=autoreset_mode, parallel=parallel, n_threads=n_threads, copy=copy, env_fns=env_fns
        )

    def step(self, actions: Any):
        actions = np.asarray(actions)
        if actions.shape != self.action_space.shape:
            raise ValueError(f"actions must have shape {self.action_space.shape}, got {actions.shape}")
        stepping = ~self._autoreset_envs if self.autoreset_mode == AutoresetMode.NEXT_STEP else None
        self.windows.begin(actions, stepping)
        return super().step(actions)


def make_from_config(env_config: dict[str, Any] | None = None) -> gym.Env | ECVTGearVectorEnv:
    """``ECVTGear-v0`` from one mapping of keywords: the env creator of registries that pass one config
    (RLlib's ``register_env``; its env runners call it with ``num_envs`` added to build a vector env).

    :param env_config: the :class:`ecvt_gym.envs.ECVTGearEnv` keywords, plus optionally ``num_envs`` (then an
        :class:`ECVTGearVectorEnv` of that many envs), ``max_episode_steps`` (default 3600, the registered
        limit; None: none), ``parallel`` and ``n_threads`` (vector env only).
    """
    config = dict(env_config or {})
    max_episode_steps = config.pop("max_episode_steps", 3600)
    if "num_envs" in config:
        return ECVTGearVectorEnv(config.pop("num_envs"), max_episode_steps=max_episode_steps, **config)
    for key in ("parallel", "n_threads"):
        if key in config:
            raise TypeError(f"{key} is a vector env keyword: pass num_envs too")
    return _make_env(config, max_episode_steps)
