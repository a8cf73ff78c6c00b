"""The commands' settings of P3..P5 of docs/problems.md (tracking, the robustness campaign's trackers) and
of the open-loop simulation: the only place their numbers are written (P1 and P2 are
:mod:`flexarm.ocp.plans`', the plants :mod:`flexarm.presets`').

Every number is a default of a frozen config dataclass, or of the solver options nested in it
(:class:`~flexarm.control.MPCOptions`): the dataclasses are the configuration's schema.
``dataclasses.replace`` (or :mod:`flexarm.app.config`'s TOML and ``--set`` overrides) changes any of
them; :mod:`flexarm.app.pipeline` turns them into results.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from flexarm.control.mpc import MPCOptions, refuse_riccati_bounds
from flexarm.ocp.plans import PROBLEM_NAMES
from flexarm.physics.params import ArmParams
from flexarm.presets import PLANTS, TRACKING_WEIGHTS, check_benchmark_plant, diag
from flexarm.sim.goal import DEFAULT_TOLERANCE


@dataclass(frozen=True)
class SimulateConfig:
    """An open-loop simulation: constant torque u [N m] from x0 for ``duration`` seconds."""

    params: ArmParams = field(default_factory=ArmParams)
    """The arm."""
    x0: tuple[float, ...] = (0.5, -0.5, 0.0, 0.0)
    """Initial state (θ1, θ2, θ̇1, θ̇2) [rad, rad/s]."""
    u: float = 0.0
    """Constant torque on joint 1 [N m]."""
    duration: float = 5.0
    """Simulated time [s]."""
    dt: float = 1e-3
    """Step [s]."""
    integrator: str = "euler"
    """'euler' or 'rk4'."""

    def __post_init__(self):
        if len(self.x0) != 4:
            raise ValueError(f"x0 must have 4 values (θ1, θ2, θ̇1, θ̇2), got {self.x0!r}")
        if not 0 < self.duration < math.inf:
            raise ValueError(f"duration must be a finite number > 0 seconds, got {self.duration!r}")
        if not 0 < self.dt < math.inf:
            raise ValueError(f"dt must be a finite number > 0 seconds, got {self.dt!r}")
        steps = round(self.duration / self.dt)
        if not 1 <= steps <= 5e7:
            raise ValueError(f"duration / dt = {self.duration!r} / {self.dt!r} gives {steps} steps; between 1 and "
                             "5e7 are accepted")
        if abs(steps * self.dt - self.duration) > 1e-9 * self.duration:
            raise ValueError(f"duration {self.duration!r} s is not a whole number of steps of dt = {self.dt!r} s "
                             f"(the nearest: {steps * self.dt:.12g} s)")


@dataclass(frozen=True)
class TrackConfig:
    """A tracking run (docs/problems.md P3: TV-LQR; P4: MPC) on a true plant derived from the nominal one.

    The trajectory tracked is a ``solution`` file written by ``flexarm plan``, or else the canonical
    ``problem`` solved first on ``params`` (None: the problem's own arm) moved onto plant ``preset``.
    ``Q``, ``R``, ``Q_T`` are TV-LQR's weights (diagonals; Q_T None means Q), ``mpc`` the MPC's settings
    (its own weights, horizon, terminal cost, solver and bounds). ``mismatch`` holds
    ``NAME=VALUE`` parameter overrides of the true plant; noise is given as standard deviations. The
    run succeeds when its final state is within ``goal_tolerance`` of the trajectory's last state.
    """

    controller: str = "tvlqr"
    """'tvlqr' or 'mpc' (tracking the plan), or a board controller (``flexarm benchmark --list``), which
    plans its own swing-up on ``preset``'s arm and is run from rest hanging + ``delta`` for the
    performance board's 10 s."""
    problem: str = "swingup"
    """The canonical plan tracked when no ``solution`` is given: 'p1' or 'swingup'."""
    preset: str | None = None
    """Plant preset the plan is moved onto (see ``PLANTS``), or None."""
    solution: str | None = None
    """Path of a solution.npz to track instead of solving ``problem``."""
    params: ArmParams | None = None
    """The nominal arm the plan is solved on (None: the problem's or preset's)."""
    delta: tuple[float, ...] = (0.3, -0.4, 0.0, 0.0)
    """Initial perturbation added to the trajectory's first state [rad, rad, rad/s, rad/s]."""
    Q: tuple[float, ...] = TRACKING_WEIGHTS[0]
    """TV-LQR: diagonal of the state weight."""
    R: float = TRACKING_WEIGHTS[1]
    """TV-LQR: the input weight."""
    Q_T: tuple[float, ...] | None = None
    """TV-LQR: diagonal of the final weight (None: Q)."""
    mpc: MPCOptions = field(default_factory=MPCOptions)
    """The MPC's settings (controller 'mpc')."""
    # true plant
    mismatch: tuple[str, ...] = ()
    """``NAME=VALUE`` overrides of the true plant's arm parameters."""
    plant_integrator: str | None = None
    """The true plant's integrator (None: the model's)."""
    substeps: int = 1
    """Integration sub-steps of the true plant per control period."""
    process_noise: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)
    """Standard deviation per state of the noise added after each period."""
    measurement_noise: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)
    """Standard deviation per state of the noise on the measurement."""
    torque_limit: float | None = None
    """The true plant's saturation [N m], or None."""
    delay: int = 0
    """Input delay [samples]."""
    seed: int = 0
    """Seed of the noise."""
    goal_tolerance: tuple[float, ...] = DEFAULT_TOLERANCE
    """|θ1|, |θ2| [rad], |θ̇1|, |θ̇2| [rad/s] of the final error that count as success."""

    def __post_init__(self):
        if self.controller not in CONTROLLERS:
            self._check_board_controller()
        if self.problem not in PROBLEM_NAMES:
            raise ValueError(f"unknown problem {self.problem!r}; expected one of {list(PROBLEM_NAMES)}")
        if self.preset is not None and self.preset not in PLANTS:
            raise ValueError(f"unknown preset {self.preset!r}; expected one of {sorted(PLANTS)}")
        if self.solution is not None and (self.preset is not None or self.params is not None):
            raise ValueError("a solution file brings its own arm: preset and arm parameters apply only to a "
                             "problem solved here (for the true plant, use mismatch)")
        if len(self.delta) != 4:
            raise ValueError(f"delta must have 4 values, got {self.delta!r}")
        for name in ("process_noise", "measurement_noise"):  # here, before a plan is solved for the run
            if len(getattr(self, name)) != 4 or min(getattr(self, name)) < 0:
                raise ValueError(f"{name} must be 4 standard deviations >= 0, got {getattr(self, name)!r}")
        if any(m.partition("=")[0].strip() == "actuated" for m in self.mismatch):
            raise ValueError("the actuated joint is the arm's design, not a parameter the true plant may mismatch")
        ArmParams().with_overrides(list(self.mismatch))  # names, numbers, none twice: refused here, before any run
        if len(self.Q) != 4 or (self.Q_T is not None and len(self.Q_T) != 4):
            raise ValueError(f"Q and Q_T are diagonals of 4 numbers, got {self.Q!r}, {self.Q_T!r}")
        if self.controller == "mpc":
            refuse_riccati_bounds(self.mpc)  # here, before a plan is solved for it
        if self.torque_limit is not None and not self.torque_limit > 0:
            raise ValueError(f"torque_limit must be > 0 (or none for no limit), got {self.torque_limit!r}")
        if len(self.goal_tolerance) != 4 or not min(self.goal_tolerance) > 0:
            raise ValueError(f"goal_tolerance must be 4 positive numbers, got {self.goal_tolerance!r}")
        for name in ("delay", "substeps", "seed"):
            v = getattr(self, name)
            if int(v) != v or v < (1 if name == "substeps" else 0):
                raise ValueError(f"{name} must be an integer >= {1 if name == 'substeps' else 0}, got {v!r}")


    @property
    def compiled(self) -> bool:
        """Whether this run's tracker declares a compiled law (TV-LQR, an MPC whose options say so)."""
        return self.controller == "tvlqr" or self.mpc.compiled

    def unread(self) -> dict[str, str]:
        """Field -> why this run does not read it: the MPC's settings for TV-LQR, TV-LQR's weights for
        the MPC (it has its own in ``mpc``), both for a board controller (it brings its own weights).
        Refused when set, and left out of the config.toml a run writes."""
        fields, reason = UNREAD_BY.get(self.controller, UNREAD_BY_BOARD)
        return dict.fromkeys(fields, reason.format(controller=self.controller))

    def _check_board_controller(self):
        from flexarm.benchmark.controllers import is_user_controller
        from flexarm.control.designs import CONTROLLERS as BOARD

        if self.controller not in BOARD and not is_user_controller(self.controller):
            raise ValueError(f"controller must be one of {list(CONTROLLERS)} or a board controller "
                             f"{sorted(BOARD)}, or yours (path/to/file.py:NAME, package.module:NAME, path/to/best.json), got "
                             f"{self.controller!r}")
        if self.solution is not None or self.params is not None or self.problem != "swingup" or self.preset is None:
            raise ValueError(f"the board controller {self.controller!r} plans its own swing-up on a preset's arm: "
                             "it takes a preset, and no solution, problem or arm parameters")
        if self.preset in PLANTS:
            check_benchmark_plant(self.preset, ", which a board controller is built for")


