"""The two forms of angle wrapping, the compiled one of the loops and the arrays' one, agree to the bit."""
import numpy as np

from flexarm._kernels.goal import wrap, within
from flexarm.model.angles import wrapped_error


def test_the_compiled_wrap_is_the_arrays_wrap():
    rng = np.random.default_rng(0)
    xs = rng.uniform(-40, 40, (2000, 4))
    goal = np.array([np.pi, 0.0, 0.0, 0.0])
    d = wrapped_error(xs, goal)
    assert np.array_equal(d[:, :2], np.array([[wrap(x[0] - np.pi), wrap(x[1])] for x in xs]))
    assert np.all((-np.pi <= d[:, :2]) & (d[:, :2] < np.pi))
    assert within(np.array([np.pi + 2 * np.pi * 3, 0.1, 0.0, 0.0]), goal, np.array([0.35, 0.35, 1.0, 1.0]))
