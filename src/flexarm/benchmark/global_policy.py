"""The global-policy board of the double_pendulum suite (the ICRA 2025 competition, its pendubot
``simulation_v3``): one 60 s run in which, 15 times, the board takes the arm away from the controller and
drives it to a random state; the controller must swing it up again each time. Read from the suite's
``controller/global_policy_testing_controller.py`` (GlobalPolicyTestingControllerV2),
``controller/pid/point_pid_controller.py``, ``controller/abstract_controller.py``,
``analysis/leaderboard.py`` (get_uptime, get_number_of_swingups, score v3) and
``leaderboard/pendubot/simulation_v3/``.

The board, per sample t (accumulated as the suite's simulator does, t += dt):

* reset states: 151 (10 n + 1) rows uniform in [−π, π) for every coordinate, velocities × 0, of which the
  first 15 are the resets' (the PID below only looks at the angles); reset times: linspace(60/16,
  60 − 60/16, 15) + 2 (r − ½), r uniform in [0, 1), drawn after them;
* at the first sample with t ≥ the next reset time, the reset starts: a PID (kp 10, ki 0.1, kd 1) on the raw
  angle errors (not wrapped), clipped to ±6 N m per joint, plus the gravity torque G(q) of the nominal arm
  on both joints; the board's plant takes torque on both joints (limits [6, 6]) for this;
* it ends at the first sample at which its timer, the sum of the sample steps since it began, exceeds
  0.2 s; from that sample on the controller is called again with (t, x);
* score = uptime / 60, uptime = Σ Δt over the samples (after the first) whose end effector is above
  0.9 (l1 + l2); the swing-up count: rising edges of that test at least 1 s after the last one counted;
  both over the N samples of the commanded torques, not the state at t = 60 s (the suite scores its saved
  trajectory, whose columns it cuts to the shortest, the torques').

This is the suite as of its commit 1e8544e (the reset schedule of 92ba6a7, 2025-05-06). Its schedule before
(commit 531c97e: 15 state rows with velocities × 4, times linspace(60/16, 60, 15)) drew other reset times
from the same seed. Run by the suite's own code beside flexarm's on seed 333, the rows agree to the six
digits the suite gives (tvlqr-nmpc 0.715500 both, nmpc-recover 0.833900 both; tvlqr-nmpc's states within
2e-12 over the run, nmpc-recover's within 1e-6: the rounding an NMPC amplifies).

The suite's quirks, reproduced: the PID integrates and differentiates with its own default step of 1 ms,
not the board's 2 ms; its error history is never cleared, so its integral runs over every reset and its
first difference in a reset spans the previous one; the derivative is zero for its first two calls only.
The published board drew the reset times and states from numpy's global generator seeded with 333;
flexarm draws the same numbers in the same order from ``numpy.random.RandomState(seed)``.

Differences kept on purpose: the controller flexarm calls is the one whose torque it applies (the suite's
abstract controller adds friction and gravity compensation, zero here); the criteria are taken on the true
states (the board has no noise, so they are the measured ones).
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass

import numpy as np

from flexarm.benchmark.performance import tip_up
from flexarm.benchmark.robustness_v2 import steps
from flexarm.model.discretize import Integrator
from flexarm.errors import SolverError
from flexarm.physics.params import ArmParams
from flexarm._kernels.plant import plant_step

CRITERIA = ("uptime", "n_swingups")


@dataclass(frozen=True)
class GlobalPolicy:
    """The board's settings (the suite's values by default)."""

    t_final: float = 60.0
    """Length of the run [s]; the score's normalization."""
    n_resets: int = 15
    reset_length: float = 0.2
    """How long the reset PID drives the arm [s] (its timer must exceed this)."""
    gains: tuple[float, float, float] = (10.0, 0.1, 1.0)
    """The reset PID's kp, ki, kd."""
    pid_dt: float = 0.001
    """The step the PID integrates and differentiates with (the suite's default, not the sample time)."""
    torque_limit: tuple[float, float] = (6.0, 6.0)
    """The board plant's limit per joint [N m] (and the PID's clip)."""
    deadtime: float = 1.0
    """A swing-up counts if it comes this long after the last one counted [s]."""
    seed: int = 333

    def __post_init__(self):
        if not (self.t_final > 0 and self.n_resets >= 0 and self.reset_length >= 0):
            raise ValueError(f"GlobalPolicy needs t_final > 0, n_resets >= 0, reset_length >= 0, got {self}")
        if int(self.seed) != self.seed or self.seed < 0:
            raise ValueError(f"GlobalPolicy.seed must be an integer >= 0, got {self.seed!r}")


def reset_schedule(board: GlobalPolicy) -> tuple[np.ndarray, np.ndarray]:
    """The reset states (n, 4) and times (n,) [s], drawn as the suite draws them."""
    rng = np.random.RandomState(board.seed)
    n = board.n_resets
    states = rng.uniform(0.0, 2 * np.pi, (10 * n + 1, 4))[:n] - np.pi  # the suite draws 10 n + 1, uses n
    states[:, 2:] = 0.0
    gap = board.t_final / (n + 1)
    times = np.linspace(gap, board.t_final - gap, n)
    return states, times + 2.0 * (rng.rand(n) - 0.5)