UNREAD_BY = {"tvlqr": (("mpc",), "for the MPC, which 'track tvlqr' does not run"),
             "mpc": (("Q", "R", "Q_T"), "TV-LQR's weights; the MPC reads its own (mpc.Q, mpc.R, mpc.Q_T)")}
"""TrackConfig's fields each tracker does not read, and why (:meth:`TrackConfig.unread`)."""
UNREAD_BY_BOARD = (("Q", "R", "Q_T", "mpc"),
                   "for TV-LQR or the MPC; the board controller {controller!r} brings its own weights")
"""The same for a board controller."""
CONTROLLERS = ("tvlqr", "mpc")
"""The report's trackers of a plan; ``track`` also runs the board controllers."""

P3 = TrackConfig(controller="tvlqr")
P3_LARGE = TrackConfig(controller="tvlqr", delta=(0.5, -0.6, 0.2, 0.2))
P4 = TrackConfig(controller="mpc", delta=(0.1, -0.1, 0.0, 0.0),
                 mpc=MPCOptions(horizon=5, Q=diag(1e4, 1e4, 100, 100), R=1e-3))
P4_SECOND = dataclasses.replace(P4, mpc=dataclasses.replace(P4.mpc, Q=diag(1e5, 1e5, 0.1, 0.1),
                                                            Q_T=diag(1e6, 1e6, 1.0, 1.0)))
