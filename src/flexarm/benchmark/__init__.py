"""The RealAIGym boards of the double_pendulum suite, with the suite's semantics (read from its code):
robustness v2 and performance v2 for the pendubot, and flexarm's controllers for them, runnable by
another harness through :func:`make_controller`."""
from flexarm.benchmark.controllers import CONTROLLERS, make_controller
from flexarm.benchmark.robustness_v2 import RobustnessV2

__all__ = ["CONTROLLERS", "RobustnessV2", "make_controller"]
