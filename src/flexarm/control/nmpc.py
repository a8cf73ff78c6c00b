"""Nonlinear MPC by real-time iteration of flexarm's Newton step, towards upright from wherever the arm is.

Each sample: roll the nominal model out from the measured state under the previous window's policy
(u = ū + K (x − x̄), clipped to the torque bound), linearize there, take the box-constrained Riccati step
towards the nearest upright equilibrium at rest (the cost of a swing-up plan: Q, R and a final weight
Q_T), keep the best of a few step lengths by the window's cost, apply the first input and shift the
window. The same compiled iteration serves every call; a 0.6 s window costs about 0.6 ms here.
"""
from __future__ import annotations

import numpy as np

from flexarm._kernels.nmpc import shift_window, nmpc_iteration
from flexarm.control.law import Controller
from flexarm.presets import UPRIGHT

STEPS = np.array([1.0, 0.5, 0.25])
"""The feed-forward step lengths tried each sample, beside the previous policy as it is."""


class SwingUpNMPC(Controller):
    """Real-time-iteration NMPC towards the nearest upright equilibrium, called once per sample (it
    declares no compiled law). Warm-started from ``plan`` = (xs, us,
    K), a swing-up and its TV-LQR gains, so that from rest it starts along that plan (from anywhere else,
    from holding the top).

    Parameters
    ----------
    model : the nominal DiscreteModel;  plan : (xs (T, 4), us (T, 1), K (T-1, 1, 4)) the warm start
    K_top : (1, 4) the LQR gain at the top (the window's tail policy);  horizon : window [samples]
    Q, QT : (4,) stage and final weights (diagonals);  R : torque weight;  u_max : torque bound [N m]
    """

    solver = "per-sample"

    def __init__(self, model, plan, K_top, horizon: int, Q, R: float, QT, u_max: float, name: str = "nmpc"):
        self.model, self.dt, self.N, self.name = model, model.dt, int(horizon), name
        self.plan_xs, self.plan_us, self.plan_K = (np.ascontiguousarray(a, float) for a in plan)
        self.K_top = np.asarray(K_top, float).reshape(1, 1, 4)
        self.Q, self.R, self.QT, self.u_max = np.asarray(Q, float), float(R), np.asarray(QT, float), float(u_max)
        self.p = model.params.joint_params().vector()
        self.method = model.integrator.code
        N = self.N
        self._work = [np.empty((N + 1, 4)), np.empty((N, 1)), np.empty((N, 1, 4)), np.empty((N, 4, 4)),
                      np.empty((N, 4, 1)), np.empty((N, 4)), np.empty((N, 1)), np.empty((N, 1)),
                      np.empty((N + 1, 4, 4)), np.empty((N + 1, 4)), np.empty((N + 1, 4)), np.empty((N, 1)),
                      np.empty((N, 1)), np.empty((N, 1)), np.zeros((N, 1))]
        self.reset()
        self.control(0, self.plan_xs[0])  # the kernels load now, not in a run's first call (tens of ms)
        self.reset()

    def _from_plan(self, k: int, n: int):
        """The plan's window of n stages from sample k (past its end: upright at rest under the top LQR)."""
        T = len(self.plan_K)
        stages, samples = np.arange(k, k + n), np.arange(k, k + n + 1)
        xs = self.plan_xs[np.minimum(samples, T)].copy()
        xs[samples >= T] = UPRIGHT
        inside = stages < T
        us = np.where(inside[:, None], self.plan_us[np.minimum(stages, T - 1)], 0.0)
        K = np.where(inside[:, None, None], self.plan_K[np.minimum(stages, T - 1)], self.K_top)
        return np.ascontiguousarray(xs), np.ascontiguousarray(us), np.ascontiguousarray(K)

    def start_along_plan(self, k: int) -> None:
        """Take over at sample k: the window from the plan's sample k on (a hand-over mid-run)."""
        self.xw, self.uw, self.Kw = self._from_plan(k, self.N)
        self._first = False

    def reset(self) -> None:
        self.xw, self.uw, self.Kw = self._from_plan(0, self.N)  # the window, updated in place per sample
        self._first = True

    def control(self, k: int, y) -> float:
        """The torque at sample k (calls once per sample, in order) from the measured state y."""
        y = np.asarray(y, float)
        if self._first:  # the plan warm-starts only a run that begins where the plan does
            self._first = False
            if np.abs(y - self.plan_xs[0]).max() > 0.1:
                self.xw, self.uw, self.Kw = self._from_plan(len(self.plan_K), self.N)
        # the window's angles in the turn the arm is in (its policy acts on x − x̄)
        self.xw[:, :2] += 2 * np.pi * np.round((y[:2] - self.xw[0, :2]) / (2 * np.pi))
        ref = np.array([np.pi + 2 * np.pi * np.round((y[0] - np.pi) / (2 * np.pi)),
                        2 * np.pi * np.round(y[1] / (2 * np.pi)), 0.0, 0.0])
        xs, us, K, *rest = self._work
        nmpc_iteration(y, self.xw, self.uw, self.Kw, ref, self.Q, self.R, self.QT, self.p, self.dt, self.method,
                       self.u_max, STEPS, xs, us, K, *rest)
        shift_window(xs, us, K, self.K_top[0], ref, self.xw, self.uw, self.Kw)
        return float(us[0, 0])
