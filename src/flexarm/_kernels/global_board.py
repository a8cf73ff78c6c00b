"""The global-policy board's run of an NMPC law, compiled: the same samples as the per-sample loop of
:func:`flexarm.benchmark.global_policy.run_global` (its header describes the board), with the controller's
call (:func:`flexarm._kernels.recovery.recovery_control`) inside the loop."""
import numpy as np
from numba import njit

from flexarm._kernels.nmpc import nmpc_work, window_from_plan
from flexarm._kernels.plant import plant_step
from flexarm._kernels.recovery import recovery_control, recovery_work


@njit(cache=True)
def run_global_nmpc(plan_xs, plan_us, plan_K, K_top, m, horizon, Q, R, QT, p_nom, dt_nom, method_nom, u_max, limit,
                    steps, upright, first_lower, iterations, recovery, reset_states, reset_times, reset_length, gains, pid_dt,
                    torque_limit, t_all, p, dt, method, act, xs, taus, resetting):
    """The board's run of an NMPC law (an :class:`~flexarm.control.law.NMPCLaw`'s ``args`` first) from xs[0]
    on the arm p: reset_states (n, 4) and reset_times (n + 1,; the last inf) as drawn, the reset PID's
    ``gains`` (kp, ki, kd) with its own step pid_dt, the board's torque_limit (2,) on both joints, its clock
    t_all (N + 1,). Fills xs (N + 1, 4), taus (N + 1, 2) and resetting (N + 1,) as the per-sample loop does;
    returns the sample at which the state was first not finite (the rest left as it was), or -1."""
    N = t_all.shape[0] - 1
    kp, ki, kd = gains
    xw, uw, Kw = np.empty((horizon + 1, 4)), np.empty((horizon, 1)), np.empty((horizon, 1, 4))
    window_from_plan(plan_xs, plan_us, plan_K, K_top, 0, m, upright, xw, uw, Kw)
    first = np.ones(1, np.bool_)
    w, rw = nmpc_work(horizon), recovery_work(recovery[1], recovery[2])
    sums, last, goal, e, tau, x = np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), np.empty(4)
    calls, k, in_reset, timer, last_t = 0, 0, False, 0.0, 0.0
    for n in range(N):
        t = t_all[n]
        x[:] = xs[n]
        if t >= reset_times[k] and not in_reset:
            in_reset, timer = True, 0.0
            goal[0], goal[1] = reset_states[k, 0], reset_states[k, 1]
            k += 1
        if in_reset and timer > reset_length:
            in_reset = False
        if in_reset:  # the suite's point PID on the raw angles, plus the nominal gravity torque
            calls += 1
            for j in range(2):
                e[j] = goal[j] - x[j]
                sums[j] += e[j]
            g2 = p[4] * np.sin(x[0] + x[1])
            grav = (p[3] * np.sin(x[0]) + g2, g2)
            for j in range(2):
                d = kd * (e[j] - last[j]) / pid_dt if calls > 2 else 0.0
                last[j] = e[j]
                tau[j] = min(max(kp * e[j] + ki * sums[j] * pid_dt + d, -torque_limit[j]), torque_limit[j]) + grav[j]
            timer += t - last_t
        else:
            tau[:] = 0.0
            v = recovery_control(x, int(np.round(t / dt_nom)), first, plan_xs, plan_us, plan_K, K_top, m, upright, Q,
                                 R, QT, p_nom, dt_nom, method_nom, u_max, steps, first_lower, iterations, xw, uw, Kw, w, recovery,
                                 rw)
            tau[act] = min(max(v, -limit), limit)
        last_t = t
        for j in range(2):
            tau[j] = min(max(tau[j], -torque_limit[j]), torque_limit[j])
            taus[n, j] = tau[j]
        resetting[n] = in_reset
        xs[n + 1] = x
        u = tau[act]
        w1, w2 = (0.0, tau[1]) if act == 0 else (tau[0], 0.0)
        plant_step(xs[n + 1], u, w1, w2, p, dt, method, 1)
        if not np.isfinite(xs[n + 1]).all():
            return n + 1
    return -1
