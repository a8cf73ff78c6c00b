"""A board controller's law: TV-LQR along a plan, then the stationary LQR at the top once the plan has
ended, with a bound on its own command and an optional estimator: one gain schedule over a board's whole
run, which the runner compiles (its :class:`~flexarm.control.law.GainLaw`)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexarm._kernels.estimator import estimate, estimator_work
from flexarm.control.law import NO_ESTIMATOR, Estimator, GainLaw
from flexarm.control.tracker import Tracker
from flexarm.control.tvlqr import TVLQR
from flexarm.ocp.lq import solve_lq
from flexarm.presets import UPRIGHT

GOAL = np.array(UPRIGHT)
"""The boards' goal: upright at rest."""


def goal_reference(n_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """The boards' goal, upright at rest with no torque, as a reference of ``n_steps`` steps."""
    return np.repeat(GOAL[None], n_steps + 1, 0), np.zeros((n_steps + 1, 1))


@dataclass
class GainScheduleController(Tracker):
    """u_t = clip(ū_t + K_t (x̂_t − x̄_t), ±command_limit) over a board's N steps: the plan's samples, then
    the goal (ū = 0) with the stationary LQR gain. x̂_t is the measurement itself, or with ``alpha`` < 1,
    ``beta`` > 0, ``pred`` > 0 or ``max_delay`` > 0 the estimate of :mod:`flexarm._kernels.estimator` on the nominal
    model. Built by :func:`build`."""

    model: object
    xs_ref: np.ndarray
    us_ref: np.ndarray
    gains: np.ndarray
    command_limit: float | None
    name: str = "tvlqr-baseline"
    solver: str = "riccati"
    alpha: float = 1.0
    """The velocity filter's gain (1: none)."""
    pred: int = 0
    """The measurement delay compensated [samples] (0: none)."""
    max_delay: int = 0
    """The largest measurement delay identified online [samples] (0: none)."""
    beta: float = 0.0
    """The measured angles' innovation's gain on the velocities (0: none)."""

    def __post_init__(self):
        self.dt, self._method = self.model.dt, self.model.integrator.code
        estimator = Estimator(self.model.params.joint_params().vector(), float(self.alpha), int(self.pred),
                              int(self.max_delay), beta=float(self.beta))
        self.estimator = NO_ESTIMATOR if estimator.neutral else estimator
        self._est = self.estimator.args  # built once: the per-sample call only reads it
        self.reset()
        if self.estimator is not NO_ESTIMATOR and len(self.gains):
            self.load_kernels(self.xs_ref[0])

    def law(self) -> GainLaw:
        return GainLaw(self.xs_ref, self.us_ref, self.gains, self.limit, self.estimator)

    def reset(self) -> None:
        self._cmd, self._z = np.zeros(len(self.gains) + 1), np.zeros(4)
        self._ews = estimator_work(self.estimator.max_delay)

    def control(self, t: int, y) -> float:
        """The command at sample t (calls come once per sample, in order, after :meth:`reset`)."""
        y = np.asarray(y, float)
        if t >= len(self._cmd):  # a run longer than the schedule: the top's LQR goes on, and so does the log
            self._cmd = np.concatenate([self._cmd, np.zeros(max(t + 1, len(self._cmd)))])
        if self.estimator is not NO_ESTIMATOR:
            estimate(y, t, self._cmd, self._ews, self._est, self.dt, self._method, self._z)
            y = self._z
        k = min(t, len(self.gains) - 1)
        u = float(self.us_ref[k, 0] + self.gains[k, 0] @ (y - self.xs_ref[k]))
        if self.command_limit is not None:
            u = min(max(u, -self.command_limit), self.command_limit)
        self._cmd[t] = u
        return u

    def describe(self) -> dict:
        return {"controller": self.name, "solver": self.solver, "command_limit": self.command_limit,
                "alpha": self.alpha, "beta": self.beta, "pred": self.pred, "max_delay": self.max_delay}





def stationary_lqr(model, goal, Q, R, stages: int = 20000) -> tuple[np.ndarray, np.ndarray]:
    """The infinite-horizon LQR gain (1, 4) and cost-to-go (4, 4) at the equilibrium ``goal`` (u = 0): the
    one Riccati solver run backwards over ``stages`` steps of the constant linearization."""

    As, Bs = np.empty((1, 4, 4)), np.empty((1, 4, 1))
    model.linearize_into(np.ascontiguousarray(goal[None], float), np.zeros((1, 1)), As, Bs)
    lq = solve_lq(np.repeat(As, stages, 0), np.repeat(Bs, stages, 0), Q, np.atleast_2d(R), Q)
    return lq.K[0], lq.P[0]


def schedule(model, xs, us, Q, R, n_steps: int, command_limit: float, name: str, Q_T=None, alpha: float = 1.0,
             pred: int = 0, top=None, max_delay: int = 0, beta: float = 0.0) -> GainScheduleController:
    """TV-LQR with weights Q, R (diagonals) along the plan (xs, us), then the stationary LQR at the goal
    for the rest of ``n_steps``. ``Q_T``: the TV-LQR's final weight (None: the stationary LQR's cost-to-go,
    so that the gains run smoothly into the top's). ``alpha``, ``beta``, ``pred``, ``max_delay``: the law's estimator (none
    by default).
    ``top``: (Q, R) of the top's LQR (None: the tracking's)."""

    Q, R = np.diag(np.asarray(Q, float)), float(R)
    Q_top, R_top = (Q, R) if top is None else (np.diag(np.asarray(top[0], float)), float(top[1]))
    K_top, P_top = stationary_lqr(model, GOAL, Q_top, R_top)
    K = TVLQR(model, xs, us, Q, R, P_top if Q_T is None else np.diag(np.asarray(Q_T, float))).gains
    extra = n_steps + 1 - len(xs)
    if extra > 0:  # after the plan: hold the boards' goal, upright at rest, with the stationary LQR
        K = np.concatenate([K, np.repeat(K_top[None], extra + 1, 0)])
        xs = np.concatenate([xs, np.repeat(GOAL[None], extra, 0)])
        us = np.concatenate([us, np.zeros((extra, 1))])
    K, xs, us = K[:n_steps], xs[:n_steps + 1], us[:n_steps + 1]
    return GainScheduleController(model=model, xs_ref=np.ascontiguousarray(xs), us_ref=np.ascontiguousarray(us),
                                  gains=np.ascontiguousarray(K), command_limit=command_limit, name=name, alpha=alpha,
                                  pred=pred, max_delay=max_delay, beta=beta)
