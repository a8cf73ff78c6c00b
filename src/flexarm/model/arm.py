"""The continuous-time model of the two-link arm with torque on joint 1 (report §1.1–1.2).

State ``x = [θ1, θ2, θ̇1, θ̇2]`` [rad, rad/s]: θ1 from the downward vertical, θ2 relative to link 1.
Input ``u`` [N m], the torque on joint 1.

Notes
-----
.. math::  M(θ) θ̈ + C(θ, θ̇) + F(θ̇) + G(θ) = B u

with M = [[a + 2b cos θ2, c + b cos θ2], [c + b cos θ2, c + h]] (h: a motor inertia's share),
C = [−b sin θ2 θ̇2 (θ̇2 + 2θ̇1), b sin θ2 θ̇1²], G = [d sin θ1 + e sin(θ1+θ2), e sin(θ1+θ2)],
F_i = f_i θ̇_i + cf_i arctan(100 θ̇_i), and B = (1, 0) (a pendubot) or (0, 1) (an acrobot). The dynamics
and their derivatives are generated symbolically (tools/generate_derivatives.py).
"""
from __future__ import annotations

import numpy as np

from flexarm import _kernels as K
from flexarm._validate import as_input, as_state
from flexarm.physics._generated import lagrange_terms
from flexarm.physics.params import ArmParams


class TwoLinkArm:
    """The continuous model ẋ = f(x, u) for one parameter set, with exact first and second derivatives.

    Parameters
    ----------
    params : ArmParams, optional
        The physical parameters (default: ``ArmParams()``, the report's set 3).

    Raises
    ------
    TypeError
        If ``params`` is not an ArmParams.

    Examples
    --------
    >>> arm = TwoLinkArm(ArmParams())
    >>> arm.f([0.0, 0.0, 0.0, 0.0], 0.0)
    array([0., 0., 0., 0.])
    """

    def __init__(self, params: ArmParams | None = None):
        self.params = params if params is not None else ArmParams()
        if not isinstance(self.params, ArmParams):
            raise TypeError(f"params must be an ArmParams, got {type(self.params).__name__}")
        self._p = self.params.vector()

    def __repr__(self) -> str:
        return f"TwoLinkArm({self.params!r})"

    @property
    def p(self) -> np.ndarray:
        """The kernels' parameter vector (12,) (a copy; :meth:`ArmParams.vector`)."""
        return self._p.copy()

    def f(self, x, u) -> np.ndarray:
        """ẋ = f(x, u) (4,) [rad/s, rad/s, rad/s², rad/s²] at state x (4,) and torque u [N m] (scalar or (1,)).

        Raises
        ------
        ShapeError
            If x or u has the wrong shape or is not finite.
        """
        out = np.empty(4)
        K.cont_f(as_state(x), as_input(u), self._p, out)
        return out

    def jacobians(self, x, u) -> tuple[np.ndarray, np.ndarray]:
        """The Jacobians (∂f/∂x (4, 4), ∂f/∂u (4, 1)) at state x (4,) and torque u [N m] (scalar or (1,))."""
        J = np.empty((4, 5))
        K.cont_jac(as_state(x), as_input(u), self._p, J)
        return J[:, :4].copy(), J[:, 4:].copy()

    def hessian(self, x, u) -> np.ndarray:
        """The second derivatives ∂²f_i/∂z² (4, 5, 5), z = (x, u), at state x (4,) and torque u [N m];
        entry [i, j, k] is ∂²f_i/∂z_j∂z_k."""
        H = np.empty((4, 5, 5))
        K.cont_hess(as_state(x), as_input(u), self._p, H, np.empty(50))
        return H

    # The terms of the Euler-Lagrange equation, for users (the generated source's, as every kernel's).
    def _terms(self, x) -> tuple:
        x = as_state(x)
        return lagrange_terms(x[0], x[1], x[2], x[3], self._p)

    def mass_matrix(self, theta2: float) -> np.ndarray:
        """M(θ2) (2, 2) [kg m²] = [[a + 2b cos θ2, c + b cos θ2], [c + b cos θ2, c + h]] at θ2 [rad] (h: the
        motor's share, zero without a motor inertia)."""
        m11, m12, m22 = self._terms([0.0, theta2, 0.0, 0.0])[:3]
        return np.array([[m11, m12], [m12, m22]])

    def coriolis(self, x) -> np.ndarray:
        """C(θ, θ̇) (2,) [N m] = [−b sin θ2 θ̇2 (θ̇2 + 2θ̇1), b sin θ2 θ̇1²] at state x (4,)."""
        return np.array(self._terms(x)[3:5])

    def gravity(self, theta) -> np.ndarray:
        """G(θ) (2,) [N m] = [d sin θ1 + e sin(θ1 + θ2), e sin(θ1 + θ2)] at the angles ``theta`` = (θ1, θ2)
        [rad] (a state's first two entries; a full state is accepted)."""
        return np.array(self._terms([theta[0], theta[1], 0.0, 0.0])[7:9])

    def friction(self, x) -> np.ndarray:
        """F(θ̇) (2,) [N m] = f_i θ̇_i + cf_i arctan(100 θ̇_i): viscous and Coulomb friction at state x (4,)."""
        return np.array(self._terms(x)[5:7])

    def actuation(self) -> np.ndarray:
        """B (2,): the joint torques per unit input, (1, 0) for a pendubot, (0, 1) for an acrobot."""
        return np.array([1.0, 0.0]) if self.params.actuated == 1 else np.array([0.0, 1.0])

    def energy(self, xs) -> np.ndarray:
        """Total mechanical energy (...,) [J] of states (..., 4): ½ θ̇ᵀ M θ̇ − d cos θ1 − e cos(θ1 + θ2)
        (zero potential at the pivot's height), with M and the potential of the generated source."""
        xs = np.asarray(xs, dtype=float)
        flat = xs.reshape(-1, 4)
        out = np.empty(len(flat))
        for i, x in enumerate(flat):
            m11, m12, m22 = lagrange_terms(x[0], x[1], 0.0, 0.0, self._p)[:3]
            # G = ∂V/∂θ with V = −d cos θ1 − e cos(θ1 + θ2): G1 at θ1 − π/2 is V itself
            potential = lagrange_terms(x[0] - np.pi / 2, x[1], 0.0, 0.0, self._p)[7]
            w1, w2 = x[2], x[3]
            out[i] = 0.5 * (m11 * w1 * w1 + 2 * m12 * w1 * w2 + m22 * w2 * w2) + potential
        return out.reshape(xs.shape[:-1])

    def joint_positions(self, xs) -> tuple[np.ndarray, np.ndarray]:
        """Elbow and tip positions [m] (..., 2) in a frame with y up, the arm hanging at θ = 0."""
        xs = np.asarray(xs, dtype=float)
        p = self.params
        th1, th12 = xs[..., 0], xs[..., 0] + xs[..., 1]
        elbow = np.stack([p.l1 * np.sin(th1), -p.l1 * np.cos(th1)], axis=-1)
        tip = elbow + np.stack([p.l2 * np.sin(th12), -p.l2 * np.cos(th12)], axis=-1)
        return elbow, tip
