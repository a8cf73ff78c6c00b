"""The batched closed loop, compiled: one run or many (threads sharing the runs) of a gain law, of the
constrained MPC's law, of the NMPC's or of a hand-over from a gain law to the NMPC, on the true plant of
:mod:`flexarm._kernels.plant`; :mod:`flexarm.sim.loop` dispatches to them on the law a controller declares.
"""
import numpy as np
from numba import get_num_threads, njit, prange

from flexarm._kernels.estimator import estimate, estimator_work
from flexarm._kernels.goal import first_within, wrap
from flexarm._kernels.mpc import qp_mpc_step, qp_work
from flexarm._kernels.nmpc import nmpc_work, window_from_plan
from flexarm._kernels.recovery import recovery_control, recovery_work
from flexarm._kernels.plant import advance, measure


def batch_threads() -> int:
    """The threads a batch kernel's runs are shared among (numba's, as set now)."""
    return get_num_threads()


@njit(cache=True)
def stop_run(xs, us, k):
    """End a run at sample k: xs[k] is its last state; the states after it and the inputs from k on are NaN."""
    xs[k + 1:] = np.nan
    us[k:] = np.nan


@njit(cache=True)
def apply_command(v, limit, t, xs, us, cmd, u_ref_t, delay, torque_limit, lag, sig_tau, pushes, sig_proc, p, dt, method,
           substeps, max_speed, rng, tau_prev):
    """Command v, clipped to ±limit, at sample t and the plant advanced to t + 1; returns the first
    diverged sample (the run then ends there) or -1."""
    cmd[t] = min(max(v, -limit), limit)
    if advance(xs, us, cmd, t, u_ref_t, delay, torque_limit, lag, sig_tau, pushes, sig_proc, p, dt, method, substeps,
               max_speed, rng, tau_prev):
        stop_run(xs, us, t + 1)
        return t + 1
    return -1


@njit(cache=True)
def gain_command(y, t, cmd, ews, z, xs_ref, us_ref, K, est, dt, method):
    """A gain law's command at sample t, before its clip: ū_t + K_t (x̂_t − x̄_t), x̂ the estimate of y
    (:func:`flexarm._kernels.estimator.estimate` with settings est and state ews, into z) from the commands
    so far (cmd)."""
    estimate(y, t, cmd, ews, est, dt, method, z)
    v = us_ref[t, 0]
    for j in range(4):
        v += K[t, 0, j] * (z[j] - xs_ref[t, j])
    return v


@njit(cache=True)
def record_run(r, xs, bad, goal, eps, final, diverged_at, reached):
    """Run r's outputs of a batch: its first diverged (or stopped) sample, last state, and whether a
    sample after t = 0 was within eps of goal."""
    diverged_at[r] = bad
    last = xs.shape[0] - 1 if bad < 0 else bad - 1
    final[r] = xs[last]
    reached[r] = first_within(xs, goal, eps, 1, last + 1) >= 0


@njit(cache=True)
def run_gains(xs_ref, us_ref, K, cmd_limit, est, x0, p, sig_meas, sig_proc, sig_tau, lag, torque_limit,
               delay, mdelay, pushes, seed, dt, method, substeps, max_speed, xs, us):
    """One closed-loop run of u = clip(ū + K (x̂ − x̄), ±cmd_limit), x̂ the estimate of
    :func:`flexarm._kernels.estimator.estimate` with the settings est (the measurement y itself at the
    neutral ones); fills xs (T, 4), us (T-1, 1). Returns the first diverged sample or -1."""
    N = us.shape[0]
    rng = np.array([seed], dtype=np.uint64)
    cmd = np.empty(N)
    y, z, ews = np.empty(4), np.empty(4), estimator_work(est[3])
    tau_prev = np.zeros(1)
    xs[0] = x0
    for t in range(N):
        measure(xs, t, mdelay, sig_meas, rng, y)
        v = gain_command(y, t, cmd, ews, z, xs_ref, us_ref, K, est, dt, method)
        bad = apply_command(v, cmd_limit, t, xs, us, cmd, us_ref[t, 0], delay, torque_limit, lag, sig_tau, pushes, sig_proc, p,
                     dt, method, substeps, max_speed, rng, tau_prev)
        if bad >= 0:
            return bad
    return -1


