"""Gymnasium environments of the benchmark plants: ``flexarm/Pendubot-v0`` and ``flexarm/Acrobot-v0``.

Registered by ``import flexarm.envs``; ``gymnasium.make("flexarm/Pendubot-v0")`` gives :class:`ArmEnv`,
``gymnasium.make_vec("flexarm/Pendubot-v0", num_envs=1024)`` gives :class:`ArmVectorEnv`, whose copies all
step in one compiled kernel (:mod:`flexarm._kernels.envs`) on the boards' plant step: for the same torques
an episode's internal float64 state is the boards' run's.

What the suite's ``simulation/gym_env.py`` defines is kept: the action in [−1, 1] scaled to the actuated
joint's torque limit; observations in [−1, 1], representation 2 ``[(q mod 2π − π)/π, q̇/v_max]`` or 3
``[cos q1, sin q1, cos q2, sin q2, q̇/v_max]`` with the velocities clipped to ±v_max (20 rad/s); the
default reward is the quadratic one of its reinforcement-learning examples (Q = diag(100, 100, 1, 1),
R = 0.01, on the wrapped state and the commanded torque). Differences kept on purpose: the suite's env
keeps only the observation and rebuilds the state from it each step (so a clipped velocity feeds back
into its dynamics, and its representation 3 rebuilds q as arctan2(cos, sin)); here the true state is kept
apart and the observation is only what the agent sees. The plant's sample time is the preset's (2 ms, as
the boards), not the 10 ms of the suite's examples; an episode lasts the boards' 10 s (5000 steps) and
ends ``terminated`` only if the state diverges (not finite, or |q̇| > 200 rad/s, as a board's run).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any, Callable

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from flexarm._kernels import envs as _kenv
from flexarm.names import ARMS
from flexarm.physics.params import ArmParams
from flexarm.presets import PLANTS
from flexarm.sim.sweep import Sweep

MAX_SPEED = 200.0
"""|q̇| [rad/s] past which an episode has diverged (the boards' plant's bound)."""
PARALLEL_FROM = 64
"""Copies from which a step runs on every core (below, the threads' start costs more than they save)."""
MAX_DELAY = 1.0
"""The longest measurement delay [s] a randomization may draw (the board's is 0.04 s)."""


@dataclass(frozen=True)
class QuadraticReward:
    """r = −((x̃ − x_up)ᵀ diag(q) (x̃ − x_up) + r τ²): x̃ the true state with q1 in [0, 2π) and q2 in [−π, π),
    x_up = [π, 0, 0, 0], τ the commanded torque [N m]. Computed inside the step kernel. The default is the
    suite's reinforcement-learning examples' quadratic stage (``examples/reinforcement_learning/SAC``)."""

    q: tuple[float, float, float, float] = (100.0, 100.0, 1.0, 1.0)
    r: float = 0.01

    def __post_init__(self):
        if len(self.q) != 4 or not all(np.isfinite(self.q)) or not np.isfinite(self.r):
            raise ValueError(f"QuadraticReward takes 4 finite weights q and a finite r, got q={self.q!r}, r={self.r!r}")

    def __call__(self, x, tau) -> np.ndarray:
        """The rewards of states x (N, 4) under torques tau (N,), as the kernel computes them."""
        x, tau = np.atleast_2d(np.asarray(x, float)), np.atleast_1d(np.asarray(tau, float))
        q = np.asarray(self.q, float)
        return np.array([_kenv.quadratic_reward(xi, ui, q, float(self.r)) for xi, ui in zip(x, tau)])


@dataclass(frozen=True)
class Randomization:
    """Domain randomization: what each episode draws at its reset from the env's seeded generator, each a
    (low, high) range or None (the nominal plant). :meth:`board` gives robustness v2's ranges. Unlike the
    board, which varies one thing per run, an episode draws every range given at once."""

    model_scale: tuple[float, float] | None = None
    """Factor on each of m1 r1, J1, m2 r2, m2 (r2 held) and J2, drawn apart (the board: 0.75 to 1.25)."""
    viscous_friction: tuple[float, float] | None = None
    """b1 and b2 [N m s/rad], replacing the preset's (the board: −0.1 to 0.1)."""
    coulomb_friction: tuple[float, float] | None = None
    """cf1 and cf2 [N m], replacing the preset's (the board: −0.2 to 0.2)."""
    motor_inertia: tuple[float, float] | None = None
    """Ir [kg m²], replacing the preset's (the board: 0 to 1e-4)."""
    velocity_noise: tuple[float, float] | None = None
    """σ of the noise on the measured q̇ [rad/s] (the board: 0 to 0.5)."""
    torque_noise: tuple[float, float] | None = None
    """σ of the noise on the motor's torque [N m] (the board: 0 to 1.1)."""
    torque_response: tuple[float, float] | None = None
    """κ of the motor's response τ ← τ + κ (τ_cmd − τ) (the board: 0.1 to 2)."""
    delay: tuple[float, float] | None = None
    """Measurement delay [s], taken as int(delay / dt) samples (the board: 0 to 0.04)."""

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None:
                continue
            try:
                lo, hi = (float(x) for x in v)
            except (TypeError, ValueError):
                raise ValueError(f"Randomization.{f.name} must be a (low, high) range of two numbers, got {v!r}") from None
            if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
                raise ValueError(f"Randomization.{f.name} must be a (low, high) range of finite numbers with low <= "
                                 f"high, got {v!r}")
        for name in ("velocity_noise", "torque_noise", "motor_inertia", "delay", "model_scale"):
            v = getattr(self, name)
            if v is not None and v[0] < 0:
                raise ValueError(f"Randomization.{name} must not go below 0, got {v!r}")
        if self.torque_response is not None and not (0 < self.torque_response[0] and self.torque_response[1] <= 2):
            raise ValueError(f"Randomization.torque_response must lie in (0, 2], got {self.torque_response!r}")
        if self.delay is not None and self.delay[1] > MAX_DELAY:
            raise ValueError(f"Randomization.delay must lie in [0, {MAX_DELAY}] s, got {self.delay!r}")

    @classmethod
    def board(cls) -> "Randomization":
        """Robustness v2's ranges (:class:`flexarm.sim.sweep.Sweep`'s defaults), all at once."""
        s = Sweep()
        return cls(model_scale=s.model_scale, viscous_friction=s.viscous_friction,
                   coulomb_friction=s.coulomb_friction, motor_inertia=s.motor_inertia,
                   velocity_noise=(0.0, s.velocity_noise_max), torque_noise=(0.0, s.torque_noise_max),
                   torque_response=s.torque_response, delay=(0.0, s.delay_max))

    def longest_delay(self, dt: float) -> int:
        """The most samples of delay a draw can give."""
        return 0 if self.delay is None else int(self.delay[1] / dt)


def _draw(rng: np.random.Generator, rand: Randomization, params: ArmParams, dt: float):
    """One episode's plant: (parameter vector (12,), κ, σ_τ, σ_meas (4,), delay [samples])."""
    def u(r, default):
        return default if r is None else float(rng.uniform(*r))

    joint = params.joint_params()
    change = {}
    if rand.model_scale is not None:
        factor = {name: float(rng.uniform(*rand.model_scale)) for name in ("m1r1", "J1", "m2r2", "m2", "J2")}
        change = {name: getattr(joint, name) * f for name, f in factor.items()}
        change["m2r2"] *= factor["m2"]  # m2's draw holds r2, so m2 r2 moves with it (as the board's)
    for name, r in (("f1", rand.viscous_friction), ("f2", rand.viscous_friction), ("cf1", rand.coulomb_friction),
                    ("cf2", rand.coulomb_friction), ("Ir", rand.motor_inertia)):
        if r is not None:
            change[name] = u(r, 0.0)
    p = replace(joint, **change).vector() if change else joint.vector()
    sig_v = u(rand.velocity_noise, 0.0)
    return p, u(rand.torque_response, 1.0), u(rand.torque_noise, 0.0), np.array([0.0, 0.0, sig_v, sig_v]), \
        int(u(rand.delay, 0.0) / dt)


class _Copies:
    """N copies of the plant: their arrays, the kernel's calls, and the draws of a reset. The one core of
    :class:`ArmEnv` (N = 1) and :class:`ArmVectorEnv`."""

    def __init__(self, n: int, arm: str | None, preset: str, params: ArmParams | None, torque_limit: float | None,
                 state_representation: int, max_velocity: float, reward, randomization: Randomization | None,
                 reset_noise: float):
        if arm is not None and arm not in ARMS:
            raise ValueError(f"arm must be one of {list(ARMS)}, got {arm!r}")
        if preset not in PLANTS:
            raise ValueError(f"preset {preset!r} is not available; expected one of {sorted(PLANTS)}")
        plant = PLANTS[preset]
        self.params = plant.params if params is None else params
        if arm is not None and self.params.actuated != ARMS[arm]:
            raise ValueError(f"the {arm} drives joint {ARMS[arm]}; preset {preset!r} drives joint "
                             f"{self.params.actuated}")
        limit = plant.torque_limit if torque_limit is None else torque_limit
        if limit is None:
            raise ValueError(f"preset {preset!r} has no torque limit to scale the action by; give torque_limit=")
        if not limit > 0:
            raise ValueError(f"torque_limit must be > 0 (the action's scale), got {limit!r}")
        if state_representation not in (2, 3):
            raise ValueError(f"state_representation must be 2 or 3 (the suite's), got {state_representation!r}")
        if not max_velocity > 0:
            raise ValueError(f"max_velocity must be > 0, got {max_velocity!r}")
        if not reset_noise >= 0:
            raise ValueError(f"reset_noise must be >= 0, got {reset_noise!r}")
        if randomization is not None and not isinstance(randomization, Randomization):
            raise ValueError(f"randomization must be a Randomization (Randomization.board(): the board's ranges), "
                             f"got {randomization!r}")
        if reward is not None and not callable(reward):
            raise ValueError(f"reward must be callable as reward(x (N, 4), tau (N,)) -> (N,), got {reward!r}")
        self.n, self.dt, self.method = int(n), float(plant.dt), 1 if plant.integrator == "rk4" else 0
        self.representation, self.max_velocity = int(state_representation), float(max_velocity)
        self.randomization = randomization or Randomization()
        self.reset_noise = float(reset_noise)
        self.reward = reward if reward is not None else QuadraticReward()
        quadratic = isinstance(self.reward, QuadraticReward)
        self.q = np.asarray(self.reward.q if quadratic else (0.0,) * 4, float)
        self.r = float(self.reward.r) if quadratic else 0.0
        self.custom_reward = not quadratic
        n, H = self.n, self.randomization.longest_delay(self.dt) + 1
        self.xs, self.hist = np.zeros((n, 4)), np.zeros((n, H, 4))
        self.steps, self.tau_prev = np.zeros(n, np.int64), np.zeros(n)
        self.p = np.tile(self.params.vector(), (n, 1))
        self.lag, self.sig_tau = np.ones(n), np.zeros(n)
        self.sig_meas, self.mdelay = np.zeros((n, 4)), np.zeros(n, np.int64)
        self.limit = np.full(n, float(limit))
        self.rngs = np.zeros((n, 1), np.uint64)
        self.obs = np.zeros((n, 4 if self.representation == 2 else 6))
        self.rewards, self.diverged = np.zeros(n), np.zeros(n, np.bool_)
        self.torques, self._y, self._ys = np.zeros(n), np.zeros(4), np.zeros((n, 4))

    def reset(self, i: int, rng: np.random.Generator, x0=None) -> None:
        """Copy i's next episode: a plant drawn from the randomization, a start (x0, or hanging at rest
        plus U(±reset_noise) on each state) and the seed of its noise."""
        self.p[i], self.lag[i], self.sig_tau[i], self.sig_meas[i], self.mdelay[i] = _draw(
            rng, self.randomization, self.params, self.dt)
        self.rngs[i, 0] = rng.integers(0, 2**63, dtype=np.uint64)
        start = rng.uniform(-self.reset_noise, self.reset_noise, 4) if x0 is None else x0
        _kenv.reset_copy(i, np.asarray(start, float), self.xs, self.hist, self.steps, self.tau_prev, self.mdelay,
                         self.sig_meas, self.rngs, self.representation, self.max_velocity, self.obs, self._y)

    def step(self, actions: np.ndarray) -> None:
        """Every copy one sample under actions (N,): observations, rewards, divergence."""
        kernel = _kenv.step_copies_parallel if self.n >= PARALLEL_FROM else _kenv.step_copies
        kernel(actions, self.xs, self.hist, self.steps, self.tau_prev, self.p, self.lag, self.sig_tau, self.sig_meas,
               self.mdelay, self.limit, self.dt, self.method, MAX_SPEED, self.rngs, self.representation,
               self.max_velocity, self.q, self.r, self.obs, self.rewards, self.diverged, self.torques, self._ys)
        if self.custom_reward:
            rewards = np.asarray(self.reward(self.xs.copy(), self.limit * np.clip(actions, -1.0, 1.0)), float)
            if rewards.shape != (self.n,) or not np.all(np.isfinite(rewards)):
                raise ValueError(f"reward(x, tau) must return {self.n} finite numbers (one a copy), got shape "
                                 f"{rewards.shape}" + ("" if rewards.shape != (self.n,) else " with a non-finite one"))
            self.rewards[:] = rewards

    def spaces(self) -> tuple[gym.spaces.Box, gym.spaces.Box]:
        m = self.obs.shape[1]
        return (gym.spaces.Box(-1.0, 1.0, (m,), np.float32), gym.spaces.Box(-1.0, 1.0, (1,), np.float32))


def _start(options: dict | None, n: int):
    """The start of each copy that ``options={"state": x}`` gives ((4,) for all, or (N, 4)), or None."""
    if not options or "state" not in options:
        return None
    what = "4 finite numbers" + (f" (or {n} rows of them)" if n > 1 else "")
    try:
        x = np.asarray(options["state"], float)
    except (TypeError, ValueError):
        raise ValueError(f"options['state'] must be {what}, got {options['state']!r}") from None
    if x.shape == (4,):
        x = np.tile(x, (n, 1))
    if x.shape != (n, 4) or not np.all(np.isfinite(x)):
        raise ValueError(f"options['state'] must be {what}, got {options['state']!r}")
    return x


def _actions(action, n: int) -> np.ndarray:
    """The actions of n copies as the kernel takes them (n,): one finite number a copy."""
    if type(action) is np.ndarray and action.dtype.kind == "f" and action.shape in ((n,), (n, 1)):
        a = action.reshape(n).astype(float)  # the usual case, quickly: an agent's float array
        if (math.isfinite(a[0]) if n == 1 else np.isfinite(a).all()):
            return a
    try:
        a = np.asarray(action, float)
    except (TypeError, ValueError):
        raise ValueError(f"an action is one number in [-1, 1] a copy, got {action!r}") from None
    if not (a.shape in ((n,), (n, 1)) or (n == 1 and a.shape == ())):
        raise ValueError(("the action must be one number (shape (1,))" if n == 1 else
                          f"the actions must have shape ({n}, 1) (one number a copy)") + f", got shape {a.shape}")
    a = a.reshape(n)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"the action must be finite, got {action!r}")
    return a


