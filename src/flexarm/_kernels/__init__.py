"""Compiled kernels: the dynamics and its derivatives, rollouts and linearizations, LQ sweeps, costs.

Everything here takes plain arrays and floats (never dataclasses) so numba can compile and cache it.
Conventions: ``p = [a, b, c, d, e, f1, f2]`` (see ``ArmParams.vector``), ``method`` is 0 for forward
Euler and 1 for RK4, states are (4,), inputs (1,), trajectories carry time on the first axis.
The public wrappers in ``model/arm.py`` and ``model/discretize.py`` validate inputs and pack results.

Modules: ``layout`` (sizes, codes, compile flags), ``dynamics`` (one state: f, the Euler and RK4 steps
and their derivatives), ``trajectories`` (over a horizon: rollouts, linearization, closed loop),
``riccati`` (the LQ sweeps), ``cost`` (tracking cost, gradients, linear cost): their public names are
re-exported here (``from flexarm import _kernels as _k; _k.<name>``). The compiled control laws and the
closed loop are imported by module: ``estimator``, ``qp`` (the active-set QP), ``mpc`` (the MPCs' laws),
``nmpc`` and ``recovery`` (the NMPC's iteration and recovery step), ``plant`` (the true plant's step),
``goal`` (the success test's core) and ``loop`` (one run or a batch of a gain or QP law).
"""
from flexarm._kernels.cost import linear_cost, tracking_cost, tracking_gradients
from flexarm._kernels.dynamics import (cont_f, cont_hess, cont_jac, coulomb_free, euler_jac, f_scalar, step,
                                       step_hess, step_jac, step_scalar)
from flexarm._kernels.layout import EULER, FAST, NU, NX, NZ, RK4, stage
from flexarm._kernels.riccati import lq_backward, lq_forward
from flexarm._kernels.trajectories import (closed_loop_rollout, linear_closed_loop_rollout, linearize,
                                           linearize_into, rollout, step_hessians_into, weighted_hessians)

__all__ = [
    "EULER", "RK4", "NX", "NU", "NZ", "FAST", "stage",
    "f_scalar", "step_scalar", "step", "cont_f", "cont_jac", "cont_hess", "euler_jac", "coulomb_free",
    "step_jac", "step_hess",
    "rollout", "linearize", "linearize_into", "step_hessians_into", "weighted_hessians",
    "closed_loop_rollout", "linear_closed_loop_rollout",
    "lq_backward", "lq_forward",
    "tracking_cost", "tracking_gradients", "linear_cost",
]
