"""Running a controller on a board: every run of robustness v2 in one batched kernel call, the one
swing-up of performance v2, and the leaderboard row each gives."""
from __future__ import annotations

from typing import get_args

import time

import numpy as np

from flexarm.names import Board
from flexarm.benchmark import global_policy, performance
from flexarm.benchmark.controllers import board_controller, in_protocol
from flexarm.control.designs import GOAL, goal_reference
from flexarm.benchmark.robustness_v2 import RobustnessV2, steps
from flexarm.physics.params import ArmParams
from flexarm.presets import PLANTS
from flexarm.sim.goal import DEFAULT_TOLERANCE, final_success, run_status
from flexarm.control.law import CalledController
from flexarm.sim.loop import run_batch, simulate, timed_calls
from flexarm.sim.plant import Plant
from flexarm.sim.sweep import CRITERIA, build_runs
from flexarm.sim.sweep import score as score_runs
from flexarm.sim.trace import Trace

BOARDS = get_args(Board)
"""The boards ``flexarm benchmark`` runs."""
T_FINAL = {"robustness-v2": 10.0, "performance-v2": 10.0, "global": global_policy.GlobalPolicy.t_final}
"""The length of each board's run [s]."""

def run_robustness_v2(board: RobustnessV2, controller, params: ArmParams, torque_limit: float, dt: float,
                      integrator: str) -> dict:
    """The board's row for ``controller`` (the protocol of :mod:`flexarm.control.law`): criteria, overall
    score, and the runs (criterion, parameter, value, success). A declared law (a flexarm gain schedule,
    built over ``steps(t_final, dt)`` steps) runs every run in one batched kernel call; a controller with
    none is called once per sample of each run, reset before each."""
    runs = build_runs(board.sweep(), params, dt, integrator, torque_limit, np.zeros(4), board.t_final)
    criterion, label, value = runs.criterion, runs.label, runs.value
    R, N = len(criterion), steps(board.t_final, dt)
    eps = np.asarray(board.eps, float)
    started = time.perf_counter()
    final, stopped, _, times = run_batch(controller, runs.x0, runs.plants, GOAL, eps, reference=goal_reference(N))
    wall = time.perf_counter() - started
    if controller.law() is not None:  # compiled code has no timer: a harness's calls, on runs of the board
        times = sampled_call_times(controller, dt, runs, N, eps)
    success = final_success(final, stopped, GOAL, eps)
    return {"scores": score_runs(criterion, value, success), "runs": R, "kernel_time_s": wall,
            "call_times": times,
            "rows": [{"criterion": str(c), "parameter": str(l), "value": float(v), "success": bool(s)}
                     for c, l, v, s in zip(criterion, label, value, success)]}


def sampled_call_times(controller, dt: float, runs, N: int, eps) -> np.ndarray:
    """The time [s] of each call ``tau = c(t, x)`` as another harness makes them, on the board's first run
    of each criterion, run again sample by sample (the same runs as the batch's: what a law declared to
    the compiled loop costs where the board takes it, a hand-over's NMPC included)."""
    first = np.unique(runs.criterion, return_index=True)[1]
    return run_batch(CalledController(controller, dt), runs.x0[first], runs.plants.select(first), GOAL, eps,
                     reference=goal_reference(N))[3]


def call_times(controller, dt: float, xs) -> np.ndarray:
    """The time [s] of each call ``tau = c(t, x)`` as another harness makes them, along the states xs."""
    return timed_calls(controller, np.arange(len(xs) - 1) * dt, xs[:-1])


def step_time(times, dt: float) -> dict:
    """A row's real-time figures: median, p99 and max of the calls [µs] against the sample time, the number of
    calls longer than the sample (over_budget) and of calls timed (calls)."""
    times = np.asarray(times, float)
    if times.size == 0:
        return {"median": None, "p99": None, "max": None, "over_budget": None, "calls": 0, "budget": dt * 1e6,
                "within_budget": None}
    p99 = float(np.percentile(times, 99) * 1e6)
    return {"median": float(np.median(times) * 1e6), "p99": p99, "max": float(times.max() * 1e6),
            "over_budget": int(np.count_nonzero(times > dt)), "calls": int(times.size), "budget": dt * 1e6,
            "within_budget": p99 < dt * 1e6}


