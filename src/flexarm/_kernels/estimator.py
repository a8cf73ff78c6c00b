"""A state estimator for a sampled law, on the controller's nominal model and its own commands.

Two parts, each off at its neutral setting:

* a velocity filter: the measured angles are taken as they are (the boards' noise is on the velocities),
  the velocities blended, v̂_t = v_pred + α (v_meas − v_pred), where v_pred is the nominal model's step
  from the previous estimate under the command applied then (α = 1: the measurement itself);
* delay compensation: the measurement is assumed ``pred`` samples old, and the estimate is carried that
  many samples forward through the commands given since (pred = 0: none).

The same compiled function serves the batched kernels and the controller called sample by sample.
"""
from numba import njit

from flexarm import _kernels as _k


@njit(cache=True)
def estimate(y, t, cmd, xhat, p, dt, method, alpha, pred, out):
    """The state the law acts on at sample t, into out (4,).

    Parameters
    ----------
    y : (4,) the measurement at t;  t : the sample;  cmd : (≥ t,) the commands given at 0 … t−1 [N m]
    xhat : (4,) the filtered estimate of the measured state, updated in place (its value at t − 1 on entry)
    p, dt, method : the nominal model's parameter vector, step [s] and integrator (0 Euler, 1 RK4)
    alpha : the velocity filter's gain in (0, 1];  pred : the assumed measurement delay [samples]
    """
    if t == 0 or alpha >= 1.0:
        for i in range(4):
            xhat[i] = y[i]
    else:
        k = t - 1 - pred  # the command that drove the measured state from t − 1 to t
        u = cmd[k] if k >= 0 else 0.0
        x1, x2, x3, x4 = _k.step_scalar(xhat[0], xhat[1], xhat[2], xhat[3], u, p, dt, method)
        xhat[0], xhat[1] = y[0], y[1]
        xhat[2] = x3 + alpha * (y[2] - x3)
        xhat[3] = x4 + alpha * (y[3] - x4)
    x1, x2, x3, x4 = xhat[0], xhat[1], xhat[2], xhat[3]
    for j in range(pred):
        k = t - pred + j
        u = cmd[k] if k >= 0 else 0.0
        x1, x2, x3, x4 = _k.step_scalar(x1, x2, x3, x4, u, p, dt, method)
    out[0], out[1], out[2], out[3] = x1, x2, x3, x4
