"""The ``flexarm`` command. Every user error is one line on stderr and exit code 2."""
# The docstring above is also the parser's description (``flexarm --help``): keep it to that line.
# This module owns the command line only: parsing, turning flags into configs, and printing; the work
# is done by flexarm.app.pipeline, artifacts and report. Every flexarm import is inside the command
# that needs it, so that `flexarm --help`, a refused flag and the quick commands load no kernel module
# and no plotting library (tests/test_cli_speed.py checks it).
from __future__ import annotations

import argparse
import dataclasses
import os
import re
import signal
import sys
import time
from pathlib import Path

import numpy as np

from flexarm.errors import ConfigError


def _floats(text: str, n: int | None = None, name: str = "value") -> tuple[float, ...]:
    """Comma-separated numbers (exactly ``n`` when given); ConfigError naming ``name`` otherwise."""
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise ConfigError(f"{name} must be comma-separated numbers, got {text!r}") from None
    if n is not None and len(vals) != n:
        raise ConfigError(f"{name} must have {n} comma-separated numbers, got {text!r}")
    return vals


def _state(text: str) -> tuple[float, ...]:
    """An argparse ``type``: four comma-separated numbers (a state or its perturbation)."""
    try:
        return _floats(text, 4, "a state")
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _common(p: argparse.ArgumentParser, out: str | None = None, sets: bool = True,
            param_help: str = "override one arm parameter",
            config_help: str = "TOML file with [arm] and this command's table") -> None:
    """Add the options most commands share: --config, --param, --set (if ``sets``) and, when ``out``
    names a default directory, --out and --force."""
    p.add_argument("--config", metavar="FILE",
                   help=config_help + " (a config.toml that flexarm wrote reproduces its run)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help=param_help + " (m1, m2, l1, l2, r1, r2, I1, I2, g, f1, f2, cf1, cf2, Ir, gr; "
                                     "actuated: 1 or 2)")
    if sets:
        p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                       help="override any setting of this command's config")
    if out is not None:
        p.add_argument("--out", default=out, metavar="DIR", help=f"output directory (default {out})")
        p.add_argument("--force", action="store_true",
                       help="replace a directory that already has files (its old contents are removed)")


def _no_figures(p: argparse.ArgumentParser, more: str = "") -> None:
    """Add --no-figures (sets ``figures`` False): the data only, without the figures' half a second
    or more each."""
    p.add_argument("--no-figures", dest="figures", action="store_false",
                   help="write the data only, no figures/ (quicker" + (f"; {more}" if more else "") + ")")


def cmd_equilibria(args) -> int:
    """``flexarm equilibria``: print the four equilibria near --theta1 (rad, or deg with --deg) with their
    holding torque, stability, controllability and the eigenvalues of the linearization. Writes nothing;
    returns 0."""
    from flexarm.model.equilibria import equilibrium_family
    from flexarm.physics.params import ArmParams

    params = ArmParams.load(args.config) if args.config else ArmParams()
    params = params.with_overrides(args.param)
    if not np.isfinite(args.theta1):
        raise ValueError(f"--theta1 must be a finite angle, got {args.theta1!r}")
    theta1 = np.deg2rad(args.theta1) if args.deg else args.theta1
    unit, conv = ("deg", np.rad2deg) if args.deg else ("rad", lambda v: v)
    family = equilibrium_family(params, theta1)
    print(f"{'name':<10} {'θ1 [' + unit + ']':>10} {'θ2 [' + unit + ']':>10} {'u_E [N m]':>10} "
          f"{'stable':>7} {'ctrb':>5} {'max Re λ':>9}  eigenvalues of A")
    for name, eq in family.items():
        eig = " ".join(f"{z.real:+.3f}{z.imag:+.3f}j" for z in sorted(eq.eigenvalues, key=lambda z: z.real))
        print(f"{name:<10} {conv(eq.x[0]):>10.4f} {conv(eq.x[1]):>10.4f} {eq.u[0]:>10.4f} "
              f"{'yes' if eq.stable else 'no':>7} {'yes' if eq.controllable else 'no':>5} "
              f"{eq.eigenvalues.real.max():>9.3f}  {eig}")
    return 0


def cmd_simulate(args) -> int:
    """``flexarm simulate``: roll the arm out open loop under a constant torque and write
    trajectory.npz, trajectory.csv, config.toml and figures/simulation.png under --out.

    Returns 0; a simulation that blows up is a ValueError (exit code 2, nothing written).
    """
    from flexarm._io import save_figure, write_npz
    from flexarm.model.discretize import discretize
    from flexarm.model.arm import TwoLinkArm
    from flexarm.app import artifacts, config
    from flexarm.app.presets import SimulateConfig

    cli = {k: v for k, v in (("x0", args.x0), ("u", args.u), ("duration", args.duration), ("dt", args.dt),
                             ("integrator", args.integrator)) if v is not None}
    cfg = config.load(SimulateConfig(), args.config, "simulate", args.set, args.param, cli)
    clock = args.clock
    with _output_dir(args) as out:
        with clock.part("to simulate"):
            dm = discretize(TwoLinkArm(cfg.params), cfg.dt, cfg.integrator)
            n = int(round(cfg.duration / cfg.dt))
            us = np.full((n, 1), cfg.u)
            xs = dm.rollout(np.array(cfg.x0), us)
        bad = np.flatnonzero(~np.all(np.isfinite(xs), axis=1))
        if bad.size:
            raise ValueError(f"the simulation blew up at t = {bad[0] * cfg.dt:.4g} s; try a smaller dt or rk4")
        time_ = np.arange(n + 1) * cfg.dt
        us_full = np.vstack([us, us[-1:]])
        with clock.part("to write the results"):
            write_npz(out / "trajectory.npz", time=time_, xs=xs, us=us_full)
            artifacts.trajectory_csv(out / "trajectory.csv", time_, xs, us_full)
            artifacts.write_config(out, cfg, "simulate")
        with clock.part("to draw the figure"):
            from flexarm.viz import plotting

            title = f"Open loop, u = {cfg.u:g} N m, {cfg.integrator}, dt = {cfg.dt:g} s"
            save_figure(plotting.states_and_input(time_, xs, us_full, title=title), out / "figures" / "simulation.png")
    energy = dm.arm.energy(xs[[0, -1]])  # the first and last only: what the line below prints
    print(f"simulated {cfg.duration:g} s ({n} steps, {cfg.integrator}); final state "
          f"{np.array2string(xs[-1], precision=4)}; energy {energy[0]:.4f} -> {energy[-1]:.4f} J")
    print(f"wrote {args.out}/trajectory.npz, trajectory.csv, config.toml, figures/simulation.png")
    clock.report()
    return 0