class ResetPID:
    """The suite's point PID toward a goal's angles, with its quirks (see the module's header)."""

    def __init__(self, board: GlobalPolicy):
        self.kp, self.ki, self.kd = board.gains
        self.dt, self.limit = board.pid_dt, np.asarray(board.torque_limit, float)
        self.sums = np.zeros(2)
        self.last = np.zeros(2)
        self.calls = 0
        self.goal = np.zeros(2)

    def __call__(self, x) -> np.ndarray:
        e = self.goal - np.asarray(x[:2], float)
        self.sums += e
        self.calls += 1
        d = self.kd * (e - self.last) / self.dt if self.calls > 2 else np.zeros(2)
        self.last = e
        return np.clip(self.kp * e + self.ki * self.sums * self.dt + d, -self.limit, self.limit)


def gravity_torque(p, x) -> np.ndarray:
    """The torques (2,) that hold the arm of parameter vector p still at x's angles: G(q)."""
    g2 = p[4] * np.sin(x[0] + x[1])
    return np.array([p[3] * np.sin(x[0]) + g2, g2])


def uptime(time, xs, l1: float, l2: float) -> float:
    """Σ Δt [s] over the samples after the first whose end effector is above the board's line."""
    dt = np.diff(np.asarray(time, float), prepend=0.0)
    return float(np.sum(dt[tip_up(xs, l1, l2)]))


def n_swingups(time, xs, l1: float, l2: float, deadtime: float = 1.0) -> int:
    """Rising edges of the height test, each counted if it comes ``deadtime`` [s] after the last counted."""
    up = tip_up(xs, l1, l2)
    count, last_counted = 0, -deadtime
    for i in np.flatnonzero(up & ~np.concatenate([[False], up[:-1]])):  # the scan starts from "not up"
        if time[i] - last_counted > deadtime:
            count, last_counted = count + 1, time[i]
    return count


def _run_per_sample(board, controller, states, times, p, method, act, limit, t_all, dt, xs, taus, resetting):
    """The board's samples with the controller called once each (``tau = controller(t, x)``): fills xs, taus,
    resetting; (status, message, the first sample not simulated, the calls' times [s])."""
    N = len(t_all) - 1
    calls = []
    pid = ResetPID(board)
    controller.reset()
    last_t, timer, k, in_reset = 0.0, 0.0, 0, False
    status, message, end = "completed", "", N
    for n in range(N):
        x, t = xs[n], t_all[n]
        if t >= times[k] and not in_reset:
            in_reset, timer, pid.goal, k = True, 0.0, states[k, :2], k + 1
        if in_reset and timer > board.reset_length:
            in_reset = False
        if in_reset:
            tau = pid(x) + gravity_torque(p, x)
            timer += t - last_t
        else:
            tau = np.zeros(2)
            c0 = _time.perf_counter()
            try:
                tau[act] = controller(t, x.copy())
            except SolverError as exc:
                status, message, end = "solver_failed", f"the controller's solver failed at t = {t:.3f} s: {exc}", n
                break
            calls.append(_time.perf_counter() - c0)
        last_t = t
        tau = np.clip(tau, -limit, limit)
        taus[n], resetting[n] = tau, in_reset
        xs[n + 1] = x
        w = [tau[0], tau[1]]
        u, w[act] = w[act], 0.0
        plant_step(xs[n + 1], u, w[0], w[1], p, dt, method, 1)
        if not np.all(np.isfinite(xs[n + 1])):  # however fast it spins, the suite simulates on; a reset may catch it
            status, message, end = "diverged", f"diverged at t = {t_all[n + 1]:.3f} s", n + 1
            break
    return status, message, end, calls


def run_global(board: GlobalPolicy, controller, params: ArmParams, dt: float, integrator: str,
               x0=None) -> dict:
    """The board's run of ``controller`` (``reset()``, then ``tau = controller(t, x)``, the torque on the
    actuated joint) on the arm ``params`` from x0 (default hanging at rest): its time (N,), states (N, 4), joint torques (N, 2), reset
    flags (N,), criteria, score, the controller's call times [s] and the run's status: ``completed``, or
    ``solver_failed`` / ``diverged`` (a state not finite) where it ended early (the samples after it count
    as not up)."""
    states, times = reset_schedule(board)
    times = np.append(times, np.inf)
    p = params.joint_params().vector()
    method = Integrator(integrator).code
    act = params.actuated - 1
    limit = np.asarray(board.torque_limit, float)
    N = steps(board.t_final, dt)
    # the suite's clock, t += dt (cumsum adds in the same order)
    t_all = np.concatenate([[0.0], np.cumsum(np.full(N, dt))])
    xs, taus = np.zeros((N + 1, 4)), np.zeros((N + 1, 2))
    if x0 is not None:
        xs[0] = x0
    resetting = np.zeros(N + 1, bool)
    # one call a sample, each timed as the harness makes it: a compiled law's run followed by its calls replayed
    # to time them (the same bits) took twice as long
    status, message, end, calls = _run_per_sample(board, controller, states, times, p, method, act, limit, t_all, dt,
                                                  xs, taus, resetting)
    taus[N], resetting[N] = taus[N - 1], resetting[N - 1]
    if end < N:  # what was not simulated is not up
        xs[end + 1:] = np.nan
        taus[end:] = np.nan
    scored = slice(0, N)  # the suite's saved trajectory: as many states as torques, the last state cut
    t_s, xs_s = t_all[scored], xs[scored]
    up = uptime(t_s, xs_s, params.l1, params.l2)
    criteria = {"uptime": up, "n_swingups": n_swingups(t_s, xs_s, params.l1, params.l2, board.deadtime)}
    return {"criteria": criteria, "score": up / board.t_final, "time": t_all, "xs": xs, "taus": taus,
            "resetting": resetting, "reset_times": times[:-1], "call_times": np.asarray(calls), "status": status,
            "message": message}
