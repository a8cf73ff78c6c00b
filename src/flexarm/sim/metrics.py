"""Numbers that say how well a closed-loop run went, computed from a Trace only."""
from __future__ import annotations

import numpy as np

from flexarm.sim.goal import wrapped_error
from flexarm.sim.trace import Trace


def tracking_metrics(trace: Trace) -> dict:
    """RMS and final tracking error per state, the norm of the final error, max |u|, control effort
    Σ u² dt [N² m² s], and the controller's time per step (median, 99th percentile) against the budget dt.

    Every error has its angles wrapped into [−π, π) (a run that ends upright one turn on is on its goal).
    The final error is the last state's difference to the goal (the reference's last state): what the success test of :mod:`flexarm.sim.goal` compares with the tolerance. A
    run that stopped early (diverged, solver failed) has its errors computed over the samples before
    the stop and an infinite final error.

    Returns
    -------
    dict
        Plain data (JSON): names and status of the run, ``rms_error`` (4,), ``final_error`` and
        ``final_error_per_state`` (4,), ``max_abs_u`` [N m], ``control_effort`` [N² m² s], step times
        and their budget [s].
    """
    stopped = trace.stopped_at >= 0
    T = trace.stopped_at if stopped else trace.xs.shape[0]
    dt = float(trace.time[1] - trace.time[0])
    err = wrapped_error(trace.xs[:T], trace.xs_ref[:T])
    u = trace.us[: max(T - 1, 1), 0]
    final = np.full(4, np.inf) if stopped else wrapped_error(trace.xs[-1], trace.xs_ref[-1])
    st = trace.solve_time[: max(T - 1, 1)]
    return {
        "controller": trace.controller,
        "solver": trace.solver,
        "status": trace.status.value,
        "message": trace.message,
        "stopped_at_s": float(trace.time[trace.stopped_at]) if stopped else None,
        "rms_error": np.sqrt(np.mean(err**2, axis=0)).tolist(),
        "final_error": float(np.linalg.norm(final)),
        "final_error_per_state": final.tolist(),
        "goal_tolerance": trace.info.get("goal_tolerance"),
        "max_abs_u": float(np.max(np.abs(u))),
        "control_effort": float(np.sum(u**2) * dt),
        "step_time_median_s": float(np.median(st)),
        "step_time_p99_s": float(np.percentile(st, 99)),
        "step_budget_s": dt,
        "solve_time_kind": trace.info.get("solve_time", "per step"),
    }


# The names a trace's summary gives the performance board's criteria (flexarm.benchmark.performance).
CRITERIA_NAMES = {"swingup_time": "swingup_time", "max_tau": "max_torque", "energy": "energy",
                  "integ_tau": "integrated_torque", "tau_cost": "torque_cost", "tau_smoothness": "torque_smoothness",
                  "velocity_cost": "velocity_cost"}


def benchmark_criteria(trace: Trace, l1: float, l2: float, actuated: int = 1) -> dict:
    """The criteria and score of the double_pendulum suite's performance v2 board
    (:mod:`flexarm.benchmark.performance`, its definitions) for a run, under this module's names:
    swing-up time, max |τ| (``max_torque``), energy, integrated torque, torque cost, smoothness and velocity
    cost, ``success`` and ``score``. On the same run they equal the board's row (tested). One difference
    kept on purpose: a run that never swings up, or that diverged (its criteria are then taken up to its
    last finite state), has an infinite swing-up time, where the board writes its last sample's time;
    both score 0.

    Parameters
    ----------
    trace : Trace
    l1, l2 : float
        Link lengths [m] of the plant the run was on.
    actuated : int
        The joint the trace's torque drives (1: the pendubot, 2: the acrobot).
    """
    from flexarm.benchmark import performance

    finite = np.all(np.isfinite(trace.xs), axis=1) & np.isfinite(trace.us[:len(trace.time), 0])
    n = len(trace.time) if finite.all() else int(np.argmin(finite))
    if n < 2:
        return {**{v: (np.inf if v == "swingup_time" else 0.0) for v in CRITERIA_NAMES.values()},
                "success": False, "score": 0.0}
    taus = np.zeros((n, 2))
    taus[:, actuated - 1] = trace.us[:n, 0]
    board = performance.criteria(trace.time[:n], trace.xs[:n], taus, l1, l2)
    c = {name: board[key] for key, name in CRITERIA_NAMES.items()}
    c["success"] = trace.stopped_at < 0 and n == len(trace.time) and board["swingup_time"] < trace.time[-1]
    c["score"] = performance.score(board, float(trace.time[-1])) if c["success"] else 0.0
    if not c["success"]:
        c["swingup_time"] = np.inf
    return c
