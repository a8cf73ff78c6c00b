"""The canonical problems P1 and P2 of docs/problems.md as data, every number a default of
:class:`PlanConfig`; moved onto a plant preset (:func:`with_preset`), built into an OCProblem and solved
(:func:`solve_plan`): what ``flexarm plan`` runs, and the plan the trackers and the baseline board
controller track.
"""
from __future__ import annotations

from typing import get_args

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from flexarm.names import Problem
from flexarm.model.arm import TwoLinkArm
from flexarm.model.discretize import discretize
from flexarm.model.equilibria import equilibrium
from flexarm.ocp.cost import TrackingCost
from flexarm.ocp.newton import NewtonOptions, solve_continuation, solve_newton, solve_regularized_then_exact
from flexarm.ocp.problem import OCProblem
from flexarm.ocp.reference import point_to_point, resonant_swing_up, swing_up
from flexarm.physics.params import ArmParams
from flexarm.presets import PLANTS, diag

PROBLEM_NAMES = get_args(Problem)


@dataclass(frozen=True)
class PlanConfig:
    """A trajectory-generation problem: P1 ('p1') or P2 ('swingup'), with every number of docs/problems.md.

    Weights are given by their diagonals. ``tails`` are P2's continuation stages (samples after the
    transition); the full horizon is always the last stage.
    """

    problem: str = "p1"
    """'p1' (the transition between two equilibria) or 'swingup'."""
    params: ArmParams = field(default_factory=ArmParams)
    """The arm planned for."""
    dt: float = 1e-3
    """Step of the discretization [s]."""
    integrator: str = "euler"
    """'euler' or 'rk4'."""
    T: int = 20000
    """Horizon [samples], at most ``MAX_SAMPLES``."""
    # P1
    theta1_start_deg: float = -20.0
    """P1: θ1 of the start equilibrium [deg] (link 2 hanging: θ2 = −θ1 for the pendubot; the acrobot's
    puts the arm's centre of mass under joint 1, see :mod:`flexarm.model.equilibria`)."""
    theta1_end_deg: float = 30.0
    """P1: θ1 of the end equilibrium [deg]."""
    n_before: int = 7500
    """P1: samples held at the start before the transition."""
    n_transition: int = 5000
    """P1: samples of the transition (the rest of T holds the end)."""
    shape: str = "cubic"
    """P1: the transition's shape, 'cubic', 'quintic' or 'step'."""
    # P2
    n_rest: int = 7500
    """P2: samples at rest before the transition."""
    n_range: tuple[int, int] = (100, 10000)
    """P2: the range searched for the transition's length [samples]."""
    tails: tuple[int, ...] = (400, 800, 1600, 3200, 6400)
    """P2: continuation stages [samples after the transition]."""
    u_max: float | None = None
    """Torque bound inside the optimizer [N m], or None."""
    velocity_max: float | None = None
    """Soft bound on |θ̇1|, |θ̇2| inside the optimizer [rad/s] (penalty ``velocity_penalty``), or None."""
    velocity_penalty: float = 1e6
    """ρ of the soft velocity bound's penalty ½ρ max(0, |θ̇| − velocity_max)²."""
    # cost
    Q: tuple[float, ...] = diag(1000, 1000, 10, 10)
    """Diagonal of the state weight."""
    R: float = 1.0
    """The input weight."""
    Q_T: tuple[float, ...] | None = None
    """Diagonal of the final state's weight (None: Q)."""
    newton: NewtonOptions = field(default_factory=lambda: NewtonOptions(armijo_curve_points=15))
    """The solver's settings: tolerance, Hessian, Armijo line search, initial rollout."""

    def unread(self) -> dict[str, str]:
        """Field -> why this plan does not read it: the other problem's, P2's for the acrobot's swing-up
        (its reference is the resonant one, solved in one go), and velocity_penalty without velocity_max.
        Refused when set, and left out of the config.toml a plan writes."""
        if self.problem == "p1":
            unused = P2_FIELDS
        else:
            unused = P1_FIELDS + (P2_FIELDS if self.params.actuated == 2 else ())
        unused += ("velocity_penalty",) if self.velocity_max is None else ()
        return dict.fromkeys(unused, f"not read by this plan (P1 reads {', '.join(P1_FIELDS)}; the pendubot's P2 "
                                     f"{', '.join(P2_FIELDS)}; velocity_penalty needs velocity_max)")

    def __post_init__(self):
        if self.problem not in PROBLEM_NAMES:
            raise ValueError(f"unknown problem {self.problem!r}; expected one of {list(PROBLEM_NAMES)}")
        if len(self.Q) != 4 or (self.Q_T is not None and len(self.Q_T) != 4):
            raise ValueError(f"Q and Q_T are diagonals of 4 numbers, got Q = {self.Q!r}, Q_T = {self.Q_T!r}")
        if int(self.T) != self.T or self.T < 2:
            raise ValueError(f"T must be an integer number of samples >= 2, got {self.T!r}")
        if self.T > MAX_SAMPLES:
            raise ValueError(f"T = {self.T} samples would need about {self.T * BYTES_PER_SAMPLE / 1e9:.0f} GB of "
                             f"memory; at most {MAX_SAMPLES} samples are accepted")
        for name in ("u_max", "velocity_max"):
            v = getattr(self, name)
            if v is not None and not v > 0:
                raise ValueError(f"{name} must be > 0 (or none for no bound), got {v!r}")
        if not self.dt > 0:
            raise ValueError(f"dt must be > 0 seconds, got {self.dt!r}")


