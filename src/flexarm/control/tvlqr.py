"""Time-varying LQR tracking (report §4.1): gains from the difference Riccati equation on the
linearization along the trajectory, u_t = ū_t + K_t (x_t − x̄_t)."""
from __future__ import annotations

import numpy as np

from flexarm.control.law import GainLaw
from flexarm.control.tracker import Tracker
from flexarm.ocp.cost import as_weight
from flexarm.ocp.lq import solve_lq


class TVLQR(Tracker):
    """TV-LQR tracking: u_t = ū_t + K_t (y_t − x̄_t).

    Parameters
    ----------
    model : DiscreteModel
        The controller's (nominal) model.
    xs_ref, us_ref : (T, 4), (T or T-1, 1) ndarray
        The trajectory to track, usually a Newton Solution's.
    Q, R, Q_T : ndarray or float
        Regulator weights (matrices or diagonals); docs/problems.md P3: diag(1e4, 1e4, 100, 100), 1, Q.

    Attributes
    ----------
    gains : (T-1, 1, 4) ndarray
        The gains K_t.
    P : (T, 4, 4) ndarray
        The cost-to-go (MPC's terminal weight).

    Raises
    ------
    ValueError
        If the trajectory or a weight is malformed; NotConvexError if the Riccati sweep fails.
    """

    name = "tvlqr"
    solver = "riccati"

    def __init__(self, model, xs_ref, us_ref, Q, R, Q_T):
        super().__init__(model, xs_ref, us_ref)
        self.Q, self.R, self.Q_T = (as_weight(W, s, n) for W, s, n in
                                    ((Q, (4, 4), "Q"), (np.atleast_1d(R), (1, 1), "R"), (Q_T, (4, 4), "Q_T")))
        lq = solve_lq(self.As, self.Bs, self.Q, self.R, self.Q_T)
        self.gains = lq.K      # (T-1, 1, 4)
        self.P = lq.P          # (T, 4, 4) cost-to-go, also MPC's terminal cost

    def law(self) -> GainLaw:
        """TV-LQR is a fixed gain schedule."""
        return GainLaw(self.xs_ref, self.us_ref, self.gains, self.limit)

    def control(self, t: int, y) -> float:
        """ū_t + K_t (y − x̄_t) [N m] at sample t from the measured state y (4,)."""
        return float(self.us_ref[t, 0] + self.gains[t, 0] @ (np.asarray(y) - self.xs_ref[t]))

    def describe(self) -> dict:
        """Name, solver and the weights' diagonals, as plain data."""
        return {**super().describe(), "Q": np.diag(self.Q).tolist(), "R": float(self.R[0, 0]),
                "Q_T": np.diag(self.Q_T).tolist()}
