"""Test doubles: models whose exact answers are known."""
import numpy as np

from flexarm import _kernels as K
from flexarm.errors import ShapeError
from flexarm.model.discretize import Integrator


class LinearModel:
    """A linear time-invariant model x⁺ = A x + B u with the solvers' model protocol
    (``flexarm.model.discretize.SolverModel``): there Newton's method converges in one step."""

    integrator = Integrator.EULER

    def __init__(self, A, B, dt: float = 1e-3):
        self.A = np.ascontiguousarray(A, dtype=float)
        self.B = np.ascontiguousarray(B, dtype=float).reshape(-1, 1)
        if self.A.shape != (4, 4) or self.B.shape != (4, 1):
            raise ShapeError(f"A must be (4, 4) and B (4, 1), got {self.A.shape} and {self.B.shape}")
        self.dt = float(dt)
        self.params = None

    def rollout(self, x0, us):
        xs = np.empty((len(us) + 1, 4))
        xs[0] = x0
        for t in range(len(us)):
            xs[t + 1] = self.A @ xs[t] + self.B[:, 0] * us[t, 0]
        return xs

    def linearize_into(self, xs, us, As, Bs) -> None:
        As[:], Bs[:] = self.A, self.B

    def hessians_into(self, xs, us, out) -> None:
        out[:] = 0.0

    def closed_loop_into(self, xs, us, K_, sigma, gamma, xs_new, us_new, u_max=np.inf) -> int:
        return K.linear_closed_loop_rollout(self.A, self.B, xs, us, K_, sigma, gamma, xs_new, us_new, u_max)
