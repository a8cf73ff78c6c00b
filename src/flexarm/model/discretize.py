"""Discrete-time models x⁺ = F(x, u) from the continuous arm: forward Euler (the report's) or RK4.

Notes
-----
Euler: F(x, u) = x + dt f(x, u), A = I + dt ∂f/∂x, B = dt ∂f/∂u (report §1.3–1.4).
RK4: the classical four-stage scheme; its Jacobians and second derivatives are propagated exactly
through the stages. Trajectory-level functions run as one compiled kernel each.
"""
from __future__ import annotations

from enum import Enum
from typing import Protocol

import numpy as np

from flexarm import _kernels as K
from flexarm._kernels.layout import EULER, RK4
from flexarm._validate import as_input, as_inputs, as_state, as_states
from flexarm.errors import ShapeError
from flexarm.model.arm import TwoLinkArm
from flexarm.physics.params import ArmParams


class Integrator(str, Enum):
    """The discretization of ẋ = f(x, u) over one step dt."""

    EULER = "euler"
    RK4 = "rk4"

    @property
    def code(self) -> int:
        """The kernels' code of this integrator (``method``)."""
        return _CODES[self]


_CODES = {Integrator.EULER: EULER, Integrator.RK4: RK4}


class DiscreteModel:
    """A discretized arm: ``step``, ``jacobians``, ``hessian`` at one point; ``rollout`` and
    ``linearize`` along whole trajectories. Build it with :func:`euler` or :func:`rk4`.

    Parameters
    ----------
    arm : TwoLinkArm
        The continuous model.
    dt : float
        The step [s], finite and positive.
    integrator : Integrator or {'euler', 'rk4'}
        The scheme.

    Raises
    ------
    TypeError
        If ``arm`` is not a TwoLinkArm.
    ValueError
        If ``dt`` is not a positive finite number or ``integrator`` is unknown.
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
        """The arm's ArmParams."""
        return self.arm.params

    def step(self, x, u) -> np.ndarray:
        """x⁺ = F(x, u) (4,) from state x (4,) and torque u [N m] (scalar or (1,)), held over one step dt."""
        out = np.empty(4)
        K.step(as_state(x), as_input(u), self._p, self.dt, self._method, out)
        return out

    def jacobians(self, x, u) -> tuple[np.ndarray, np.ndarray]:
        """(A = ∂F/∂x (4, 4), B = ∂F/∂u (4, 1)) at state x (4,) and torque u [N m]."""
        A, B = np.empty((4, 4)), np.empty((4, 1))
        K.step_jac(as_state(x), as_input(u), self._p, self.dt, self._method, A, B, np.zeros((7, 4, 5)))
        return A, B

    def hessian(self, x, u) -> np.ndarray:
        """∂²F_i/∂z² (4, 5, 5), z = (x, u), at state x (4,) and torque u [N m]."""
        H = np.empty((4, 5, 5))
        K.step_hess(as_state(x), as_input(u), self._p, self.dt, self._method, H)
        return H

    def rollout(self, x0, us) -> np.ndarray:
        """States (N+1, 4) from x0 (4,) under torques us (N, 1) [N m] (a 1-D array of N is accepted).
        May contain inf/NaN if the arm blows up: check before use."""
        return K.rollout(as_state(x0, "x0"), as_inputs(us), self._p, self.dt, self._method)

    def linearize(self, xs, us) -> tuple[np.ndarray, np.ndarray]:
        """(As (N, 4, 4), Bs (N, 4, 1)) at (xs[t], us[t]) for the N = len(us) inputs;
        xs has N or N+1 rows (a trailing state is ignored)."""
        xs, us = as_states(xs), as_inputs(us)
        if xs.shape[0] not in (us.shape[0], us.shape[0] + 1):
            raise ShapeError(f"xs has {xs.shape[0]} rows; expected len(us) = {us.shape[0]} or one more")
        return K.linearize(xs, us, self._p, self.dt, self._method)

    @property
    def kernel_params(self) -> tuple[np.ndarray, float, int]:
        """(p (12,), dt [s], method code): what the compiled kernels take for this model, so that a
        solver can call kernels that fuse the model's passes with others (Newton's backward sweep)."""
        return self._p, self.dt, self._method

    # The solvers' entry points (the SolverModel protocol): arrays already validated, C-contiguous and
    # preallocated by the caller, so a Newton iteration allocates nothing.
    def linearize_into(self, xs, us, As, Bs) -> None:
        """A_t, B_t at (xs[t], us[t]) for t < N = len(us) into As (N, 4, 4), Bs (N, 4, 1)."""
        K.linearize_into(xs, us, self._p, self.dt, self._method, As, Bs)

    def hessians_into(self, xs, us, out) -> None:
        """∂²F/∂z² at (xs[t], us[t]), z = (x, u), for t < N = len(us) into out (N, 4, 5, 5)."""
        K.step_hessians_into(xs, us, self._p, self.dt, self._method, out)

    def closed_loop_into(self, xs, us, K_, sigma, gamma, xs_new, us_new, u_max=np.inf) -> int:
        """The closed-loop update u⁺_t = clip(u_t + γσ_t + K_t(x⁺_t − x_t), ±u_max), x⁺_{t+1} = F(x⁺_t, u⁺_t)
        from x⁺_0 = xs[0] (Newton's update; with γ = 0 and K the TV-LQR gains, tracking of (xs, us)).

        Parameters
        ----------
        xs : (T, 4) ndarray
            The trajectory the update starts from (only xs[0] and the deviations from it matter).
        us : (T-1, 1) ndarray
            Its inputs [N m].
        K_ : (T-1, 1, 4) ndarray
            Feedback gains (columns in N m/rad for the angles, N m s/rad for the velocities).
        sigma : (T-1, 1) ndarray
            Feed-forward direction [N m].
        gamma : float
            Step along ``sigma``.
        xs_new : (T, 4) ndarray
            Receives the new states (NaN after a blow-up).
        us_new : (T-1, 1) ndarray
            Receives the new inputs [N m].
        u_max : float
            Torque bound [N m]; inf for none.

        Returns
        -------
        int
            The first sample whose state is not finite, or -1.
        """
        return K.closed_loop_rollout(xs, us, K_, sigma, gamma, self._p, self.dt, self._method, xs_new, us_new,
                                     u_max)


