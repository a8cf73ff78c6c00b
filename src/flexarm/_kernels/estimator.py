"""A state estimator for a sampled law, on the controller's nominal model and its own commands.

Three parts, each off at its neutral setting:

* a velocity filter: the measured angles are taken as they are (the boards' noise is on the velocities),
  the velocities blended, v̂_t = v_pred + α (v_meas − v_pred) + β (θ_meas − θ_pred) / dt, where (θ_pred,
  v_pred) is the nominal model's step from the previous estimate under the command applied then: the
  measured angles' innovation over the step corrects the velocities the model predicted (α = 1, β = 0: the
  measurement itself);
* delay compensation: the measurement is assumed ``pred`` samples old, and the estimate is carried that
  many samples forward through the commands given since (pred = 0: none);
* delay identification (``max_delay`` > 0, in place of a fixed ``pred``): the torque that moved the arm is
  read off the measured angles' second difference through the nominal model, τ̂_t, and matched against
  the commands given d = 0 … max_delay samples before; the delay compensated is the d whose squared
  misfit, discounted by ``forget`` a sample, is least (a switch only once it is under half the current
  one's, so that noise shared by every candidate does not move it; a sample no candidate explains, a push,
  is skipped). Only the angles are read: the boards' measurement noise is on the velocities. The delay is
  identified over a run's first ``until`` samples, where a swing-up's commands tell the candidates apart,
  and held after them: a delay is the hardware's, and identified all along it is set off by pushes.

The estimator's settings travel as one tuple, ``est`` = (p_nom, alpha, pred, max_delay, forget, until, beta)
(:attr:`flexarm.control.law.Estimator.args`), its state in one array (:func:`estimator_work`). The same
compiled function serves the batched kernels and the controller called sample by sample.
"""
import numpy as np
from numba import njit

from flexarm import _kernels as _k

_SWITCH = 0.5
"""A candidate delay replaces the current one once its misfit is under this fraction of the current's."""
_EXPLAINED = 0.05
"""[N m] A sample whose torque no candidate delay's command explains to within this (a push, torque noise, a
model that is not the arm's) says nothing about the delay: the misfits are left as they are."""


@njit(cache=True)
def estimator_work(max_delay):
    """The estimator's state: x̂ (4), the last two measured angle pairs (4), the delay compensated (1) and
    each candidate delay's discounted misfit (max_delay + 1)."""
    return np.zeros(9 + max_delay + 1)


@njit(cache=True)
def _command(cmd, k):
    """The command given at sample k (0 before the start, when the arm was at rest; a plant with an input delay
    applies its own torque then, which the identification takes for a misfit)."""
    return cmd[k] if k >= 0 else 0.0


@njit(cache=True)
def _lagged(cmd, t, d):
    """The torque over the two steps before sample t, were the measurement d samples old."""
    return 0.5 * (_command(cmd, t - 1 - d) + _command(cmd, t - 2 - d))


@njit(cache=True)
def identify_delay(y, t, cmd, ws, p, dt, max_delay, forget, until):
    """The measurement delay [samples] to compensate at sample t, the state ws updated with y; identified
    over the samples before ``until``, then held."""
    mis = ws[9:]
    if t == 0:
        mis[:] = 0.0
        ws[8] = 0.0
    elif 2 <= t < until:
        # the accelerations between the last three measurements, and the torque that explains them best
        e1 = (y[0] - 2.0 * ws[4] + ws[6]) / (dt * dt)
        e2 = (y[1] - 2.0 * ws[5] + ws[7]) / (dt * dt)
        v1, v2 = (y[0] - ws[6]) / (2.0 * dt), (y[1] - ws[7]) / (2.0 * dt)
        _, _, f1, f2 = _k.f_scalar(ws[4], ws[5], v1, v2, 0.0, p)
        _, _, h1, h2 = _k.f_scalar(ws[4], ws[5], v1, v2, 1.0, p)
        g1, g2 = h1 - f1, h2 - f2
        tau = (g1 * (e1 - f1) + g2 * (e2 - f2)) / (g1 * g1 + g2 * g2)
        explained = False
        for d in range(max_delay + 1):
            if abs(tau - _lagged(cmd, t, d)) <= _EXPLAINED:
                explained = True
                break
        if explained:
            best = 0
            for d in range(max_delay + 1):
                u = _lagged(cmd, t, d)
                mis[d] = forget * mis[d] + (tau - u) * (tau - u)
                if mis[d] < mis[best]:
                    best = d
            if mis[best] < _SWITCH * mis[int(ws[8])]:
                ws[8] = best
    ws[6], ws[7] = ws[4], ws[5]
    ws[4], ws[5] = y[0], y[1]
    return int(ws[8])


@njit(cache=True)
def estimate(y, t, cmd, ws, est, dt, method, out):
    """The state the law acts on at sample t, into out (4,).

    Parameters
    ----------
    y : (4,) the measurement at t;  t : the sample;  cmd : (≥ t,) the commands given at 0 … t−1 [N m]
    ws : the estimator's state (:func:`estimator_work`), updated in place; its first four numbers are the
        filtered estimate of the measured state (its value at t − 1 on entry)
    est : (p_nom, alpha, pred, max_delay, forget, until, beta): the nominal model's parameter vector, the
        velocity filter's gain in (0, 1], the assumed measurement delay [samples], the largest delay
        identified (0: none, pred stands), the misfit's discount a sample, the samples it is identified over,
        and the angle innovation's gain on the velocities in [0, 1]
    dt, method : the nominal model's step [s] and integrator (0 Euler, 1 RK4)
    """
    p, alpha, pred, max_delay, forget, until, beta = est
    if max_delay > 0:
        pred = identify_delay(y, t, cmd, ws, p, dt, max_delay, forget, until)
    if t == 0 or (alpha >= 1.0 and beta == 0.0):
        for i in range(4):
            ws[i] = y[i]
    else:
        u = _command(cmd, t - 1 - pred)  # the command that drove the measured state from t − 1 to t
        x1, x2, x3, x4 = _k.step_scalar(ws[0], ws[1], ws[2], ws[3], u, p, dt, method)
        ws[0], ws[1] = y[0], y[1]
        ws[2] = x3 + alpha * (y[2] - x3)
        ws[3] = x4 + alpha * (y[3] - x4)
        if beta != 0.0:
            ws[2] += beta * (y[0] - x1) / dt
            ws[3] += beta * (y[1] - x2) / dt
    x1, x2, x3, x4 = ws[0], ws[1], ws[2], ws[3]
    for j in range(pred):
        u = _command(cmd, t - pred + j)
        x1, x2, x3, x4 = _k.step_scalar(x1, x2, x3, x4, u, p, dt, method)
    out[0], out[1], out[2], out[3] = x1, x2, x3, x4