@njit(cache=True, parallel=True)
def batch_gains(xs_ref, us_ref, K, cmd_limit, est, X0, p, sig_meas, sig_proc, sig_tau, lag, torque_limit,
              delay, mdelay, pushes, seed, dt, method, substeps, max_speed, goal, eps, final, diverged_at, reached):
    """R closed-loop runs of one gain schedule, threads sharing the runs. Writes each run's final state
    (R, 4), first diverged sample (R,) and whether a sample after t = 0 was within eps of goal (the
    one success test of :mod:`flexarm.sim.goal`).

    Parameters
    ----------
    xs_ref, us_ref : (T, 4), (T, 1) the trajectory tracked;  K : (T-1, 1, 4) the gain schedule
    cmd_limit : the controller's own bound on its command [N m] (inf: none)
    est : the law's estimator's settings (its ``args``: nominal parameters, velocity filter gain, delay
        compensated, largest delay identified, the identification's discount and length)
    X0 : (R, 4) start of each run
    p, sig_meas, sig_proc, sig_tau, lag, torque_limit, delay, mdelay, pushes, seed : per run, as the fields of
        :class:`~flexarm.sim.plant.PlantArrays` of the same names ((R, 7), (R, 4), (R, 4), (R,), ...)
    dt, method, substeps, max_speed : shared by the runs (PlantArrays' scalars)
    goal : (4,) goal state;  eps : (4,) its tolerance
    final : (R, 4), diverged_at : (R,) int, reached : (R,) bool: the outputs, written in place
    """
    R, T = X0.shape[0], xs_ref.shape[0]
    for r in prange(R):
        xs = np.empty((T, 4))
        us = np.empty((T - 1, 1))
        bad = run_gains(xs_ref, us_ref, K, cmd_limit, est, X0[r], p[r], sig_meas[r], sig_proc[r], sig_tau[r], lag[r], torque_limit[r],
                         delay[r], mdelay[r], pushes[r], seed[r], dt, method, substeps, max_speed, xs, us)
        record_run(r, xs, bad, goal, eps, final, diverged_at, reached)


@njit(cache=True)
def run_qp(xs_ref, us_ref, As, Bs, Q, R, P_end, N, u_max, v_max, Gam, Psi, x0, p, sig_meas, sig_proc, sig_tau, lag,
            torque_limit, delay, mdelay, pushes, seed, dt, method, substeps, max_speed, xs, us):
    """One closed-loop run of the constrained MPC (:func:`flexarm._kernels.mpc.qp_mpc_step`, warm-started
    from sample to sample) on the measurement; fills xs (T, 4), us (T-1, 1). Returns the first diverged
    sample, or the sample after one whose QP failed (the run stops there, as a failed solver does in
    :func:`run_sampled`), or -1."""
    T = us.shape[0]
    rng = np.array([seed], dtype=np.uint64)
    cmd = np.empty(T)
    y = np.empty(4)
    tau_prev = np.zeros(1)
    ws = qp_work(N)
    xs[0] = x0
    for t in range(T):
        measure(xs, t, mdelay, sig_meas, rng, y)
        v = qp_mpc_step(As, Bs, Q, R, P_end, xs_ref, us_ref, t, N, y, u_max, v_max, Gam, Psi, ws)
        if not np.isfinite(v):  # the QP failed: the state at t stands, nothing after it is simulated
            stop_run(xs, us, t)
            return t + 1
        bad = apply_command(v, u_max, t, xs, us, cmd, us_ref[t, 0], delay, torque_limit, lag, sig_tau, pushes, sig_proc, p,
                     dt, method, substeps, max_speed, rng, tau_prev)
        if bad >= 0:
            return bad
    return -1


