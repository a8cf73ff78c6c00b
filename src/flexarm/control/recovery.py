"""The NMPC with a planned recovery: after a surprise (a reset, a push), a fixed-arrival swing-up plan is
solved over the next few samples and tracked, instead of one real-time iteration a sample towards the top.

Between surprises the controller is :class:`~flexarm.control.nmpc.SwingUpNMPC`. A surprise is a measured
angle farther than ``threshold`` from the window's prediction (what feedback sees of a reset; the board's
reset times are never read). The velocities are not tested: they carry the measurement's noise (the
robustness board's, up to 0.5 rad/s), which set the recovery off again and again when they were. Then, counting samples from the surprise:

1. samples 0..E−1: zero torque, while 15 bang-bang guesses of a plan that arrives upright at rest H samples
   after the surprise (three uprights: the nearest and a turn either way; five sign patterns of ±6 N m) are
   scored by open-loop rollout from the state predicted at E, five guesses a call;
2. samples E..D−1: the best guess's first inputs are applied, and its rest, from the state predicted at D,
   is improved by box-constrained Gauss-Newton steps (the Riccati step of :func:`lq_backward`, Levenberg-
   Marquardt damping on R, halving line search), ``SOLVE_STEPS`` a call: a min-time-like cost, tiny stage
   weights and a heavy final weight at rest;
3. from D on: the plan is tracked with its own LQ gains, its remainder re-solved each call from the state
   predicted for the next sample;
4. ``handover`` samples before the arrival the NMPC takes over, its window the rest of the plan (a stage
   every ``interval`` samples of it), then the top.

The plan keeps one stage a sample whatever the NMPC's window (its steps are few and its horizon fixed). A plan of
2, 5 or 10 samples a stage, tracked between its nodes and re-solved once a stage, cut the calls' p99 on the global
board from 0.95 ms to 0.42, 0.20 and 0.14 ms, but its mean over the design seeds 11-18 from 0.8285 to 0.8245, 0.818
and 0.799 (with 2, 4 and 5 Gauss-Newton steps a stage, the best of each; more did not close the gap).

Offline, such plans reach the top catchable 0.39–0.56 s after the global board's resets, where the plain
NMPC takes 0.83–1.58 s (``tools/global_recovery_bound.py``); the damping is what lets a few steps a call
converge (undamped, 5 of 15 plans ended catchable, damped 14 of 15).

The whole per-sample work, the phases included, is one compiled call
(:func:`flexarm._kernels.recovery.recovery_control`, the plain NMPC's too), declared as the NMPC's law with its
:class:`Recovery`: a batch runs it inside the compiled loop, a caller sample by sample through ``control``.
"""
from __future__ import annotations

import numpy as np

from flexarm.control.law import Recovery
from flexarm.control.nmpc import SwingUpNMPC

STEPS = 0.5 ** np.arange(8)
"""The step lengths a recovery step tries, the first that lowers the cost taken."""
SOLVE_STEPS, TRACK_STEPS = 1, 1
"""Gauss-Newton steps of the recovery plan a call while it is solved, and while it is tracked (with the
tracking and the re-rolled plan, each call stays within the 2 ms sample)."""


class RecoveryNMPC(SwingUpNMPC):
    """:class:`SwingUpNMPC` with a planned recovery after a surprise (the module's header says how).

    Parameters beyond SwingUpNMPC's: threshold (a surprise's size on an angle, rad), H (samples from the
    surprise to the planned arrival), D (the sample from which the plan is tracked), handover (samples
    before the arrival at which the NMPC takes over), the recovery cost Qr, Rr, QTr (diagonals) and mu0
    (the first damping)."""

    def __init__(self, *args, threshold: float = 0.3, H: int = 350, D: int = 20, handover: int = 50,
                 Qr=(1e-2, 1e-2, 0.0, 0.0), Rr: float = 1e-3, QTr=(1e4, 1e4, 3e2, 3e2), mu0: float = 10.0, **kwargs):
        super().__init__(*args, recovery=Recovery(float(threshold), int(H), int(D), int(handover), np.asarray(Qr, float),
                                                  float(Rr), np.asarray(QTr, float), float(mu0), STEPS, SOLVE_STEPS,
                                                  TRACK_STEPS), **kwargs)
