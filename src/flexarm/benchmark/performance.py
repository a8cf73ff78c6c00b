"""The performance v2 board of the double_pendulum suite: one swing-up from rest, its seven criteria and
the weighted score, with the suite's definitions (``analysis/leaderboard.py``,
``leaderboard/pendubot/simulation_v2/calculate_leaderboard_score.py``).

The suite's simulator records n torques for the n + 1 states of a run and its CSV, which the leaderboard
scores, keeps the first n rows of each: the criteria are taken on those (the last state and the torque
asked there enter none). Differences kept on purpose, none of which changes a number on this board: the criteria are taken on the
true states and applied torques (the suite takes measured states and commanded torques; the board has no
noise and flexarm's controllers clip their own command to the limit, so both are the same here).
"""
from __future__ import annotations

import numpy as np

WEIGHTS = {"swingup_time": 1.0, "max_tau": 0.0, "energy": 1.0, "integ_tau": 0.0, "tau_cost": 1.0,
           "tau_smoothness": 1.0, "velocity_cost": 1.0}
"""The board's weights: max |τ| and the integrated torque are reported but do not count."""
NORMS = {"swingup_time": 20.0, "max_tau": 1.0, "energy": 60.0, "integ_tau": 1.0, "tau_cost": 20.0,
         "tau_smoothness": 0.1, "velocity_cost": 400.0}
"""The board's normalizations (max |τ| and integrated torque: unused)."""
HEIGHT = 0.9
"""The end effector counts as up above this fraction of l1 + l2."""


def tip_up(xs, l1: float, l2: float) -> np.ndarray:
    """Whether each state's end effector is above ``HEIGHT`` (l1 + l2) (N,): the suite's height test."""
    tip_y = -l1 * np.cos(xs[:, 0]) - l2 * np.cos(xs[:, 0] + xs[:, 1])
    return np.isfinite(tip_y) & (tip_y > HEIGHT * (l1 + l2))


def swingup_time(time, xs, l1: float, l2: float) -> float:
    """The suite's swing-up time [s]: the start of the last unbroken run of samples with the end effector
    above ``HEIGHT`` (l1 + l2), scanning back from the second-to-last sample (the last one is not looked
    at, and the first can never be the start); ``time[-1]`` if that sample is not up (no swing-up).

    Parameters
    ----------
    time : (N,) [s];  xs : (N, 4) states [rad, rad/s];  l1, l2 : link lengths [m]
    """
    up = tip_up(xs, l1, l2)
    index = len(time) - 1
    for i in range(len(up) - 2, 0, -1):
        if not up[i]:
            break
        index = i
    return float(time[index])


def criteria(time, xs, taus, l1: float, l2: float) -> dict:
    """The seven criteria of a run with states xs (N, 4) at ``time`` (N,) under the joint torques taus
    (N, 2) [N m] (the last row enters no sum; a passive joint's column is zero): swing-up time [s], energy
    Σ|Δq τ| [J], max |τ| [N m], integrated |τ| [N m s], torque cost Σ τᵀτ Δt [N² m² s], smoothness
    Σ_joints std(Δτ) [N m] and velocity cost Σ q̇ᵀq̇ Δt [rad²/s]."""
    dt = np.diff(time)
    taus = np.asarray(taus, float).reshape(len(time), 2)
    return {
        "swingup_time": swingup_time(time, xs, l1, l2),
        "energy": float(np.sum(np.abs(np.diff(xs[:, :2], axis=0) * taus[:-1]))),
        "max_tau": float(np.max(np.abs(taus))),
        "integ_tau": float(np.sum(np.abs(taus[:-1]) * dt[:, None])),
        "tau_cost": float(np.sum(taus[:-1] ** 2 * dt[:, None])),
        "tau_smoothness": float(np.sum(np.std(np.diff(taus, axis=0), axis=0))),
        "velocity_cost": float(np.sum(xs[:-1, 2:] ** 2 * dt[:, None])),
    }


def scored_run(time, xs, taus, l1: float, l2: float) -> tuple[dict, float]:
    """The criteria and score of a whole run of n + 1 samples as the suite scores it: on its record, the first
    n rows (its simulator records n torques, its CSV keeps that many rows of each)."""
    c = criteria(time[:-1], xs[:-1], taus[:-1], l1, l2)
    return c, score(c, float(time[-2]))


def score(c: dict, t_final: float) -> float:
    """Score v2 = success · (1 − (1/n) Σ tanh(π w_i c_i / n_i)) over the n criteria of nonzero weight;
    success: a swing-up time before the end of the run."""
    if not c["swingup_time"] < t_final:
        return 0.0
    used = [k for k, w in WEIGHTS.items() if w != 0.0]
    penalty = sum(np.tanh(np.pi * WEIGHTS[k] * c[k] / NORMS[k]) for k in used) / len(used)
    return float(1.0 - penalty)


# The names a trace's summary gives the performance board's criteria (this module's).
CRITERIA_NAMES = {"swingup_time": "swingup_time", "max_tau": "max_torque", "energy": "energy",
                  "integ_tau": "integrated_torque", "tau_cost": "torque_cost", "tau_smoothness": "torque_smoothness",
                  "velocity_cost": "velocity_cost"}


def benchmark_criteria(trace, l1: float, l2: float, actuated: int = 1) -> dict:
    """The criteria and score of the double_pendulum suite's performance v2 board
    (this module's definitions) for a run, under this module's names:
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
    finite = np.all(np.isfinite(trace.xs), axis=1) & np.isfinite(trace.us[:len(trace.time), 0])
    n = len(trace.time) if finite.all() else int(np.argmin(finite))
    if n < 2:
        return {**{v: (np.inf if v == "swingup_time" else 0.0) for v in CRITERIA_NAMES.values()},
                "success": False, "score": 0.0}
    whole = n == len(trace.time)
    taus = np.zeros((n, 2))
    taus[:, actuated - 1] = trace.us[:n, 0]
    if whole:  # as the suite scores it: its record, the first n of the n + 1 samples
        board, value = scored_run(trace.time, trace.xs, taus, l1, l2)
        end = trace.time[-2]
    else:
        board = criteria(trace.time[:n], trace.xs[:n], taus, l1, l2)
        value, end = 0.0, trace.time[n - 1]
    c = {name: board[key] for key, name in CRITERIA_NAMES.items()}
    c["success"] = trace.stopped_at < 0 and whole and board["swingup_time"] < end
    c["score"] = value if c["success"] else 0.0
    if not c["success"]:
        c["swingup_time"] = np.inf
    return c
