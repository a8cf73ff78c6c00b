"""The immutable description of a trajectory-optimization problem: model, reference, cost, x0."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from flexarm import _kernels as _k
from flexarm.ocp.cost import TrackingCost
from flexarm.model.discretize import SolverModel
from flexarm.errors import ShapeError
from flexarm.ocp.reference import Reference


@dataclass(frozen=True)
class OCProblem:
    """min_u J(x, u) (see ``cost.py``) subject to x_{t+1} = F(x_t, u_t), x_0 fixed.

    Attributes
    ----------
    model : SolverModel
        The discrete model F (a DiscreteModel).
    reference : Reference
        Desired states (T, 4) and inputs (T, 1).
    cost : TrackingCost
        The tracking weights.
    x0 : (4,) ndarray
        Initial state, by default the reference's first state.
    name : str
        A label for results.
    u_max : float or None
        Torque bound |u_t| ≤ u_max [N m] enforced by the solver, or None.
    velocity_max : float or None
        Soft bound |θ̇1|, |θ̇2| ≤ velocity_max [rad/s], or None: J gets
        Σ_t Σ_i ½ ρ max(0, |θ̇_i,t| − velocity_max)².
    velocity_penalty : float
        That ρ.

    Raises
    ------
    ShapeError
        If the reference is not (T, 4), (T, 1) with T ≥ 2, x0 is not a finite (4,), or a time-varying
        weight's stages do not match T − 1.
    ValueError
        If u_max or velocity_max is not positive and finite, or velocity_penalty is not positive.
    """

    model: SolverModel
    reference: Reference
    cost: TrackingCost
    x0: np.ndarray | None = None
    name: str = ""
    u_max: float | None = None
    velocity_max: float | None = None
    velocity_penalty: float = 1e6

    def __post_init__(self):
        ref = self.reference
        if ref.xs.ndim != 2 or ref.xs.shape[1] != 4 or ref.us.shape != (ref.xs.shape[0], 1):
            raise ShapeError(f"reference must hold xs (T, 4) and us (T, 1); got {ref.xs.shape}, {ref.us.shape}")
        if ref.T < 2:
            raise ShapeError(f"horizon must have at least 2 samples, got {ref.T}")
        x0 = ref.xs[0] if self.x0 is None else np.asarray(self.x0, dtype=float)
        if x0.shape != (4,) or not np.all(np.isfinite(x0)):
            raise ShapeError(f"x0 must be a finite state of shape (4,), got {x0!r}")
        object.__setattr__(self, "x0", x0)
        if self.u_max is not None and not (np.isfinite(self.u_max) and self.u_max > 0):
            raise ValueError(f"u_max must be a positive number of N m or None, got {self.u_max!r}")
        if self.velocity_max is not None and not (np.isfinite(self.velocity_max) and self.velocity_max > 0):
            raise ValueError(f"velocity_max must be a positive number of rad/s or None, got {self.velocity_max!r}")
        if not self.velocity_penalty > 0:
            raise ValueError(f"velocity_penalty must be > 0, got {self.velocity_penalty!r}")
        for W, name in ((self.cost.Q, "Q"), (self.cost.R, "R")):
            if W.ndim == 3 and W.shape[0] != ref.T - 1:
                raise ShapeError(f"time-varying {name} has {W.shape[0]} stages; the horizon has {ref.T - 1}")

    @property
    def T(self) -> int:
        """Horizon [samples]: the reference's length."""
        return self.reference.T

    @property
    def dt(self) -> float:
        """The model's step [s]."""
        return self.model.dt

    @property
    def soft_bound(self) -> tuple[float, float]:
        """(velocity_max, velocity_penalty) as the kernels take them: (inf, 0) for no bound."""
        return (np.inf, 0.0) if self.velocity_max is None else (float(self.velocity_max), float(self.velocity_penalty))

    def velocity_curvature(self, xs) -> np.ndarray | None:
        """The soft velocity bound's Gauss-Newton curvature ρ on the active samples: (T, 2), or None."""
        if self.velocity_max is None:
            return None
        return self.velocity_penalty * (np.abs(xs[:, 2:]) > self.velocity_max)

    @property
    def bound(self) -> float:
        """u_max, or inf for the kernels when there is none."""
        return np.inf if self.u_max is None else float(self.u_max)

    @cached_property
    def weights(self) -> tuple[np.ndarray, np.ndarray]:
        """(Qs, Rs) as the kernels take them: (T-1 or 1, 4, 4), (T-1 or 1, 1, 1); computed once."""
        return self.cost.stage_weights(self.T)

    def cost_of(self, xs, us) -> float:
        """J of a trajectory (xs (T, 4), us [N m] with at least T-1 rows), with the soft velocity bound."""
        Qs, Rs = self.weights
        return _k.tracking_cost(xs, us, self.reference.xs, self.reference.us, Qs, Rs, self.cost.Q_T, *self.soft_bound)

    def gradients(self, xs, us) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q (T-1, 4), r (T-1, 1), q_T (4,)): the cost's gradients (with the soft velocity bound's) at a
        trajectory xs (T, 4), us (at least T-1 rows)."""
        Qs, Rs = self.weights
        return _k.tracking_gradients(xs, us, self.reference.xs, self.reference.us, Qs, Rs, self.cost.Q_T,
                                     *self.soft_bound)

    def truncated(self, T: int) -> "OCProblem":
        """The same problem on the first T samples (time-varying weights cut likewise)."""
        if not 2 <= T <= self.T:
            raise ValueError(f"truncation length must be in [2, {self.T}], got {T}")
        ref = self.reference
        cut = lambda a: None if a is None else a[:T]
        new_ref = Reference(xs=ref.xs[:T], us=ref.us[:T], name=ref.name, transition=ref.transition,
                            xs_model=cut(ref.xs_model), us_model=cut(ref.us_model))
        Q = self.cost.Q[: T - 1] if self.cost.Q.ndim == 3 else self.cost.Q
        R = self.cost.R[: T - 1] if self.cost.R.ndim == 3 else self.cost.R
        return OCProblem(self.model, new_ref, TrackingCost(Q, R, self.cost.Q_T), self.x0, self.name, self.u_max,
                         self.velocity_max, self.velocity_penalty)
