"""A stand-in for the double_pendulum suite's controller base class (controller/abstract_controller.py), as
much of it as a controller written for the suite relies on: init() and reset() calling the subclass's
init_() and reset_(), and get_control_output(x, t) returning get_control_output_'s torques on both joints.
flexarm's tests use it in place of the suite, which is not on the package index."""
import numpy as np


class AbstractController:
    def __init__(self):
        self.initialized = False

    def init(self):
        self.init_()
        self.initialized = True

    def init_(self):
        pass

    def reset(self):
        self.reset_()

    def reset_(self):
        pass

    def get_control_output(self, x, t=None):
        return np.asarray(self.get_control_output_(x, t), dtype=float)

    def get_control_output_(self, x, t=None):
        raise NotImplementedError
