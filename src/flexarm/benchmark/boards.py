"""Running a controller on a board: every run of robustness v2 in one batched kernel call, the one
swing-up of performance v2, and the leaderboard row each gives."""
from __future__ import annotations

import dataclasses
import time

import numpy as np

from flexarm.benchmark import global_policy, performance
from flexarm.benchmark.robustness_v2 import (CRITERIA, TORQUE_NOISE_REPETITIONS, RobustnessV2, model_values,
                                             pulse_profile, scores)
from flexarm.model.params import ArmParams
from flexarm.sim.goal import final_success
from flexarm.sim.loop import run_batch, simulate
from flexarm.sim.plant import Plant, PlantArrays

BOARDS = ("robustness-v2", "performance-v2", "global")
"""The boards ``flexarm benchmark`` runs."""
GOAL = np.array([np.pi, 0.0, 0.0, 0.0])
"""Upright at rest, the boards' goal."""
T_FINAL = {"robustness-v2": 10.0, "performance-v2": 10.0, "global": global_policy.GlobalPolicy.t_final}
"""The length of each board's run [s]."""

_SWEPT = {"Ir": "Ir", "m1r1": "m1r1", "I1": "J1", "b1": "f1", "cf1": "cf1", "m2r2": "m2r2", "m2": "m2",
          "I2": "J2", "b2": "f2", "cf2": "cf2"}
"""The suite's name of each swept model parameter -> the JointParams field it sets."""


def robustness_runs(board: RobustnessV2, params: ArmParams, torque_limit: float, dt: float, method: int) -> tuple:
    """Every run of the board: (criterion (R,), swept parameter (R,), value (R,), PlantArrays)."""
    rng = np.random.default_rng(board.seed)
    joint = params.joint_params()
    nominal = {"m1r1": joint.m1r1, "I1": joint.J1, "m2r2": joint.m2r2, "m2": joint.m2, "I2": joint.J2}
    r2 = joint.m2r2 / joint.m2
    rows, vectors, sig_meas, sig_tau, lag, mdelay, pushes = [], [], [], [], [], [], []

    def add(criterion, label, value, vector=None, meas=0.0, tau=0.0, k=1.0, delay=0, pulses=()):
        rows.append((criterion, label, float(value)))
        vectors.append(joint.vector() if vector is None else vector)
        sig_meas.append((0.0, 0.0, meas, meas))
        sig_tau.append(tau)
        lag.append(k)
        mdelay.append(delay)
        pushes.append(pulses)

    for name, values in model_values(nominal, board.n_var).items():
        for v in values:
            change = {_SWEPT[name]: v}
            if name == "m2":  # the suite holds r2: m2 r2 moves with m2
                change["m2r2"] = v * r2
            add("model", name, v, dataclasses.replace(joint, **change).vector())
    for s in np.linspace(0.0, 0.5, board.n_var):
        for _ in range(board.repetitions):
            add("velocity_noise", "", s, meas=float(s))
    for s in np.linspace(0.0, 1.1, board.n_var):
        for _ in range(TORQUE_NOISE_REPETITIONS):
            add("torque_noise", "", s, tau=float(s))
    for k in np.linspace(0.1, 2.0, board.n_var):
        add("torque_response", "", k, k=float(k))
    for d in np.linspace(0.0, 0.04, board.n_var):
        add("delay", "", d, delay=int(d / dt))  # the suite's int(delay / dt): truncation, not rounding
    passive = 2.0 if params.actuated == 1 else 1.0
    for i in range(board.n_perturbations):
        profile = pulse_profile(rng, board.t_final)
        if not board.strict:  # the suite's plant multiplies every torque by B: the passive joint's go
            profile = [pl for pl in profile if pl[0] != passive]
        add("perturbations", "", i, pulses=tuple(profile))
    R = len(rows)
    P = max(len(pl) for pl in pushes) or 1
    push = np.zeros((R, P, 4))
    for i, pl in enumerate(pushes):
        if pl:
            push[i, : len(pl)] = pl
    arrays = PlantArrays(p=np.ascontiguousarray(vectors, float), sig_meas=np.array(sig_meas), sig_proc=np.zeros((R, 4)),
                         sig_tau=np.array(sig_tau), lag=np.array(lag), torque_limit=np.full(R, float(torque_limit)),
                         delay=np.zeros(R, np.int64), mdelay=np.array(mdelay, np.int64), pushes=push,
                         seed=rng.integers(1, 2**62, size=R).astype(np.uint64), dt=dt, method=method, substeps=1,
                         max_speed=Plant.max_speed)
    criterion, label, value = (np.array(c) for c in zip(*rows))
    return criterion, label, value, arrays


