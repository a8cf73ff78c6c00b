"""The controller protocol, one for every controller flexarm runs, and the laws a controller declares.

    controller.reset()                  before a run
    controller.control(k, y) -> tau     at sample k, from the measured state y (4,): the torque [N m]
    controller(t, x) -> tau             the same for a harness that counts time, k = round(t / dt)
    controller.law() -> Law | None      what a runner may compile: a :class:`GainLaw`, a :class:`QPLaw`,
                                        an :class:`NMPCLaw` or a :class:`HandOverLaw` of the two
                                        (typed, with their estimator and limits), or None: called per sample

A runner dispatches on the declared law, never on a class or a probed attribute. A controller of
another convention (the suite's ``get_control_output(x, t)``; ``reset()``, ``tau = c(t, x)``) is
converted once, at the edge, by :func:`flexarm.benchmark.controllers.in_protocol`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Estimator:
    """The state a law acts on (:func:`flexarm._kernels.estimator.estimate`): the measurement's velocities
    blended with the nominal model's prediction by ``alpha`` and corrected by the measured angles' innovation
    by ``beta``, and the measurement carried forward by the delay ``pred`` or, with ``max_delay`` > 0, by the
    delay identified online from the measured angles.
    The neutral setting (alpha 1, beta 0, pred 0, max_delay 0) is the measurement itself."""

    p_nom: np.ndarray = field(default_factory=lambda: np.zeros(12))
    """The nominal model's parameter vector (12,)."""
    alpha: float = 1.0
    """The velocity filter's gain in (0, 1] (1: the measured velocity as it is)."""
    pred: int = 0
    """The measurement delay compensated [samples] (0: none)."""
    max_delay: int = 0
    """The largest measurement delay identified online [samples] (0: none; ``pred`` is then the delay)."""
    memory: float = 50.0
    """The identification's memory [samples]: a sample's misfit is discounted by exp(−1/memory) a sample."""
    identify_for: int = 250
    """The samples of a run the delay is identified over, from its start; it is held after them."""
    beta: float = 0.0
    """The gain in [0, 1] of the measured angles' innovation over a step (divided by the step) on the
    velocities the model predicted (0: none)."""

    def __post_init__(self):
        if not 0 < self.alpha <= 1:
            raise ValueError(f"an estimator's alpha must be in (0, 1], got {self.alpha!r}")
        if not 0 <= self.beta <= 1:
            raise ValueError(f"an estimator's beta must be in [0, 1], got {self.beta!r}")
        for name, low in (("pred", 0), ("max_delay", 0), ("identify_for", 3)):
            v = getattr(self, name)
            if not (isinstance(v, (int, np.integer)) or (isinstance(v, float) and v.is_integer())) or v < low:
                raise ValueError(f"an estimator's {name} must be an integer >= {low}, got {v!r}")
        if self.pred > 0 and self.max_delay > 0:
            raise ValueError(f"an estimator compensates a fixed delay (pred = {self.pred}) or identifies one "
                             f"(max_delay = {self.max_delay}), not both")
        if not self.memory > 0:
            raise ValueError(f"an estimator's memory must be > 0 samples, got {self.memory!r}")
        p = np.asarray(self.p_nom, float)
        if self.max_delay > 0 and (p.shape != (12,) or not np.all(np.isfinite(p)) or not np.any(p[10:12])):
            raise ValueError("an estimator that identifies its delay needs the nominal model's parameter vector "
                             f"(12,) with an actuated joint, got {self.p_nom!r}")

    @property
    def neutral(self) -> bool:
        """Whether it passes the measurement through as it is."""
        return self.alpha == 1.0 and self.beta == 0.0 and self.pred == 0 and self.max_delay == 0

    @property
    def args(self) -> tuple:
        """(p_nom, alpha, pred, max_delay, forget, identify_for, beta): the ``est`` the compiled kernels take."""
        return (np.ascontiguousarray(self.p_nom, float), float(self.alpha), int(self.pred), int(self.max_delay),
                math.exp(-1.0 / self.memory), int(self.identify_for), float(self.beta))


NO_ESTIMATOR = Estimator()
"""A law that acts on the measurement itself."""


@dataclass(frozen=True)
class GainLaw:
    """u_t = clip(ū_t + K_t (x̂_t − x̄_t), ±limit), x̂_t the ``estimator``'s state: TV-LQR, the unconstrained
    MPC as its equivalent gains, a board's gain schedule."""

    xs_ref: np.ndarray
    """(T, 4) the states tracked."""
    us_ref: np.ndarray
    """(T, 1) the inputs tracked."""
    gains: np.ndarray
    """(T-1, 1, 4) the gains K_t."""
    limit: float = math.inf
    """The bound on the controller's own command [N m] (inf: none)."""
    estimator: Estimator = NO_ESTIMATOR

    @property
    def samples(self) -> int:
        """The samples a run of it may last: its reference's."""
        return len(self.xs_ref)


