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

from flexarm.control.tracker import Tracker

CONTROLLERS = {
    "tvlqr-baseline": "the plan of `flexarm plan swingup --preset PRESET` (within the preset's torque limit), "
                      "tracked by TV-LQR with P3's weights, then LQR at the top; command clipped to the limit",
}
"""The board controllers (``flexarm benchmark --list``)."""


@dataclass
class GainScheduleController(Tracker):
    """u_t = clip(ū_t + K_t (y − x̄_t), ±command_limit) over a board's N steps: the plan's samples, then the
    goal (ū = 0) with the stationary LQR gain. Built by :func:`build`."""

    model: object
    xs_ref: np.ndarray
    us_ref: np.ndarray
    gains: np.ndarray
    command_limit: float | None
    name: str = "tvlqr-baseline"
    solver: str = "riccati"

    def __post_init__(self):
        self.dt = self.model.dt

    def gain_schedule(self) -> np.ndarray:
        return self.gains

    def control(self, t: int, y) -> float:
        t = min(t, len(self.gains) - 1)
        return float(self.us_ref[t, 0] + self.gains[t, 0] @ (np.asarray(y, float) - self.xs_ref[t]))

    def describe(self) -> dict:
        return {"controller": self.name, "solver": self.solver, "command_limit": self.command_limit}


def stationary_gain(model, goal, Q, R, stages: int = 20000) -> np.ndarray:
    """The infinite-horizon LQR gain (1, 4) at the equilibrium ``goal`` (u = 0): the one Riccati solver
    run backwards over ``stages`` steps of the constant linearization until its first gain is stationary."""
    from flexarm.ocp.lq import solve_lq

    As, Bs = np.empty((1, 4, 4)), np.empty((1, 4, 1))
    model.linearize_into(np.ascontiguousarray(goal[None], float), np.zeros((1, 1)), As, Bs)
    lq = solve_lq(np.repeat(As, stages, 0), np.repeat(Bs, stages, 0), Q, np.atleast_2d(R), Q)
    return lq.K[0]


def build(name: str, preset: str, n_steps: int, plan=None) -> GainScheduleController:
    """The board controller ``name`` on plant ``preset`` over ``n_steps`` control steps, tracking ``plan``
    = (problem, solution) of the preset's swing-up, or else that plan solved here on the preset's arm."""
    from flexarm.app.pipeline import build_controller, nominal_plan, solve_plan
    from flexarm.app.presets import P3, PLANTS

    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; expected one of {sorted(CONTROLLERS)} (flexarm benchmark --list)")
    problem, sol = plan if plan is not None else solve_plan(nominal_plan("swingup", preset))
    if not sol.success:
        raise ValueError(f"the swing-up plan on {preset!r} did not converge ({sol.message})")
    tvlqr = build_controller(P3, problem.model, sol.xs, sol.us)
    K, xs, us = tvlqr.gain_schedule(), sol.xs, sol.us
    extra = n_steps + 1 - len(xs)
    if extra > 0:  # after the plan: hold the boards' goal, upright at rest, with the stationary LQR
        goal = np.array([np.pi, 0.0, 0.0, 0.0])
        K_top = stationary_gain(problem.model, goal, np.diag(P3.Q), P3.R)
        K = np.concatenate([K, np.repeat(K_top[None], extra + 1, 0)])
        xs = np.concatenate([xs, np.repeat(goal[None], extra, 0)])
        us = np.concatenate([us, np.zeros((extra, 1))])
    K, xs, us = K[:n_steps], xs[:n_steps + 1], us[:n_steps + 1]
    return GainScheduleController(model=problem.model, xs_ref=np.ascontiguousarray(xs), us_ref=np.ascontiguousarray(us),
                                  gains=np.ascontiguousarray(K), command_limit=PLANTS[preset].torque_limit, name=name)


class ExternalController:
    """A board controller as another harness calls it: ``reset()``, then ``c(t, x)`` once per sample."""

    def __init__(self, controller: GainScheduleController):
        self.controller = controller

    def reset(self) -> None:
        self.controller.reset()

    def __call__(self, t: float, x) -> float:
        k = int(round(t / self.controller.dt))
        u = self.controller.control(k, x)
        lim = self.controller.command_limit
        return u if lim is None else float(min(max(u, -lim), lim))


def make_controller(name: str, preset: str = "dp-c1.1", t_final: float = 10.0) -> ExternalController:
    """The board controller ``name`` for plant ``preset``, callable as ``tau = c(t, x)`` by any harness."""
    from flexarm.app.presets import PLANTS

    if preset not in PLANTS:
        raise ValueError(f"unknown preset {preset!r}; expected one of {sorted(PLANTS)}")
    from flexarm.benchmark.robustness_v2 import steps

    # one step more than a board's run: a harness may ask for the torque at t_final itself
    return ExternalController(build(name, preset, steps(t_final, PLANTS[preset].dt) + 1))

