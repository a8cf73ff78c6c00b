"""The Gymnasium environments' step, compiled: every copy of a batch advanced one sample by the boards' plant
step (:func:`flexarm._kernels.plant.plant_step`), its motor (response, noise, limit) as the boards' plant
applies it, its measurement (delayed, noisy) and its observation scaled as the suite's ``gym_env.py``.
"""
import numpy as np
from numba import njit, prange

from flexarm._kernels.plant import normal, plant_step

WRAP = 2.0 * np.pi


@njit(cache=True)
def observe(y, representation, max_velocity, obs):
    """The suite's observation of the state y (4,) into obs: representation 2, ``[(q mod 2π − π)/π, q̇ clipped
    to ±max_velocity / max_velocity]``; 3, ``[cos q1, sin q1, cos q2, sin q2, the same velocities]``."""
    v1 = min(max(y[2], -max_velocity), max_velocity) / max_velocity
    v2 = min(max(y[3], -max_velocity), max_velocity) / max_velocity
    if representation == 2:
        obs[0] = (y[0] % WRAP - np.pi) / np.pi
        obs[1] = (y[1] % WRAP - np.pi) / np.pi
        obs[2], obs[3] = v1, v2
    else:
        obs[0], obs[1] = np.cos(y[0]), np.sin(y[0])
        obs[2], obs[3] = np.cos(y[1]), np.sin(y[1])
        obs[4], obs[5] = v1, v2


@njit(cache=True)
def quadratic_reward(x, u, q, r):
    """−((x̃ − x_up)ᵀ diag(q) (x̃ − x_up) + r u²), x̃ with q1 in [0, 2π) and q2 in [−π, π) as the suite's
    reinforcement-learning examples wrap it, x_up = [π, 0, 0, 0]."""
    e0 = x[0] % WRAP - np.pi
    e1 = (x[1] + np.pi) % WRAP - np.pi
    return -(q[0] * e0 * e0 + q[1] * e1 * e1 + q[2] * x[2] * x[2] + q[3] * x[3] * x[3] + r * u * u)


@njit(cache=True)
def measure_into(hist, steps, mdelay, sig_meas, rng, y):
    """y = x_{k − d} (the start before it) + noise, from the copy's ring of its last H states."""
    H = hist.shape[0]
    s = steps - mdelay if steps >= mdelay else 0
    for j in range(4):
        y[j] = hist[s % H, j] + (sig_meas[j] * normal(rng) if sig_meas[j] > 0 else 0.0)


@njit(cache=True)
def reset_copy(i, x0, xs, hist, steps, tau_prev, mdelay, sig_meas, rngs, representation, max_velocity, obs, y):
    """Copy i starts at x0 (4,) at rest of its motor; its first observation into obs[i]."""
    for j in range(4):
        xs[i, j] = x0[j]
        hist[i, 0, j] = x0[j]
    steps[i] = 0
    tau_prev[i] = 0.0
    measure_into(hist[i], 0, mdelay[i], sig_meas[i], rngs[i], y)
    observe(y, representation, max_velocity, obs[i])


@njit(cache=True)
def step_copy(i, actions, xs, hist, steps, tau_prev, p, lag, sig_tau, sig_meas, mdelay, limit, dt, method, max_speed,
              rngs, representation, max_velocity, q, r, obs, rewards, diverged, torques, y):
    """Copy i one sample: torque = limit · clip(action, ±1) commanded; the motor's response, noise and limit as
    the boards' plant (:func:`flexarm._kernels.plant.advance`); the arm's step; its reward (the quadratic one,
    q (4,) and r, on the state reached and the commanded torque) and its observation (y (4,): scratch); a copy
    whose state is not finite or spins past max_speed is marked diverged (its state is kept)."""
    H = hist.shape[1]
    u = limit[i] * min(max(actions[i], -1.0), 1.0)
    tau = tau_prev[i] + lag[i] * (u - tau_prev[i])
    if sig_tau[i] > 0:
        tau += sig_tau[i] * normal(rngs[i])
    tau = min(max(tau, -limit[i]), limit[i])
    tau_prev[i] = tau
    torques[i] = tau
    x = xs[i]
    plant_step(x, tau, 0.0, 0.0, p[i], dt, method, 1)
    diverged[i] = not (np.isfinite(x[0] + x[1] + x[2] + x[3]) and abs(x[2]) <= max_speed and abs(x[3]) <= max_speed)
    steps[i] += 1
    for j in range(4):
        hist[i, steps[i] % H, j] = x[j]
    rewards[i] = quadratic_reward(x, u, q, r)
    measure_into(hist[i], steps[i], mdelay[i], sig_meas[i], rngs[i], y)
    observe(y, representation, max_velocity, obs[i])


@njit(cache=True)
def step_copies(actions, xs, hist, steps, tau_prev, p, lag, sig_tau, sig_meas, mdelay, limit, dt, method,
                max_speed, rngs, representation, max_velocity, q, r, obs, rewards, diverged, torques, ys):
    """Every copy one sample (:func:`step_copy`), one after the other; ys (N, 4): scratch."""
    for i in range(xs.shape[0]):
        step_copy(i, actions, xs, hist, steps, tau_prev, p, lag, sig_tau, sig_meas, mdelay, limit, dt, method,
                  max_speed, rngs, representation, max_velocity, q, r, obs, rewards, diverged, torques, ys[i])


@njit(cache=True, parallel=True)
def step_copies_parallel(actions, xs, hist, steps, tau_prev, p, lag, sig_tau, sig_meas, mdelay, limit, dt, method,
                         max_speed, rngs, representation, max_velocity, q, r, obs, rewards, diverged, torques, ys):
    """The same on every core: the copies are independent (each its own state, noise and scratch row), so the
    result is step_copies' to the bit."""
    for i in prange(xs.shape[0]):
        step_copy(i, actions, xs, hist, steps, tau_prev, p, lag, sig_tau, sig_meas, mdelay, limit, dt, method,
                  max_speed, rngs, representation, max_velocity, q, r, obs, rewards, diverged, torques, ys[i])
