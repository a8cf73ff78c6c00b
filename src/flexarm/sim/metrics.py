"""Numbers that say how well a closed-loop run went, computed from a Trace only."""
from __future__ import annotations

import numpy as np

from flexarm.model.angles import wrapped_error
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