@dataclass(frozen=True)
class QPLaw:
    """The constrained MPC of :func:`flexarm._kernels.mpc.qp_mpc_step` along (xs_ref, us_ref): the window's
    linearization, weights, terminal costs, bounds and free-response gains; its command clipped to
    ±u_max."""

    xs_ref: np.ndarray
    us_ref: np.ndarray
    As: np.ndarray
    Bs: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    P_end: np.ndarray
    N: int
    u_max: float
    v_max: float
    Gam: np.ndarray
    Psi: np.ndarray

    @property
    def samples(self) -> int:
        """The samples a run of it may last: its reference's."""
        return len(self.xs_ref)

    @property
    def args(self) -> tuple:
        """(As, Bs, Q, R, P_end, N, u_max, v_max, Gam, Psi), as the compiled kernels take them."""
        return (self.As, self.Bs, self.Q, self.R, self.P_end, self.N, self.u_max, self.v_max, self.Gam, self.Psi)


@dataclass(frozen=True)
class Recovery:
    """The planned recovery of :class:`flexarm.control.recovery.RecoveryNMPC` (its module says how it works): a
    surprise beyond ``threshold`` [rad] on an angle, arrival ``H`` samples after it, tracking from ``D``, the NMPC
    back ``handover`` samples before the arrival; the plan's cost (diagonals Qr, QTr; weight Rr), its first
    damping ``mu0``, the step lengths of its line search and its Gauss-Newton steps a call while solved and
    while tracked. The default, a threshold of inf, is none: the NMPC alone."""

    threshold: float = math.inf
    H: int = 5
    D: int = 4
    handover: int = 0
    Qr: np.ndarray = field(default_factory=lambda: np.zeros(4))
    Rr: float = 0.0
    QTr: np.ndarray = field(default_factory=lambda: np.zeros(4))
    mu0: float = 1.0
    steps: np.ndarray = field(default_factory=lambda: np.ones(1))
    solve_steps: int = 1
    track_steps: int = 1

    def __post_init__(self):
        # the phases' sizes (3 samples of guesses, then solving, tracking, the hand-over) index the plan's arrays
        if not (3 < self.D < self.H and 0 <= self.handover < self.H - self.D):
            raise ValueError(f"a recovery needs 3 < D < H and 0 <= handover < H - D, got D = {self.D}, H = {self.H}, "
                             f"handover = {self.handover}")

    @property
    def args(self) -> tuple:
        """The tuple :func:`flexarm._kernels.recovery.recovery_control` takes."""
        return (float(self.threshold), int(self.H), int(self.D), int(self.handover),
                np.ascontiguousarray(self.Qr, float), float(self.Rr), np.ascontiguousarray(self.QTr, float),
                float(self.mu0), np.ascontiguousarray(self.steps, float), int(self.solve_steps),
                int(self.track_steps))


NO_RECOVERY = Recovery()
"""An NMPC law without a planned recovery."""


@dataclass(frozen=True)
class NMPCLaw:
    """The real-time-iteration NMPC of :func:`flexarm._kernels.nmpc.nmpc_control`: warm-started along a
    plan (xs (T, 4), us (T, 1), gains (T-1, 1, 4)) and the top's LQR gain (1, 4), a window of ``stages``
    stages of ``interval`` samples each, its cost (diagonals Q, QT; weight R) and torque bound, on the
    nominal model (parameter vector p, sample time dt, integrator code ``method``); its command clipped
    to ±limit. It needs no reference: it runs as long as a run lasts."""

    plan_xs: np.ndarray
    plan_us: np.ndarray
    plan_K: np.ndarray
    K_top: np.ndarray
    interval: int
    stages: int
    Q: np.ndarray
    R: float
    QT: np.ndarray
    u_max: float
    p: np.ndarray
    dt: float
    method: int
    steps: np.ndarray
    """The feed-forward step lengths its line search tries."""
    upright: np.ndarray
    """(4,) the upright state at rest, in the plan's turn."""
    first_lower: bool = False
    """Its line search keeps the first step length that lowers the window's cost (else the best)."""
    limit: float = math.inf
    iterations: int = 1
    """Real-time iterations a sample, each from the last one's window."""
    recovery: Recovery = NO_RECOVERY
    """The planned recovery after a surprise (none by default)."""
    samples = math.inf
    """The samples a run of it may last: any number."""

    @property
    def args(self) -> tuple:
        """(plan_xs, plan_us, plan_K, K_top, interval, stages, Q, R, QT, p, dt, method, u_max, limit, steps,
        upright, first_lower, iterations, the recovery's args), as the compiled loop takes them."""
        return (self.plan_xs, self.plan_us, self.plan_K, self.K_top, int(self.interval), int(self.stages), self.Q,
                float(self.R), self.QT, self.p, float(self.dt), int(self.method), float(self.u_max), float(self.limit),
                self.steps, self.upright, bool(self.first_lower), int(self.iterations), self.recovery.args)