TRACKS = {"tvlqr": P3, "mpc": P4}


def track_preset(controller: str) -> TrackConfig:
    """The defaults of ``flexarm track CONTROLLER``: P3 for TV-LQR, P4 for the MPC, and for a board
    controller the performance board's start (rest hanging) on the benchmark pendubot."""
    if controller in TRACKS:
        return TRACKS[controller]
    return TrackConfig(controller=controller, preset="dp-c1.1", delta=(0.0, 0.0, 0.0, 0.0))

OSQP_BOUND_FACTOR = 1.2
"""The constrained (OSQP) MPC of the report and the campaigns bounds |u| by this multiple of max |u*|."""

CAMPAIGN = {
    "tvlqr": P3,
    "mpc": P4,
    "mpc-report": dataclasses.replace(P4, mpc=dataclasses.replace(P4.mpc, terminal="Q_T")),
    "mpc-qp": dataclasses.replace(P4, mpc=dataclasses.replace(P4.mpc, solver="active-set")),
    "mpc-osqp": dataclasses.replace(P4, mpc=dataclasses.replace(P4.mpc, solver="osqp")),
}
"""The robustness campaign's controllers: P3's TV-LQR, P4's MPC with the TV-LQR terminal cost, with the
report's Q_T, and constrained to ``OSQP_BOUND_FACTOR`` max |u*| (by the compiled active-set QP, and by
OSQP as its cross-check)."""