P1_FIELDS = ("theta1_start_deg", "theta1_end_deg", "n_before", "n_transition", "shape")
"""The settings of PlanConfig that only P1 reads."""
P2_FIELDS = ("n_rest", "n_range", "tails")
"""The settings of PlanConfig that only the pendubot's P2 reads."""
MAX_SAMPLES = 5_000_000
"""The longest horizon accepted: a solve keeps about ``BYTES_PER_SAMPLE`` bytes per sample."""
BYTES_PER_SAMPLE = 2500
"""Memory of a Newton solve per sample [bytes]: states, inputs, gains, linearization, workspaces."""

P1 = PlanConfig(problem="p1")
P2 = PlanConfig(problem="swingup", Q=diag(1e5, 1e5, 0.01, 0.01), R=100.0,
                newton=NewtonOptions(initial_rollout="closed_loop", armijo_curve_points=15))
PROBLEMS = {"p1": P1, "swingup": P2}


def with_preset(cfg: PlanConfig, name: str) -> PlanConfig:
    """A PlanConfig moved onto the plant preset ``name``: its parameters, step, integrator, horizon and
    torque limit; P1's constant/transition/constant split and P2's rest and stages follow the horizon, and
    the swing-up takes the preset's own weights where it has them."""
    if name not in PLANTS:
        raise ValueError(f"unknown preset {name!r}; expected one of {sorted(PLANTS)} (see 'flexarm presets')")
    pr = PLANTS[name]
    T = pr.T
    cfg = dataclasses.replace(cfg, params=pr.params, dt=pr.dt, integrator=pr.integrator, T=T,
                              n_before=int(round(0.375 * T)), n_transition=int(round(0.25 * T)),
                              n_rest=pr.n_rest, tails=pr.tails, u_max=pr.torque_limit)
    if cfg.problem == "swingup" and pr.swingup_weights is not None:
        Q, R, Q_T = pr.swingup_weights
        cfg = dataclasses.replace(cfg, Q=Q, R=R, Q_T=Q_T)
    return cfg


def build_problem(cfg: PlanConfig) -> OCProblem:
    """The OCProblem a PlanConfig describes: its discretized arm, reference curve (P1's blend between
    two equilibria or P2's swing-up), tracking cost and bounds.

    Raises
    ------
    ValueError
        If P1's n_before + n_transition exceeds T, or the reference cannot be built from the config.
    """
    arm = TwoLinkArm(cfg.params)
    model = discretize(arm, cfg.dt, cfg.integrator)
    if cfg.problem == "p1":
        start = equilibrium(arm, np.deg2rad(cfg.theta1_start_deg))
        end = equilibrium(arm, np.deg2rad(cfg.theta1_end_deg))
        n_after = cfg.T - cfg.n_before - cfg.n_transition
        if n_after < 0:
            raise ValueError(f"n_before + n_transition = {cfg.n_before + cfg.n_transition} exceeds T = {cfg.T}")
        ref = point_to_point(start, end, cfg.n_before, cfg.n_transition, n_after, cfg.shape)
    elif cfg.params.actuated == 2:
        ref = resonant_swing_up(cfg.params, cfg.dt, cfg.T)
    else:
        ref = swing_up(cfg.params, cfg.dt, cfg.T, cfg.n_rest, cfg.n_range)
    Q = np.diag(cfg.Q)
    Q_T = Q if cfg.Q_T is None else np.diag(cfg.Q_T)
    return OCProblem(model, ref, TrackingCost(Q, np.array([[cfg.R]]), Q_T), name=cfg.problem, u_max=cfg.u_max,
                     velocity_max=cfg.velocity_max, velocity_penalty=cfg.velocity_penalty)


def continuation_horizons(problem: OCProblem, tails) -> list[int]:
    """P2's stages: the horizon cut ``tail`` samples after the transition, then the full T."""
    end = problem.reference.transition[1] + 1
    return [h for h in (end + int(t) for t in tails) if h < problem.T] + [problem.T]


def solve_plan(cfg: PlanConfig, progress=None, figures: bool = False):
    """Solve P1 (Newton from the held first reference sample) or P2 (continuation over the horizon,
    started from the reference's model-consistent curve with a closed-loop rollout), as docs/problems.md says.

    Parameters
    ----------
    cfg : PlanConfig
    progress : called with (stage, iteration, IterationRecord) after each direction, or None
    figures : collect what the plan's figures draw, as ``cfg.newton`` says: each iterate's (xs, us)
        (``keep_iterates``) and the cost sampled along each line search (``armijo_curve_points``, one
        extra rollout a sample: about two thirds of P1's solve time). False (the default): neither is
        collected; the iterates, costs and solution are the same, to the bit.

    Returns
    -------
    (problem, solution)
    """
    problem = build_problem(cfg)
    options = cfg.newton if figures else dataclasses.replace(cfg.newton, keep_iterates=False, armijo_curve_points=0)
    if cfg.problem == "p1":
        cb = None if progress is None else (lambda it, rec: progress(0, it, rec))
        return problem, solve_newton(problem, options, progress=cb)
    ref = problem.reference
    if cfg.params.actuated == 2:
        return problem, solve_regularized_then_exact(problem, options, progress=progress)
    horizons = continuation_horizons(problem, cfg.tails)
    return problem, solve_continuation(problem, horizons, options, guess=(ref.xs_model, ref.us_model),
                                       progress=progress)


def nominal_plan(problem: str, preset: str | None = None, params: ArmParams | None = None) -> PlanConfig:
    """The canonical plan ``problem`` moved onto plant ``preset`` (None: the report's arm), on ``params``
    when given: the plan that ``track`` and ``robustness`` solve before tracking it."""
    if problem not in PROBLEMS:
        raise ValueError(f"unknown problem {problem!r}; expected one of {list(PROBLEMS)}")
    cfg = PROBLEMS[problem] if preset is None else with_preset(PROBLEMS[problem], preset)
    return cfg if params is None else dataclasses.replace(cfg, params=params)
