"""Board controllers designed for the boards: a swing-up planned with the boards' own trade-offs and a
torque margin, tracked by TV-LQR that runs smoothly into the LQR at the top.

The baseline tracks the report's swing-up (planned to ride the 6 N m limit and to follow the report's
curve), which leaves its feedback no authority and scores poorly on torque and smoothness. A design here
plans from the hanging arm towards upright with a cost that weighs what the boards weigh (the angles'
distance from the top, the velocities, the torque) and a bound ``u_plan`` below the actuator's, so the
feedback keeps ``limit − u_plan`` for itself; the TV-LQR's final weight is the top LQR's cost-to-go.
Every number is a field: :mod:`flexarm.benchmark.tuning` searches them on the boards.
"""
from __future__ import annotations

import functools
from dataclasses import asdict, dataclass, replace

import numpy as np

from flexarm.control.designs.schedule import schedule
from flexarm.model.arm import TwoLinkArm
from flexarm.model.discretize import discretize
from flexarm.ocp.cost import TrackingCost
from flexarm.ocp.newton import NewtonOptions, solve_regularized_then_exact
from flexarm.ocp.problem import OCProblem
from flexarm.ocp.rate import refine_rate
from flexarm.ocp.reference import resonant_swing_up
from flexarm.presets import PLANTS


@dataclass(frozen=True)
class MarginDesign:
    """A swing-up plan with margin and its TV-LQR. Defaults: the values the board search chose."""

    name: str = "tvlqr-margin"
    horizon: float = 3.0
    """Length of the plan [s]; the LQR at the top holds the rest of a board's run."""
    u_plan: float = 3.0
    """The plan's torque bound [N m], below the actuator's: the feedback's margin."""
    Q: tuple[float, ...] = (1.0, 1.0, 0.1, 0.1)
    """The plan's state weight (diagonal), towards upright at rest."""
    R: float = 4.0
    """The plan's torque weight."""
    Q_T: tuple[float, ...] = (1e4, 1e4, 1e3, 1e3)
    """The plan's final weight: arrive upright at rest."""
    Q_track: tuple[float, ...] = (1e4, 1e4, 100.0, 100.0)
    """TV-LQR's and the top LQR's state weight (diagonal)."""
    R_track: float = 1.0
    """TV-LQR's and the top LQR's torque weight."""
    Q_top: tuple[float, ...] | None = None
    """The top LQR's state weight (diagonal), None: ``Q_track``; the swing and the top may want other gains."""
    R_top: float | None = None
    """The top LQR's torque weight, None: ``R_track``."""
    alpha: float = 1.0
    """The velocity filter's gain of the estimator (1: the measured velocity as it is)."""
    beta: float = 0.0
    """The estimator's gain of the measured angles' innovation on the velocities (0: none)."""
    pred: int = 0
    """The measurement delay the estimator compensates [samples] (0: none)."""
    max_delay: int = 0
    """The largest measurement delay the estimator identifies online and compensates [samples] (0: none;
    in place of ``pred``)."""
    rate: float = 0.0
    """The plan's torque-rate weight W: ½ W Σ (u_t − u_{t−1})² added to its cost
    (:func:`flexarm.ocp.rate.refine_rate`; 0: none), for the boards' torque smoothness."""
    guess_amplitude: float = 1.0
    """The amplitude [N m] of the resonant initial guess the plan starts from."""

    def __post_init__(self):
        # the plan's other numbers are checked where they are used (the problem, the estimator); its length here,
        # before it sizes any array
        if not 0 < self.horizon <= MAX_HORIZON:
            raise ValueError(f"horizon must be a plan length in (0, {MAX_HORIZON}] s, got {self.horizon!r}")

    def describe(self) -> dict:
        return asdict(self)


MAX_HORIZON = 60.0
"""The longest plan a design may ask for [s]: the longest board's run."""