class SolverModel(Protocol):
    """What the solvers (Newton, the continuation) need of a discretized model: :class:`DiscreteModel`
    has it, and so can a test double (a linear model whose Newton converges in one step). A model that
    also has :attr:`DiscreteModel.kernel_params` gets Newton's fused kernels; any other takes each
    direction as these methods' separate passes."""

    dt: float
    integrator: Integrator
    params: ArmParams | None

    def rollout(self, x0, us) -> np.ndarray:
        """States (N+1, 4) from x0 (4,) under inputs us (N, 1); see :meth:`DiscreteModel.rollout`."""
        ...

    def linearize_into(self, xs, us, As, Bs) -> None:
        """A_t, B_t into As (N, 4, 4), Bs (N, 4, 1); see :meth:`DiscreteModel.linearize_into`."""
        ...

    def hessians_into(self, xs, us, out) -> None:
        """∂²F/∂z² into out (N, 4, 5, 5); see :meth:`DiscreteModel.hessians_into`."""
        ...

    def closed_loop_into(self, xs, us, K_, sigma, gamma, xs_new, us_new, u_max=np.inf) -> int:
        """The closed-loop update into xs_new, us_new; see :meth:`DiscreteModel.closed_loop_into`."""
        ...


def euler(arm: TwoLinkArm, dt: float = 1e-3) -> DiscreteModel:
    """Forward-Euler discretization (the report's and the default) of ``arm`` with step dt [s]."""
    return DiscreteModel(arm, dt, Integrator.EULER)


def rk4(arm: TwoLinkArm, dt: float = 1e-3) -> DiscreteModel:
    """Classical four-stage Runge-Kutta discretization of ``arm`` with step dt [s]."""
    return DiscreteModel(arm, dt, Integrator.RK4)


def discretize(arm: TwoLinkArm, dt: float = 1e-3, integrator: Integrator | str = "euler") -> DiscreteModel:
    """Discretize ``arm`` with step dt [s] by name: ``integrator`` is 'euler' or 'rk4'."""
    return DiscreteModel(arm, dt, integrator)