PLAN_FLAGS = {"tol": "newton.tol", "max_iter": "newton.max_iter", "hessian": "newton.hessian", "dt": "dt",
              "T": "T", "integrator": "integrator", "u_max": "u_max", "velocity_max": "velocity_max"}
"""Command-line flag of ``plan`` -> the PlanConfig setting it sets."""


def _plan_config(args):
    """The PlanConfig of ``plan``: the problem's defaults, moved onto --preset, then --config, --param,
    --set and the flags of ``PLAN_FLAGS``, in that order."""
    from flexarm.app import config
    from flexarm.ocp.plans import PROBLEMS, with_preset

    base = PROBLEMS[args.problem]
    if args.preset:
        base = with_preset(base, args.preset)
    cli = {key: getattr(args, flag) for flag, key in PLAN_FLAGS.items() if getattr(args, flag) is not None}
    cfg = config.load(base, args.config, "plan", args.set, args.param, cli)
    if cfg.problem != args.problem:
        where = f"{args.config!r} is a config of" if args.config else "--set names"
        raise ConfigError(f"{where} problem {cfg.problem!r}, not {args.problem!r}")
    return cfg


def print_iteration(stage: int | None, it: int, rec) -> None:
    """One progress line per Newton direction (``stage`` numbers continuation stages, or None)."""
    prefix = f"stage {stage + 1} " if stage is not None else ""
    print(f"  {prefix}iter {it:3d}  cost {rec.cost:14.8g}  Σ‖Δu‖² {rec.du_squared:10.3e}  step {rec.step:.4g}",
          flush=True)


def cmd_plan(args) -> int:
    """``flexarm plan p1|swingup``: solve the problem by Newton's method (continuation for the swing-up),
    printing one line per iteration, and write solution.npz, solution.csv, summary.json, config.toml and
    (unless --no-figures) figures/ under --out. Returns 0 when it converged, else 1."""
    from flexarm.app import artifacts
    from flexarm.ocp.plans import solve_plan

    cfg = _plan_config(args)
    clock = args.clock
    with _output_dir(args, figures=args.figures) as out:
        print(f"solving {cfg.problem} (T = {cfg.T}, dt = {cfg.dt:g} s, {cfg.newton.hessian} Hessian, "
              f"tol {cfg.newton.tol:g})")
        staged = cfg.problem == "swingup"
        with clock.part("to plan"):
            _, sol = solve_plan(cfg, progress=lambda s, it, rec: print_iteration(s if staged else None, it, rec),
                                figures=args.figures)
        with clock.part("to write the results"):
            summary = artifacts.write_plan(out, cfg, sol, figures=False)
        if args.figures:
            with clock.part("to draw the figures"):
                artifacts.save_figures(out, artifacts.plan_figures(sol, cfg.problem))
    print(f"{sol.status.value}: {sol.message}")
    print(f"cost {sol.cost:.10g} after {sol.nit} iterations in {summary['wall_time_s']:.3f} s; "
          f"final state {np.array2string(sol.xs[-1], precision=5)}")
    print(f"wrote {args.out}/solution.npz, solution.csv, summary.json, config.toml"
          + (", figures/" if args.figures else ""))
    clock.report()
    return 0 if sol.success else 1


def _reference(cfg, clock):
    """(model, xs*, us*, torque bound of the plan) that a TrackConfig tracks: its solution file, or
    its problem solved here (timed on ``clock``)."""
    from flexarm.model.discretize import discretize
    from flexarm.model.arm import TwoLinkArm
    from flexarm.physics.params import ArmParams
    from flexarm.ocp.solution import Solution

    if cfg.solution:
        with clock.part("to read the plan"):
            sol = Solution.load(cfg.solution)
        info = sol.info
        if info.get("params") is None:
            raise ValueError(f"{cfg.solution!r} does not record the arm's parameters")
        model = discretize(TwoLinkArm(ArmParams(**info["params"])), info.get("dt", sol.dt),
                           info.get("integrator", "euler"))
        print(f"tracking {cfg.solution} ({sol.status.value}, cost {sol.cost:.6g})")
        if not sol.success:
            print(f"warning: this plan did not converge ({sol.message}); its trajectory is not optimal")
        return model, sol.xs, sol.us, info.get("u_max")
    with clock.part("to plan"):
        plan, model, sol = _solve_nominal(cfg.problem, cfg.preset, cfg.params)
    return model, sol.xs, sol.us, plan.u_max


def _solve_nominal(problem: str, preset: str | None, params):
    """Solve a canonical plan (on a preset plant, on ``params`` when given) for a controller to track:
    (plan config, nominal model, solution)."""
    from flexarm.ocp.plans import nominal_plan, solve_plan

    cfg = nominal_plan(problem, preset, params)
    print(f"solving {problem} on the nominal model ...", flush=True)
    plan, sol = solve_plan(cfg)
    if not sol.success:
        raise ValueError(f"the {problem} plan did not converge ({sol.message}); nothing to track")
    return cfg, plan.model, sol


def _with_params(cfg, assignments):
    """``cfg`` with ``--param`` assignments applied to its nominal arm (its problem's or preset's when
    it names none)."""
    if not assignments:
        return cfg
    from flexarm.app import config
    from flexarm.ocp.plans import nominal_plan

    base = cfg.params if cfg.params is not None else nominal_plan(cfg.problem, cfg.preset, None).params
    return config.apply(cfg, {"arm": {**base.to_dict(), **config.parse_assignments(assignments)}}, "arm")


MPC_FLAGS = ("solver", "horizon", "u_max", "terminal", "relinearize", "velocity_max")
"""Flags of ``track`` that set the MPC (TrackConfig.mpc)."""
TRACK_FLAGS = ("problem", "preset", "delta", "delay", "measurement_noise", "process_noise", "torque_limit", "seed")
"""Flags of ``track`` that set a TrackConfig field of the same name."""