DESIGNS = {
    "tvlqr-margin": MarginDesign(),
    # `flexarm tune --fix Q_angle=1 --fix horizon=3 --trials 120 --finalists 8` (sampler seed 0; the space it was
    # searched in, before the margin space proposed the plan's angle weight and length) on robustness v2's reduced
    # grid with seed 1, its best eight and the trials tied with the eighth re-scored on the full grid with seed 3
    # and the best of those kept: its trial 114 at five digits; reported on seeds 0 and 2
    "tvlqr-robust": MarginDesign(
        name="tvlqr-robust", u_plan=3.2469, R=3.8251, Q=(1.0, 1.0, 0.14357, 0.14357),
        Q_track=(312.46, 312.46, 107.07, 107.07), R_track=53.448, Q_top=(772.79, 772.79, 57.058, 57.058),
        R_top=43.534, alpha=0.58019, pred=10),
    # `flexarm tune --objective performance` (80 trials): the best of performance v2, which has no seeds
    "tvlqr-smooth": MarginDesign(
        name="tvlqr-smooth", u_plan=3.115, R=10.035, Q=(1.0, 1.0, 0.311, 0.311), Q_track=(3645.5, 3645.5, 14.96, 14.96),
        R_track=83.21, Q_top=(85.711, 85.711, 109.29, 109.29), R_top=40.043, alpha=0.597, pred=2),
    # tvlqr-smooth's design with the plan's torque rate weighed (``rate``), searched for performance v2 by optuna's
    # TPE over tuning.propose's space plus the rate (200 trials, seed 0), then around the best with Q_T's scale,
    # the horizon and the guess's amplitude (150 trials, seed 1); a script beside `flexarm tune`, whose space had
    # no rate then. Many designs of that search score 0.7000-0.7003. Its row is found again by `flexarm tune --space
    # rate --base tvlqr-smooth --objective performance --trials 350` (other numbers, 0.70030)
    "tvlqr-rate": MarginDesign(
        name="tvlqr-rate", horizon=2.941, u_plan=3.942, Q=(1.8164, 1.8164, 0.81318, 0.81318), R=17.058,
        Q_T=(18591.0, 18591.0, 1859.1, 1859.1), Q_track=(1915.0, 1915.0, 50.092, 50.092), R_track=96.903,
        Q_top=(29.693, 29.693, 136.22, 136.22), R_top=60.630, alpha=0.31160, pred=0, rate=44038.0,
        guess_amplitude=0.8720),
    # `flexarm tune --preset dp-acrobot-c1.1 --trials 200 --finalists 8` (robustness, sampler seed 0) on the acrobot's
    # reduced robustness v2 grid with seed 1: its trial 57, second there and the finalists' best on the full grid
    # with seed 3 (first found as the best trial of the same search without finalists, on another machine's path);
    # reported on the full grid with seeds 0 and 2
    "tvlqr-acrobot": MarginDesign(  # at full precision: five digits move its plan to another optimum
        name="tvlqr-acrobot", horizon=4.0, u_plan=2.7819857226124367, R=4.87059744252484,
        Q=(3.6451225210151303, 3.6451225210151303, 0.023119728051609244, 0.023119728051609244),
        Q_track=(729.4838133274168, 729.4838133274168, 43.02876600823109, 43.02876600823109),
        R_track=0.9214155875783057, Q_top=(59.2521026664891, 59.2521026664891, 40.33936722483789, 40.33936722483789),
        R_top=10.9246310341958, alpha=0.20161097626323005, pred=7),
    # `flexarm tune --space rate --preset dp-acrobot-c1.1 --objective performance --trials 60 --name
    # tvlqr-acrobot-rate` (sampler seed 0, from tvlqr-rate's numbers): its best trial, 20, at full precision;
    # performance v2 0.668 on the acrobot (robustness v2 0.615 on seeds 0 and 2). The acrobot champion's plan
    "tvlqr-acrobot-rate": MarginDesign(
        name="tvlqr-acrobot-rate", horizon=3.3699964912887848, u_plan=2.9526530829021884,
        Q=(0.12579850700648773, 0.12579850700648773, 0.010772431199747141, 0.010772431199747141), R=2.1368090779436524,
        Q_T=(66139.32416103805, 66139.32416103805, 6613.932416103804, 6613.932416103804),
        Q_track=(514.9909065675603, 514.9909065675603, 1.7751078326414205, 1.7751078326414205),
        R_track=0.5353688313445172, Q_top=(86.64891372474321, 86.64891372474321, 781.1721732183338, 781.1721732183338),
        R_top=0.5916917019564941, alpha=0.7307533671228196, rate=8893.70823881977, guess_amplitude=0.6442683995296756),
}
"""The designs selectable by name (``flexarm benchmark --controller``)."""


TRACKING_FIELDS = ("Q_track", "R_track", "Q_top", "R_top", "alpha", "beta", "pred", "max_delay")
"""The fields of a design its plan does not read (its feedback's and estimator's)."""


def plan(design: MarginDesign, preset: str):
    """(problem, solution): the design's swing-up on the preset's arm, solved by regularized then exact
    Newton from the hanging arm's resonance. Raises ValueError if it does not converge. Kept for the next
    call with a design of the same plan (the controllers built on it only read it): the boards' builds, the
    NMPC's warm start, the hand-over and a search's trials over the feedback all plan it once."""
    neutral = MarginDesign()
    return _plan(replace(design, **{f: getattr(neutral, f) for f in TRACKING_FIELDS}), preset)


@functools.lru_cache(maxsize=16)
def _plan(design: MarginDesign, preset: str):
    pr = PLANTS[preset]
    T = int(round(design.horizon / pr.dt)) + 1
    # planned (and so modelled by the controllers built on the plan) without the arm's Coulomb friction: the
    # acrobot champion's plan through dp-acrobot-v3's arctan(100 v) converges, but the design built on it scores no
    # better on that plant's global board (README: what limits the acrobot's global board)
    model = discretize(TwoLinkArm(replace(pr.params, cf1=0.0, cf2=0.0)), pr.dt, pr.integrator)
    cost = TrackingCost(np.diag(design.Q), np.array([[design.R]]), np.diag(design.Q_T))
    problem = OCProblem(model, resonant_swing_up(pr.params, pr.dt, T, design.guess_amplitude), cost, name=design.name,
                        u_max=design.u_plan)
    sol = solve_regularized_then_exact(problem, NewtonOptions(max_iter=150, keep_iterates=False))
    if not sol.success:
        raise ValueError(f"the {design.name} plan on {preset!r} did not converge ({sol.message})")
    if design.rate > 0:  # the same plan with the torque rate weighed as well (K, σ: those of the plan without)

        xs, us, J, _, status = refine_rate(problem, sol.xs, sol.us, design.rate)
        if status == "max_iterations":
            raise ValueError(f"the {design.name} plan's torque-rate refinement did not converge on {preset!r}")
        sol = replace(sol, xs=xs, us=us, cost=J)
    return problem, sol


def build(design: MarginDesign, preset: str, n_steps: int, planned=None):
    """The design's board controller over ``n_steps`` steps (its plan solved here unless ``planned``)."""

    problem, sol = planned if planned is not None else plan(design, preset)
    return schedule(problem.model, sol.xs, sol.us, design.Q_track, design.R_track, n_steps,
                    PLANTS[preset].torque_limit, design.name, alpha=design.alpha, pred=design.pred,
                    max_delay=design.max_delay, beta=design.beta,
                    top=None if design.Q_top is None and design.R_top is None else
                    (design.Q_top or design.Q_track, design.R_track if design.R_top is None else design.R_top))
