"""Numbers that say how well a closed-loop run went, computed from a Trace only."""
from __future__ import annotations

import numpy as np

from .solution import Trace


def wrap(angle):
    """Angles into [−π, π)."""
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def tracking_metrics(trace: Trace) -> dict:
    """RMS and final tracking error per state, the norm of the final error, max |u|, control effort
    Σ u² dt [N² m² s], and the controller's time per step (median, 99th percentile) against the budget dt.

    A diverged run's errors are computed over the samples before it diverged and flagged by ``status``.
    """
    T = trace.xs.shape[0] if trace.diverged_at < 0 else trace.diverged_at
    dt = float(trace.time[1] - trace.time[0])
    err = trace.xs[:T] - trace.xs_ref[:T]
    u = trace.us[: max(T - 1, 1), 0]
    final = trace.xs[T - 1] - trace.xs_ref[-1] if trace.diverged_at < 0 else np.full(4, np.inf)
    st = trace.solve_time[: max(T - 1, 1)]
    return {
        "controller": trace.controller,
        "solver": trace.solver,
        "status": trace.status,
        "diverged_at_s": None if trace.diverged_at < 0 else float(trace.time[trace.diverged_at]),
        "rms_error": np.sqrt(np.mean(err**2, axis=0)).tolist(),
        "final_error": float(np.linalg.norm(final)),
        "final_error_per_state": final.tolist(),
        "max_abs_u": float(np.max(np.abs(u))),
        "control_effort": float(np.sum(u**2) * dt),
        "step_time_median_s": float(np.median(st)),
        "step_time_p99_s": float(np.percentile(st, 99)),
        "step_budget_s": dt,
        "solve_time_kind": trace.info.get("solve_time", "per step"),
    }