def cmd_track(args) -> int:
    """``flexarm track CONTROLLER``: track a plan (a --solution file, or --problem solved here first) by
    TV-LQR or MPC from x0* + delta, or run a board controller (which plans its own swing-up) from rest
    hanging + delta, on the true plant; write trace.npz, trace.csv, summary.json, config.toml and
    (unless --no-figures) figures/ under --out. Prints the run's status, errors, step times and
    benchmark criteria.

    Returns 0 when the run reached its goal, else 1. MPC-only flags given to another controller are a
    ConfigError.
    """
    from flexarm.app import artifacts, config
    from flexarm.app.presets import track_preset

    cli = {k: getattr(args, k) for k in TRACK_FLAGS if getattr(args, k, None) is not None}
    mpc_only = sorted(k for k in MPC_FLAGS if getattr(args, k, None) is not None)
    if args.controller != "mpc" and mpc_only:
        one = len(mpc_only) == 1
        raise ConfigError(f"{', '.join('--' + k.replace('_', '-') for k in mpc_only)} {'sets' if one else 'set'} "
                          f"the MPC; 'track {args.controller}' does not take {'it' if one else 'them'}")
    cli.update({f"mpc.{k}": getattr(args, k) for k in mpc_only})
    if args.mismatch:
        cli["mismatch"] = tuple(args.mismatch)
    if args.solution is not None:
        cli["solution"] = str(Path(args.solution).resolve())
    elif args.problem is not None:
        cli["solution"] = None
    cfg = config.load(track_preset(args.controller), args.config, "track", args.set, flags=cli)
    if cfg.controller != args.controller:
        where = f"{args.config!r} is a config of" if args.config else "--set names"
        raise ConfigError(f"{where} controller {cfg.controller!r}, not {args.controller!r}")
    cfg = _with_params(cfg, args.param)
    clock = args.clock
    with _output_dir(args, figures=args.figures, solution=cfg.solution) as out:
        trace, wall = _track(cfg, clock)
        with clock.part("to write the results"):
            s = artifacts.write_track(out, cfg, trace, figures=False)
        if args.figures:
            with clock.part("to draw the figures"):
                artifacts.save_figures(out, artifacts.track_figures(trace, f"{trace.controller}_{trace.solver}"))
    print(f"{trace.status.value}: {trace.message}; final error {s['final_error']:.3e} "
          f"(tolerance {list(cfg.goal_tolerance)}), RMS error "
          f"{np.array2string(np.array(s['rms_error']), precision=4)}, max |u| {s['max_abs_u']:.3f} N m, "
          f"{_step_times(s)}; the run took {wall:.2f} s")
    if artifacts.is_swingup(trace):
        print_criteria(s["criteria"])
    print(f"wrote {args.out}/trace.npz, trace.csv, summary.json, config.toml" + (", figures/" if args.figures else ""))
    clock.report()
    return 0 if trace.ok else 1


def _step_times(s: dict) -> str:
    """A run's controller time per step, in words: a compiled gain schedule's is the run's mean, not timed
    call by call."""
    budget = f"(budget {s['step_budget_s'] * 1e6:.0f} µs)"
    if s["solve_time_kind"] == "amortized":
        return f"step time {s['step_time_median_s'] * 1e6:.1f} µs a step, amortized over one compiled run {budget}"
    return f"step time median {s['step_time_median_s'] * 1e6:.1f} µs / p99 {s['step_time_p99_s'] * 1e6:.1f} µs {budget}"


def _track(cfg, clock):
    """(trace, wall time [s]) of the run a TrackConfig describes: a plan tracked by TV-LQR or MPC, or a
    board controller from rest hanging."""
    from flexarm.app.presets import CONTROLLERS
    from flexarm.app.pipeline import run_board_track, run_track

    if cfg.controller not in CONTROLLERS:
        print(f"{cfg.controller} on {cfg.preset} from rest hanging + {list(cfg.delta)} for 10 s ...", flush=True)
        t0 = time.perf_counter()
        with clock.part("to plan and track"):
            trace = run_board_track(cfg)
        return trace, time.perf_counter() - t0
    model, xs_ref, us_ref, u_max = _reference(cfg, clock)
    if cfg.torque_limit is None and u_max is not None:  # planned within a limit: the arm has that limit
        cfg = dataclasses.replace(cfg, torque_limit=float(u_max))
        print(f"the plant saturates at the plan's torque limit, {u_max:g} N m")
    print(f"{cfg.controller} ({cfg.mpc.solver if cfg.controller == 'mpc' else 'riccati'}) from x0* + "
          f"{list(cfg.delta)} on {len(xs_ref)} samples ...", flush=True)
    t0 = time.perf_counter()
    with clock.part("to track"):
        trace = run_track(cfg, model, xs_ref, us_ref)
    return trace, time.perf_counter() - t0


def cmd_plot(args) -> int:
    """``flexarm plot DIR``: draw the figures of a run that ``plan`` or ``track`` wrote, from its
    solution.npz or trace.npz, into DIR/figures/ (the same figures, replacing those of the same name);
    nothing is solved or run again. Returns 0."""
    from flexarm.app import artifacts
    from flexarm.ocp.solution import Solution
    from flexarm.sim.trace import Trace

    run, clock = Path(args.dir), args.clock
    if not (run / "solution.npz").is_file() and not (run / "trace.npz").is_file():
        raise FileNotFoundError(f"{str(run)!r} holds no solution.npz or trace.npz (a directory that 'flexarm plan' "
                                "or 'flexarm track' wrote)")
    with clock.part("to read the results"):
        plan = (run / "solution.npz").is_file()
        result = Solution.load(run / "solution.npz") if plan else Trace.load(run / "trace.npz")
    if plan and not any(h.xs is not None for h in result.history):
        print("this plan was solved with --no-figures: it kept no iterates or line searches, so only its "
              "optimal-vs-desired and convergence figures can be drawn")
    with clock.part("to draw the figures"):
        figs = (artifacts.plan_figures(result, result.info.get("problem", "plan")) if plan else
                artifacts.track_figures(result, f"{result.controller}_{result.solver}"))
        paths = artifacts.save_figures(run, figs)
    print(f"wrote {len(paths)} figures in {run / 'figures'}: " + ", ".join(p.name for p in paths))
    clock.report()
    return 0


def print_criteria(c: dict) -> None:
    """Print the benchmark criteria ``c`` (name -> value) on one line."""
    print("benchmark criteria: " + ", ".join(
        f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in c.items()))