@njit(cache=True, parallel=True)
def batch_qp(xs_ref, us_ref, As, Bs, Q, R, P_end, N, u_max, v_max, Gam, Psi, X0, p, sig_meas, sig_proc, sig_tau, lag,
                 torque_limit, delay, mdelay, pushes, seed, dt, method, substeps, max_speed, goal, eps, final,
                 diverged_at, reached):
    """:func:`batch_gains` for the constrained MPC's law (a :class:`~flexarm.control.law.QPLaw`'s ``args``) in
    place of the gain schedule: the same runs, the same outputs (a run whose QP failed counts as stopped
    there)."""
    R_, T = X0.shape[0], xs_ref.shape[0]
    for r in prange(R_):
        xs = np.empty((T, 4))
        us = np.empty((T - 1, 1))
        bad = run_qp(xs_ref, us_ref, As, Bs, Q, R, P_end, N, u_max, v_max, Gam, Psi, X0[r], p[r], sig_meas[r], sig_proc[r],
                      sig_tau[r], lag[r], torque_limit[r], delay[r], mdelay[r], pushes[r], seed[r], dt, method,
                      substeps, max_speed, xs, us)
        record_run(r, xs, bad, goal, eps, final, diverged_at, reached)


@njit(cache=True)
def run_nmpc(plan_xs, plan_us, plan_K, K_top, m, horizon, Q, R, QT, p_nom, dt_nom, method_nom, u_max, limit, steps,
             upright, first_lower, iterations, recovery, us_ref, x0, p, sig_meas, sig_proc, sig_tau, lag, torque_limit, delay, mdelay, pushes, seed, dt,
             method, substeps, max_speed, xs, us):
    """One closed-loop run of the NMPC (:func:`flexarm._kernels.recovery.recovery_control` each sample, with its
    planned recovery if it has one, its window warm-started along the plan as a reset does) on the
    measurement; us_ref (T, 1): the inputs applied while an input delay has none of the controller's yet. Fills xs (T, 4), us (T-1, 1); returns the first
    diverged sample or -1."""
    T = us.shape[0]
    rng = np.array([seed], dtype=np.uint64)
    cmd = np.empty(T)
    y = np.empty(4)
    tau_prev = np.zeros(1)
    xw, uw, Kw = np.empty((horizon + 1, 4)), np.empty((horizon, 1)), np.empty((horizon, 1, 4))
    window_from_plan(plan_xs, plan_us, plan_K, K_top, 0, m, upright, xw, uw, Kw)
    first = np.ones(1, np.bool_)
    w, rw = nmpc_work(horizon), recovery_work(recovery[1], recovery[2])
    xs[0] = x0
    for t in range(T):
        measure(xs, t, mdelay, sig_meas, rng, y)
        v = recovery_control(y, t, first, plan_xs, plan_us, plan_K, K_top, m, upright, Q, R, QT, p_nom, dt_nom,
                             method_nom, u_max, steps, first_lower, iterations, xw, uw, Kw, w, recovery, rw)
        bad = apply_command(v, limit, t, xs, us, cmd, us_ref[t, 0], delay, torque_limit, lag, sig_tau, pushes, sig_proc,
                            p, dt, method, substeps, max_speed, rng, tau_prev)
        if bad >= 0:
            return bad
    return -1


@njit(cache=True, parallel=True)
def batch_nmpc(plan_xs, plan_us, plan_K, K_top, m, horizon, Q, R, QT, p_nom, dt_nom, method_nom, u_max, limit, steps,
               upright, first_lower, iterations, recovery, us_ref, X0, p, sig_meas, sig_proc, sig_tau, lag, torque_limit, delay, mdelay, pushes, seed, dt,
               method, substeps, max_speed, goal, eps, final, diverged_at, reached):
    """:func:`batch_gains` for the NMPC's law (an :class:`~flexarm.control.law.NMPCLaw`'s ``args``, its step
    lengths and upright state), each run along us_ref (T, 1): the same runs, the same outputs."""
    R_, T = X0.shape[0], us_ref.shape[0]
    for r in prange(R_):
        xs = np.empty((T, 4))
        us = np.empty((T - 1, 1))
        bad = run_nmpc(plan_xs, plan_us, plan_K, K_top, m, horizon, Q, R, QT, p_nom, dt_nom, method_nom, u_max, limit,
                       steps, upright, first_lower, iterations, recovery, us_ref, X0[r], p[r], sig_meas[r], sig_proc[r], sig_tau[r], lag[r],
                       torque_limit[r], delay[r], mdelay[r], pushes[r], seed[r], dt, method, substeps, max_speed, xs, us)
        record_run(r, xs, bad, goal, eps, final, diverged_at, reached)


