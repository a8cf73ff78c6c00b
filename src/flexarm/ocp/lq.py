"""The one time-varying affine LQ solver (difference Riccati equation) that Newton, TV-LQR and MPC share.

Notes
-----
Solves, over N stages with Δx_0 given,

.. math::
    \\min \\sum_{t=0}^{N-1} \\tfrac12 [Δx_t; Δu_t]^T [[Q_t, S_t^T], [S_t, R_t]] [Δx_t; Δu_t]
      + q_t^T Δx_t + r_t^T Δu_t \\; + \\tfrac12 Δx_N^T Q_T Δx_N + q_T^T Δx_N
    \\quad \\text{s.t.}\\quad Δx_{t+1} = A_t Δx_t + B_t Δu_t + c_t .

With P_N = Q_T, p_N = q_T and, backwards, Q_uu = R + BᵀPB, Q_ux = S + BᵀPA, q_u = r + Bᵀ(p + Pc):

    K_t = −Q_uu⁻¹ Q_ux,   σ_t = −Q_uu⁻¹ q_u,
    P_t = Q + AᵀPA + Q_uxᵀ K_t,   p_t = q + Aᵀ(p + Pc) + Q_uxᵀ σ_t,

and the optimal input is the feedback law **Δu_t = K_t Δx_t + σ_t** (the sign used throughout
flexarm: a tracking controller applies u_t = u*_t + K_t (x_t − x*_t)). P_t, p_t define the optimal
cost-to-go ½ΔxᵀP_tΔx + p_tᵀΔx (+ const). Report §2.3 and §4.1.

Given the dynamics' second derivatives F_zz, the sweep is DDP's: stage t's Hessian [[Q, Sᵀ], [S, R]]
gets Σ_i p_{t+1,i} ∂²F_i/∂z² (z = (x, u)) as it is reached, so the exact Newton's curvature is weighted by
the value function's gradient, which the closed-loop recursion p_t = q + Kᵀr + (A + BK)ᵀp_{t+1}
(c = 0) keeps bounded, rather than by the open-loop co-state λ_t = q + Aᵀλ_{t+1}, which amplifies
round-off along an unstable stretch. Stage Hessians may then be indefinite: the problem is still convex
in the inputs as long as every Q_uu,t is positive.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexarm import _kernels as _k


class NotConvexError(ValueError):
    """Some Q_uu,t = R + BᵀPB (+ curvature) is not positive: the LQ problem has no minimum in the inputs.
    ``stage`` is the first such t met by the backward sweep (the last in time)."""

    def __init__(self, stage: int):
        super().__init__(f"LQ problem not convex: R + BᵀPB is not positive definite at stage {stage}")
        self.stage = stage


@dataclass(frozen=True)
class LQSolution:
    """The solution of the LQ problem of the module header.

    Attributes
    ----------
    K : (N, m, n) ndarray
        Feedback gains K_t (Δu_t = K_t Δx_t + σ_t).
    sigma : (N, m) ndarray
        Feed-forward terms σ_t.
    P : (N+1, n, n) ndarray
        Cost-to-go Hessians P_t (P_N = Q_T); (1, n, n), P_0 alone, in Newton's fused direction.
    p : (N+1, n) ndarray
        Cost-to-go gradients p_t (p_N = q_T); (1, n), p_0 alone, in Newton's fused direction.
    dxs : (N+1, n) ndarray
        The optimal Δx_t from Δx_0 = dx0, by the forward pass; (1, n), Δx_0 = 0 alone, in Newton's
        fused direction (which needs only Δu and the slope).
    dus : (N, m) ndarray
        The optimal Δu_t.
    """

    K: np.ndarray
    sigma: np.ndarray
    P: np.ndarray
    p: np.ndarray
    dxs: np.ndarray
    dus: np.ndarray


def stagewise(M, N: int, shape: tuple[int, ...], name: str) -> np.ndarray:
    """A constant (shape) or time-varying (N, *shape) weight as the kernels take it: contiguous
    (N, *shape), or (1, *shape) for a constant."""
    arr = np.asarray(M, dtype=float)
    if arr.shape == shape:
        arr = arr[None]
    elif arr.shape not in ((N,) + shape, (1,) + shape):
        raise ValueError(f"{name} must have shape {shape} or {(N,) + shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return np.ascontiguousarray(arr)


def solve_lq(A, B, Q, R, Q_T, q=None, r=None, q_T=None, S=None, c=None, dx0=None,
             out: LQSolution | None = None, du_bounds=None, F_zz=None) -> LQSolution:
    """Solve the affine LQ problem above.

    Parameters
    ----------
    A, B : (N, n, n), (N, n, m) ndarray
        The dynamics, with n = 4, m = 1: the kernel is compiled for the arm's sizes.
    Q : (n, n) or (N, n, n) ndarray
        State weights.
    R : (m, m) or (N, m, m) ndarray
        Input weights.
    Q_T : (n, n) ndarray
        The last state's weight.
    q, r, q_T, S, c, dx0 : ndarray, optional
        (N, n), (N, m), (n,), (m, n) or (N, m, n), (N, n), (n,); zero when omitted.
    out : LQSolution, optional
        An LQSolution of the same sizes to write into (a solver calling this repeatedly reuses one:
        fresh multi-megabyte arrays cost page faults at every call). It is returned.
    du_bounds : (lo, hi), optional
        Each (N, 1): a box on the feed-forward σ_t, as in control-limited DDP (a clamped stage gets
        K_t = 0); ``dus`` is then the forward pass of that clamped policy.
    F_zz : (N, n, n+m, n+m) ndarray, optional
        ∂²F_i/∂z² of the dynamics at each stage, contracted in the sweep with p_{t+1} and added to stage
        t's Hessian (DDP, see Notes above). Without it the sweep is the plain one, to the bit.

    Returns
    -------
    LQSolution
        ``out`` when given, else new arrays.

    Raises
    ------
    NotConvexError
        If some Q_uu,t is not positive definite (a ValueError naming the stage).
    ValueError
        On a shape mismatch.
    """
    A = np.ascontiguousarray(A, dtype=float)
    B = np.ascontiguousarray(B, dtype=float)
    if A.ndim != 3 or B.ndim != 3 or A.shape[1:] != (4, 4) or B.shape[1:] != (4, 1) or len(A) != len(B):
        raise ValueError(f"A must be (N, 4, 4) and B (N, 4, 1) (the arm's 4 states, 1 input); "
                         f"got {A.shape} and {B.shape}")
    N, n, m = B.shape
    Q = stagewise(Q, N, (n, n), "Q")
    R = stagewise(R, N, (m, m), "R")
    S = np.zeros((1, m, n)) if S is None else stagewise(S, N, (m, n), "S")
    Q_T = np.ascontiguousarray(np.broadcast_to(np.asarray(Q_T, dtype=float), (n, n)))
    q = _vectors(q, (N, n), "q")
    r = _vectors(r, (N, m), "r")
    c = np.zeros((1, n)) if c is None else _vectors(c, (N, n), "c")
    q_T = _vectors(q_T, (n,), "q_T")
    dx0 = _vectors(dx0, (n,), "dx0")
    if out is None:
        out = LQSolution(K=np.empty((N, m, n)), sigma=np.empty((N, m)), P=np.empty((N + 1, n, n)),
                         p=np.empty((N + 1, n)), dxs=np.empty((N + 1, n)), dus=np.empty((N, m)))
    elif out.K.shape != (N, m, n):
        raise ValueError(f"out has {out.K.shape[0]} stages; the problem has {N}")
    if du_bounds is None:
        lo, hi = np.full((1, 1), -np.inf), np.full((1, 1), np.inf)
    else:
        lo, hi = (_vectors(b, (N, m), name) for b, name in zip(du_bounds, ("du_bounds[0]", "du_bounds[1]")))
    if F_zz is not None:
        F_zz = np.asarray(F_zz, dtype=float)
        if F_zz.shape != (N, n, n + m, n + m):
            raise ValueError(f"F_zz must have shape {(N, n, n + m, n + m)}, got {F_zz.shape}")
        F_zz = np.ascontiguousarray(F_zz)
    bad = _k.lq_backward(A, B, Q, R, S, q, r, c, Q_T, q_T, out.K, out.sigma, out.P, out.p, lo, hi, F_zz)
    if bad >= 0:
        raise NotConvexError(bad)
    _k.lq_forward(A, B, c, out.K, out.sigma, dx0, out.dxs, out.dus)
    return out


def _vectors(v, shape, name):
    if v is None:
        return np.zeros(shape)
    arr = np.asarray(v, dtype=float)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    return np.ascontiguousarray(arr)
