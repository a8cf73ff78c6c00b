"""Closed-loop simulation: the true plant (mismatch, noise, delay, lag, pushes), single and batched
loops, the Trace they return, the one success test, and the metrics of a run."""
from flexarm.sim.goal import DEFAULT_TOLERANCE, RunStatus, run_status
from flexarm.sim.loop import simulate
from flexarm.sim.plant import Plant
from flexarm.sim.trace import Trace

__all__ = ["DEFAULT_TOLERANCE", "RunStatus", "run_status", "simulate", "Plant", "Trace"]
