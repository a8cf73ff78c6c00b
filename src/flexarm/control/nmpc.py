"""Nonlinear MPC by real-time iteration of flexarm's Newton step, towards upright from wherever the arm is.

Each sample: roll the nominal model out from the measured state under the previous window's policy
(u = ū + K (x − x̄), clipped to the torque bound), linearize there, take the box-constrained Riccati step
towards the nearest upright equilibrium at rest (the cost of a swing-up plan: Q, R and a final weight
Q_T), keep the best of a few step lengths by the window's cost, apply the first input and shift the
window. The same compiled call serves every sample, in a batch's compiled loop or called one by one; a
0.6 s window costs about 0.6 ms here.
"""
from __future__ import annotations

import numpy as np

from flexarm._kernels.nmpc import nmpc_work, window_from_plan
from flexarm._kernels.recovery import recovery_control, recovery_work
from flexarm.control.law import NO_RECOVERY, Controller, NMPCLaw, Recovery
from flexarm.presets import UPRIGHT

STEPS = np.array([1.0, 0.5, 0.25])
"""The feed-forward step lengths tried each sample, beside the previous policy as it is."""
UPRIGHT_STATE = np.array(UPRIGHT, float)


class SwingUpNMPC(Controller):
    """Real-time-iteration NMPC towards the nearest upright equilibrium. Warm-started from ``plan`` = (xs,
    us, K), a swing-up and its TV-LQR gains, so that from rest it starts along that plan (from anywhere
    else, from holding the top). Its whole per-sample work is one compiled call
    (:func:`flexarm._kernels.recovery.recovery_control`: the real-time iteration of
    :func:`flexarm._kernels.nmpc.nmpc_control`, with its planned recovery if it has one), which it declares as its law (:class:`NMPCLaw`): a
    batch of runs calls it inside the compiled loop, a caller sample by sample through :meth:`control`.

    Parameters
    ----------
    model : the nominal DiscreteModel;  plan : (xs (T, 4), us (T, 1), K (T-1, 1, 4)) the warm start
    K_top : (1, 4) the LQR gain at the top (the window's tail policy);  horizon : window [samples]
    Q, QT : (4,) stage and final weights (diagonals; per sample);  R : torque weight;  u_max : torque bound [N m]
    interval : samples a stage of the window lasts, integrated by one step of the model's integrator (its
    cost weighed by as many samples); the window shifts by one sample each call, its nodes interpolated
    between its stages;  first_lower : the line search keeps the first step length that lowers the
    window's cost, not the best of them (fewer rollouts a call);  iterations : real-time iterations a call,
    each from the window the last one made;  recovery : the planned recovery after a surprise
    (:class:`~flexarm.control.recovery.RecoveryNMPC` sets it; none by default)
    """

    solver = "rti"

    def __init__(self, model, plan, K_top, horizon: int, Q, R: float, QT, u_max: float, name: str = "nmpc",
                 interval: int = 1, first_lower: bool = False, iterations: int = 1, recovery: Recovery = NO_RECOVERY):
        if int(interval) != interval or interval < 1 or horizon % interval:
            raise ValueError(f"interval must be a whole number of samples >= 1 dividing the horizon ({horizon}), "
                             f"got {interval!r}")
        if int(iterations) != iterations or iterations < 1:
            raise ValueError(f"iterations must be a whole number >= 1, got {iterations!r}")
        self.model, self.dt, self.name, self.m, self.first_lower = model, model.dt, name, int(interval), bool(first_lower)
        self.iterations, self.recovery = int(iterations), recovery
        self._recovery_args, self._rw = recovery.args, recovery_work(recovery.H, recovery.D)
        self.N = int(horizon) // self.m  # the window's stages
        self.plan_xs, self.plan_us, self.plan_K = (np.ascontiguousarray(a, float) for a in plan)
        self.K_top = np.ascontiguousarray(np.asarray(K_top, float).reshape(1, 4))
        self.Q, self.R, self.QT, self.u_max = np.asarray(Q, float), float(R), np.asarray(QT, float), float(u_max)
        if self.m > 1:  # a stage's cost weighs all its samples
            self.Q, self.R = self.Q * self.m, self.R * self.m
        self.p = model.params.joint_params().vector()
        self.method = model.integrator.code
        N = self.N
        self.xw, self.uw, self.Kw = np.empty((N + 1, 4)), np.empty((N, 1)), np.empty((N, 1, 4))
        self._first = np.ones(1, np.bool_)
        self._work = nmpc_work(N)
        self.reset()
        self.load_kernels(self.plan_xs[0])  # tens of ms

    def law(self) -> NMPCLaw:
        return NMPCLaw(self.plan_xs, self.plan_us, self.plan_K, self.K_top, self.m, self.N, self.Q, self.R, self.QT,
                       self.u_max, self.p, self.dt, self.method, STEPS, UPRIGHT_STATE, self.first_lower, self.limit,
                       self.iterations, self.recovery)

    def start_along_plan(self, k: int) -> None:
        """Take over at sample k: the window from the plan's sample k on (a hand-over mid-run)."""
        window_from_plan(self.plan_xs, self.plan_us, self.plan_K, self.K_top, k, self.m, UPRIGHT_STATE, self.xw,
                         self.uw, self.Kw)
        self._first[0] = False

    def reset(self) -> None:
        window_from_plan(self.plan_xs, self.plan_us, self.plan_K, self.K_top, 0, self.m, UPRIGHT_STATE, self.xw,
                         self.uw, self.Kw)  # the window, updated in place per sample
        self._first[0] = True
        self._rw[0][:] = 0  # no recovery under way

    def control(self, k: int, y) -> float:
        """The torque at sample k (calls once per sample, in order) from the measured state y."""
        return float(recovery_control(np.asarray(y, float), k, self._first, self.plan_xs, self.plan_us, self.plan_K,
                                      self.K_top, self.m, UPRIGHT_STATE, self.Q, self.R, self.QT, self.p, self.dt,
                                      self.method, self.u_max, STEPS, self.first_lower, self.iterations, self.xw,
                                      self.uw, self.Kw, self._work, self._recovery_args, self._rw))
