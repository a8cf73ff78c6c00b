"""The planned recovery's compiled Gauss-Newton step (:class:`flexarm.control.recovery.RecoveryNMPC` calls it)."""
import numpy as np
from numba import njit

from flexarm._kernels.nmpc import rollout_cost, box_lq_step


@njit(cache=True)
def recovery_step(y, xw, uw, cost, ref, Q, R, QT, p, dt, method, u_max, mu, steps, K, A, B, q, r, sig, P, pv,
                  xt, ut, lo, hi):
    """One box-constrained Gauss-Newton step, damped by mu on R, of the plan (xw (N+1, 4), uw (N, 1)) from y,
    whose cost is ``cost``: the first of ``steps`` that lowers it replaces xw, uw (and K, the plan's gains).
    Returns the new cost (``cost`` if no step lowered it, or the LQ step was not convex)."""
    Kt = np.empty_like(K)
    if box_lq_step(xw, uw, ref, Q, R, QT, mu, p, dt, method, u_max, Kt, A, B, q, r, sig, P, pv, lo, hi) >= 0:
        return cost
    K[:] = Kt
    for a in steps:
        c = rollout_cost(y, xw, uw, sig, Kt, a, ref, Q, R, QT, p, dt, method, u_max, xt, ut)
        if c < cost:
            xw[:] = xt
            uw[:, 0] = ut[:, 0]
            return c
    return cost
