"""The NMPC with a planned recovery: after a surprise (a reset, a push), a fixed-arrival swing-up plan is
solved over the next few samples and tracked, instead of one real-time iteration a sample towards the top.

Between surprises the controller is :class:`~flexarm.control.nmpc.SwingUpNMPC`. A surprise is a measured
state farther than ``threshold`` from the window's prediction, in any coordinate (what feedback sees of a
reset; the board's reset times are never read). Then, counting samples from the surprise:

1. samples 0..E−1: zero torque, while 15 bang-bang guesses of a plan that arrives upright at rest H samples
   after the surprise (three uprights: the nearest and a turn either way; five sign patterns of ±6 N m) are
   scored by open-loop rollout from the state predicted at E, five guesses a call;
2. samples E..D−1: the best guess's first inputs are applied, and its rest, from the state predicted at D,
   is improved by box-constrained Gauss-Newton steps (the Riccati step of :func:`lq_backward`, Levenberg-
   Marquardt damping on R, halving line search), ``ITERATIONS`` a call: a min-time-like cost, tiny stage
   weights and a heavy final weight at rest;
3. from D on: the plan is tracked with its own LQ gains, its remainder re-solved each call from the state
   predicted for the next sample;
4. ``handover`` samples before the arrival the NMPC takes over, its window the rest of the plan, then the top.

Offline, such plans reach the top catchable 0.41–0.60 s after the global board's resets, where the plain
NMPC takes 0.83–1.43 s (``tools/global_recovery_bound.py``); the damping is what lets a few steps a call
converge (undamped, 5 of 15 plans ended catchable, damped 14 of 15).
"""
from __future__ import annotations

import numpy as np

from flexarm import _kernels as _k
from flexarm._kernels.nmpc import rollout_cost
from flexarm._kernels.recovery import recovery_step
from flexarm.control.nmpc import SwingUpNMPC
from flexarm.presets import UPRIGHT

STEPS = 0.5 ** np.arange(8)
"""The step lengths a recovery step tries, the first that lowers the cost taken."""
SOLVE_STEPS, TRACK_STEPS = 1, 1
"""Gauss-Newton steps of the recovery plan a call while it is solved, and while it is tracked (with the
tracking and the re-rolled plan, each call stays within the 2 ms sample)."""


class _Plan:
    """A recovery plan of n stages and its work arrays."""

    def __init__(self, n: int):
        self.xw, self.uw, self.K = np.empty((n + 1, 4)), np.empty((n, 1)), np.zeros((n, 1, 4))
        self.work = [np.empty((n, 4, 4)), np.empty((n, 4, 1)), np.empty((n, 4)), np.empty((n, 1)),
                     np.empty((n, 1)), np.empty((n + 1, 4, 4)), np.empty((n + 1, 4)), np.empty((n + 1, 4)),
                     np.empty((n, 1)), np.empty((n, 1)), np.empty((n, 1))]

    def view(self, s: int):
        """The plan from its stage s on: (xw, uw, K, work) as views."""
        n = self.uw.shape[0] - s
        return self.xw[s:], self.uw[s:], self.K[s:], [w[:n + 1] if w.shape[0] == self.uw.shape[0] + 1 else w[:n]
                                                    for w in self.work]


