"""Closed-loop simulation of a controller on a *true plant* that may differ from the controller's model.

The plant may have other parameters, another integrator or finer substeps, additive process noise,
measurement noise, a torque limit and an input delay of k samples. Per sample t:

    y_t = x_t + v_t                        (measurement, v_t ~ N(0, diag σ_meas²))
    u_cmd,t = controller(t, y_t)
    u_t = clip(u_cmd,t−k, ±u_max)          (delay k: the first k samples apply the reference input)
    x_{t+1} = F_true(x_t, u_t) + w_t       (w_t ~ N(0, diag σ_proc²); F_true with `substeps` sub-steps)

A run stops as diverged at the first non-finite state or runaway (|θ̇| > ``max_speed``), and the
trace says where. Noise is drawn from ``seed`` before the run, so a run is reproducible.
"""
from __future__ import annotations

import time as _time
from dataclasses import asdict, dataclass, field

import numpy as np
from numba import njit

from . import _kernels as _k
from .discretize import Integrator
from .params import ArmParams
from .solution import Trace


@dataclass(frozen=True)
class Plant:
    """The true plant of a closed-loop run (problems.md P3/P4: the nominal arm, no noise)."""

    params: ArmParams = field(default_factory=ArmParams)
    """Its physical parameters (may differ from the controller's model)."""
    dt: float = 1e-3
    """Control period [s]: the trajectory's sample time."""
    integrator: str = "euler"
    """'euler' or 'rk4'."""
    substeps: int = 1
    """Integration sub-steps per control period (a finer true plant)."""
    process_noise: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)
    """Standard deviation per state of the additive noise after each period."""
    measurement_noise: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)
    """Standard deviation per state of the noise on what the controller sees."""
    u_max: float | None = None
    """Torque limit [N m] (saturation), or None."""
    delay: int = 0
    """Input delay [samples]."""
    seed: int = 0
    """Seed of the noise."""
    max_speed: float = 200.0
    """|θ̇| [rad/s] beyond which the run counts as diverged."""

    def __post_init__(self):
        try:
            Integrator(self.integrator)
        except ValueError:
            raise ValueError(f"Plant.integrator must be 'euler' or 'rk4', got {self.integrator!r}") from None
        if not self.dt > 0:
            raise ValueError(f"Plant.dt must be > 0, got {self.dt!r}")
        for name in ("substeps", "delay", "seed"):
            v = getattr(self, name)
            if int(v) != v or v < (1 if name == "substeps" else 0):
                raise ValueError(f"Plant.{name} must be an integer >= {1 if name == 'substeps' else 0}, got {v!r}")
        for name in ("process_noise", "measurement_noise"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (4,) or np.any(v < 0) or not np.all(np.isfinite(v)):
                raise ValueError(f"Plant.{name} must be 4 non-negative standard deviations, got {getattr(self, name)!r}")
        if self.u_max is not None and not self.u_max > 0:
            raise ValueError(f"Plant.u_max must be > 0 or None, got {self.u_max!r}")

    @property
    def method(self) -> int:
        return _k.EULER if self.integrator == "euler" else _k.RK4

    def noises(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(measurement (n, 4), process (n, 4)) noise samples for a run of n steps."""
        rng = np.random.default_rng(self.seed)
        meas = rng.standard_normal((n, 4)) * np.asarray(self.measurement_noise)
        proc = rng.standard_normal((n, 4)) * np.asarray(self.process_noise)
        return meas, proc

    def to_dict(self) -> dict:
        d = asdict(self)
        d["params"] = self.params.to_dict()
        return d


@njit(cache=True)
def plant_step(x, u, p, dt, method, substeps, out):
    """One control period of the true plant: ``substeps`` steps of dt/substeps, into out (4,)."""
    h = dt / substeps
    x1, x2, x3, x4 = x[0], x[1], x[2], x[3]
    for _ in range(substeps):
        x1, x2, x3, x4 = _k.step_scalar(x1, x2, x3, x4, u, p, h, method)
    out[0], out[1], out[2], out[3] = x1, x2, x3, x4


@njit(cache=True)
def _diverged(x, max_speed) -> bool:
    return not (np.isfinite(x[0] + x[1] + x[2] + x[3]) and abs(x[2]) <= max_speed and abs(x[3]) <= max_speed)


@njit(cache=True)
def simulate_gains(xs_ref, us_ref, K, x0, p, dt, method, substeps, meas, proc, u_max, delay, max_speed,
                   xs, us):
    """The closed loop of u_t = ū_t + K_t (y_t − x̄_t) on the true plant, in one kernel (see the module
    docstring for the plant). Writes xs (T, 4), us (T-1, 1); returns the first diverged sample or -1."""
    N = us.shape[0]
    xs[0] = x0
    cmd = np.empty(N)
    y = np.empty(4)
    for t in range(N):
        for i in range(4):
            y[i] = xs[t, i] + meas[t, i]
        v = us_ref[t, 0]
        for j in range(4):
            v += K[t, 0, j] * (y[j] - xs_ref[t, j])
        cmd[t] = v
        u = cmd[t - delay] if t >= delay else us_ref[t, 0]
        if u_max > 0:
            u = min(max(u, -u_max), u_max)
        us[t, 0] = u
        plant_step(xs[t], u, p, dt, method, substeps, xs[t + 1])
        for i in range(4):
            xs[t + 1, i] += proc[t, i]
        if _diverged(xs[t + 1], max_speed):
            xs[t + 2:] = np.nan
            us[t + 1:] = np.nan
            return t + 1
    return -1


def _finish(controller, plant, xs_ref, us_ref, xs, us, solve_time, bad, extra=None) -> Trace:
    T = xs_ref.shape[0]
    us_full = np.vstack([us, us[-1:]])
    info = {"plant": plant.to_dict(), **controller.describe(), **(extra or {})}
    return Trace(time=np.arange(T) * plant.dt, xs=xs, us=us_full, xs_ref=xs_ref, us_ref=us_ref,
                 solve_time=solve_time, controller=controller.name, solver=getattr(controller, "solver", ""),
                 status="ok" if bad < 0 else "diverged", diverged_at=int(bad), info=info)


def simulate(controller, x0, plant: Plant | None = None) -> Trace:
    """Run ``controller`` along its own reference from x0 on ``plant`` (default: the nominal arm).

    Controllers with fixed gains (TV-LQR) run as one compiled kernel (their solve time per step is
    then the kernel's time divided by the steps, and ``info['solve_time']`` says 'amortized'); others
    are called once per sample through ``controller.control(t, y)`` and timed one by one.
    """
    plant = plant or Plant(dt=controller.dt)
    if abs(plant.dt - controller.dt) > 1e-15:
        raise ValueError(f"plant.dt = {plant.dt} differs from the controller's dt = {controller.dt}")
    xs_ref, us_ref = controller.xs_ref, controller.us_ref
    T = xs_ref.shape[0]
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (4,) or not np.all(np.isfinite(x0)):
        raise ValueError(f"x0 must be a finite state of shape (4,), got {x0!r}")
    meas, proc = plant.noises(T - 1)
    p = plant.params.vector()
    u_max = -1.0 if plant.u_max is None else float(plant.u_max)
    xs, us = np.empty((T, 4)), np.empty((T - 1, 1))
    controller.reset()
    gains = getattr(controller, "gains", None)
    if gains is not None:
        t0 = _time.perf_counter()
        bad = simulate_gains(xs_ref, us_ref, gains, x0, p, plant.dt, plant.method, plant.substeps, meas, proc,
                             u_max, plant.delay, plant.max_speed, xs, us)
        per_step = (_time.perf_counter() - t0) / (T - 1)
        return _finish(controller, plant, xs_ref, us_ref, xs, us, np.full(T - 1, per_step), bad,
                       {"solve_time": "amortized"})
    solve_time = np.zeros(T - 1)
    cmd = np.empty(T - 1)
    xs[0] = x0
    bad = -1
    for t in range(T - 1):  # one controller call per sample; the plant is a compiled step
        y = xs[t] + meas[t]
        t0 = _time.perf_counter()
        cmd[t] = controller.control(t, y)
        solve_time[t] = _time.perf_counter() - t0
        u = cmd[t - plant.delay] if t >= plant.delay else us_ref[t, 0]
        if plant.u_max is not None:
            u = min(max(u, -plant.u_max), plant.u_max)
        us[t, 0] = u
        plant_step(xs[t], u, p, plant.dt, plant.method, plant.substeps, xs[t + 1])
        xs[t + 1] += proc[t]
        if _diverged(xs[t + 1], plant.max_speed):
            xs[t + 2:] = np.nan
            us[t + 1:] = np.nan
            bad = t + 1
            break
    return _finish(controller, plant, xs_ref, us_ref, xs, us, solve_time, bad, {"solve_time": "per step"})