def cmd_score(args) -> int:
    """Print a trace's status and the pendubot benchmark's criteria; exit 1 when the run missed its goal."""
    from flexarm.app import artifacts
    from flexarm.sim.trace import Trace

    trace = Trace.load(args.trace)
    print(f"run status: {trace.status.value} ({trace.message})")
    if not artifacts.is_swingup(trace):
        print("not a swing-up (the trajectory does not end upright): the benchmark's criteria do not apply")
        return 0 if trace.ok else 1
    c = artifacts.criteria_of(trace)
    width = max(len(k) for k in c)
    for k, v in c.items():
        print(f"{k:<{width}}  {v:.6g}" if isinstance(v, float) else f"{k:<{width}}  {v}")
    return 0 if trace.ok else 1


def cmd_presets(args) -> int:
    """``flexarm presets``: print each plant preset's description, parameters, integrator, step,
    horizon and torque limit. Returns 0."""
    from flexarm.presets import PLANTS

    for name, pr in PLANTS.items():
        p = pr.params
        print(f"{name}: {pr.description}")
        print(f"    m1={p.m1:.6g} m2={p.m2:.6g} l1={p.l1:g} l2={p.l2:g} r1={p.r1:.6g} r2={p.r2:.6g} "
              f"I1={p.I1:.6g} I2={p.I2:.6g} g={p.g:g} f1={p.f1:g} f2={p.f2:g} cf1={p.cf1:g} cf2={p.cf2:g} "
              f"Ir={p.Ir:g} gr={p.gr:g} actuated joint {p.actuated}")
        limit = "none" if pr.torque_limit is None else f"{pr.torque_limit:g} N m"
        print(f"    {pr.integrator}, dt = {pr.dt:g} s, {pr.T} samples ({pr.duration:g} s), torque limit {limit}")
    return 0


def cmd_robustness(args) -> int:
    """``flexarm robustness``: solve the nominal plan, run the robustness campaign of the chosen
    controllers and criteria (locally, in worker processes, or on a Dask cluster with --scheduler), and
    write scores.json, curves.json, runs.csv, config.toml and figures/ under --out. Prints the score
    table; returns 0."""
    from flexarm._io import save_figure, write_json
    from flexarm.app import artifacts, config
    from flexarm.app.pipeline import run_robustness
    from flexarm.robustness.campaign import CONTROLLERS, QUICK, RobustnessConfig, success_curves

    cli = {"problem": args.problem, "preset": args.preset}
    if args.controller:
        cli["controllers"] = CONTROLLERS if args.controller == "all" else (args.controller,)
    if args.criteria:
        cli["criteria"] = tuple(args.criteria.split(","))
    cfg = config.load(QUICK if args.quick else RobustnessConfig(), args.config, "robustness", args.set,
                      flags={k: v for k, v in cli.items() if v is not None})
    cfg = _with_params(cfg, args.param)
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    from flexarm.app.presets import CAMPAIGN

    per_sample = [n for n in cfg.controllers if not CAMPAIGN[n].compiled]
    if args.workers is not None and (args.scheduler or not per_sample):
        where = ("--scheduler runs them on its cluster" if args.scheduler else
                 f"{', '.join(cfg.controllers)} run in the batched kernels, on every core")
        raise ValueError(f"--workers sets the local processes of the controllers run sample by sample "
                         f"(mpc-osqp); {where}")
    clock = args.clock
    with _output_dir(args) as out:
        with clock.part("to plan"):
            plan, model, sol = _solve_nominal(cfg.problem, cfg.preset, cfg.params)
        if cfg.torque_limit is None and plan.u_max is not None:  # the preset's arm has that limit
            cfg = dataclasses.replace(cfg, torque_limit=plan.u_max)
        t0 = time.perf_counter()
        with clock.part("for the runs"):
            res = run_robustness(cfg, model, sol.xs, sol.us, scheduler=args.scheduler, workers=args.workers,
                                 progress=lambda s: print(f"  {s}", flush=True))
        wall = time.perf_counter() - t0
        rows = res["runs"]
        with clock.part("to write the results"):
            curves = success_curves(cfg, rows)
            write_json(out / "scores.json", {**res["scores"], "wall_time_s": wall, "runs": len(rows)})
            write_json(out / "curves.json", curves)
            artifacts.write_table_csv(out / "runs.csv", rows)
            artifacts.write_config(out, cfg, "robustness")
        with clock.part("to draw the figures"):
            from flexarm.viz import plotting

            for criterion in cfg.criteria:
                if criterion != "region":
                    save_figure(plotting.robustness_curves(curves, criterion), out / "figures" / f"{criterion}.png")
            if "region" in cfg.criteria:
                for name in cfg.controllers:
                    save_figure(plotting.robustness_region(rows, name), out / "figures" / f"region_{name}.png")
            save_figure(plotting.robustness_bars(res["scores"]), out / "figures" / "scorecard.png")
    names = list(res["scores"])
    crit = list(next(iter(res["scores"].values())))
    print(f"{'criterion':<16}" + "".join(f"{n:>12}" for n in names))
    for c in crit:
        print(f"{c:<16}" + "".join(f"{res['scores'][n].get(c, float('nan')):>12.3f}" for n in names))
    print(f"{len(rows)} runs in {wall:.1f} s; wrote {args.out}/scores.json, runs.csv, curves.json, figures/, "
          "config.toml")
    clock.report()
    return 0


def _grid(text: str) -> tuple[int, int, int]:
    try:
        n, r, k = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--grid takes N_VAR,REPETITIONS,N_PERTURBATIONS, got {text!r}") from None
    return n, r, k


BENCHMARK_DEFAULTS = {"controller": "tvlqr-baseline", "preset": "dp-c1.1", "out": "benchmark"}
"""The defaults of ``benchmark``'s options (``--list`` refuses any other value: it would be ignored)."""