_DOC_ARGS = """
    Parameters
    ----------
    arm : {"pendubot", "acrobot"}
        The actuated joint the preset must drive (set by the id).
    preset : str
        A plant preset of :data:`flexarm.presets.PLANTS` (its arm, sample time, integrator, torque limit).
    params : ArmParams, optional
        Another arm in place of the preset's (a user's own plant).
    torque_limit : float, optional
        The torque [N m] an action of ±1 commands (the preset's limit by default).
    state_representation : {2, 3}
        The suite's observation: 4 scaled values, or 6 with the angles as cos and sin.
    max_velocity : float
        v_max [rad/s] of the velocities' scaling and clip.
    reward : callable, optional
        ``reward(x, tau) -> rewards``: x (N, 4) the true states reached, tau (N,) the commanded torques;
        :class:`QuadraticReward` (the default) is computed in the step kernel.
    randomization : Randomization, optional
        What each episode draws at its reset (nothing by default).
    reset_noise : float
        A start is hanging at rest plus U(±reset_noise) on each state, unless ``reset(options={"state": x})``.
    render_mode : {None, "rgb_array"}
        ``"rgb_array"``: ``render()`` draws the arm as the animation does (an (H, W, 3) uint8 frame; pygame).
"""


class ArmEnv(gym.Env):
    __doc__ = ("One benchmark arm, a sample (2 ms) a step; the torque an action in [−1, 1] commands, scaled to the "
               "limit, goes through the boards' plant (motor response, noise, limit, then the arm's RK4 step).\n"
               + _DOC_ARGS)

    metadata = {"render_modes": ["rgb_array"], "render_fps": 500}
    """A frame a step: 500 at the benchmark plants' 2 ms (the instance's is its preset's)."""

    def __init__(self, arm: str = "pendubot", preset: str = "dp-c1.1", params: ArmParams | None = None,
                 torque_limit: float | None = None, state_representation: int = 2, max_velocity: float = 20.0,
                 reward: Callable | None = None, randomization: Randomization | None = None,
                 reset_noise: float = 0.01, render_mode: str | None = None):
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self._copies = _Copies(1, arm, preset, params, torque_limit, state_representation, max_velocity, reward,
                               randomization, reset_noise)
        self.observation_space, self.action_space = self._copies.spaces()
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self._copies.dt))}  # a frame a step

    def render(self):
        """The arm now, as an (H, W, 3) uint8 frame (``render_mode="rgb_array"``), drawn by the animation's
        scene with the goal (upright) as its reference; None without a render mode."""
        if self.render_mode is None:
            return None
        from flexarm.sim.trace import Trace
        from flexarm.viz.animation import Scene

        c, x = self._copies, self._copies.xs[0]
        up = np.array([np.pi, 0.0, 0.0, 0.0])
        k = max(int(c.steps[0]), 1)  # the episode's time shows in the frame
        trace = Trace(time=np.array([k - 1, k]) * c.dt, xs=np.array([x, x]), us=np.zeros((2, 1)), xs_ref=np.array([up, up]),
                      us_ref=np.zeros((2, 1)), solve_time=np.zeros(1), controller="flexarm env", solver="gymnasium")
        return Scene(trace, c.params, size=(480, 360), buttons=False).frame(1)

    @property
    def state(self) -> np.ndarray:
        """The true state [q1, q2, q̇1, q̇2] (float64; a copy)."""
        return self._copies.xs[0].copy()

    @property
    def dt(self) -> float:
        return self._copies.dt

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        x0 = _start(options, 1)
        self._copies.reset(0, self.np_random, None if x0 is None else x0[0])
        return self._copies.obs[0].astype(np.float32), {}

    def step(self, action):
        c = self._copies
        c.step(_actions(action, 1))
        return (c.obs[0].astype(np.float32), float(c.rewards[0]), bool(c.diverged[0]), False,
                {"torque": float(c.torques[0])})


