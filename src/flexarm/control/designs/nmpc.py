"""The NMPC board controllers: real-time-iteration NMPC towards the nearest upright, warm-started along a
margin design's plan (optionally planning and tracking a recovery after a surprise), and the hand-over
from a margin design's TV-LQR to the NMPC once the arm has left the plan."""
from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from flexarm.control.designs.margin import DESIGNS, MarginDesign, build
from flexarm.control.law import Controller, GainLaw, HandOverLaw, NMPCLaw
from flexarm.control.nmpc import SwingUpNMPC
from flexarm.control.recovery import RecoveryNMPC
from flexarm.model.angles import wrapped_error
from flexarm.presets import PLANTS


@dataclass(frozen=True)
class NMPCDesign:
    """Real-time-iteration NMPC towards the nearest upright (:class:`flexarm.control.nmpc.SwingUpNMPC`),
    warm-started along the plan and gains of the board design ``start``: it swings up again from
    wherever a reset leaves the arm. Its weights were chosen on the global board (seed 333) from a
    handful of runs and are reported on seeds 1 and 2 as well."""

    name: str = "nmpc-global"
    start: str = "tvlqr-robust"
    """The design whose plan and TV-LQR warm-start the first windows."""
    horizon: int = 300
    """The window [samples]: 0.6 s at 2 ms."""
    Q: tuple[float, ...] = (30.0, 30.0, 0.14, 0.14)
    R: float = 1.0
    Q_T: tuple[float, ...] = (1e4, 1e4, 1e3, 1e3)
    recovery: bool = False
    """Plan and track a recovery after a surprise (:class:`flexarm.control.recovery.RecoveryNMPC`, its defaults)."""
    interval: int = 1
    """Samples a stage of the window lasts (its shooting grid); 1: a stage a sample."""
    line_search: str = "best"
    """'best': the best of the step lengths 1, 0.5, 0.25; 'first': the first that lowers the window's cost."""
    iterations: int = 1
    """Real-time iterations a sample, each from the window the last one made."""

    def __post_init__(self):
        if self.line_search not in ("best", "first"):
            raise ValueError(f"line_search must be 'best' or 'first', got {self.line_search!r}")
        for name in ("horizon", "interval", "iterations"):
            value = getattr(self, name)
            if int(value) != value or value < 1:
                raise ValueError(f"{name} must be a whole number >= 1, got {value!r}")
        if self.horizon % self.interval:
            raise ValueError(f"interval ({self.interval}) must divide the horizon ({self.horizon} samples)")
        if not all(len(w) == 4 and all(v >= 0 for v in w) for w in (self.Q, self.Q_T)) or not self.R > 0:
            raise ValueError(f"Q and Q_T must be 4 weights >= 0 and R > 0, got {self.Q}, {self.Q_T}, {self.R!r}")

    def describe(self) -> dict:
        return asdict(self)


NMPC_DESIGNS = {# its shooting grid (30 stages of 20 ms) was chosen among 1, 5 and 10 samples a stage (0.6 s) and
                # 10 / 20 with longer windows, on the global board's seeds 11, 12, 13; the window's weights are
                # those chosen at one stage a sample
                # and its line search, the first step length that lowers the cost (mean 0.7537 against 0.7540 for
                # the best of three, calls a quarter cheaper), on the same seeds
                "nmpc-global": NMPCDesign(interval=10, line_search="first"),
                # the recovery's settings were chosen on the global board's seed 333 from some 20 runs (a helper's),
                # then its arrival (350 samples) and tracking start (20) among four variants by the mean over seeds
                # 333, 1, 2; seeds 4 and 5 took no part. Its window then took nmpc-global's grid and line search:
                # over seeds 11-18, 0.8338 against 0.8249 at one stage a sample (0.8295 with the best of the step
                # lengths), its calls a tenth
                "nmpc-recover": NMPCDesign(name="nmpc-recover", recovery=True, interval=10, line_search="first"),
                # nmpc-global's window with a final weight five times heavier: with nmpc-global's, the acrobot's window
                # prefers a bent posture to the top over 0.6 s and leaves the upright from 0.05 rad off it. Chosen on
                # the acrobot's global board, seeds 11-18: final weights of 3e4 / 5e4 / 1e5 on the angles (a tenth on
                # the velocities) gave means of 0.587 / 0.604 / 0.604 (1e4: 0.401, nmpc-global's; 1e6: 0.304). Its
                # window, 0.6 s, is at the edge of a plateau: over seeds 11-26, 0.4 / 0.5 / 0.6 / 0.7 / 0.8 s gave
                # 0.211 / 0.599 / 0.602 / 0.510 / 0.487. Two real-time iterations a sample, each from the window the
                # last one made, over seeds 11-42 (the champion's hand-over at 1.2 rad): 0.624 against 0.592 for one
                "nmpc-acrobot": NMPCDesign(name="nmpc-acrobot", start="tvlqr-acrobot-rate", Q_T=(5e4, 5e4, 5e3, 5e3),
                                           interval=10, line_search="first", iterations=2)}


