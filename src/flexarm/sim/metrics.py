"""Numbers that say how well a closed-loop run went, computed from a Trace only."""
from __future__ import annotations

import numpy as np

from flexarm.sim.goal import wrapped_error
from flexarm.sim.trace import Trace


def tracking_metrics(trace: Trace) -> dict:
    """RMS and final tracking error per state, the norm of the final error, max |u|, control effort
    Σ u² dt [N² m² s], and the controller's time per step (median, 99th percentile) against the budget dt.

    The final error is the last state's difference to the goal (the reference's last state), angles
    wrapped into [−π, π): what the success test of :mod:`flexarm.sim.goal` compares with the tolerance. A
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
    err = trace.xs[:T] - trace.xs_ref[:T]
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


# The double-pendulum benchmark suite's performance criteria: normalizations of the five that enter its score.
SCORE_NORMS = {"swingup_time": 20.0, "energy": 60.0, "torque_cost": 20.0, "torque_smoothness": 0.1,
               "velocity_cost": 400.0}


def benchmark_criteria(trace: Trace, l1: float, l2: float, height: float = 0.9) -> dict:
    """The pendubot benchmark's criteria for a run, and its score.

    swing-up time: the earliest time from which the tip stays above ``height`` (l1 + l2) to the end
    (infinite if never, or if the run diverged); success: a finite swing-up time; max |τ|; energy
    Σ|Δq1 u1|; integrated torque Σ|u1| dt; torque cost Σ u1² dt; torque smoothness std(diff(u1));
    velocity cost Σ q̇ᵀq̇ dt; score S = success · (1 − ⅕ Σ tanh(π c_i / n_i)) over swing-up time,
    energy, torque cost, smoothness and velocity cost, with the normalizations of ``SCORE_NORMS``.

    Parameters
    ----------
    trace : Trace
    l1, l2 : float
        Link lengths [m] of the plant the run was on.
    height : float
        Fraction of the reach l1 + l2 the tip must stay above (the pivot at 0, y up).

    Returns
    -------
    dict
        The criteria by name (times [s], torques [N m], costs in the units of their sums) and ``score``
        in [0, 1].
    """
    t, xs, u = trace.time, trace.xs, trace.us[:-1, 0]
    dt = float(t[1] - t[0])
    tip_y = -l1 * np.cos(xs[:, 0]) - l2 * np.cos(xs[:, 0] + xs[:, 1])
    above = np.isfinite(tip_y) & (tip_y > height * (l1 + l2))
    if trace.stopped_at >= 0 or not above[-1]:
        swingup_time = np.inf
    else:
        below = np.flatnonzero(~above)
        swingup_time = float(t[below[-1] + 1] if below.size else t[0])
    finite = np.all(np.isfinite(xs), axis=1)
    n = int(np.argmin(finite)) if not finite.all() else len(t)
    uu = u[: max(n - 1, 0)]
    c = {
        "swingup_time": swingup_time,
        "success": bool(np.isfinite(swingup_time)),
        "max_torque": float(np.max(np.abs(uu))) if uu.size else 0.0,
        "energy": float(np.sum(np.abs(np.diff(xs[:n, 0]) * uu))),
        "integrated_torque": float(np.sum(np.abs(uu)) * dt),
        "torque_cost": float(np.sum(uu**2) * dt),
        "torque_smoothness": float(np.std(np.diff(uu))) if uu.size > 1 else 0.0,
        "velocity_cost": float(np.sum(xs[: n - 1, 2:] ** 2) * dt),
    }
    penalty = sum(np.tanh(np.pi * c[k] / norm) for k, norm in SCORE_NORMS.items()) / len(SCORE_NORMS)
    c["score"] = float(c["success"] * (1.0 - penalty)) if c["success"] else 0.0
    return c
