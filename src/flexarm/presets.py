"""The plant presets: numbers only, the one place they are written (``flexarm presets`` prints them).

Every layer may read this module; it reads only the arm's parameters (:mod:`flexarm.physics.params`). The
canonical problems' numbers are the defaults of :class:`flexarm.ocp.plans.PlanConfig`, the trackers' those
of the command's settings (:mod:`flexarm.app.presets`), the board designs' their tables.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from flexarm.physics.params import ArmParams


def diag(*v) -> tuple[float, ...]:
    """A weight's diagonal as a tuple of floats."""
    return tuple(float(x) for x in v)


UPRIGHT = (math.pi, 0.0, 0.0, 0.0)
"""The boards' goal: upright at rest (θ1 = π from hanging, θ2 = 0, no speed)."""
TOLERANCE = (0.35, 0.35, 1.0, 1.0)
"""|θ1|, |θ2| [rad], |θ̇1|, |θ̇2| [rad/s] of a final error that reaches the goal: the double-pendulum suite's ε,
the one success test's default (:mod:`flexarm.sim.goal`)."""
TRACKING_WEIGHTS = (diag(1e4, 1e4, 100, 100), 1.0)
"""P3's TV-LQR weights (diagonal of Q, R); the baseline board controller tracks with them too."""


@dataclass(frozen=True)
class PlantPreset:
    """A plant selectable by name (``--preset``): its parameters and how it is simulated and limited."""

    description: str
    """What the plant is, in words (``flexarm presets`` prints it)."""
    params: ArmParams
    """Its arm."""
    dt: float
    """Step [s]."""
    integrator: str
    """'euler' or 'rk4'."""
    T: int
    """Horizon [samples]."""
    torque_limit: float | None
    """Torque limit of the actuated joint [N m]: the optimizer's bound and the plant's saturation."""
    n_rest: int
    """Swing-up: samples at rest before the transition."""
    tails: tuple[int, ...]
    """Swing-up: continuation stages [samples after the transition]."""
    swingup_weights: tuple | None = None
    """Swing-up: (Q, R, Q_T) diagonals replacing P2's, or None to keep them."""

    @property
    def duration(self) -> float:
        """Length of the horizon [s]: (T − 1) dt."""
        return (self.T - 1) * self.dt


PLANTS = {
    "report": PlantPreset("the report's set 3 with I2 = I1 (docs/problems.md); Euler at 1 ms over 20 s, no limit",
                          ArmParams(), 1e-3, "euler", 20000, None, 7500, (400, 800, 1600, 3200, 6400)),
    "dp-c1.1": PlantPreset(
        "the pendubot of the double-pendulum benchmark suite, design C.1, model 1.1 (inertias given about the "
        "joints, converted); RK4 at 2 ms over 10 s, 6 N m on joint 1",
        ArmParams.from_joint_inertias(0.031887199591513114, 0.05086984812807257, m1=0.5234602302310271,
                                      m2=0.6255677234174437, l1=0.2, l2=0.3, r1=0.2, r2=0.25569305436052964,
                                      f1=0.0, f2=0.0, g=9.81, gr=6.0),
        0.002, "rk4", 5001, 6.0, 500, (200, 400, 800, 1600)),
}
PLANTS["dp-acrobot-c1.1"] = PlantPreset(
    "the acrobot of the double-pendulum benchmark suite: the same arm (design C.1, model 1.1) with the motor "
    "on joint 2, 6 N m; RK4 at 2 ms; its swing-up is planned over 3 s from the resonance of the hanging arm "
    "(LQR holds the top after it)",
    dataclasses.replace(PLANTS["dp-c1.1"].params, actuated=2), 0.002, "rk4", 1500, 6.0, 0, (),
    swingup_weights=(diag(1, 1, 0.01, 0.01), 1.0, diag(1e4, 1e4, 1e3, 1e3)))

PLANTS["dp-acrobot-v3"] = PlantPreset(
    "the acrobot of the suite's global board as its commit 44d3cc5 has it (leaderboard/acrobot/simulation_v3; its "
    "main branch zeroes what this keeps: that plant is dp-acrobot-c1.1's): design C.1, model 1.0 with its viscous "
    "damping (0.001 N m s/rad on each joint), Coulomb friction (0.16 and 0.12 N m) and motor inertia (6.29e-5 kg "
    "m², gear 6) kept; the motor on joint 2, 6 N m; RK4 at 2 ms",
    ArmParams.from_joint_inertias(0.031887199591513114, 0.05086984812807257, m1=0.5234602302310271,
                                  m2=0.6255677234174437, l1=0.2, l2=0.3, r1=0.2, r2=0.25569305436052964,
                                  f1=0.001, f2=0.001, cf1=0.16, cf2=0.12, Ir=6.287203962819607e-05, g=9.81, gr=6.0,
                                  actuated=2),
    0.002, "rk4", 1500, 6.0, 0, (), swingup_weights=PLANTS["dp-acrobot-c1.1"].swingup_weights)

BENCHMARK_PLANTS = tuple(k for k, v in PLANTS.items() if v.torque_limit is not None)
"""The presets a board runs on and a board controller is built for: the benchmark's plants (those with a
torque limit)."""


def check_benchmark_plant(name: str, why: str = "") -> None:
    """Refuse a preset that is no benchmark plant: ValueError naming it and the ones there are."""
    if name not in BENCHMARK_PLANTS:
        raise ValueError(f"preset {name!r} is not a benchmark plant{why}; expected one of {sorted(BENCHMARK_PLANTS)}")