def run_performance_v2(controller, params: ArmParams, torque_limit: float, dt: float, integrator: str) -> dict:
    """The board's row: the swing-up from rest on the nominal plant, its seven criteria and score, and the
    run (time, xs, taus and its Trace)."""
    plant = Plant(params=params, dt=dt, integrator=integrator, torque_limit=torque_limit)
    n = steps(T_FINAL["performance-v2"], dt)
    reference = controller.reference()
    if reference is None:
        reference = goal_reference(n)
    elif len(reference[0]) < n + 1:
        raise ValueError(f"{controller.name} tracks a reference of {len(reference[0])} samples; the board's run "
                         f"takes {n + 1}")
    else:  # the board's 10 s, whatever the controller was built for (make_controller's is a sample longer)
        reference = (reference[0][:n + 1], reference[1][:n + 1])
    trace = simulate(controller, np.zeros(4), plant, tolerance=DEFAULT_TOLERANCE, reference=reference)
    time_, xs, us = trace.time, trace.xs, trace.us[:, 0]
    # a compiled law's time is amortized over the run: replay its states as a harness calls it
    times = call_times(controller, dt, xs) if trace.info["solve_time"] == "amortized" else trace.solve_time
    taus = np.zeros((len(time_), 2))
    taus[:, params.actuated - 1] = us
    c, score = performance.scored_run(time_, xs, taus, params.l1, params.l2)
    return {"criteria": c, "score": score, "time": time_, "xs": xs, "taus": taus,
            "trace": trace, "call_times": times}


def board_row(name: str, controller, preset_name: str, board: RobustnessV2 | None = None,
              seed: int | None = None) -> tuple[dict, dict]:
    """The leaderboard row (board, controller, preset, criteria, score, wall_time_s, and for robustness v2
    its grid, seed, runs and kernel time; for the global board its seed, status and the controller's call times) of
    ``controller`` on the board ``name`` for the plant preset ``preset_name``, and the board's whole result
    (robustness v2: its runs; performance v2 and global: the time series). ``board``: robustness v2's grid
    (the suite's full one if None); ``seed``: the global board's numpy seed of its resets (the suite's 333 if
    None). ``controller``: a controller of flexarm's protocol, one of the suite's (``get_control_output(x, t)``)
    or any object with ``reset()`` and ``tau = controller(t, x)``, each torque checked
    (:func:`flexarm.benchmark.controllers.in_protocol`; see also ``make_controller``)."""
    preset = PLANTS[preset_name]
    params, torque_limit, dt = preset.params, preset.torque_limit, preset.dt
    controller = in_protocol(controller, preset_name)
    t0 = time.perf_counter()
    if name == "robustness-v2":
        board = board or RobustnessV2()
        res = run_robustness_v2(board, controller, params, torque_limit, dt, preset.integrator)
        extra = {"grid": {"n_var": board.n_var, "repetitions": board.repetitions,
                          "n_perturbations": board.n_perturbations}, "seed": board.seed, "runs": res["runs"],
                 "kernel_time_s": res["kernel_time_s"], "variant": board.name,
                 "step_time_us": step_time(res["call_times"], dt)}
        criteria, score = {c: res["scores"][c] for c in CRITERIA}, res["scores"]["overall"]
    elif name == "performance-v2":
        res = run_performance_v2(controller, params, torque_limit, dt, preset.integrator)
        criteria, score, extra = res["criteria"], res["score"], {"step_time_us": step_time(res["call_times"], dt)}
    elif name == "global":
        policy = global_policy.GlobalPolicy() if seed is None else global_policy.GlobalPolicy(seed=seed)
        res = global_policy.run_global(policy, controller, params, dt, preset.integrator)
        criteria, score = res["criteria"], res["score"]
        extra = {"seed": policy.seed, "status": res["status"], "message": res["message"],
                 "step_time_us": step_time(res["call_times"], dt)}
    else:
        raise ValueError(f"board {name!r} is not available; expected one of {list(BOARDS)}")
    row = {"board": name, "controller": controller.name, "preset": preset_name,
           "criteria": criteria, "score": score, "wall_time_s": time.perf_counter() - t0, **extra}
    return row, res


