"""Angles on the circle: a difference of joint angles wrapped into [−π, π), for arrays of states. The
compiled loops wrap one difference at a time with :func:`flexarm._kernels.goal.wrap`, the same formula
(tests/model/test_angles.py holds the two together)."""
from __future__ import annotations

import numpy as np


def wrap_angles(a):
    """Angles (or their differences) [rad], any shape, wrapped into [−π, π)."""
    return (a + np.pi) % (2 * np.pi) - np.pi


def wrapped_error(xs, goal) -> np.ndarray:
    """xs − goal with the angle differences wrapped into [−π, π); xs (..., 4)."""
    d = np.asarray(xs, dtype=float) - goal
    d[..., :2] = wrap_angles(d[..., :2])
    return d