def run_robustness_v2(board: RobustnessV2, controller, params: ArmParams, torque_limit: float) -> dict:
    """The board's row for a gain-schedule ``controller`` (built over ``steps(t_final, dt)`` steps):
    criteria, overall score, and the runs (criterion, parameter, value, success)."""
    K = controller.gain_schedule()
    if K is None:
        raise ValueError(f"{controller.name!r} is not a gain schedule: the batched board cannot run it")
    dt, method = controller.model.dt, 0 if controller.model.integrator.value == "euler" else 1
    criterion, label, value, a = robustness_runs(board, params, torque_limit, dt, method)
    R = len(criterion)
    final, stopped, reached = np.empty((R, 4)), np.empty(R, np.int64), np.empty(R, np.bool_)
    eps = np.asarray(board.eps, float)
    limit = np.inf if controller.command_limit is None else float(controller.command_limit)
    started = time.perf_counter()
    run_batch(controller.xs_ref, controller.us_ref, K, limit, np.zeros((R, 4)), a.p, a.sig_meas, a.sig_proc,
              a.sig_tau, a.lag, a.torque_limit, a.delay, a.mdelay, a.pushes, a.seed, a.dt, a.method, a.substeps,
              a.max_speed, GOAL, eps, final, stopped, reached)
    wall = time.perf_counter() - started
    success = final_success(final, stopped, GOAL, eps)
    return {"scores": scores(board, criterion, value, success), "runs": R, "kernel_time_s": wall,
            "rows": [{"criterion": c, "parameter": l, "value": float(v), "success": bool(s)}
                     for c, l, v, s in zip(criterion, label, value, success)]}


def run_performance_v2(controller, params: ArmParams, torque_limit: float) -> dict:
    """The board's row: the swing-up from rest on the nominal plant, its seven criteria and score."""
    model = controller.model
    plant = Plant(params=params, dt=model.dt, integrator=model.integrator.value, torque_limit=torque_limit)
    trace = simulate(controller, np.zeros(4), plant, tolerance=(0.35, 0.35, 1.0, 1.0))
    taus = np.zeros((len(trace.time), 2))
    taus[:, params.actuated - 1] = trace.us[:, 0]
    c = performance.criteria(trace.time, trace.xs, taus, params.l1, params.l2)
    return {"criteria": c, "score": performance.score(c, float(trace.time[-1])), "trace": trace,
            "time": trace.time, "xs": trace.xs, "taus": taus}


def board_row(name: str, controller, preset_name: str, params: ArmParams, torque_limit: float,
              board: RobustnessV2 | None = None) -> tuple[dict, dict]:
    """The leaderboard row (board, controller, preset, criteria, score, wall_time_s, and for robustness v2
    its grid, runs and kernel time) of ``controller`` on the board ``name``, and the board's whole result
    (robustness v2: its runs; performance v2: its trace; global: its time series). ``board``: robustness v2's grid (the suite's
    full one if None)."""
    t0 = time.perf_counter()
    if name == "robustness-v2":
        board = board or RobustnessV2()
        res = run_robustness_v2(board, controller, params, torque_limit)
        extra = {"grid": {"n_var": board.n_var, "repetitions": board.repetitions,
                          "n_perturbations": board.n_perturbations}, "runs": res["runs"],
                 "kernel_time_s": res["kernel_time_s"], "variant": board.name}
        criteria, score = {c: res["scores"][c] for c in CRITERIA}, res["scores"]["overall"]
    elif name == "performance-v2":
        res = run_performance_v2(controller, params, torque_limit)
        criteria, score, extra = res["criteria"], res["score"], {}
    elif name == "global":
        from flexarm.benchmark.controllers import ExternalController

        res = global_policy.run_global(global_policy.GlobalPolicy(), ExternalController(controller), params,
                                       controller.model.dt, controller.model.integrator.value)
        calls = res["call_times"]
        criteria, score = res["criteria"], res["score"]
        extra = {"status": res["status"], "message": res["message"],
                 "step_time_us": {"median": float(np.median(calls) * 1e6) if len(calls) else None,
                                  "p99": float(np.percentile(calls, 99) * 1e6) if len(calls) else None}}
    else:
        raise ValueError(f"board {name!r} is not available; expected one of {list(BOARDS)}")
    row = {"board": name, "controller": controller.name, "preset": preset_name, "criteria": criteria,
           "score": score, "wall_time_s": time.perf_counter() - t0, **extra}
    return row, res
