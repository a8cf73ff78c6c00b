"""The one runner: any controller on a true plant, one run with its Trace (:func:`simulate`) or a batch of
runs (:func:`run_batch`), dispatched on the law the controller declares (:mod:`flexarm.control.law`): a
:class:`~flexarm.control.law.GainLaw` runs in one compiled kernel (a batch's runs sharing the threads),
a :class:`~flexarm.control.law.QPLaw`, an :class:`~flexarm.control.law.NMPCLaw` or a
:class:`~flexarm.control.law.HandOverLaw` too in a batch (a single run calls it per sample, so that each
call is timed), and a controller with no law is called once per sample. The plant's step is
:mod:`flexarm.sim.plant`'s.
"""
from __future__ import annotations

import time as _time

import numpy as np

from flexarm._kernels.loop import (apply_command, batch_gains, batch_handover, batch_nmpc, batch_qp, batch_threads,
                                   record_run, run_gains, stop_run)
from flexarm._kernels.plant import measure
from flexarm.control.law import GainLaw, HandOverLaw, NMPCLaw, QPLaw
from flexarm.errors import SolverError
from flexarm.sim.goal import DEFAULT_TOLERANCE, run_status
from flexarm.sim.plant import Plant, PlantArrays
from flexarm.sim.trace import Trace


# ---- single runs ----------------------------------------------------------------------------------

def _finish(controller, plant, xs_ref, us_ref, xs, us, solve_time, stopped, tolerance, extra=None,
            failure: str = "") -> Trace:
    T = xs_ref.shape[0]
    us_full = np.vstack([us, us[-1:]])
    info = {"plant": plant.to_dict(), **controller.describe(), "goal_tolerance": list(tolerance), **(extra or {})}
    status = run_status(xs, xs_ref[-1], tolerance, stopped, solver_failed=bool(failure))
    message = failure or {
        "success": "reached the goal (the final reference state within the tolerance)",
        "missed": "ended outside the goal's tolerance",
        "diverged": f"diverged at t = {stopped * plant.dt:.4g} s"}[status.value]
    return Trace(time=np.arange(T) * plant.dt, xs=xs, us=us_full, xs_ref=xs_ref, us_ref=us_ref,
                 solve_time=solve_time, controller=controller.name, solver=controller.solver,
                 status=status, stopped_at=int(stopped), message=message, info=info)


def simulate(controller, x0, plant: Plant | None = None, tolerance=DEFAULT_TOLERANCE, reference=None) -> Trace:
    """Run ``controller`` along ``reference`` (its own by default) from x0 (4,) on ``plant``; returns the Trace.

    With no plant given, the true plant is the controller's own model (parameters, step, integrator)
    and nothing else. The run lasts the reference (xs (T, 4), us (T, 1)); its status is the one success
    test of :mod:`flexarm.sim.goal`: its final state within ``tolerance`` (4,) of the reference's last
    state. A controller whose solver fails (:class:`~flexarm.errors.SolverError`) ends the run there with
    status ``solver_failed``.

    A controller that declares a :class:`~flexarm.control.law.GainLaw` (TV-LQR, the unconstrained LQ-MPC,
    a board's gain schedule) runs as one compiled kernel; its solve time per step is then the kernel's
    time divided by the steps (``info['solve_time'] == 'amortized'``). Others are called once per sample
    through ``controller.control(k, y)`` and timed one by one.

    Raises
    ------
    ValueError
        If the plant's dt differs from the controller's, x0 is not a finite (4,), ``tolerance`` is
        not 4 positive numbers (|θ1|, |θ2| [rad], |θ̇1|, |θ̇2| [rad/s]), the controller tracks no
        reference and none is given, or a delay of the plant lasts the whole run.
    """
    if plant is None:
        model = controller.model
        plant = Plant(params=model.params, dt=model.dt, integrator=model.integrator.value)
    if abs(plant.dt - controller.dt) > 1e-15:
        raise ValueError(f"plant.dt = {plant.dt} differs from the controller's dt = {controller.dt}")
    reference = reference if reference is not None else controller.reference()
    if reference is None:
        raise ValueError(f"{controller.name} tracks no reference of its own: give the run one")
    xs_ref, us_ref = reference
    T = xs_ref.shape[0]
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (4,) or not np.all(np.isfinite(x0)):
        raise ValueError(f"x0 must be a finite state of shape (4,), got {x0!r}")
    tolerance = tuple(float(e) for e in tolerance)
    if len(tolerance) != 4 or not all(e > 0 for e in tolerance):
        raise ValueError(f"tolerance must be 4 positive numbers, got {tolerance!r}")
    arrays = plant.arrays()
    for name, d in (("input delay", arrays.delay[0]), ("measurement delay", arrays.mdelay[0])):
        if d >= T - 1:
            raise ValueError(f"the {name} of {d} samples is as long as the run ({T - 1} steps): the controller "
                             "would never act on the arm")
    args = arrays.run_args(0)
    xs, us = np.empty((T, 4)), np.empty((T - 1, 1))
    controller.reset()
    law = controller.law()
    if law is not None and law.samples < T:
        raise ValueError(f"{controller.name}'s law covers {law.samples} samples, fewer than the run's {T}")
    if isinstance(law, GainLaw):
        gain_args = (law.xs_ref[:T], law.us_ref[:T], law.gains[:T - 1], law.limit, law.estimator.args)
        # a two-sample run first: the kernel's loading (or compiling) is no part of the controller's time
        run_gains(law.xs_ref[:2], law.us_ref[:2], law.gains[:1], law.limit, law.estimator.args, x0, *args,
                   xs[:2].copy(), us[:1].copy())
        t0 = _time.perf_counter()
        bad = run_gains(*gain_args, x0, *args, xs, us)
        per_step = (_time.perf_counter() - t0) / (T - 1)
        return _finish(controller, plant, xs_ref, us_ref, xs, us, np.full(T - 1, per_step), bad, tolerance,
                       {"solve_time": "amortized"})
    solve_time, bad, failure = run_sampled(controller.control, controller.limit, us_ref, x0, args, xs, us)
    return _finish(controller, plant, xs_ref, us_ref, xs, us, solve_time, bad, tolerance,
                   {"solve_time": "per step"}, failure)


