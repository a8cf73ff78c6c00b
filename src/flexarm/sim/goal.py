"""The one success test of a closed-loop run, and the statuses a run can end with.

``track``, ``score``, the robustness campaigns (single and batched) and the report all judge a run by
:func:`within` here: a state reaches the goal when each component is *strictly* inside its tolerance,
the angles compared after wrapping their difference into [−π, π) (the double-pendulum benchmark suite's
test, with its ε = [0.35, 0.35, 1.0, 1.0] as the default). A run succeeds when it did not stop early and
its final sample reaches the goal, or, with ``any_time``, when some sample after t = 0 does: the start
never counts.
"""
from __future__ import annotations

from enum import Enum

import numpy as np

from flexarm._kernels.goal import first_within, within
from flexarm.presets import TOLERANCE as DEFAULT_TOLERANCE


class RunStatus(str, Enum):
    """How a closed-loop run ended."""

    def __str__(self) -> str:
        return self.value

    SUCCESS = "success"
    """It reached the goal."""
    MISSED = "missed"
    """It ran to the end without reaching the goal."""
    DIVERGED = "diverged"
    """Its state blew up (non-finite, or a speed beyond the plant's ``max_speed``)."""
    SOLVER_FAILED = "solver_failed"
    """The controller's solver failed; the run stopped there."""


def run_status(xs, goal, eps=DEFAULT_TOLERANCE, stopped_at: int = -1, any_time: bool = False,
               solver_failed: bool = False) -> RunStatus:
    """The status of a run with states xs (T, 4) tracking toward ``goal`` (4,).

    ``stopped_at`` is the first sample the run did not reach (-1: it ran to the end); with
    ``solver_failed`` the stop was the controller's solver, otherwise a divergence.
    """
    xs, goal, eps = np.asarray(xs, float), np.asarray(goal, float), np.asarray(eps, float)
    if stopped_at >= 0 and not any_time:
        return RunStatus.SOLVER_FAILED if solver_failed else RunStatus.DIVERGED
    stop = len(xs) if stopped_at < 0 else stopped_at
    if any_time:
        reached = first_within(xs, goal, eps, 1, stop) >= 0
    else:
        reached = len(xs) > 1 and within(xs[-1], goal, eps)
    if reached:
        return RunStatus.SUCCESS
    if stopped_at >= 0:
        return RunStatus.SOLVER_FAILED if solver_failed else RunStatus.DIVERGED
    return RunStatus.MISSED


def final_success(final, stopped_at, goal, eps) -> np.ndarray:
    """Per run of a batch: it ran to the end (stopped_at (R,) < 0) and its final state (R, 4) is within
    eps of goal: the final-sample test of :func:`run_status`, for many runs at once."""
    final, goal, eps = np.asarray(final, float), np.asarray(goal, float), np.asarray(eps, float)
    return np.array([s < 0 and within(f, goal, eps) for f, s in zip(final, stopped_at)], dtype=bool)
