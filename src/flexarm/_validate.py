"""Input checks shared by the public wrappers: shapes, finiteness, clear messages."""
import numpy as np

from flexarm.errors import ShapeError


def as_state(x, name: str = "x") -> np.ndarray:
    """A length-4 finite float array."""
    arr = np.asarray(x, dtype=float)
    if arr.shape != (4,):
        raise ShapeError(f"{name} must be a state of shape (4,), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ShapeError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def as_input(u, name: str = "u") -> float:
    """A scalar or length-1 finite input, returned as a float."""
    arr = np.asarray(u, dtype=float)
    if arr.shape not in ((), (1,)):
        raise ShapeError(f"{name} must be a scalar or shape (1,), got shape {arr.shape}")
    value = float(arr.reshape(()))
    if not np.isfinite(value):
        raise ShapeError(f"{name} must be finite, got {value}")
    return value


def as_inputs(us, name: str = "us") -> np.ndarray:
    """An (N, 1) finite input trajectory; a 1-D array of length N is accepted."""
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
    """A (T, 4) finite state trajectory."""
    arr = np.asarray(xs, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise ShapeError(f"{name} must have shape (T, 4), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.argmax(~np.all(np.isfinite(arr), axis=1)))
        raise ShapeError(f"{name} must be finite; row {bad} is {arr[bad].tolist()}")
    return np.ascontiguousarray(arr)