# ---- batches --------------------------------------------------------------------------------------

def run_law_batch(law: GainLaw | QPLaw | NMPCLaw | HandOverLaw, X0, a: PlantArrays, goal, eps, us_ref=None) -> tuple:
    """R runs of a compiled law from X0 (R, 4) on the plants ``a`` (R runs of PlantArrays), in one kernel
    call over the threads: each run's final state (R, 4), first diverged or stopped sample (R,; -1: none)
    and whether a sample after t = 0 was within eps of goal (R,). A gain or QP law runs along its own
    reference; an NMPC law, which has none, and a hand-over to one along ``us_ref`` (T, 1): the runs last
    it, and an input delay applies it until the controller's commands arrive."""
    if isinstance(law, (NMPCLaw, HandOverLaw)) and (us_ref is None or len(us_ref) > law.samples):
        raise ValueError("an NMPC's runs need the inputs of a reference (us_ref) no longer than its law covers "
                         f"({law.samples} samples)")
    R = X0.shape[0]
    order = dealt(R, batch_threads())
    X0, a = np.ascontiguousarray(X0[order]), a.select(order)
    final, stopped, reached = np.empty((R, 4)), np.empty(R, np.int64), np.empty(R, np.bool_)
    plants = (X0, a.p, a.sig_meas, a.sig_proc, a.sig_tau, a.lag, a.torque_limit, a.delay, a.mdelay, a.pushes, a.seed,
              a.dt, a.method, a.substeps, a.max_speed, np.asarray(goal, float), np.asarray(eps, float))
    if isinstance(law, GainLaw):
        batch_gains(law.xs_ref, law.us_ref, law.gains, law.limit, law.estimator.args, *plants, final, stopped, reached)
    elif isinstance(law, QPLaw):
        batch_qp(law.xs_ref, law.us_ref, *law.args, *plants, final, stopped, reached)
    elif isinstance(law, NMPCLaw):
        batch_nmpc(*law.args, np.ascontiguousarray(us_ref, float), *plants, final, stopped, reached)
    else:
        g = law.gain
        batch_handover(g.xs_ref, g.us_ref, g.gains, g.limit, g.estimator.args, float(law.threshold), float(law.limit),
                       *law.nmpc.args,
                       np.ascontiguousarray(us_ref, float), *plants, final, stopped, reached)
    back = np.argsort(order)
    return final[back], stopped[back], reached[back]