@njit(cache=True)
def run_handover(xs_ref, us_plan, K, cmd_limit, est, threshold, limit_all, plan_xs, plan_us, plan_K,
                 K_top, m, horizon, Q, R, QT, p_nom, dt_nom, method_nom, u_max, limit, steps, upright, first_lower, iterations, recovery,
                 us_ref, x0, p,
                 sig_meas, sig_proc, sig_tau, lag, torque_limit, delay, mdelay, pushes, seed, dt, method, substeps, max_speed,
                 xs, us):
    """One closed-loop run of a gain law (:func:`run_gains`' first arguments) along its plan that hands over
    to the NMPC (:func:`run_nmpc`'s) for the rest of the run at the first sample whose measured angles are
    farther than threshold [rad] from the plan's (wrapped), the NMPC's window then the plan's from there;
    the gain law's command is clipped to its own cmd_limit, every command to limit_all (the hand-over's).
    Fills xs (T, 4), us (T-1, 1); returns the first diverged sample or -1."""
    T = us.shape[0]
    rng = np.array([seed], dtype=np.uint64)
    cmd = np.empty(T)
    y, z, ews = np.empty(4), np.empty(4), estimator_work(est[3])
    tau_prev = np.zeros(1)
    xw, uw, Kw = np.empty((horizon + 1, 4)), np.empty((horizon, 1)), np.empty((horizon, 1, 4))
    first = np.zeros(1, np.bool_)
    w, rw = nmpc_work(horizon), recovery_work(recovery[1], recovery[2])
    handed = False
    xs[0] = x0
    for t in range(T):
        measure(xs, t, mdelay, sig_meas, rng, y)
        if not handed:
            r = min(t, xs_ref.shape[0] - 1)
            if max(abs(wrap(y[0] - xs_ref[r, 0])), abs(wrap(y[1] - xs_ref[r, 1]))) > threshold:
                handed = True
                window_from_plan(plan_xs, plan_us, plan_K, K_top, t, m, upright, xw, uw, Kw)
        if handed:
            v = recovery_control(y, t, first, plan_xs, plan_us, plan_K, K_top, m, upright, Q, R, QT, p_nom, dt_nom,
                                 method_nom, u_max, steps, first_lower, iterations, xw, uw, Kw, w, recovery, rw)
        else:
            v = gain_command(y, t, cmd, ews, z, xs_ref, us_plan, K, est, dt_nom, method_nom)
            v = min(max(v, -cmd_limit), cmd_limit)
        bad = apply_command(v, limit_all, t, xs, us, cmd, us_ref[t, 0], delay, torque_limit, lag, sig_tau, pushes,
                            sig_proc, p, dt, method, substeps, max_speed, rng, tau_prev)
        if bad >= 0:
            return bad
    return -1


@njit(cache=True, parallel=True)
def batch_handover(xs_ref, us_plan, K, cmd_limit, est, threshold, limit_all, plan_xs, plan_us,
                   plan_K, K_top, m, horizon, Q, R, QT, p_nom, dt_nom, method_nom, u_max, limit, steps, upright, first_lower,
                   iterations, recovery, us_ref, X0, p,
                   sig_meas, sig_proc, sig_tau, lag, torque_limit, delay, mdelay, pushes, seed, dt, method, substeps, max_speed,
                   goal, eps, final, diverged_at, reached):
    """:func:`batch_gains` for a hand-over law (:func:`run_handover`'s arguments): the same runs, the same
    outputs."""
    R_, T = X0.shape[0], us_ref.shape[0]
    for r in prange(R_):
        xs = np.empty((T, 4))
        us = np.empty((T - 1, 1))
        bad = run_handover(xs_ref, us_plan, K, cmd_limit, est, threshold, limit_all, plan_xs, plan_us,
                           plan_K, K_top, m, horizon, Q, R, QT, p_nom, dt_nom, method_nom, u_max, limit, steps, upright,
                           first_lower, iterations, recovery, us_ref, X0[r], p[r], sig_meas[r], sig_proc[r], sig_tau[r], lag[r], torque_limit[r],
                           delay[r], mdelay[r], pushes[r], seed[r], dt, method, substeps, max_speed, xs, us)
        record_run(r, xs, bad, goal, eps, final, diverged_at, reached)
