"""Input checks shared by the public wrappers: shapes, finiteness, clear messages.

Each function returns its argument as a float array (or float) of the documented shape, and raises
:class:`~flexarm.errors.ShapeError` naming the argument (``name``) and what was wrong: the shape
received, or the first non-finite value or row.
"""
import numpy as np

from flexarm.errors import ShapeError


def as_state(x, name: str = "x") -> np.ndarray:
    """A finite state (4,) [rad, rad, rad/s, rad/s] as a float array."""
    arr = np.asarray(x, dtype=float)
    if arr.shape != (4,):
        raise ShapeError(f"{name} must be a state of shape (4,), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ShapeError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def as_input(u, name: str = "u") -> float:
    """A scalar or length-1 finite input [N m], returned as a float."""
    arr = np.asarray(u, dtype=float)
    if arr.shape not in ((), (1,)):
        raise ShapeError(f"{name} must be a scalar or shape (1,), got shape {arr.shape}")
    value = float(arr.reshape(()))
    if not np.isfinite(value):
        raise ShapeError(f"{name} must be finite, got {value}")
    return value


def as_inputs(us, name: str = "us") -> np.ndarray:
    """A finite input trajectory (N, 1) [N m], C-contiguous; a 1-D array of length N is accepted."""
    arr = np.asarray(us, dtype=float)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[1] != 1:
        raise ShapeError(f"{name} must have shape (N, 1), got shape {np.shape(us)}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.argmax(~np.isfinite(arr[:, 0])))
        raise ShapeError(f"{name} must be finite; row {bad} is {arr[bad].tolist()}")
    return np.ascontiguousarray(arr)


def as_states(xs, name: str = "xs") -> np.ndarray:
    """A finite state trajectory (T, 4), C-contiguous."""
    arr = np.asarray(xs, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise ShapeError(f"{name} must have shape (T, 4), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.argmax(~np.all(np.isfinite(arr), axis=1)))
        raise ShapeError(f"{name} must be finite; row {bad} is {arr[bad].tolist()}")
    return np.ascontiguousarray(arr)
