"""Time-varying LQR tracking (report §4.1): gains from the difference Riccati equation on the
linearization along the trajectory, u_t = ū_t + K_t (x_t − x̄_t)."""
from __future__ import annotations

import numpy as np

from flexarm.ocp.cost import _as_weight
from flexarm.ocp.lq import solve_lq


class Tracker:
    """What every tracking controller holds: the trajectory (x̄ (T, 4), ū (T, 1)), the nominal model
    and its linearization along the trajectory, As (T-1, 4, 4), Bs (T-1, 4, 1)."""

    name = "tracker"
    solver = ""

    def __init__(self, model, xs_ref, us_ref):
        xs_ref = np.ascontiguousarray(xs_ref, dtype=float)
        us_ref = np.ascontiguousarray(us_ref, dtype=float).reshape(-1, 1)
        T = xs_ref.shape[0]
        if xs_ref.shape != (T, 4) or us_ref.shape[0] not in (T, T - 1) or T < 2:
            raise ValueError(f"reference must be xs (T, 4) and us (T or T-1, 1); got {xs_ref.shape}, {us_ref.shape}")
        if us_ref.shape[0] == T - 1:
            us_ref = np.vstack([us_ref, us_ref[-1:]])
        if not (np.all(np.isfinite(xs_ref)) and np.all(np.isfinite(us_ref))):
            raise ValueError("the reference to track must be finite")
        self.model = model
        self.dt = model.dt
        self.xs_ref, self.us_ref = xs_ref, us_ref
        self.As, self.Bs = model.linearize(xs_ref, us_ref[: T - 1])

    @property
    def T(self) -> int:
        return self.xs_ref.shape[0]

    def reset(self) -> None:
        """Forget any state kept between samples (a new run starts)."""

    def describe(self) -> dict:
        return {"controller": self.name, "solver": self.solver}


class TVLQR(Tracker):
    """TV-LQR tracking: u_t = ū_t + K_t (y_t − x̄_t).

    Parameters
    ----------
    model : the controller's (nominal) DiscreteModel
    xs_ref, us_ref : (T, 4), (T, 1) trajectory to track, usually a Newton Solution's
    Q, R, Q_T : regulator weights (matrices or diagonals); docs/problems.md P3: diag(1e4, 1e4, 100, 100), 1, Q
    """

    name = "tvlqr"
    solver = "riccati"

    def __init__(self, model, xs_ref, us_ref, Q, R, Q_T):
        super().__init__(model, xs_ref, us_ref)
        self.Q, self.R, self.Q_T = (_as_weight(W, s, n) for W, s, n in
                                    ((Q, (4, 4), "Q"), (np.atleast_1d(R), (1, 1), "R"), (Q_T, (4, 4), "Q_T")))
        lq = solve_lq(self.As, self.Bs, self.Q, self.R, self.Q_T)
        self.gains = lq.K      # (T-1, 1, 4); simulate() runs these in one compiled loop
        self.P = lq.P          # (T, 4, 4) cost-to-go, also MPC's terminal cost

    def control(self, t: int, y) -> float:
        return float(self.us_ref[t, 0] + self.gains[t, 0] @ (np.asarray(y) - self.xs_ref[t]))

    def describe(self) -> dict:
        return {**super().describe(), "Q": np.diag(self.Q).tolist(), "R": float(self.R[0, 0]),
                "Q_T": np.diag(self.Q_T).tolist()}