def dealt(R: int, threads: int) -> np.ndarray:
    """The order of R runs dealt round the threads: a kernel's threads take contiguous blocks of its runs,
    and a board's costly runs are contiguous (a criterion's hard end, where a hand-over's NMPC runs), so
    in the board's order one thread took them all; dealt, each block has every threads-th run."""
    return np.concatenate([np.arange(k, R, threads) for k in range(max(threads, 1))])


def run_batch(controller, X0, a: PlantArrays, goal, eps, reference=None) -> tuple:
    """R runs of ``controller`` from X0 (R, 4) on the plants ``a``: (final (R, 4), stopped (R,), reached (R,),
    the per-sample calls' times [s]) as :func:`run_law_batch` gives them. A declared law runs compiled (no
    call times: an empty array); a controller with no law is reset and called sample by sample in each run
    along ``reference`` (its own by default: the runs last it). A declared law runs along its own reference:
    a given one must not be longer."""
    law = controller.law()
    if law is not None and reference is not None and len(reference[0]) > law.samples:
        raise ValueError(f"{controller.name}'s law covers {law.samples} samples, fewer than the runs' "
                         f"{len(reference[0])}")
    if isinstance(law, (GainLaw, QPLaw)):  # along their own reference
        return (*run_law_batch(law, X0, a, goal, eps), np.empty(0))
    reference = reference if reference is not None else controller.reference()
    if reference is None:
        raise ValueError(f"{controller.name} tracks no reference of its own: give the runs one")
    if law is not None:
        return (*run_law_batch(law, X0, a, goal, eps, reference[1]), np.empty(0))
    us_ref = reference[1]
    R, T = X0.shape[0], us_ref.shape[0]
    final, stopped, reached = np.empty((R, 4)), np.empty(R, np.int64), np.empty(R, np.bool_)
    xs, us, times = np.empty((T, 4)), np.empty((T - 1, 1)), []
    goal, eps = np.asarray(goal, float), np.asarray(eps, float)
    for r in range(R):
        controller.reset()
        t_r, bad, _ = run_sampled(controller.control, controller.limit, us_ref, X0[r], a.run_args(r), xs, us)
        record_run(r, xs, bad, goal, eps, final, stopped, reached)
        last = T - 1 if bad < 0 else bad - 1  # the last state simulated
        times.append(t_r[:last + 1])
    return final, stopped, reached, np.concatenate(times)


def run_sampled(control, limit: float, us_ref, x0, args: tuple, xs, us) -> tuple[np.ndarray, int, str]:
    """One run with one Python call ``control(t, y)`` per sample t (the plant's parts compiled): fills
    xs (T, 4) and us (T-1, 1) from x0 on the plant ``args`` (one run's
    :meth:`~flexarm.sim.plant.PlantArrays.run_args`). Returns each call's time [s], the first diverged
    sample (-1: none) and, if the controller's solver failed there (:class:`~flexarm.errors.SolverError`),
    its message."""
    p, sig_meas, sig_proc, sig_tau, lag, torque_limit, delay, mdelay, pushes, seed, dt, method, substeps, max_speed = args
    T = xs.shape[0]
    rng = np.array([seed], dtype=np.uint64)
    solve_time, cmd, y, tau_prev = np.zeros(T - 1), np.empty(T - 1), np.empty(4), np.zeros(1)
    xs[0] = x0
    for t in range(T - 1):
        measure(xs, t, mdelay, sig_meas, rng, y)
        t0 = _time.perf_counter()
        try:
            v = control(t, y.copy())
        except SolverError as exc:  # the state at t stands; nothing after it was simulated
            stop_run(xs, us, t)
            return solve_time, t + 1, str(exc)
        solve_time[t] = _time.perf_counter() - t0
        bad = apply_command(float(v), limit, t, xs, us, cmd, us_ref[t, 0], delay, torque_limit, lag, sig_tau, pushes,
                     sig_proc, p, dt, method, substeps, max_speed, rng, tau_prev)
        if bad >= 0:
            return solve_time, bad, ""
    return solve_time, -1, ""


def timed_calls(controller, times, states) -> np.ndarray:
    """The time [s] of each call ``tau = controller(t, x)`` a harness makes at the times (n,) with the states
    (n, 4), in order, after a reset: what a compiled law, which has no timer, costs called from outside."""
    controller.reset()
    out = np.empty(len(times))
    for i, (t, x) in enumerate(zip(times, states)):
        t0 = _time.perf_counter()
        controller(t, x.copy())
        out[i] = _time.perf_counter() - t0
    return out
