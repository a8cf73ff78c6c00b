"""Trajectory-tracking controllers. All of them apply, at sample t from the measured state y_t,

    u_t = ū_t + Δu_t,

with (x̄, ū) the trajectory tracked. TV-LQR's law is Δu_t = K_t (y_t − x̄_t) with the gains of the
shared Riccati solver (``flexarm.ocp.lq``) on the linearization along (x̄, ū) — the sign of K is that of
docs/problems.md. MPC solves, each sample, the LQ problem over a window of N samples on the same
linearization and applies its first input.
"""
from flexarm.control.mpc import CvxpyMPC, LQMPC, MPCOptions, OSQPMPC, QPMPC, make_mpc
from flexarm.control.tracker import Tracker
from flexarm.control.tvlqr import TVLQR

__all__ = ["Tracker", "TVLQR", "LQMPC", "QPMPC", "OSQPMPC", "CvxpyMPC", "MPCOptions", "make_mpc"]
