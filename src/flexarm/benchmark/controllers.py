"""flexarm's controllers for the boards, by name, and the interface that lets another harness run them.

A board controller is a gain schedule over the board's whole run (a plan tracked by TV-LQR, then a
time-invariant LQR at the top once the plan has ended) with a bound on its own command, so that the
boards run it in flexarm's batched kernel. :func:`make_controller` wraps one as the suite's controllers
are called: ``c.reset(); tau = c(t, x)`` with x = [q1, q2, q̇1, q̇2] (q1 from hanging down, q2 relative
to link 1) and tau the torque on the actuated joint [N m].
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexarm.control.estimator import estimate
from flexarm.control.law import NO_ESTIMATOR, Estimator, GainLaw
from flexarm.control.tracker import Tracker

CONTROLLERS = {
    "tvlqr-baseline": "the plan of `flexarm plan swingup --preset PRESET` (within the preset's torque limit), "
                      "tracked by TV-LQR with P3's weights, then LQR at the top; command clipped to the limit",
    "tvlqr-margin": "a 3 s swing-up planned for the boards (torque, velocity and the distance from the top "
                    "weighed; planned within 3 of the 6 N m), TV-LQR into the LQR at the top "
                    "(flexarm.benchmark.designs)",
    "tvlqr-robust": "the same design with the weights, margin and estimator (velocity filter α = 0.58, 20 ms "
                    "of delay compensated) that a search on the boards chose for robustness",
    "tvlqr-smooth": "the same design as a search chose it for performance v2",
    "tvlqr-rate": "tvlqr-smooth's design with the plan's torque rate weighed (½ W Σ Δu² in its cost), searched "
                  "again for performance v2",
    "tvlqr-acrobot": "the same design as a search on the acrobot's boards chose it for robustness (for "
                     "--preset dp-acrobot-c1.1)",
    "nmpc-global": "real-time-iteration NMPC (flexarm's Newton step, 0.6 s window, box on the torque) towards the "
                   "nearest upright, warm-started along tvlqr-robust's plan; swings up again after a reset. Called "
                   "per sample: robustness v2's full grid takes about half an hour",
    "nmpc-recover": "nmpc-global that, after a surprise (a reset, a push), plans a 0.7 s recovery to upright at rest "
                    "over its next 20 samples and tracks it (flexarm.control.recovery); called per sample",
    "tvlqr-nmpc": "tvlqr-robust along its plan, handing over to nmpc-global once an angle is 0.6 rad off the plan",
}
"""The board controllers (``flexarm benchmark --list``)."""


@dataclass
class GainScheduleController(Tracker):
    """u_t = clip(ū_t + K_t (x̂_t − x̄_t), ±command_limit) over a board's N steps: the plan's samples, then
    the goal (ū = 0) with the stationary LQR gain. x̂_t is the measurement itself, or with ``alpha`` < 1 or
    ``pred`` > 0 the estimate of :mod:`flexarm.control.estimator` on the nominal model. Built by
    :func:`build`."""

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

    def __post_init__(self):
        self.dt, self._method = self.model.dt, self.model.integrator.code
        self.estimator = NO_ESTIMATOR
        if self.alpha < 1.0 or self.pred > 0:
            self.estimator = Estimator(self.model.params.joint_params().vector(), float(self.alpha), int(self.pred))
        self.reset()

    def law(self) -> GainLaw:
        return GainLaw(self.xs_ref, self.us_ref, self.gains, self.limit, self.estimator)

    def reset(self) -> None:
        self._cmd, self._xhat, self._z = np.zeros(len(self.gains) + 1), np.zeros(4), np.zeros(4)

    def control(self, t: int, y) -> float:
        """The command at sample t (calls come once per sample, in order, after :meth:`reset`)."""
        y = np.asarray(y, float)
        if t >= len(self._cmd):  # a run longer than the schedule: the top's LQR goes on, and so does the log
            self._cmd = np.concatenate([self._cmd, np.zeros(max(t + 1, len(self._cmd)))])
        if self.estimator is not NO_ESTIMATOR:
            p, alpha, pred = self.estimator.args
            estimate(y, t, self._cmd, self._xhat, p, self.dt, self._method, alpha, pred, self._z)
            y = self._z
        k = min(t, len(self.gains) - 1)
        u = float(self.us_ref[k, 0] + self.gains[k, 0] @ (y - self.xs_ref[k]))
        if self.command_limit is not None:
            u = min(max(u, -self.command_limit), self.command_limit)
        self._cmd[t] = u
        return u

    def describe(self) -> dict:
        return {"controller": self.name, "solver": self.solver, "command_limit": self.command_limit,
                "alpha": self.alpha, "pred": self.pred}


GOAL = np.array([np.pi, 0.0, 0.0, 0.0])
"""The boards' goal: upright at rest."""