def cmd_benchmark(args) -> int:
    """Run a board controller on a RealAIGym board; write row.json (and the runs, a figure)."""
    from flexarm._io import save_figure, write_json
    from flexarm.app import artifacts
    from flexarm.presets import PLANTS, check_benchmark_plant
    from flexarm.benchmark.boards import BOARDS, T_FINAL, board_row, board_trace, robustness_board
    from flexarm.control.designs import CONTROLLERS, build
    from flexarm.benchmark.published import published_rows
    from flexarm.benchmark.robustness_v2 import steps

    if args.list:
        given = [f"--{k}" for k, v in BENCHMARK_DEFAULTS.items() if getattr(args, k) != v] + [
            f"--{k}" for k in ("grid", "seed", "strict", "compare", "force") if getattr(args, k) not in (None, False)]
        if args.board is not None or given:
            raise ConfigError(f"--list prints the board controllers and runs nothing; "
                              f"{', '.join((['BOARD'] if args.board is not None else []) + given)} would be ignored")
        for name, text in CONTROLLERS.items():
            print(f"{name}: {text}")
        return 0
    if args.board is None:
        raise ConfigError(f"name a board: one of {list(BOARDS)} (or --list the controllers)")
    if args.board not in BOARDS:
        raise ConfigError(f"board {args.board!r} is not available; expected one of {list(BOARDS)}")
    if args.controller not in CONTROLLERS:
        raise ConfigError(f"unknown controller {args.controller!r}; expected one of {sorted(CONTROLLERS)}")
    check_benchmark_plant(args.preset)
    board = robustness_board(args.board, args.grid, args.seed, args.strict)
    preset = PLANTS[args.preset]
    clock = args.clock
    with _output_dir(args) as out:
        t0 = time.perf_counter()
        print(f"building {args.controller} on {args.preset} ...", flush=True)
        with clock.part("to plan and build the controller"):
            controller = build(args.controller, args.preset, steps(T_FINAL[args.board], preset.dt))
        built = time.perf_counter() - t0
        if args.board == "robustness-v2" and controller.law() is None:
            print(f"{args.controller} is called once per sample ({board.name}: every run of 5000 samples in "
                  "Python); this takes long, minutes per hundred runs", flush=True)
        with clock.part("for the board"):
            row, res = board_row(args.board, controller, args.preset, board)
        criteria, score = row["criteria"], row["score"]
        with clock.part("to write the results"):
            if args.board == "robustness-v2":
                artifacts.write_table_csv(out / "runs.csv", res["rows"])
            else:
                artifacts.write_timeseries_csv(out / "timeseries.csv", res)
                board_trace(res, args.controller, preset).save(out / "trace.npz")  # for animate, score
            row.update(wall_time_s=time.perf_counter() - t0, build_time_s=built)
            write_json(out / "row.json", row)
        published = {p["controller"] + " (published)": {**p.get("criteria", {}), "overall": p["score"]}
                     for p in published_rows(args.board, preset.params.actuated) if "criteria" in p}
        from flexarm.viz import plotting

        title = f"{args.board} · {args.controller} on {args.preset}: score {score:.3f}"
        if board is not None:
            fig = plotting.robustness_bars({f"flexarm {args.controller}": res["scores"], **published},
                                           title=f"{board.name} on {args.preset}")
        else:
            fig = plotting.board_timeseries(res["time"], res["xs"], res["taus"], preset.torque_limit,
                                            res.get("resetting"), title)
        save_figure(fig, out / "figures" / ("row.png" if board is not None else "timeseries.png"))
        if board is not None:
            save_figure(plotting.board_sweeps(res["rows"], title=f"{board.name} · {args.controller} on {args.preset}"),
                        out / "figures" / "sweeps.png")
        clock.lap("to draw the figures")
    print(f"{args.board} · {args.controller} · {args.preset}: score {score:.3f}")
    for c, v in criteria.items():
        print(f"  {c:<16} {v:.4g}")
    st = row["step_time_us"]
    if st["median"] is not None:
        print(f"  step time median {st['median']:.0f} µs, p99 {st['p99']:.0f} µs of the {st['budget']:.0f} µs sample"
              + ("" if st["within_budget"] else ": OVER the real-time budget"))
    if args.compare:
        print("published rows:")
        for p in published_rows(args.board, preset.params.actuated):
            print(f"  {p['controller']:<22} {p['score']:.3f}" + (f" (on {p['plant']})" if "plant" in p else ""))
    written = "runs.csv, figures/" if board is not None else "timeseries.csv, trace.npz (for flexarm animate), figures/"
    print(f"wrote {args.out}/row.json, {written}")
    clock.report()
    return 0


def cmd_tune(args) -> int:
    """``flexarm tune``: search a board design's free numbers on the boards (optuna's TPE), then score the
    best on the full grid with seeds other than the tuning seed; writes history.csv, best.json, the
    holdout rows and figures/search.png."""
    from flexarm._io import save_figure, write_json
    from flexarm.app import artifacts
    from flexarm.presets import check_benchmark_plant
    from flexarm.benchmark import tuning

    if args.trials < 1:
        raise ConfigError(f"--trials must be >= 1, got {args.trials}")
    if args.seed < 0:
        raise ConfigError(f"--seed must be >= 0, got {args.seed}")
    if args.batch is not None and args.batch < 1:
        raise ConfigError(f"--batch must be >= 1, got {args.batch}")
    if args.batch is not None and args.scheduler is None:
        raise ConfigError("--batch sets how many trials a --scheduler's cluster scores at once; without one "
                          "the trials run one by one")
    if args.objective not in tuning.OBJECTIVES:
        raise ConfigError(f"--objective must be one of {list(tuning.OBJECTIVES)}, got {args.objective!r}")
    check_benchmark_plant(args.preset)
    clock = args.clock
    with _output_dir(args) as out:
        t0 = time.perf_counter()

        def show(h):
            print(f"  trial {h['trial']:>3}  value {h['value']:.3f}  robustness {h['robustness']:.3f}  "
                  f"performance {h['performance']:.3f}  ({h['seconds']:.1f} s)", flush=True)

        with clock.part("for the search"):
            best, history = tuning.search(args.trials, args.objective, args.preset, args.seed, progress=show,
                                          scheduler=args.scheduler, batch=args.batch or 8)
        artifacts.write_table_csv(out / "history.csv", history)
        seeds = " and ".join(str(s) for s in tuning.HOLDOUT_SEEDS)
        print(f"scoring the best on the full grid, seeds {seeds} ...", flush=True)
        with clock.part("for the holdout rows"):
            holdout = tuning.holdout(best, args.preset)
        write_json(out / "best.json", {"design": best.describe(), "objective": args.objective,
                                       "tuning_board": {"n_var": tuning.TUNING_GRID.n_var,
                                                        "repetitions": tuning.TUNING_GRID.repetitions,
                                                        "n_perturbations": tuning.TUNING_GRID.n_perturbations,
                                                        "seed": tuning.TUNING_GRID.seed},
                                       "best_value": max(h["value"] for h in history), "holdout": holdout,
                                       "wall_time_s": time.perf_counter() - t0})
        from flexarm.viz import plotting

        save_figure(plotting.search_history(history, tuning.best_so_far(history), args.objective),
                    out / "figures" / "search.png")
    best_trial = max(history, key=lambda h: h["value"])
    print(f"best trial {best_trial['trial']}: robustness {best_trial['robustness']:.3f}, performance "
          f"{best_trial['performance']:.3f} on the tuning board; full grid: "
          + ", ".join(f"seed {s} {r['score']:.3f}" for s, r in zip(tuning.HOLDOUT_SEEDS, holdout)))
    print(f"wrote {args.out}/best.json, history.csv, figures/search.png")
    clock.report()
    return 0


