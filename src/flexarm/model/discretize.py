"""Discrete-time models x⁺ = F(x, u) from the continuous arm: forward Euler (the report's) or RK4.

Notes
-----
Euler: F(x, u) = x + dt f(x, u), A = I + dt ∂f/∂x, B = dt ∂f/∂u (report §1.3–1.4).
RK4: the classical four-stage scheme; its Jacobians and second derivatives are propagated exactly
through the stages. Trajectory-level functions run as one compiled kernel each.
"""
from __future__ import annotations

from enum import Enum

import numpy as np

from flexarm import _kernels as K
from flexarm._validate import as_input, as_inputs, as_state, as_states
from flexarm.errors import ShapeError
from flexarm.model.arm import TwoLinkArm


class Integrator(str, Enum):
    EULER = "euler"
    RK4 = "rk4"


_CODES = {Integrator.EULER: K.EULER, Integrator.RK4: K.RK4}


class DiscreteModel:
    """A discretized arm: ``step``, ``jacobians``, ``hessian`` at one point; ``rollout`` and
    ``linearize`` along whole trajectories. Build it with :func:`euler` or :func:`rk4`.
    """

    def __init__(self, arm: TwoLinkArm, dt: float, integrator: Integrator | str):
        if not isinstance(arm, TwoLinkArm):
            raise TypeError(f"arm must be a TwoLinkArm, got {type(arm).__name__}")
        try:
            dt = float(dt)
        except (TypeError, ValueError):
            raise ValueError(f"dt must be a number of seconds, got {dt!r}") from None
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
        try:
            self.integrator = Integrator(integrator)
        except ValueError:
            raise ValueError(f"integrator must be 'euler' or 'rk4', got {integrator!r}") from None
        self.arm = arm
        self.dt = dt
        self._method = _CODES[self.integrator]
        self._p = arm.params.vector()

    def __repr__(self) -> str:
        return f"DiscreteModel({self.arm.params!r}, dt={self.dt}, integrator='{self.integrator.value}')"

    @property
    def params(self):
        return self.arm.params

    def step(self, x, u) -> np.ndarray:
        """x⁺ (4,) from x (4,) and u (scalar or (1,))."""
        out = np.empty(4)
        K.step(as_state(x), as_input(u), self._p, self.dt, self._method, out)
        return out

    def jacobians(self, x, u) -> tuple[np.ndarray, np.ndarray]:
        """(A (4, 4), B (4, 1)) at (x, u)."""
        A, B = np.empty((4, 4)), np.empty((4, 1))
        K.step_jac(as_state(x), as_input(u), self._p, self.dt, self._method, A, B, np.zeros((7, 4, 5)))
        return A, B

    def hessian(self, x, u) -> np.ndarray:
        """∂²F/∂z² (4, 5, 5), z = (x, u)."""
        H = np.empty((4, 5, 5))
        K.step_hess(as_state(x), as_input(u), self._p, self.dt, self._method, H)
        return H

    def rollout(self, x0, us) -> np.ndarray:
        """States (N+1, 4) from x0 (4,) under inputs us (N, 1). May contain inf/NaN if the arm blows up."""
        return K.rollout(as_state(x0, "x0"), as_inputs(us), self._p, self.dt, self._method)

    def linearize(self, xs, us) -> tuple[np.ndarray, np.ndarray]:
        """(As (N, 4, 4), Bs (N, 4, 1)) at (xs[t], us[t]) for the N = len(us) inputs;
        xs has N or N+1 rows (a trailing state is ignored)."""
        xs, us = as_states(xs), as_inputs(us)
        if xs.shape[0] not in (us.shape[0], us.shape[0] + 1):
            raise ShapeError(f"xs has {xs.shape[0]} rows; expected len(us) = {us.shape[0]} or one more")
        return K.linearize(xs, us, self._p, self.dt, self._method)

    def weighted_hessians(self, xs, us, lams) -> np.ndarray:
        """Σ_i λ_{t+1,i} ∂²F_i/∂z² for t < len(us): (N, 5, 5). lams has N+1 rows."""
        return K.weighted_hessians(as_states(xs), as_inputs(us), np.ascontiguousarray(lams, dtype=float),
                                   self._p, self.dt, self._method)

    # Unchecked kernel entry points for the solvers (arrays already validated and contiguous).
    def _linearize(self, xs, us):
        return K.linearize(xs, us, self._p, self.dt, self._method)

    def _linearize_into(self, xs, us, As, Bs) -> None:
        K.linearize_into(xs, us, self._p, self.dt, self._method, As, Bs)

    def _weighted_hessians(self, xs, us, lams):
        return K.weighted_hessians(xs, us, lams, self._p, self.dt, self._method)

    def _closed_loop(self, xs, us, K_, sigma, gamma, xs_new, us_new, u_max=np.inf) -> int:
        return K.closed_loop_rollout(xs, us, K_, sigma, gamma, self._p, self.dt, self._method, xs_new, us_new,
                                     u_max)


class LinearModel:
    """A linear time-invariant model x⁺ = A x + B u with the solver interface of DiscreteModel, for
    checking the solvers where the exact answer is known (Newton then converges in one step)."""

    integrator = Integrator.EULER

    def __init__(self, A, B, dt: float = 1e-3):
        self.A = np.ascontiguousarray(A, dtype=float)
        self.B = np.ascontiguousarray(B, dtype=float).reshape(-1, 1)
        if self.A.shape != (4, 4) or self.B.shape != (4, 1):
            raise ShapeError(f"A must be (4, 4) and B (4, 1), got {self.A.shape} and {self.B.shape}")
        self.dt = float(dt)
        self.params = None

    def _linearize(self, xs, us):
        N = us.shape[0]
        return np.repeat(self.A[None], N, axis=0), np.repeat(self.B[None], N, axis=0)

    def _linearize_into(self, xs, us, As, Bs) -> None:
        As[:], Bs[:] = self.A, self.B

    def _weighted_hessians(self, xs, us, lams):
        return np.zeros((us.shape[0], 5, 5))

    def _closed_loop(self, xs, us, K_, sigma, gamma, xs_new, us_new, u_max=np.inf) -> int:
        return K.linear_closed_loop_rollout(self.A, self.B, xs, us, K_, sigma, gamma, xs_new, us_new, u_max)


def euler(arm: TwoLinkArm, dt: float = 1e-3) -> DiscreteModel:
    """Forward-Euler discretization (the report's and the default), dt in seconds."""
    return DiscreteModel(arm, dt, Integrator.EULER)


def rk4(arm: TwoLinkArm, dt: float = 1e-3) -> DiscreteModel:
    """Classical Runge-Kutta discretization, dt in seconds."""
    return DiscreteModel(arm, dt, Integrator.RK4)


def discretize(arm: TwoLinkArm, dt: float = 1e-3, integrator: Integrator | str = "euler") -> DiscreteModel:
    """Discretize by name: ``integrator`` is 'euler' or 'rk4'."""
    return DiscreteModel(arm, dt, integrator)