class ArmVectorEnv(VectorEnv):
    __doc__ = ("``num_envs`` benchmark arms stepped together in one compiled kernel, with next-step autoreset: a "
               "copy that ended on the previous step starts again (reward 0) instead of stepping.\n" + _DOC_ARGS
               + """    num_envs : int
        The copies.
    max_episode_steps : int
        An episode's steps before it is truncated (the boards' 10 s at 2 ms by default).
""")

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, arm: str = "pendubot", preset: str = "dp-c1.1",
                 params: ArmParams | None = None, torque_limit: float | None = None, state_representation: int = 2,
                 max_velocity: float = 20.0, reward: Callable | None = None,
                 randomization: Randomization | None = None, reset_noise: float = 0.01,
                 max_episode_steps: int = 5000):
        if int(num_envs) != num_envs or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if int(max_episode_steps) != max_episode_steps or max_episode_steps < 1:
            raise ValueError(f"max_episode_steps must be a positive integer, got {max_episode_steps!r}")
        self.num_envs, self.max_episode_steps = int(num_envs), int(max_episode_steps)
        self._copies = _Copies(self.num_envs, arm, preset, params, torque_limit, state_representation, max_velocity,
                               reward, randomization, reset_noise)
        self.single_observation_space, self.single_action_space = self._copies.spaces()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._done = np.zeros(self.num_envs, np.bool_)

    @property
    def state(self) -> np.ndarray:
        """The true states (N, 4) (float64; a copy)."""
        return self._copies.xs.copy()

    @property
    def dt(self) -> float:
        return self._copies.dt

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        x0 = _start(options, self.num_envs)
        for i in range(self.num_envs):
            self._copies.reset(i, self.np_random, None if x0 is None else x0[i])
        self._done[:] = False
        return self._copies.obs.astype(np.float32), {}

    def step(self, actions):
        c = self._copies
        c.step(_actions(actions, self.num_envs))
        terminated = c.diverged.copy()
        truncated = c.steps >= self.max_episode_steps
        rewards = c.rewards.copy()
        for i in np.flatnonzero(self._done):  # ended last step: this step starts them again
            c.reset(int(i), self.np_random)
            rewards[i], terminated[i], truncated[i] = 0.0, False, False
        self._done = terminated | truncated
        return c.obs.astype(np.float32), rewards, terminated, truncated, {}