def cmd_animate(args) -> int:
    """``flexarm animate``: show a run (a --trace file; a plan solved and tracked here; or a board
    controller's own swing-up) in a window, or write it to a GIF or MP4 with --save. Returns 0, or 1 when
    the run made here missed its goal (it is shown all the same); no usable display is a ValueError
    (exit code 2) that suggests --save."""
    from flexarm.physics.params import ArmParams
    from flexarm.app.presets import TRACKS
    from flexarm.app.pipeline import run_board_track, run_track
    from flexarm.sim.trace import Trace

    given = [f"--{k}" for k in ("controller", "delta", "preset", "param") if getattr(args, k)]
    if args.trace and given:
        raise ConfigError(f"{', '.join(given)} set a run made here; --trace brings its own run")
    export_only = [f"--{k}" for k in ("fps", "realtime", "force") if getattr(args, k) not in (None, False)]
    if export_only and not args.save:
        raise ConfigError(f"{', '.join(export_only)} only appl{'ies' if len(export_only) == 1 else 'y'} to a --save "
                          "export (the window plays in real time, and writes nothing)")
    fps = 20 if args.fps is None else args.fps
    realtime = 1.0 if args.realtime is None else args.realtime
    if args.save:
        _check_save(args.save, args.force, fps, realtime)
    controller = args.controller or "tvlqr"
    clock = args.clock
    if args.trace:
        trace = Trace.load(args.trace)
        p = trace.info.get("plant", {}).get("params")
        params = ArmParams(**p) if p else ArmParams()
    elif controller not in TRACKS:  # a board controller: its own swing-up
        from flexarm.app.presets import track_preset
        from flexarm.presets import PLANTS

        if args.problem != "swingup" or args.param:
            raise ValueError(f"the board controller {controller!r} plans its own swing-up on a preset's arm: "
                             "no --problem p1 or --param")
        cfg = track_preset(controller)
        cfg = dataclasses.replace(cfg, preset=args.preset or cfg.preset, delta=args.delta or cfg.delta)
        print(f"{cfg.controller} on {cfg.preset} from rest hanging + {list(cfg.delta)} ...", flush=True)
        with clock.part("to plan and run"):
            trace, params = run_board_track(cfg), PLANTS[cfg.preset].params
    else:
        from flexarm.ocp.plans import nominal_plan

        params = nominal_plan(args.problem, args.preset, None).params.with_overrides(args.param)
        with clock.part("to plan"):
            plan, model, sol = _solve_nominal(args.problem, args.preset, params)
        cfg = TRACKS[controller]
        if args.delta is not None:
            cfg = dataclasses.replace(cfg, delta=args.delta)
        print(f"tracking by {controller} from x0* + {list(cfg.delta)} ...", flush=True)
        with clock.part("to track"):
            trace = run_track(cfg, model, sol.xs, sol.us)
        params = model.params
    missed = 0 if args.trace or trace.ok else 1  # a run made here that missed its goal says so
    if not args.trace:
        print(f"{trace.status.value}: {trace.message}")
    if args.save:
        from flexarm.viz.animation import export

        with clock.part("to draw and write the frames"):
            path = export(trace, params, args.save, fps=fps, realtime=realtime,
                          progress=lambda i, n: print(f"  frame {i}/{n}", flush=True))
        print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
        clock.report()
        return missed
    from flexarm.viz.animation import run_window

    try:
        run_window(trace, params)
    except RuntimeError as exc:
        raise ValueError(str(exc)) from None
    return missed


def _check_save(save: str, force: bool, fps: int, realtime: float) -> None:
    """Refuse an animation's --save target and its settings before the run, not after it: an existing
    file (unless ``force``), a directory, another format, a place no file can be written, a frame rate
    that is not positive (or above a GIF's 50), a playback speed that is not finite and positive."""
    import tempfile

    from flexarm.viz.animation import check_export

    path = Path(save)
    if path.is_dir():
        raise ValueError(f"--save {save!r} is a directory; name a .gif or .mp4 file")
    if path.exists() and not force:
        raise ValueError(f"--save {save!r} exists; pass --force to replace it")
    check_export(path, fps, realtime, flag="--")
    existing = next(p for p in [path.parent, *path.parent.parents] if p.exists())  # the rest is made
    if not existing.is_dir():
        raise ValueError(f"cannot write --save {save!r}: {str(existing)!r} is not a directory")
    try:
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as exc:
        raise ValueError(f"cannot write --save {save!r}: {exc.strerror or exc}") from None


