"""The RealAIGym boards of the double_pendulum suite, with the suite's semantics (read from its code):
robustness v2, performance v2 and the global-policy board, for the pendubot and the acrobot; flexarm's
controllers for them, runnable by another harness through :func:`make_controller`; and :func:`score`, which
puts anyone's controller (``reset()``, ``tau = c(t, x)``) on a board."""
from flexarm.benchmark.boards import BOARDS, score
from flexarm.benchmark.controllers import make_controller
from flexarm.control.designs import CONTROLLERS
from flexarm.benchmark.robustness_v2 import RobustnessV2

__all__ = ["BOARDS", "CONTROLLERS", "RobustnessV2", "make_controller", "score"]
