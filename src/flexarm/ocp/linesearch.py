"""Armijo step-size selection on a scalar function φ(γ) of the step, keeping every trial."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from flexarm.ocp.solution import ArmijoRecord


@dataclass(frozen=True)
class ArmijoOptions:
    """The settings of the Armijo backtracking line search.

    Raises
    ------
    ValueError
        If step0 ≤ 0, beta or c is outside (0, 1), or max_trials is not a positive integer.
    """

    step0: float = 1.0
    """First step tried (γ0)."""
    beta: float = 0.7
    """Shrink factor between trials, in (0, 1)."""
    c: float = 0.5
    """Sufficient-decrease constant, in (0, 1): accept when φ(γ) ≤ φ(0) + c γ φ'(0)."""
    max_trials: int = 30
    """Cap on the trials; past it the line search has failed."""

    def __post_init__(self):
        if not self.step0 > 0:
            raise ValueError(f"ArmijoOptions.step0 must be > 0, got {self.step0!r}")
        for name in ("beta", "c"):
            v = getattr(self, name)
            if not 0 < v < 1:
                raise ValueError(f"ArmijoOptions.{name} must be in (0, 1), got {v!r}")
        if int(self.max_trials) != self.max_trials or self.max_trials < 1:
            raise ValueError(f"ArmijoOptions.max_trials must be a positive integer, got {self.max_trials!r}")


def armijo(phi: Callable[[float], float], phi0: float, slope: float, options: ArmijoOptions,
           curve_points: int = 0, fixed_step: float | None = None) -> ArmijoRecord:
    """Backtrack from step0 by beta until φ(γ) ≤ φ0 + c γ slope; ``accepted`` is 0 when it fails
    (also when slope ≥ 0, which is not a descent direction). With ``fixed_step`` that one step is
    taken (``accepted``) whatever φ is there. ``curve_points`` > 0 first samples φ on a uniform grid
    over [0, step0] for plotting; the last call of φ is always the accepted step's (or the last trial's).

    Parameters
    ----------
    phi : callable
        γ -> the cost after a step γ (inf where the update blows up). Newton's φ leaves its update in
        shared arrays, which is why the order of the calls matters.
    phi0 : float
        φ(0), the current cost.
    slope : float
        φ'(0), the directional derivative ∇J·Δu.
    options : ArmijoOptions
    curve_points : int
        Number of grid samples for the figure (0: none).
    fixed_step : float, optional
        Take this step instead of searching.

    Returns
    -------
    ArmijoRecord
        Every trial with its cost, the accepted step (0: none) and the optional grid.
    """
    curve_steps = curve_costs = None
    if curve_points > 0:
        curve_steps = np.linspace(0.0, options.step0, curve_points)
        curve_costs = np.array([phi0 if g == 0 else phi(g) for g in curve_steps])
    steps, costs = [], []
    accepted = 0.0
    if fixed_step is not None:
        steps, costs, accepted = [fixed_step], [phi(fixed_step)], fixed_step
    elif slope < 0:
        gamma = options.step0
        for _ in range(options.max_trials):
            value = phi(gamma)
            steps.append(gamma)
            costs.append(value)
            if value <= phi0 + options.c * gamma * slope:
                accepted = gamma
                break
            gamma *= options.beta
    return ArmijoRecord(steps_tried=np.array(steps), costs_tried=np.array(costs), phi0=float(phi0),
                        slope=float(slope), accepted=float(accepted), c=options.c,
                        curve_steps=curve_steps, curve_costs=curve_costs)
