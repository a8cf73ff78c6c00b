"""The quadratic tracking cost of docs/problems.md: its validated weights (:class:`TrackingCost`, which
are also its Hessians), its value and its gradients (the sums run in the compiled kernels).

.. math::
    J = \\sum_{t=0}^{T-2} \\tfrac12‖x_t − \\bar x_t‖²_{Q_t} + \\tfrac12‖u_t − \\bar u_t‖²_{R_t}
        + \\tfrac12‖x_{T-1} − \\bar x_{T-1}‖²_{Q_T}
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexarm import _kernels as _k
from flexarm.ocp.lq import stagewise


def as_weight(W, shape, name):
    """A validated weight matrix: constant ``shape`` or time-varying (N, *shape) as float arrays.

    Parameters
    ----------
    W : array_like
        The matrix, its diagonal (1-D of length ``shape[0]``), or a stack of matrices (N, *shape).
    shape : tuple of int
        The matrix shape, (4, 4) for state weights or (1, 1) for input weights.
    name : str
        For the messages.

    Returns
    -------
    ndarray
        ``shape`` or (N, *shape).

    Raises
    ------
    ValueError
        If the shape does not fit, or the matrix is not finite, symmetric and positive semi-definite
        (to a relative 1e-12).
    """
    arr = np.asarray(W, dtype=float)
    if arr.ndim == 1 and arr.shape[0] == shape[0]:
        arr = np.diag(arr)
    if arr.shape[-2:] != shape or arr.ndim not in (2, 3):
        raise ValueError(f"{name} must be {shape} (or its diagonal) or time-varying (T-1, *{shape}), "
                         f"got shape {np.shape(W)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    sym = np.swapaxes(arr, -1, -2)
    if not np.allclose(arr, sym):
        raise ValueError(f"{name} must be symmetric")
    lowest = np.linalg.eigvalsh(arr).min()
    if lowest < -1e-12 * max(1.0, np.abs(arr).max()):
        given = np.diag(arr).tolist() if arr.ndim == 2 and np.allclose(arr, np.diag(np.diag(arr))) else None
        raise ValueError(f"{name} must be positive semi-definite, got "
                         + (f"the diagonal {given}" if given is not None else f"an eigenvalue {lowest:.4g}"))
    return arr


@dataclass(frozen=True)
class TrackingCost:
    """The weights of the tracking cost J of the module header.

    Attributes
    ----------
    Q : (4, 4) or (T-1, 4, 4) ndarray
        State weight of the stages t < T-1, positive semi-definite.
    R : (1, 1) or (T-1, 1, 1) ndarray
        Input weight, positive definite.
    Q_T : (4, 4) ndarray
        Weight of the last state x_{T-1}, constant.

    A 1-D array is read as a diagonal, a scalar R as (1, 1).

    Raises
    ------
    ValueError
        If a weight has the wrong shape, is not finite, symmetric and positive semi-definite, or R is
        not positive definite.
    """

    Q: np.ndarray
    R: np.ndarray
    Q_T: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "Q", as_weight(self.Q, (4, 4), "Q"))
        object.__setattr__(self, "R", as_weight(np.atleast_1d(self.R), (1, 1), "R"))
        object.__setattr__(self, "Q_T", as_weight(self.Q_T, (4, 4), "Q_T"))
        if self.Q_T.ndim != 2:
            raise ValueError(f"Q_T must be (4, 4), got {self.Q_T.shape}")
        if np.linalg.eigvalsh(self.R).min() <= 0:
            raise ValueError("R must be positive definite")

    def stage_weights(self, T: int) -> tuple[np.ndarray, np.ndarray]:
        """(Qs, Rs) for the kernels: (T-1, ·, ·) when time-varying, (1, ·, ·) when constant."""
        return stagewise(self.Q, T - 1, (4, 4), "Q"), stagewise(self.R, T - 1, (1, 1), "R")

    def value(self, xs, us, xs_ref, us_ref) -> float:
        """J of states xs (T, 4) and inputs us (at least T-1 rows, [N m]) against the reference
        (xs_ref (T, 4), us_ref (T, 1)); no velocity bound."""
        Qs, Rs = self.stage_weights(xs.shape[0])
        return _k.tracking_cost(xs, us, xs_ref, us_ref, Qs, Rs, self.Q_T, np.inf, 0.0)

    def gradients(self, xs, us, xs_ref, us_ref) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q (T-1, 4), r (T-1, 1), q_T (4,)): ∂J/∂x_t, ∂J/∂u_t for t < T-1, and ∂J/∂x_{T-1}."""
        Qs, Rs = self.stage_weights(xs.shape[0])
        return _k.tracking_gradients(xs, us, xs_ref, us_ref, Qs, Rs, self.Q_T, np.inf, 0.0)
