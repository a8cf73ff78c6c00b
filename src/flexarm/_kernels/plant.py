"""The true plant's step, compiled, shared by every closed loop: the measurement (delayed, noisy), the motor's
response, its noise and limit, the pulses and the process noise, and the arm's step under torques on
either joint. The plant's settings are :class:`flexarm.sim.plant.Plant`'s.
"""
import numpy as np
from numba import njit

from flexarm import _kernels as _k


@njit(cache=True)
def next_uniform(rng):
    """SplitMix64: advance rng[0] and return a uniform in (0, 1). Counter-based, so each run's noise
    depends on its seed alone."""
    rng[0] += np.uint64(0x9E3779B97F4A7C15)
    z = rng[0]
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return (float(z >> np.uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def normal(rng):
    """A standard normal by Box-Muller (one of the pair; simple and reproducible)."""
    u1, u2 = next_uniform(rng), next_uniform(rng)
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(2.0 * np.pi * u2)


@njit(cache=True)
def plant_step(x, u, w1, w2, p, dt, method, substeps):
    """One control period, in place on x (4,): ``substeps`` Euler or RK4 steps of dt/substeps [s] of the
    kernels' one step, under the input u on the actuated joint and the pushes w1, w2 on joints 1, 2 [N m]."""
    h = dt / substeps
    x1, x2, x3, x4 = x[0], x[1], x[2], x[3]
    for _ in range(substeps):
        if w1 == 0.0 and w2 == 0.0 and _k.coulomb_free(p):  # the model's own step (to the last bit)
            x1, x2, x3, x4 = _k.step_scalar(x1, x2, x3, x4, u, p, h, method)
        else:
            x1, x2, x3, x4 = _k.step_scalar(x1, x2, x3, x4, u, p, h, method, (w1, w2))
    x[0], x[1], x[2], x[3] = x1, x2, x3, x4


@njit(cache=True)
def _push(pushes, joint, t):
    tau = 0.0
    for i in range(pushes.shape[0]):
        if pushes[i, 0] == joint:
            z = (t - pushes[i, 1]) / pushes[i, 2]
            if abs(z) < 8.0:
                tau += pushes[i, 3] * np.exp(-0.5 * z * z)
    return tau


@njit(cache=True)
def measure(hist, t, mdelay, sig_meas, rng, y):
    """y = x_{t − d_m} (x_0 before the start) + noise; hist holds the states seen so far (T, 4)."""
    s = t - mdelay if t >= mdelay else 0
    for i in range(4):
        y[i] = hist[s, i] + (sig_meas[i] * normal(rng) if sig_meas[i] > 0 else 0.0)


@njit(cache=True)
def advance(xs, us, cmd, t, u_ref_t, delay, torque_limit, lag, sig_tau, pushes, sig_proc, p, dt, method, substeps,
            max_speed, rng, tau_prev):
    """From the commands so far, apply the torque at sample t and advance xs[t] → xs[t+1]; us[t] gets the
    motor's torque, tau_prev (1,) holds it for the next sample (0 before the first). Returns True when the
    run has diverged."""
    u = cmd[t - delay] if t >= delay else u_ref_t
    tau = tau_prev[0] + lag * (u - tau_prev[0])
    if sig_tau > 0:
        tau += sig_tau * normal(rng)
    tau = min(max(tau, -torque_limit), torque_limit)
    tau_prev[0] = tau
    time = t * dt
    us[t, 0] = tau
    xs[t + 1] = xs[t]
    plant_step(xs[t + 1], tau, _push(pushes, 1.0, time), _push(pushes, 2.0, time), p, dt, method, substeps)
    for i in range(4):
        if sig_proc[i] > 0:
            xs[t + 1, i] += sig_proc[i] * normal(rng)
    x = xs[t + 1]
    return not (np.isfinite(x[0] + x[1] + x[2] + x[3]) and abs(x[2]) <= max_speed and abs(x[3]) <= max_speed)