def build_nmpc(design: NMPCDesign, preset: str, n_steps: int, start=None):
    """The NMPC board controller (its law compiled into the runner), warm-started along ``start`` (the board
    controller of ``design.start``, built here if None)."""

    start = start if start is not None else build(DESIGNS[design.start], preset, n_steps)
    return (RecoveryNMPC if design.recovery else SwingUpNMPC)(
        start.model, (start.xs_ref, start.us_ref, start.gains), start.gains[-1], design.horizon, design.Q, design.R,
        design.Q_T, PLANTS[preset].torque_limit, name=design.name, interval=design.interval,
        first_lower=design.line_search == "first", iterations=design.iterations)


class HandOver(Controller):
    """A TV-LQR design along its plan, handing over to the NMPC for the rest of the run once the arm is
    farther from the plan than ``threshold`` [rad] on either joint's angle (wrapped): the TV-LQR's
    robustness where the plan holds, a swing-up again wherever a reset or a push has left the arm. Its
    measured angles are what is checked. When both declare compiled laws it declares their
    :class:`~flexarm.control.law.HandOverLaw`, which a batch runs in the compiled loop."""

    solver = "hand-over"

    def __init__(self, tvlqr, nmpc, threshold: float, name: str):
        self.tvlqr, self.nmpc, self.threshold, self.name = tvlqr, nmpc, float(threshold), name
        self.dt = tvlqr.dt
        self.reset()

    def law(self) -> HandOverLaw | None:
        """Both laws, when both are compiled (a gain schedule, and an NMPC with no recovery) on one nominal
        model (the compiled loop runs the TV-LQR's estimator on the NMPC's); else None."""
        gain, nmpc = self.tvlqr.law(), self.nmpc.law()
        a, b = self.tvlqr.model, self.nmpc.model
        same_model = a.dt == b.dt and a.integrator == b.integrator
        if isinstance(gain, GainLaw) and isinstance(nmpc, NMPCLaw) and same_model:
            return HandOverLaw(gain, nmpc, self.threshold, self.limit)
        return None

    def reset(self) -> None:
        self.tvlqr.reset()
        self.nmpc.reset()
        self.handed_over_at = None

    def control(self, k: int, x) -> float:
        if self.handed_over_at is None:
            ref = self.tvlqr.xs_ref[min(k, len(self.tvlqr.xs_ref) - 1)]
            if np.abs(wrapped_error(x, ref)[:2]).max() <= self.threshold:
                return self.tvlqr.control(k, x)
            self.handed_over_at = k
            self.nmpc.start_along_plan(k)
        return self.nmpc.control(k, x)


@dataclass(frozen=True)
class HandOverDesign:
    name: str = "tvlqr-nmpc"
    tvlqr: str | MarginDesign = "tvlqr-robust"
    """The TV-LQR's design: a named one, or its numbers."""
    nmpc: str | NMPCDesign = "nmpc-global"
    """The NMPC's design: a named one, or its numbers."""
    threshold: float = 0.6
    """The angle error from the plan [rad] at which the NMPC takes over."""

    def __post_init__(self):
        if not 0 < self.threshold < float("inf"):
            raise ValueError(f"threshold must be an angle > 0 [rad], got {self.threshold!r}")

    def resolved(self) -> "HandOverDesign":
        """The same design with its parts given by their numbers, not their names."""
        return replace(self, tvlqr=DESIGNS.get(self.tvlqr, self.tvlqr), nmpc=NMPC_DESIGNS.get(self.nmpc, self.nmpc))


HANDOVER_DESIGNS = {"tvlqr-nmpc": HandOverDesign()}


def build_handover(design: HandOverDesign, preset: str, n_steps: int) -> HandOver:
    design = design.resolved()
    tvlqr = build(design.tvlqr, preset, n_steps)
    return HandOver(tvlqr, build_nmpc(design.nmpc, preset, n_steps, start=tvlqr), design.threshold, design.name)