def board_trace(res: dict, name: str, preset, seconds: float | None = None) -> Trace:
    """A performance or global board's run (``res`` of :func:`board_row`) on the plant preset ``preset`` (a
    :class:`~flexarm.presets.PlantPreset`), or its first ``seconds``, as a Trace for the animation and ``flexarm score`` (``--trace``): the goal, upright at
    rest, is its reference, and its status is the one success test's against it (a run that ends spinning
    has missed); the torques are those applied (on the global board, the reset PID's while it drives)."""
    if "trace" in res and seconds is None:
        return res["trace"]
    n = len(res["time"]) if seconds is None else int(np.searchsorted(res["time"], seconds)) + 1
    xs = res["xs"][:n]
    finite = np.all(np.isfinite(xs), axis=1)
    stopped = -1 if finite.all() else int(np.argmin(finite))
    failed = res.get("status") == "solver_failed"
    status = run_status(xs, GOAL, DEFAULT_TOLERANCE, stopped, solver_failed=failed)
    message = res.get("message") or {"success": "ended upright at rest (within the tolerance)",
                                     "missed": "ended away from upright at rest (outside the tolerance)",
                                     "diverged": "diverged"}.get(status.value, "")
    board = "global" if "resetting" in res else "performance-v2"  # names files: no spaces
    plant = Plant(params=preset.params, dt=preset.dt, integrator=preset.integrator, torque_limit=preset.torque_limit)
    joint = preset.params.actuated - 1
    return Trace(time=res["time"][:n], xs=xs, us=res["taus"][:n, joint:joint + 1],
                 xs_ref=np.repeat(GOAL[None], n, 0), us_ref=np.zeros((n, 1)), solve_time=np.zeros(n - 1),
                 controller=name, solver=board, status=status, stopped_at=stopped, message=message,
                 info={"plant": plant.to_dict(), "board": board, "goal_tolerance": list(DEFAULT_TOLERANCE)})


def robustness_board(board: str, grid: tuple[int, int, int] | None = None, seed: int | None = None,
                     strict: bool = False) -> RobustnessV2 | None:
    """Robustness v2's settings for ``board`` (the suite's full grid and seed 0 by default); None for the
    other boards, which refuse a grid and strict (and performance v2 a seed: it has no random draws; the
    global board's seed is :func:`board_row`'s)."""
    if board == "robustness-v2":
        n, r, k = grid or (21, 10, 50)
        return RobustnessV2(n_var=n, repetitions=r, n_perturbations=k, strict=strict, seed=0 if seed is None else seed)
    if grid is not None or strict or (seed is not None and board == "performance-v2"):
        raise ValueError(f"grid and strict belong to robustness-v2, not {board}; a seed to robustness-v2 and the "
                         "global board (performance-v2 has no random draws)")
    return None


def score(board: str, controller, preset: str = "dp-c1.1", grid: tuple[int, int, int] | None = None,
          seed: int | None = None, strict: bool = False) -> dict:
    """The leaderboard row (as ``flexarm benchmark`` writes it to row.json) of ``controller`` on ``board``
    (one of :data:`BOARDS`) for the plant ``preset``. ``controller``: the name of a board controller (``flexarm
    benchmark --list``) or of a user's (``path/to/file.py:NAME``, ``package.module:NAME``, a design file ``best.json``), or any object with ``reset()`` and
    ``tau = controller(t, x)`` (t [s]; x = [q1, q2, q̇1, q̇2], q1 from hanging down, q2 relative; tau [N m]
    on the actuated joint), one of the suite's convention (``get_control_output(x, t)``, both joints'
    torques, ``init()``), or a flexarm board controller; a torque that is not one finite number raises
    ValueError. ``grid`` = (n_var, repetitions, n_perturbations)
    and ``strict`` set robustness v2 (the suite's full grid by default); ``seed`` its draws (0 by default) or
    the global board's (the suite's 333)."""
    if board not in BOARDS:
        raise ValueError(f"board {board!r} is not available; expected one of {list(BOARDS)}")
    spec = robustness_board(board, grid, seed, strict)
    if isinstance(controller, str):  # a name, as the command line takes it
        controller = board_controller(controller, preset, steps(T_FINAL[board], PLANTS[preset].dt))[0]
    return board_row(board, controller, preset, spec, seed=seed if board == "global" else None)[0]