class PolicyController:
    """A policy trained in these environments as a board controller (the convention ``reset()``,
    ``tau = c(t, x)``): the measured state x is observed as the env observes it, ``predict(obs)`` gives the
    action in [−1, 1], and the torque is the env's scaling of it. For a stable-baselines3 model,
    ``predict = lambda obs: model.predict(obs, deterministic=True)[0]``.

    Parameters
    ----------
    predict : callable
        obs (float32, (4,) or (6,)) -> action (one number, or an array of one).
    preset : str
        The plant the policy was trained on (its torque limit scales the action).
    state_representation, max_velocity, torque_limit
        As the env was made with.
    """

    def __init__(self, predict: Callable, preset: str = "dp-c1.1", state_representation: int = 2,
                 max_velocity: float = 20.0, torque_limit: float | None = None):
        self._copies = _Copies(1, None, preset, None, torque_limit, state_representation, max_velocity, None, None,
                               0.0)
        self.predict, self.limit = predict, float(self._copies.limit[0])
        self.name = getattr(predict, "name", "policy")

    def reset(self) -> None:
        pass

    def __call__(self, t: float, x) -> float:
        obs = self._copies.obs[0]
        _kenv.observe(np.asarray(x, float), self._copies.representation, self._copies.max_velocity, obs)
        action = float(np.asarray(self.predict(obs.astype(np.float32)), float).reshape(-1)[0])
        return self.limit * min(max(action, -1.0), 1.0)


__all__ = ["MAX_SPEED", "ArmEnv", "ArmVectorEnv", "PolicyController", "QuadraticReward", "Randomization"]
