"""The canonical problems P1..P5 of problems.md: the only place their numbers are written.

Every number is a default of a frozen config dataclass; ``dataclasses.replace`` (or ``config.py``'s
TOML and ``--set`` overrides) changes any of them.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .cost import TrackingCost
from .discretize import discretize
from .equilibria import equilibrium
from .linesearch import ArmijoOptions
from .model import TwoLinkArm
from .newton import NewtonOptions, solve_continuation, solve_newton
from .params import ArmParams
from .problem import OCProblem
from .reference import point_to_point, swing_up


PROBLEM_NAMES = ("p1", "swingup")


def _diag(*v):
    return tuple(float(x) for x in v)


@dataclass(frozen=True)
class PlanConfig:
    """A trajectory-generation problem: P1 ('p1') or P2 ('swingup'), with every number of problems.md.

    Weights are given by their diagonals. ``tails`` are P2's continuation stages (samples after the
    transition); the full horizon is always the last stage.
    """

    problem: str = "p1"
    params: ArmParams = field(default_factory=ArmParams)
    dt: float = 1e-3
    integrator: str = "euler"
    T: int = 20000
    # P1
    theta1_start_deg: float = -20.0
    theta1_end_deg: float = 30.0
    n_before: int = 7500
    n_transition: int = 5000
    shape: str = "cubic"
    # P2
    n_rest: int = 7500
    n_range: tuple[int, int] = (100, 10000)
    tails: tuple[int, ...] = (400, 800, 1600, 3200, 6400)
    # cost
    Q: tuple[float, ...] = _diag(1000, 1000, 10, 10)
    R: float = 1.0
    Q_T: tuple[float, ...] | None = None
    # Newton
    tol: float = 1e-5
    max_iter: int = 100
    hessian: str = "regularized"
    step0: float = 1.0
    beta: float = 0.7
    c: float = 0.5
    max_armijo_trials: int = 30
    armijo_curve_points: int = 15

    def __post_init__(self):
        if self.problem not in PROBLEM_NAMES:
            raise ValueError(f"unknown problem {self.problem!r}; expected one of {list(PROBLEM_NAMES)}")
        if len(self.Q) != 4 or (self.Q_T is not None and len(self.Q_T) != 4):
            raise ValueError(f"Q and Q_T are diagonals of 4 numbers, got Q = {self.Q!r}, Q_T = {self.Q_T!r}")
        if int(self.T) != self.T or self.T < 2:
            raise ValueError(f"T must be an integer number of samples >= 2, got {self.T!r}")
        self.newton_options  # validates the solver settings now, not at solve time

    @property
    def newton_options(self) -> NewtonOptions:
        return NewtonOptions(
            tol=self.tol, max_iter=self.max_iter, hessian=self.hessian,
            armijo=ArmijoOptions(step0=self.step0, beta=self.beta, c=self.c, max_trials=self.max_armijo_trials),
            initial_rollout="closed_loop" if self.problem == "swingup" else "open_loop",
            armijo_curve_points=self.armijo_curve_points)


P1 = PlanConfig(problem="p1")
P2 = PlanConfig(problem="swingup", Q=_diag(1e5, 1e5, 0.01, 0.01), R=100.0)
PROBLEMS = {"p1": P1, "swingup": P2}


def build_problem(cfg: PlanConfig) -> OCProblem:
    """The OCProblem a PlanConfig describes."""
    arm = TwoLinkArm(cfg.params)
    model = discretize(arm, cfg.dt, cfg.integrator)
    if cfg.problem == "p1":
        start = equilibrium(arm, np.deg2rad(cfg.theta1_start_deg))
        end = equilibrium(arm, np.deg2rad(cfg.theta1_end_deg))
        n_after = cfg.T - cfg.n_before - cfg.n_transition
        if n_after < 0:
            raise ValueError(f"n_before + n_transition = {cfg.n_before + cfg.n_transition} exceeds T = {cfg.T}")
        ref = point_to_point(start, end, cfg.n_before, cfg.n_transition, n_after, cfg.shape)
    else:
        ref = swing_up(cfg.params, cfg.dt, cfg.T, cfg.n_rest, cfg.n_range)
    Q = np.diag(cfg.Q)
    Q_T = Q if cfg.Q_T is None else np.diag(cfg.Q_T)
    return OCProblem(model, ref, TrackingCost(Q, np.array([[cfg.R]]), Q_T), name=cfg.problem)


def continuation_horizons(problem: OCProblem, tails) -> list[int]:
    """P2's stages: the horizon cut ``tail`` samples after the transition, then the full T."""
    end = problem.reference.transition[1] + 1
    return [h for h in (end + int(t) for t in tails) if h < problem.T] + [problem.T]


def solve_plan(cfg: PlanConfig, progress=None):
    """Solve P1 (Newton from the held first reference sample) or P2 (continuation over the horizon,
    started from the reference's model-consistent curve with a closed-loop rollout), as problems.md says.

    Returns (problem, solution). ``progress`` gets (stage, iteration, IterationRecord).
    """
    problem = build_problem(cfg)
    options = cfg.newton_options
    if cfg.problem == "p1":
        cb = None if progress is None else (lambda it, rec: progress(0, it, rec))
        return problem, solve_newton(problem, options, progress=cb)
    ref = problem.reference
    horizons = continuation_horizons(problem, cfg.tails)
    return problem, solve_continuation(problem, horizons, options, guess=(ref.xs_model, ref.us_model),
                                       progress=progress)


@dataclass(frozen=True)
class SimulateConfig:
    """An open-loop simulation: constant torque u [N m] from x0 for ``duration`` seconds."""

    params: ArmParams = field(default_factory=ArmParams)
    x0: tuple[float, ...] = (0.5, -0.5, 0.0, 0.0)
    u: float = 0.0
    duration: float = 5.0
    dt: float = 1e-3
    integrator: str = "euler"

    def __post_init__(self):
        if len(self.x0) != 4:
            raise ValueError(f"x0 must have 4 values (θ1, θ2, θ̇1, θ̇2), got {self.x0!r}")
        if not self.duration > 0:
            raise ValueError(f"duration must be > 0 seconds, got {self.duration!r}")
        if not self.dt > 0 or self.duration / self.dt > 5e7:
            raise ValueError(f"dt = {self.dt!r} must be > 0 and give at most 5e7 steps")