class RecoveryNMPC(SwingUpNMPC):
    """:class:`SwingUpNMPC` with a planned recovery after a surprise (the module's header says how).

    Parameters beyond SwingUpNMPC's: threshold (a surprise's size, rad or rad/s), H (samples from the
    surprise to the planned arrival), D (the sample from which the plan is tracked), handover (samples
    before the arrival at which the NMPC takes over), the recovery cost Qr, Rr, QTr (diagonals) and mu0
    (the first damping)."""

    E = 3
    """Samples of zero torque after a surprise, over which the guesses are scored (five a call)."""

    def __init__(self, *args, threshold: float = 0.3, H: int = 350, D: int = 20, handover: int = 50,
                 Qr=(1e-2, 1e-2, 0.0, 0.0), Rr: float = 1e-3, QTr=(1e4, 1e4, 3e2, 3e2), mu0: float = 10.0, **kwargs):
        self.threshold, self.H, self.D, self.handover, self.mu0 = float(threshold), int(H), int(D), int(handover), mu0
        self.Qr, self.Rr, self.QTr = np.asarray(Qr, float), float(Rr), np.asarray(QTr, float)
        super().__init__(*args, **kwargs)
        if self.m != 1:
            raise ValueError(f"the recovery hands its plan to a window of one stage a sample, not {self.m}")
        self.plan = _Plan(self.H - self.D)
        self._guess_xs = np.empty((self.H - self.E + 1, 4))
        self._load_kernels()

    def _load_kernels(self) -> None:
        """A prediction and one recovery step on a two-stage plan: their kernels are loaded (or compiled) now,
        not at the first surprise, where that call would take tens of milliseconds (seconds, compiling)."""
        tiny = _Plan(2)
        tiny.uw[:] = 0.0
        self._predict(np.zeros(4), 0.0, 1)
        self._cost_to(np.zeros(4), tiny.uw, np.array(UPRIGHT), tiny.xw)
        recovery_step(np.zeros(4), tiny.xw, tiny.uw, np.inf, np.array(UPRIGHT), self.Qr, self.Rr,
                      self.QTr, self.p, self.dt, self.method, self.u_max, 1.0, STEPS, tiny.K, *tiny.view(0)[3])

    def law(self) -> None:
        """None: the recovery's phases run per sample in Python (only the NMPC's own law is compiled)."""
        return None

    def reset(self) -> None:
        super().reset()
        self.phase, self.k0 = None, 0

    def _predict(self, x, u: float, n: int):
        for _ in range(n):
            x = np.array(_k.step_scalar(x[0], x[1], x[2], x[3], u, self.p, self.dt, self.method))
        return x

    def _cost_to(self, x0, us, ref, xs) -> float:
        """The recovery cost of the inputs us (n, 1) from x0, open loop; its states into xs (n+1, 4)."""
        n = us.shape[0]
        return rollout_cost(x0, np.zeros((n + 1, 4)), us, np.zeros((n, 1)), np.zeros((n, 1, 4)), 0.0, ref, self.Qr,
                             self.Rr, self.QTr, self.p, self.dt, self.method, self.u_max, xs, np.empty((n, 1)))

    def _start(self, k: int, y) -> None:
        self.phase, self.k0 = "guess", k
        self.x_e = self._predict(np.asarray(y, float), 0.0, self.E)
        self.turns = (np.round((y[0] - np.pi) / (2 * np.pi)), np.round(y[1] / (2 * np.pi)))
        self.guesses = []

    def _score(self, turn: int) -> None:
        """The five bang-bang guesses towards the upright ``turn`` turns of joint 1 away from the nearest."""
        n, xs = self.H - self.E, self._guess_xs
        ref = np.array([np.pi + 2 * np.pi * (self.turns[0] + turn), 2 * np.pi * self.turns[1], 0.0, 0.0])
        for a, b in ((0, 0), (1, 1), (-1, -1), (1, -1), (-1, 1)):
            us = np.empty((n, 1))
            us[:n // 2], us[n // 2:] = a * self.u_max, b * self.u_max
            self.guesses.append((self._cost_to(self.x_e, us, ref, xs), us, ref, xs[self.D - self.E].copy()))

    def _commit(self) -> None:
        """The best guess: its inputs up to D are applied, its rest from the state predicted at D is the plan."""
        cost, us, self.ref, x_d = min(self.guesses, key=lambda g: g[0])
        self.committed = np.concatenate([np.zeros(self.E), us[:self.D - self.E, 0]])
        self.x_d, plan = x_d, self.plan
        plan.uw[:] = us[self.D - self.E:]
        plan.K[:] = 0.0
        self.mu = self.mu0
        self.cost = self._cost_to(x_d, plan.uw, self.ref, plan.xw)
        self.phase = "solve"

    def _improve(self, x0, s: int, cost: float, steps: int) -> float:
        """``steps`` damped steps of the plan from its stage s on, starting from x0; returns its cost."""
        xw, uw, K, work = self.plan.view(s)
        for _ in range(steps):
            before = cost
            cost = recovery_step(x0, xw, uw, cost, self.ref, self.Qr, self.Rr, self.QTr, self.p, self.dt,
                                 self.method, self.u_max, self.mu, STEPS, K, *work)
            self.mu = self.mu / 3 if cost < before else min(self.mu * 10, 1e6)
        return cost

    def control(self, k: int, y) -> float:
        y = np.asarray(y, float)
        if self._first[0]:
            self._first[0] = False
            if np.abs(y - self.plan_xs[0]).max() > 0.1:
                self.xw, self.uw, self.Kw = self._from_plan(len(self.plan_K), self.N)
        if self.phase is None and np.abs(y - self.xw[0]).max() > self.threshold:
            self._start(k, y)
        j = k - self.k0
        if self.phase == "guess":
            self._score((0, -1, 1)[j])
            if j == self.E - 1:
                self._commit()
            return 0.0
        if self.phase == "solve":
            self.cost = self._improve(self.x_d, 0, self.cost, SOLVE_STEPS)
            if j == self.D - 1:
                self.phase = "track"
            return float(self.committed[j])
        if self.phase == "track":
            s, plan = j - self.D, self.plan
            n = plan.uw.shape[0]
            if s < n - self.handover:
                dx = y - plan.xw[s]
                dx[:2] -= 2 * np.pi * np.round(dx[:2] / (2 * np.pi))
                u = min(max(plan.uw[s, 0] + float(plan.K[s, 0] @ dx), -self.u_max), self.u_max)
                x1 = self._predict(y, u, 1)  # the rest re-solved from where the arm will be at the next sample
                x1[:2] -= 2 * np.pi * np.round((y[:2] - plan.xw[s, :2]) / (2 * np.pi))
                xw, uw, _, _ = plan.view(s + 1)
                self._improve(x1, s + 1, self._cost_to(x1, uw, self.ref, xw), TRACK_STEPS)
                return u
            self.phase = None  # hand over: the NMPC's window is the plan's rest, then the top
            self.xw, self.uw, self.Kw = self._from_plan(len(self.plan_K), self.N)
            m = n - s
            self.xw[:m + 1], self.uw[:m], self.Kw[:m] = plan.xw[s:], plan.uw[s:], plan.K[s:]
            self.xw[m:] = self.ref
        return super().control(k, y)