@dataclass(frozen=True)
class HandOverLaw:
    """A gain law along its plan, handing over to an NMPC law for the rest of the run at the first sample
    whose measured angles are farther than ``threshold`` [rad] from the plan's (either joint, wrapped)."""

    gain: GainLaw
    nmpc: NMPCLaw
    threshold: float
    limit: float = math.inf
    """The bound on every command [N m] (inf: none); the gain law's own applies before it."""

    @property
    def samples(self) -> int:
        """The samples a run of it may last: the gain law's."""
        return self.gain.samples


Law = GainLaw | QPLaw | NMPCLaw | HandOverLaw


class Controller:
    """The protocol's base: a controller with a name, a control period ``dt`` and no compiled law.
    Subclasses implement :meth:`control` and, when their law is one a runner may compile, :meth:`law`."""

    name = "controller"
    solver = ""
    dt: float
    command_limit: float | None = None
    """A bound on the controller's own command [N m] (None: none), applied before the plant's actuator."""

    @property
    def limit(self) -> float:
        """``command_limit`` as the compiled laws take it (inf: none)."""
        return math.inf if self.command_limit is None else float(self.command_limit)

    def reset(self) -> None:
        """Forget any state kept between samples (a new run starts)."""

    def control(self, k: int, y) -> float:
        """The torque [N m] at sample k from the measured state y (4,)."""
        raise NotImplementedError

    def __call__(self, t: float, x) -> float:
        """:meth:`control` for a harness that counts time: sample k = round(t / dt)."""
        return self.control(int(round(t / self.dt)), x)

    def load_kernels(self, y) -> None:
        """One call at sample 0 from the state y, then :meth:`reset`. numba loads a compiled kernel at its first
        call (milliseconds: over a 2 ms sample), so a controller that calls one makes this call when it is built
        and a run's first call finds it loaded."""
        self.control(0, y)
        self.reset()

    def law(self) -> Law | None:
        """The law a runner may compile, or None (here): called per sample."""
        return None

    def reference(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(xs (T, 4), us (T, 1)) the controller tracks, or None: a runner then needs one given."""
        return None

    def describe(self) -> dict:
        """The controller's name and solver (subclasses add their settings), as plain data for a Trace."""
        return {"controller": self.name, "solver": self.solver}


class TorqueError(ValueError):
    """A controller of another convention answered with something that is not one torque (its shape, its type)."""


def one_torque(tau) -> float:
    """``tau`` (a number, or an array of one) as one float, or TorqueError naming what it is."""
    try:
        if tau is not None and np.ndim(tau) <= 1 and np.size(tau) == 1:
            return float(np.asarray(tau, dtype=float).reshape(()))
    except (TypeError, ValueError):
        pass
    raise TorqueError(f"{tau!r}, not one number")


class CalledController(Controller):
    """A controller of the convention ``reset()``, ``tau = c(t, x)`` in the protocol: sample k is asked
    at t = k dt."""

    solver = "per-sample"

    def __init__(self, c, dt: float):
        self.c, self.dt = c, float(dt)
        self.name = getattr(c, "name", type(c).__name__)  # a display name only: nothing dispatches on it

    def reset(self) -> None:
        self.c.reset()

    def control(self, k: int, y) -> float:
        return one_torque(self.c(k * self.dt, y))

    def __call__(self, t: float, x) -> float:
        return one_torque(self.c(t, x))


class SuiteController(Controller):
    """A controller of the double_pendulum suite's convention in the protocol: ``init()`` before a run (its
    ``reset()`` too, if it has one), ``u = c.get_control_output(x, t)`` with u both joints' torques (2,), of which
    the actuated joint's is applied (the other is the suite's plant's to clip: its limit there is 0)."""

    solver = "per-sample"

    def __init__(self, c, dt: float, actuated: int):
        self.c, self.dt, self.joint = c, float(dt), int(actuated) - 1
        self.name = getattr(c, "name", type(c).__name__)

    def reset(self) -> None:
        for hook in ("reset", "init"):
            if callable(getattr(self.c, hook, None)):
                getattr(self.c, hook)()

    def control(self, k: int, y) -> float:
        return self(k * self.dt, y)

    def __call__(self, t: float, x) -> float:
        u = np.asarray(self.c.get_control_output(np.asarray(x, float), t), dtype=float)
        if u.shape != (2,):
            raise TorqueError(f"torques of shape {u.shape}, where the suite's convention is both joints', shape (2,)")
        return float(u[self.joint])