def stationary_lqr(model, goal, Q, R, stages: int = 20000) -> tuple[np.ndarray, np.ndarray]:
    """The infinite-horizon LQR gain (1, 4) and cost-to-go (4, 4) at the equilibrium ``goal`` (u = 0): the
    one Riccati solver run backwards over ``stages`` steps of the constant linearization."""
    from flexarm.ocp.lq import solve_lq

    As, Bs = np.empty((1, 4, 4)), np.empty((1, 4, 1))
    model.linearize_into(np.ascontiguousarray(goal[None], float), np.zeros((1, 1)), As, Bs)
    lq = solve_lq(np.repeat(As, stages, 0), np.repeat(Bs, stages, 0), Q, np.atleast_2d(R), Q)
    return lq.K[0], lq.P[0]


def schedule(model, xs, us, Q, R, n_steps: int, command_limit: float, name: str, Q_T=None, alpha: float = 1.0,
             pred: int = 0, top=None) -> GainScheduleController:
    """TV-LQR with weights Q, R (diagonals) along the plan (xs, us), then the stationary LQR at the goal
    for the rest of ``n_steps``. ``Q_T``: the TV-LQR's final weight (None: the stationary LQR's cost-to-go,
    so that the gains run smoothly into the top's). ``alpha``, ``pred``: the law's estimator (none by default).
    ``top``: (Q, R) of the top's LQR (None: the tracking's)."""
    from flexarm.control import TVLQR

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
                                  pred=pred)


def build(name: str, preset: str, n_steps: int, plan=None) -> GainScheduleController:
    """The board controller ``name`` on plant ``preset`` over ``n_steps`` control steps. The baseline tracks
    ``plan`` = (problem, solution) of the preset's swing-up, or else that plan solved here on the preset's arm;
    the designs of :mod:`flexarm.benchmark.designs` plan their own."""
    from flexarm.ocp.plans import nominal_plan, solve_plan
    from flexarm.presets import TRACKING_WEIGHTS
    from flexarm.presets import PLANTS
    from flexarm.benchmark import designs

    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; expected one of {sorted(CONTROLLERS)} (flexarm benchmark --list)")
    if name in designs.NAMED:
        return designs.build_named(name, preset, n_steps)
    problem, sol = plan if plan is not None else solve_plan(nominal_plan("swingup", preset))
    if not sol.success:
        raise ValueError(f"the swing-up plan on {preset!r} did not converge ({sol.message})")
    Q, R = TRACKING_WEIGHTS  # P3's
    return schedule(problem.model, sol.xs, sol.us, Q, R, n_steps, PLANTS[preset].torque_limit, name, Q_T=Q)


def board_controller(name: str, preset: str, n_steps: int):
    """The board controller ``name`` on plant ``preset`` over ``n_steps`` steps, with the reference a run of it
    is judged against: its own (its plan, then the goal) or, for one called per sample, the goal."""
    c = build(name, preset, n_steps)
    reference = c.reference()
    if reference is None:
        reference = (np.repeat(GOAL[None], n_steps + 1, 0), np.zeros((n_steps + 1, 1)))
    return c, reference


def make_controller(name: str, preset: str = "dp-c1.1", t_final: float = 10.0):
    """The board controller ``name`` for plant ``preset``, callable as ``tau = c(t, x)`` by any harness."""
    from flexarm.presets import PLANTS

    if preset not in PLANTS:
        raise ValueError(f"unknown preset {preset!r}; expected one of {sorted(PLANTS)}")
    from flexarm.benchmark.robustness_v2 import steps

    # one step more than a board's run: a harness may ask for the torque at t_final itself
    return build(name, preset, steps(t_final, PLANTS[preset].dt) + 1)