def cmd_all(args) -> int:
    """``flexarm all``: the main job, :func:`flexarm.app.report.run_all`; returns its exit code."""
    from flexarm.app.report import run_all

    return run_all(args.out, force=args.force, config_path=args.config, params=args.param, clock=args.clock)


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on one line (the usage is one ``--help`` away)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand; each sets ``func``, the ``cmd_*`` that runs it."""
    from flexarm import __version__

    parser = _Parser(prog="flexarm", description=__doc__, epilog=EXIT_CODES,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"flexarm {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("equilibria", help="the four equilibria near θ1, their stability and controllability")
    p.add_argument("--theta1", type=float, default=0.0, help="angle of link 1 (rad, or deg with --deg)")
    p.add_argument("--deg", action="store_true", help="angles in degrees")
    p.add_argument("--config", metavar="FILE")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE")
    p.set_defaults(func=cmd_equilibria)

    p = sub.add_parser("simulate", help="open-loop simulation under a constant torque")
    p.add_argument("--x0", type=_state, help="θ1,θ2,θ̇1,θ̇2 [rad, rad/s]")
    p.add_argument("--u", type=float, help="constant torque [N m]")
    p.add_argument("--duration", type=float, help="seconds")
    p.add_argument("--dt", type=float, help="step [s]")
    p.add_argument("--integrator", choices=("euler", "rk4"))
    _common(p, out="sim")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("plan", help="optimal trajectory by Newton's method: p1 (transition) or swingup")
    p.add_argument("problem", choices=("p1", "swingup"))
    p.add_argument("--tol", type=float, help="stop when Σ‖Δu‖² < tol")
    p.add_argument("--max-iter", dest="max_iter", type=int)
    p.add_argument("--hessian", choices=("regularized", "exact"))
    p.add_argument("--dt", type=float)
    p.add_argument("--T", type=int, help="horizon [samples]")
    p.add_argument("--integrator", choices=("euler", "rk4"))
    p.add_argument("--preset", help="plant preset (see 'flexarm presets'): parameters, step, horizon, limit")
    p.add_argument("--u-max", dest="u_max", type=float, help="torque bound |u| ≤ U inside the optimizer [N m]")
    p.add_argument("--velocity-max", dest="velocity_max", type=float,
                   help="soft bound |θ̇1|, |θ̇2| ≤ V inside the optimizer [rad/s] (penalty: --set velocity_penalty=…)")
    _no_figures(p, "the iterates and the line searches are then not kept either")
    _common(p, out="plan")
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("track", help="track an optimal trajectory by TV-LQR or MPC, or run a board controller, on a "
                                     "(perturbed) plant")
    p.add_argument("controller", help="tvlqr or mpc (tracking the plan), or a board controller of 'flexarm "
                                      "benchmark --list' (its own swing-up from rest hanging + --delta, 10 s)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--problem", choices=("p1", "swingup"),
                     help="solve this plan first (default swingup; --param and --preset change its arm)")
    src.add_argument("--solution", metavar="FILE",
                     help="a solution.npz written by 'flexarm plan' (it brings its own arm: no --param/--preset)")
    p.add_argument("--delta", type=_state, help="initial perturbation δθ1,δθ2,δθ̇1,δθ̇2")
    p.add_argument("--solver", choices=("riccati", "active-set", "osqp", "cvxpy"), help="MPC solver")
    p.add_argument("--horizon", type=int, help="MPC horizon [samples]")
    p.add_argument("--u-max", dest="u_max", type=float, help="MPC torque bound [N m] (active-set, osqp, cvxpy)")
    p.add_argument("--terminal", choices=("tvlqr", "Q_T"), help="MPC terminal cost (Q_T: the report's)")
    p.add_argument("--relinearize", action="store_true", default=None, help="MPC real-time iteration (riccati)")
    p.add_argument("--mismatch", action="append", default=[], metavar="NAME=VALUE",
                   help="true plant parameter differing from the model, e.g. m2=1.8")
    p.add_argument("--noise", dest="measurement_noise", type=_state, metavar="S1,S2,S3,S4",
                   help="measurement noise standard deviations")
    p.add_argument("--process-noise", dest="process_noise", type=_state, metavar="S1,S2,S3,S4")
    p.add_argument("--torque-limit", dest="torque_limit", type=float, help="plant saturation [N m]")
    p.add_argument("--delay", type=int, help="input delay [samples]")
    p.add_argument("--seed", type=int)
    p.add_argument("--preset", help="plant preset of the plan when solved here with --problem (a board "
                                    "controller's: dp-c1.1 by default)")
    _no_figures(p)
    _common(p, out="track", param_help="override one parameter of the nominal arm that the plan is solved on "
                                       "(not with --solution; the true plant: --mismatch)")
    p.set_defaults(func=cmd_track)

    p = sub.add_parser("plot", help="draw a plan's or a tracking run's figures again from its saved results "
                                    "(nothing is re-run)")
    p.add_argument("dir", metavar="DIR", help="a directory that 'flexarm plan' or 'flexarm track' wrote (or "
                                              "'flexarm benchmark' on the performance or global board: its run)")
    p.set_defaults(func=cmd_plot)

    p = sub.add_parser("score", help="the pendubot benchmark's performance criteria and score of a trace")
    p.add_argument("--trace", required=True, metavar="FILE", help="a trace.npz written by 'flexarm track'")
    p.set_defaults(func=cmd_score)

    p = sub.add_parser("presets", help="list the plant presets")
    p.set_defaults(func=cmd_presets)

    p = sub.add_parser("robustness", help="robustness campaign: mismatch, noise, torque response, delay, perturbations, region")
    p.add_argument("--problem", choices=("p1", "swingup"), help="the plan tracked (default swingup)")
    p.add_argument("--controller", choices=("tvlqr", "mpc", "mpc-report", "mpc-qp", "mpc-osqp", "all"),
                   help="mpc: N = 5 with the TV-LQR terminal cost; mpc-report: the report's Q_T; "
                        "mpc-qp: constrained, |u| ≤ 1.2 max|u*| (compiled active-set QP); mpc-osqp: the same "
                        "MPC by OSQP, its cross-check (slow); all: every one but mpc-osqp")
    p.add_argument("--criteria", help="comma-separated: model,velocity_noise,torque_noise,torque_response,delay,"
                                      "perturbations,region")
    p.add_argument("--quick", action="store_true", help="the reduced fixed-seed campaign the tests run")
    p.add_argument("--preset", help="plant preset (see 'flexarm presets')")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on a Dask distributed cluster")
    p.add_argument("--workers", type=int, help="local worker processes for mpc-osqp (run sample by sample)")
    _common(p, out="robustness")
    p.set_defaults(func=cmd_robustness)

    p = sub.add_parser("animate", help="the arm executing a tracking run: a window (UP, RESTART) or --save")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--trace", metavar="FILE", help="a trace.npz written by 'flexarm track' or 'flexarm benchmark'")
    src.add_argument("--problem", choices=("p1", "swingup"), default="swingup", help="plan and track it first")
    p.add_argument("--controller", help="tvlqr (default) or mpc (tracking the plan), or a board controller of "
                                        "'flexarm benchmark --list' (its own swing-up)")
    p.add_argument("--delta", type=_state, help="initial perturbation (default P3's; a board controller's: none)")
    p.add_argument("--preset", help="plant preset")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE")
    p.add_argument("--save", metavar="FILE", help="write a GIF or MP4 instead of opening a window")
    p.add_argument("--force", action="store_true", help="replace an existing --save file")
    p.add_argument("--fps", type=int, help="frames per second of the export (default 20)")
    p.add_argument("--realtime", type=float, help="playback speed of the export (default 1; 2: twice as fast)")
    p.set_defaults(func=cmd_animate)

    p = sub.add_parser("benchmark", help="a controller on a RealAIGym board (robustness-v2, performance-v2, global): "
                                         "row.json")
    p.add_argument("board", nargs="?", help="robustness-v2, performance-v2 or global")
    p.add_argument("--controller", default=BENCHMARK_DEFAULTS["controller"], help="a board controller (--list)")
    p.add_argument("--preset", default=BENCHMARK_DEFAULTS["preset"], help="the benchmark plant (see 'flexarm presets')")
    p.add_argument("--grid", type=_grid, metavar="N_VAR,REPS,N_PERTURBATIONS",
                   help="robustness-v2's grid (default the suite's 21,10,50; its reduced one: 7,3,10)")
    p.add_argument("--seed", type=int, help="robustness-v2: seed of the noise and of the pulse profiles (default 0)")
    p.add_argument("--strict", action="store_true",
                   help="robustness-v2 with the joint-2 pulses applied (flexarm's variant, not the suite's)")
    p.add_argument("--compare", action="store_true", help="print the published leaderboard rows beside")
    p.add_argument("--list", action="store_true", help="list the board controllers")
    p.add_argument("--out", default=BENCHMARK_DEFAULTS["out"], metavar="DIR", help="output directory (default benchmark)")
    p.add_argument("--force", action="store_true", help="replace a directory that already has files")
    p.set_defaults(func=cmd_benchmark)

    p = sub.add_parser("tune", help="search a board design's weights, margin and estimator on the boards (optuna)")
    p.add_argument("--trials", type=int, default=60, help="trials of the search (default 60, about 3 s each)")
    p.add_argument("--objective", default="robustness", help="robustness or performance (that v2 board's score), or "
                   "balanced (the lower of robustness / 0.93 and performance / 0.70)")
    p.add_argument("--preset", default="dp-c1.1", help="the benchmark plant")
    p.add_argument("--seed", type=int, default=0, help="seed of the sampler (default 0)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler (tcp://host:port): the trials run on "
                   "its workers, --batch at a time")
    p.add_argument("--batch", type=int, help="trials proposed and scored together on --scheduler (default 8)")
    p.add_argument("--out", default="tune", metavar="DIR", help="output directory (default tune)")
    p.add_argument("--force", action="store_true", help="replace a directory that already has files")
    p.set_defaults(func=cmd_tune)

    p = sub.add_parser("all", help="the main job: P1..P5 with every figure and report.html")
    _common(p, out="results", sets=False,
            config_help="TOML file with [arm], [plans.p1], [plans.swingup] and [tracking.<run>] tables")
    p.set_defaults(func=cmd_all)
    return parser


EXIT_CODES = """exit codes:
  0  done, and the result reached its goal (a plan converged, a run succeeded)
  1  done, but the result missed its goal (a plan did not converge, a run missed or diverged)
  2  a user's mistake: a bad value, file or option (one line on stderr, nothing written)
  3  an internal error (a bug: set FLEXARM_DEBUG=1 for the traceback)
  130  interrupted (143: terminated); what it had not finished writing is removed"""
"""The exit codes of :func:`main`, shown at the end of ``flexarm --help``."""


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C would be, so that the same clean-up runs."""


