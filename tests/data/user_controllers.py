"""Controllers as users write them, in each convention flexarm reads from a file, and some that are wrong
(tests/app/test_user_controllers.py). Each good one is flexarm's tvlqr-robust underneath."""
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from suite_standin import AbstractController  # noqa: E402

from flexarm.benchmark import make_controller  # noqa: E402


def protocol():
    """A factory of a controller of flexarm's protocol (built a sample longer than the board's run)."""
    return make_controller("tvlqr-robust", "dp-c1.1")


class SuiteStyle(AbstractController):
    """The suite's convention: both joints' torques from get_control_output(x, t), init() before a run."""

    def __init__(self):
        super().__init__()
        self.c = make_controller("tvlqr-robust", "dp-c1.1")

    def init_(self):
        self.c.reset()

    def get_control_output_(self, x, t=None):
        return np.array([self.c(t, x), 0.0])


class Called:
    """reset() and tau = c(t, x)."""

    def __init__(self):
        self.c = make_controller("tvlqr-robust", "dp-c1.1")

    def reset(self):
        self.c.reset()

    def __call__(self, t, x):
        return self.c(t, x)


called = Called()
"""An object, not a factory."""


class ThreeTorques(SuiteStyle):
    def get_control_output_(self, x, t=None):
        return np.zeros(3)


class NaNAfterASecond(Called):
    def __call__(self, t, x):
        return np.nan if t > 1.0 else super().__call__(t, x)


class SuiteNaN(SuiteStyle):
    def get_control_output_(self, x, t=None):
        return np.array([np.nan if t > 1.0 else self.c(t, x), 0.0])


class Nothing:
    pass


def failing_factory():
    raise RuntimeError("no hardware found")


class Declared:
    """flexarm's protocol declared, not inherited: control(k, y), law(), reset() and dt."""

    def __init__(self):
        self.c = protocol()
        self.dt = self.c.dt

    def reset(self):
        self.c.reset()

    def control(self, k, y):
        return self.c.control(k, y)

    def law(self):
        return self.c.law()
