"""The one success test's compiled core: a state within the tolerance of the goal, angle differences wrapped
into [−π, π) (:mod:`flexarm.sim.goal` builds every status and score on it).
"""
import numpy as np
from numba import njit


@njit(cache=True)
def wrap(d: float) -> float:
    """An angle difference [rad] wrapped into [−π, π)."""
    return (d + np.pi) % (2.0 * np.pi) - np.pi


@njit(cache=True)
def within(x, goal, eps) -> bool:
    """True when the state x (4,) is strictly within eps (4,) of goal (4,), angle differences wrapped."""
    for i in range(4):
        d = x[i] - goal[i]
        if i < 2:
            d = wrap(d)
        if not abs(d) < eps[i]:  # also False for NaN
            return False
    return True


@njit(cache=True)
def first_within(xs, goal, eps, start, stop) -> int:
    """The first sample t in [start, stop) with xs[t] within eps of goal, or -1."""
    for t in range(start, stop):
        if within(xs[t], goal, eps):
            return t
    return -1