def _terminated(signum, frame):
    raise _Terminated


def _join_negative_values(argv: list[str]) -> list[str]:
    """``--x0 -0.5,0.5,0,0`` as ``--x0=-0.5,0.5,0,0``: argparse would take a value that starts with a
    minus sign for an option (no flexarm option starts with a digit, so this is never ambiguous)."""
    out: list[str] = []
    for arg in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and re.match(r"-\.?\d", arg):
            out[-1] = f"{out[-1]}={arg}"
        else:
            out.append(arg)
    return out


def _process_age(now: float) -> float | None:
    """Seconds this process had run at ``time.perf_counter()`` reading ``now`` (Python, numpy and numba
    starting up, before :func:`main`); None where the system does not say (it is read from /proc)."""
    try:
        with open("/proc/self/stat") as f:
            ticks = int(f.read().rsplit(")", 1)[1].split()[19])  # field 22, starttime, after the name
        age = time.clock_gettime(time.CLOCK_BOOTTIME) - ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError, AttributeError):
        return None
    age -= time.perf_counter() - now
    return age if 0.0 <= age < 600.0 else None


def _output_dir(args, figures: bool = True, solution: str | None = None):
    """The staging directory of a command's --out (:func:`flexarm.app.artifacts.output_dir`), which may
    not hold the ``solution`` a track reads: its config.toml names that file, so it must stay. (A
    --config may be there: it is read first, and the config.toml written in its place is whole.)"""
    from flexarm.app import artifacts

    return artifacts.output_dir(args.out, args.force, figures=figures, inputs=[solution])


POSITIONALS = ("problem", "controller", "dir", "board")
"""The positional arguments' names (the rest are options, written --name)."""


def _empty_option(args) -> str | None:
    """The first option given as an empty string (which a default must not silently replace), named as
    the user wrote it; None if there is none."""
    for name, value in vars(args).items():
        values = value if isinstance(value, list) else [value]
        if any(isinstance(v, str) and not v.strip() for v in values):
            return name.upper() if name in POSITIONALS else f"--{name.replace('_', '-')}"
    return None


def main(argv=None) -> int:
    """Run the command ``argv`` (default: the process's arguments); returns the exit code."""
    started = time.perf_counter()
    parser = build_parser()
    try:
        args = parser.parse_args(_join_negative_values(list(sys.argv[1:] if argv is None else argv)))
    except SystemExit as exc:  # --help, --version, or a malformed command line (already printed)
        return int(exc.code or 0)
    empty = _empty_option(args)
    if empty:
        print(f"flexarm: error: {empty} is empty; give it a value or leave it out", file=sys.stderr)
        return 2
    signal.signal(signal.SIGTERM, _terminated)  # a kill cleans up as Ctrl-C does
    from flexarm.app.artifacts import Stopwatch

    args.clock = Stopwatch(before=_process_age(started) if argv is None else None, started=started)
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError, ConfigError) as exc:
        print(f"flexarm: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader went away (`| head`): stop quietly, as a command killed by SIGPIPE
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error as Python flushes it
        return 141
    except KeyboardInterrupt as exc:
        code = 143 if isinstance(exc, _Terminated) else 130
        print("flexarm: interrupted; whatever it had not finished writing was removed", file=sys.stderr)
        return code
    except Exception as exc:  # a bug: one line for the user, the traceback on request
        if os.environ.get("FLEXARM_DEBUG"):
            raise
        print(f"flexarm: internal error: {type(exc).__name__}: {exc} (set FLEXARM_DEBUG=1 for the traceback)",
              file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
