"""What every tracking controller holds: the trajectory it tracks and its nominal model.

A tracker speaks the controller protocol of :mod:`flexarm.control.law`: at sample t it gets the measured
state y_t (never the true plant's settings) and returns the torque ``control(t, y)``; one whose law a
runner may compile declares it through ``law()``.
"""
from __future__ import annotations

import numpy as np

from flexarm.control.law import Controller


class Tracker(Controller):
    """What every tracking controller holds: the trajectory (x̄ (T, 4), ū (T, 1)), the nominal model
    and its linearization along the trajectory, As (T-1, 4, 4), Bs (T-1, 4, 1).

    Parameters
    ----------
    model : DiscreteModel
        The controller's nominal model (its ``dt`` [s] is the control period).
    xs_ref : (T, 4) array_like
        States to track [rad, rad, rad/s, rad/s], T ≥ 2.
    us_ref : (T, 1) or (T-1, 1) array_like
        Inputs to track [N m]; with T-1 rows the last is repeated.

    Raises
    ------
    ValueError
        If the shapes do not fit or the trajectory is not finite.
    """

    name = "tracker"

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
        """Length of the tracked trajectory [samples]."""
        return self.xs_ref.shape[0]

    def reference(self) -> tuple[np.ndarray, np.ndarray]:
        """(x̄ (T, 4), ū (T, 1)): the trajectory tracked."""
        return self.xs_ref, self.us_ref
