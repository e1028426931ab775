"""Classical ratio-scheduling policies for ``ECVTGear-v0``, with the interface of a Stable-Baselines3 model.

Every policy here answers ``predict(obs, state=None, episode_start=None, deterministic=True) -> (action,
state)`` exactly as an SB3 model does, so the evaluation loop (:mod:`.evaluate`) treats a trained PPO agent
and a hand-written rule alike.  Policies that need the physics read it from the environment they are bound to
(``bind(env)`` or the ``env=`` constructor argument); the observation alone is not enough for them.  A rule
decides a ratio and issues it in the bound env's action convention (its ``action_space`` and
``ratio_to_action``: the normalised box [-1, 1] or, with ``action_type="ratio"``, the ratio itself).

=========================  ==================================================================================
policy                     rule
=========================  ==================================================================================
:class:`FixedRatioPolicy`  one ratio for the whole cycle (a single-speed reducer); default: the middle of the
                           variator range
:class:`EfficiencyOptimalPolicy`
                           each step, over a grid of ratios, the one with the lowest motor loss power for the
                           demanded wheel speed and torque that the motor can deliver; gear dynamics ignored
:class:`LookaheadPolicy`   each step, the ratio of a candidate grid with the best one-step reward computed
                           through the gear core (``env.unwrapped.lookahead_rewards``): the expensive oracle
:class:`RandomPolicy`      uniform random actions from its own seeded generator
=========================  ==================================================================================

Ties (for example at standstill, where every ratio costs the same) are broken towards the ratio currently
engaged, so that a rule never shifts for nothing.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ecvt_gym._validation import check_int_range, check_range

__all__ = [
    "RatioPolicy",
    "FixedRatioPolicy",
    "EfficiencyOptimalPolicy",
    "LookaheadPolicy",
    "RandomPolicy",
    "BASELINE_NAMES",
    "make_baseline",
    "ratio_bounds",
]

# relative tolerance under which two candidate scores count as equal (tie -> keep the engaged ratio)
_TIE_RTOL = 1e-9


class RatioPolicy:
    """Base class: the SB3-style ``predict`` interface over a bound single environment.

    :param env: the environment to act in (a ``gymnasium.Env``, wrapped or not); may be given later via
        :meth:`bind`.  Policies that use physics need it before :meth:`predict`.
    """

    name: str = "policy"
    needs_env: bool = False
    #: methods of the unwrapped env this policy calls beyond the ECVTGear-v0 contract (checked by bind)
    env_methods: tuple[str, ...] = ()

    def __init__(self, env: Any | None = None) -> None:
        self._env: Any | None = None
        if env is not None:
            self.bind(env)

    # -- environment binding -------------------------------------------------------------------------------
    def bind(self, env: Any) -> RatioPolicy:
        """Attach the policy to ``env`` (its ``unwrapped`` core is used for physics queries); returns self."""
        core = getattr(env, "unwrapped", env)
        for attr in ("action_to_ratio", "ratio_to_action"):
            if not callable(getattr(core, attr, None)):
                raise TypeError(
                    f"env must provide {attr}() (the ECVTGear-v0 contract); got {type(core).__name__}"
                )
        for attr in self.env_methods:
            if not callable(getattr(core, attr, None)):
                raise TypeError(
                    f"env must provide {attr}() for {type(self).__name__}; got {type(core).__name__}"
                )
        if not hasattr(core, "current_ratio"):
            raise TypeError(
                f"env must provide current_ratio (the ECVTGear-v0 contract); got {type(core).__name__}"
            )
        self._env = core
        return self

    @property
    def env(self) -> Any:
        """The bound (unwrapped) environment."""
        if self._env is None:
            raise RuntimeError(f"{type(self).__name__} is not bound to an environment: call bind(env) first")
        return self._env

    def reset(self) -> None:
        """Forget any per-episode memory (called by the evaluation loop at each episode start)."""

    # -- helpers shared by the physics policies ------------------------------------------------------------
    def _current_ratio(self) -> float:
        return float(self.env.current_ratio)

    def action_for_ratio(self, ratio: float) -> np.ndarray:
        """The action commanding ``ratio`` in the env's convention, inside its action box."""
        space = self.env.action_space
        action = np.asarray(self.env.ratio_to_action(float(ratio)), dtype=np.float32).reshape(1)
        return np.clip(action, space.low, space.high).astype(np.float32)

    def _pick(self, ratios: np.ndarray, scores: np.ndarray, maximise: bool) -> float:
        """Best-scoring ratio; among equal scores the one nearest the engaged ratio."""
        values = scores if maximise else -scores
        best = float(np.max(values))
        tol = _TIE_RTOL * max(1.0, abs(best))
        tied = np.flatnonzero(values >= best - tol)
        if tied.size == 1:
            return float(ratios[tied[0]])
        return float(ratios[tied[np.argmin(np.abs(ratios[tied] - self._current_ratio()))]])

    # -- the SB3 interface ---------------------------------------------------------------------------------
    def _act(self, obs: np.ndarray, deterministic: bool) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Action for ``observation`` (shape ``(1,)``, float32, in the env's action box) and the unchanged
        ``state``.

        :param observation: the environment's observation (unused by the physics rules, which query the env).
        :param state: recurrent state (unused; returned as given, as SB3 does for non-recurrent policies).
        :param episode_start: unused (accepted for SB3 compatibility).
        :param deterministic: unused by the rules (:class:`RandomPolicy` is seeded instead); a trained policy
            takes its mean action when true.
        """
        return self._act(np.asarray(observation), deterministic), state

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


class FixedRatioPolicy(RatioPolicy):
    """One ratio for the whole cycle, as a single-speed reducer would have.

    :param ratio: the variator ratio (dimensionless); ``None`` means the middle of the variator range.  It is
        checked against the range of the bound environment.
    :param env: optional environment to bind at once.
    """

    name = "fixed"
    needs_env = True

    def __init__(self, ratio: float | None = None, env: Any | None = None) -> None:
        self.ratio = None if ratio is None else float(ratio)
        self._action: np.ndarray | None = None
        super().__init__(env)

    def bind(self, env: Any) -> FixedRatioPolicy:
        super().bind(env)
        lo, hi = ratio_bounds(self.env)
        if self.ratio is not None:
            check_range("ratio", self.ratio, lo, hi)
        self._action = self.action_for_ratio(0.5 * (lo + hi) if self.ratio is None else self.ratio)
        return self

    def _act(self, obs: np.ndarray, deterministic: bool) -> np.ndarray:
        if self._action is None:
            raise RuntimeError("FixedRatioPolicy is not bound to an environment: call bind(env) first")
        return self._action.copy()

    def __repr__(self) -> str:
        return f"FixedRatioPolicy(ratio={self.ratio})"


class EfficiencyOptimalPolicy(RatioPolicy):
    """Per step, the feasible ratio with the lowest motor loss for the demanded wheel power.

    The wheel demand of the step about to be taken comes from ``env.unwrapped.current_wheel_demand()``; each
    candidate ratio's motor operating point and power flows from the drivetrain
    (:func:`motor_losses_for_ratios`).  Among the ratios that deliver the demand without overspeeding the
    motor it picks the one drawing the least electrical power.  While driving, the delivered wheel power and
    the driveline loss (a fixed efficiency) do not depend on the ratio, so this is exactly the ratio of lowest
    motor loss; while braking it is the ratio that recovers the most energy (a pure loss minimum would prefer
    ratios that leave the braking to the friction brakes).  Gear dynamics (DTE, rattle, chaos) and the ratio
    rate limit are ignored: this is the efficiency-first schedule of an energy-management engineer.  When no
    ratio delivers the demand, it takes the one leaving the least traction torque undelivered.

    :param n_candidates: ratios on the grid, spread uniformly over the variator range (>= 2).
    :param env: optional environment to bind at once.
    """

    name = "efficiency"
    needs_env = True
    env_methods = ("current_wheel_demand",)

    def __init__(self, n_candidates: int = 41, env: Any | None = None) -> None:
        self.n_candidates = check_int_range("n_candidates", n_candidates, 2, 10_000)
        self._grid: np.ndarray | None = None
        super().__init__(env)

    def bind(self, env: Any) -> EfficiencyOptimalPolicy:
        super().bind(env)
        self._grid = np.linspace(*ratio_bounds(self.env), self.n_candidates)
        return self

    def optimal_ratio(self) -> float:
        """The efficiency-optimal ratio for the demand of the coming step (no side effects)."""
        wheel_speed_rad_s, wheel_torque_nm = self.env.current_wheel_demand()
        _, electrical_w, feasible = motor_losses_for_ratios(
            self.env, wheel_speed_rad_s, wheel_torque_nm, self._grid
        )
        if np.any(feasible):
            return self._pick(self._grid, np.where(feasible, electrical_w, np.inf), maximise=False)
        # nothing delivers the demand: the ratio that leaves the least traction torque undelivered
        points = self.env.drivetrain.operating_points(wheel_speed_rad_s, wheel_torque_nm, self._grid)
        return self._pick(self._grid, np.asarray(points.traction_deficit_nm), maximise=False)

    def _act(self, obs: np.ndarray, deterministic: bool) -> np.ndarray:
        return self.action_for_ratio(self.optimal_ratio())

    def __repr__(self) -> str:
        return f"EfficiencyOptimalPolicy(n_candidates={self.n_candidates})"


class LookaheadPolicy(RatioPolicy):
    """Dynamics-aware oracle: the candidate ratio with the best one-step reward through the gear core.

    Each step it calls ``env.unwrapped.lookahead_rewards(ratios)``, which integrates the gear dynamics once
    per candidate without changing the environment state, so a step costs about ``n_candidates + 2``
    environment steps.  The candidates are a uniform grid over the variator range plus the ratio engaged now
    (holding costs no jerk) and the efficiency-optimal ratio of :class:`EfficiencyOptimalPolicy` (so the
    oracle's one-step reward is never below that rule's).  It is greedy (one step ahead): an upper reference
    for myopic schedules, not the optimum over the cycle.

    :param n_candidates: ratios on the uniform grid (>= 2).
    :param include_current: also try the engaged ratio.
    :param include_efficiency_optimum: also try the efficiency-optimal ratio.
    :param env: optional environment to bind at once.
    """

    name = "lookahead"
    needs_env = True
    env_methods = ("lookahead_rewards",)

    def __init__(
        self,
        n_candidates: int = 11,
        include_current: bool = True,
        include_efficiency_optimum: bool = True,
        env: Any | None = None,
    ) -> None:
        self.n_candidates = check_int_range("n_candidates", n_candidates, 2, 1000)
        for name, value in (
            ("include_current", include_current),
            ("include_efficiency_optimum", include_efficiency_optimum),
        ):
            if not isinstance(value, (bool, np.bool_)):
                raise TypeError(f"{name} must be a bool, got {value!r}")
        self.include_current = bool(include_current)
        self.include_efficiency_optimum = bool(include_efficiency_optimum)
        self._grid: np.ndarray | None = None
        self._efficiency: EfficiencyOptimalPolicy | None = None
        super().__init__(env)

    def bind(self, env: Any) -> LookaheadPolicy:
        super().bind(env)
        self._grid = np.linspace(*ratio_bounds(self.env), self.n_candidates)
        self._efficiency = EfficiencyOptimalPolicy(env=env) if self.include_efficiency_optimum else None
        return self

    def candidates(self) -> np.ndarray:
        """The candidate ratios of the coming step (sorted, duplicates removed)."""
        extra = []
        if self.include_current:
            extra.append(self._current_ratio())
        if self._efficiency is not None:
            extra.append(self._efficiency.optimal_ratio())
        return np.unique(np.concatenate([self._grid, np.asarray(extra, dtype=np.float64)]))

    def _act(self, obs: np.ndarray, deterministic: bool) -> np.ndarray:
        ratios = self.candidates()
        rewards = np.asarray(self.env.lookahead_rewards(ratios), dtype=np.float64)
        if rewards.shape != ratios.shape:
            raise RuntimeError(f"lookahead_rewards returned shape {rewards.shape}, expected {ratios.shape}")
        rewards = np.where(np.isfinite(rewards), rewards, -np.inf)
        return self.action_for_ratio(self._pick(ratios, rewards, maximise=True))

    def __repr__(self) -> str:
        return (
            f"LookaheadPolicy(n_candidates={self.n_candidates}, include_current={self.include_current}, "
            f"include_efficiency_optimum={self.include_efficiency_optimum})"
        )


class RandomPolicy(RatioPolicy):
    """Uniform random actions over the bound env's action box from a seeded generator (same seed, same
    actions); unbound, over the normalised box [-1, 1].

    :param seed: seed of the policy's own ``numpy.random.Generator``; :meth:`reset` does not reseed, so the
        stream continues across episodes as an SB3 model's sampling would.
    :param env: optional environment (its action box; with ``action_type="ratio"`` the draws are ratios).
    """

    name = "random"

    def __init__(self, seed: int = 0, env: Any | None = None) -> None:
        self.seed = check_int_range("seed", seed, 0)
        self._rng = np.random.default_rng(self.seed)
        super().__init__(env)

    def _act(self, obs: np.ndarray, deterministic: bool) -> np.ndarray:
        if self._env is None:
            low, high = -1.0, 1.0
        else:
            low, high = float(self._env.action_space.low[0]), float(self._env.action_space.high[0])
        return self._rng.uniform(low, high, size=1).astype(np.float32)

    def __repr__(self) -> str:
        return f"RandomPolicy(seed={self.seed})"


BASELINE_NAMES: tuple[str, ...] = ("fixed", "efficiency", "lookahead", "random")


def make_baseline(name: str, env: Any | None = None, **kwargs: Any) -> RatioPolicy:
    """Build the baseline called ``name`` (one of :data:`BASELINE_NAMES`), bound to ``env`` if given."""
    classes = {
        "fixed": FixedRatioPolicy,
        "efficiency": EfficiencyOptimalPolicy,
        "lookahead": LookaheadPolicy,
        "random": RandomPolicy,
    }
    if name not in classes:
        raise ValueError(f"baseline name must be one of {list(classes)}, got {name!r}")
    return classes[name](env=env, **kwargs)


def ratio_bounds(env: Any) -> tuple[float, float]:
    """``(lowest, highest)`` ratio the env's action box commands (its ``action_to_ratio`` at the box's ends).

    :param env: an ``ECVTGear-v0`` env, wrapped or not.
    """
    core = getattr(env, "unwrapped", env)
    space = core.action_space
    ends = (float(core.action_to_ratio(space.low)), float(core.action_to_ratio(space.high)))
    return min(ends), max(ends)


def motor_losses_for_ratios(
    env: Any, wheel_speed_rad_s: float, wheel_torque_nm: float, ratios: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Motor loss power, electrical power (W) and a feasibility mask for each candidate ratio.

    Uses the environment's drivetrain (``env.drivetrain.operating_points``), which maps the wheel demand at
    each ratio onto the motor operating point (speed and torque clipped to the motor envelope) and its power
    flows.  A ratio is feasible when the motor is not over its maximum speed and delivers the whole drive
    torque (no traction deficit); when braking, regeneration clipped by the envelope is feasible (the friction
    brakes take the rest).

    :param env: the unwrapped ``ECVTGearEnv``.
    :param wheel_speed_rad_s: wheel speed of the coming step, rad/s (>= 0).
    :param wheel_torque_nm: wheel torque demand of the coming step, N m (negative when braking).
    :param ratios: candidate variator ratios, shape ``(n,)``, inside the variator range.
    :returns: ``(motor_loss_w, electrical_power_w, feasible)``, each of shape ``(n,)``.
    """
    points = env.drivetrain.operating_points(float(wheel_speed_rad_s), float(wheel_torque_nm), ratios)
    deficit_tol = 1e-9 * max(1.0, abs(float(wheel_torque_nm)))
    feasible = (~np.asarray(points.overspeed)) & (np.asarray(points.traction_deficit_nm) <= deficit_tol)
    return (
        np.asarray(points.motor_loss_w, dtype=np.float64),
        np.asarray(points.electrical_power_w, dtype=np.float64),
        feasible,
    )
