"""Controllers as users write them, in each convention flexarm reads from a file, and some that are wrong
(tests/app/test_user_controllers.py). Each good one is flexarm's tvlqr-robust underneath. The file imports
its neighbour and defines a dataclass, as a script would: flexarm imports it as one is run."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from suite_standin import AbstractController

from flexarm.benchmark import make_controller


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


@dataclass
class NoneTorque:
    calls: int = 0

    def reset(self):
        self.calls = 0

    def __call__(self, t, x):
        return None


class RaisesMidRun(Called):
    def __call__(self, t, x):
        if t > 0.5:
            raise ZeroDivisionError("the user's own bug")
        return super().__call__(t, x)


class DeclaredNaN(Declared):
    def control(self, k, y):
        return np.nan if k > 100 else super().control(k, y)

    def law(self):
        return None  # called per sample


class Nothing:
    pass


def failing_factory():
    raise RuntimeError("no hardware found")
