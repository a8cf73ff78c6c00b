"""Angles on the circle: the one place a difference of joint angles is wrapped into [−π, π)."""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def wrap(d: float) -> float:
    """An angle difference [rad] wrapped into [−π, π)."""
    return (d + np.pi) % (2.0 * np.pi) - np.pi


def wrapped_error(xs, goal) -> np.ndarray:
    """xs − goal with the angle differences wrapped into [−π, π); xs (..., 4)."""
    d = np.asarray(xs, dtype=float) - goal
    d[..., :2] = (d[..., :2] + np.pi) % (2 * np.pi) - np.pi
    return d
