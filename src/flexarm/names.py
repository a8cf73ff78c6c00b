"""The names a setting chooses among, each written once, as a ``Literal`` (the arms as a table): the code
that owns a name (``ocp.plans``, ``control.mpc``, the boards, ...) takes its tuple from here with
``typing.get_args``, and the command line its choices. Nothing here is imported from elsewhere in flexarm, so that ``flexarm
--help`` reads them without loading a kernel."""
from __future__ import annotations

from typing import Literal, get_args

Arm = Literal["pendubot", "acrobot"]
"""The two arms: the torque on the first joint, or on the second."""
ARMS = {arm: joint for joint, arm in enumerate(get_args(Arm), start=1)}
"""Each arm's actuated joint."""
Problem = Literal["p1", "swingup"]
"""The canonical plans: P1 (the transition) and P2 (the swing-up)."""
Integrator = Literal["euler", "rk4"]
Hessian = Literal["regularized", "exact"]
"""Newton's method: the Hessian regularized to be positive definite, or the exact one."""
MPCSolver = Literal["riccati", "active-set", "osqp", "cvxpy"]
Terminal = Literal["tvlqr", "Q_T"]
"""The MPC's terminal cost: TV-LQR's cost-to-go, or the report's Q_T."""
CampaignController = Literal["tvlqr", "mpc", "mpc-report", "mpc-qp", "mpc-osqp"]
"""The robustness campaign's trackers (mpc-osqp: the compiled QP's cross-check by OSQP)."""
Board = Literal["robustness-v2", "performance-v2", "global"]
"""The RealAIGym boards."""
Objective = Literal["robustness", "performance", "balanced", "targets"]
"""What ``flexarm tune`` maximizes."""
Space = Literal["margin", "rate", "champion"]
"""The numbers ``flexarm tune`` searches: a margin design's, or those with its plan's torque-rate weight, its final
weight's scale, its guess's amplitude and any horizon (the margin space's is one of three), or the champion's own
(its TV-LQR's estimator and tracking weights on tvlqr-rate's plan, handing over to nmpc-recover, or on the acrobot
tvlqr-acrobot-rate's, handing over to nmpc-acrobot)."""


def is_user_controller(spec: str) -> bool:
    """Whether a controller's name is a user's, ``path/to/file.py:NAME``, ``package.module:NAME`` or a design file
    ``path/to/best.json`` (what ``flexarm tune`` writes), rather than one of flexarm's (whose names have no colon
    and no .json)."""
    return ":" in spec or spec.endswith(".json")


Criterion = Literal["model", "velocity_noise", "torque_noise", "torque_response", "delay", "perturbations"]
"""The six criteria of a robustness sweep's overall score, in the suite's names."""
