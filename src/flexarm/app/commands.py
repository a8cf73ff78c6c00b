"""What each command does, given its settings (:mod:`flexarm.app.settings`) and a stopwatch: the work,
the files it writes and the lines it prints. Every flexarm module is imported inside the command that
needs it, so that `flexarm --help`, a refused flag and the quick commands load no kernel module and no
plotting library (tests/app/test_cli_speed.py checks it)."""
from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import get_args

import numpy as np

from flexarm.app import config
from flexarm.app.flags import flag_settings, given
from flexarm.errors import ConfigError


def equilibria(s, clock) -> int:
    """``flexarm equilibria``: print the four equilibria near --theta1 (rad, or deg with --deg) with their
    holding torque, stability, controllability and the eigenvalues of the linearization. Writes nothing;
    returns 0."""
    from flexarm.model.equilibria import equilibrium_family
    from flexarm.physics.params import ArmParams

    params = (ArmParams.load(s.config) if s.config else ArmParams()).with_overrides(list(s.param))
    theta1 = np.deg2rad(s.theta1) if s.deg else s.theta1
    unit, conv = ("deg", np.rad2deg) if s.deg else ("rad", lambda v: v)
    family = equilibrium_family(params, theta1)
    print(f"{'name':<10} {'θ1 [' + unit + ']':>10} {'θ2 [' + unit + ']':>10} {'u_E [N m]':>10} "
          f"{'stable':>7} {'ctrb':>5} {'max Re λ':>9}  eigenvalues of A")
    for name, eq in family.items():
        eig = " ".join(f"{z.real:+.3f}{z.imag:+.3f}j" for z in sorted(eq.eigenvalues, key=lambda z: z.real))
        print(f"{name:<10} {conv(eq.x[0]):>10.4f} {conv(eq.x[1]):>10.4f} {eq.u[0]:>10.4f} "
              f"{'yes' if eq.stable else 'no':>7} {'yes' if eq.controllable else 'no':>5} "
              f"{eq.eigenvalues.real.max():>9.3f}  {eig}")
    return 0


def simulate(s, clock) -> int:
    """``flexarm simulate``: roll the arm out open loop under a constant torque and write
    trajectory.npz, trajectory.csv, config.toml and figures/simulation.png under --out.

    Returns 0; a simulation that blows up is a ValueError (exit code 2, nothing written).
    """
    from flexarm._io import save_figure, write_npz
    from flexarm.model.discretize import discretize
    from flexarm.model.arm import TwoLinkArm
    from flexarm.app import artifacts
    from flexarm.app.presets import SimulateConfig

    cfg = config.load(SimulateConfig(), s.config, "simulate", s.set, s.param, *flag_settings(s))
    with _output_dir(s) as out:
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
    print(f"wrote {s.out}/trajectory.npz, trajectory.csv, config.toml, figures/simulation.png")
    clock.report()
    return 0


def _plan_config(s):
    """The PlanConfig of ``plan``: the problem's defaults, moved onto --preset, then --config, --param,
    --set and the flags, in that order."""
    from flexarm.ocp.plans import PROBLEMS, with_preset

    base = PROBLEMS[s.problem]
    if s.preset:
        base = with_preset(base, s.preset)
    cfg = config.load(base, s.config, "plan", s.set, s.param, *flag_settings(s))
    if cfg.problem != s.problem:
        where = f"{s.config!r} is a config of" if s.config else "--set names"
        raise ConfigError(f"{where} problem {cfg.problem!r}, not {s.problem!r}")
    return cfg


def print_iteration(stage: int | None, it: int, rec) -> None:
    """One progress line per Newton direction (``stage`` numbers continuation stages, or None)."""
    prefix = f"stage {stage + 1} " if stage is not None else ""
    print(f"  {prefix}iter {it:3d}  cost {rec.cost:14.8g}  Σ‖Δu‖² {rec.du_squared:10.3e}  step {rec.step:.4g}",
          flush=True)


def plan(s, clock) -> int:
    """``flexarm plan p1|swingup``: solve the problem by Newton's method (continuation for the swing-up),
    printing one line per iteration, and write solution.npz, solution.csv, summary.json, config.toml and
    (unless --no-figures) figures/ under --out. Returns 0 when it converged, else 1."""
    from flexarm.app import artifacts
    from flexarm.ocp.plans import solve_plan

    cfg = _plan_config(s)
    with _output_dir(s, figures=s.figures) as out:
        print(f"solving {cfg.problem} (T = {cfg.T}, dt = {cfg.dt:g} s, {cfg.newton.hessian} Hessian, "
              f"tol {cfg.newton.tol:g})")
        staged = cfg.problem == "swingup"
        with clock.part("to plan"):
            _, sol = solve_plan(cfg, progress=lambda s, it, rec: print_iteration(s if staged else None, it, rec),
                                figures=s.figures)
        with clock.part("to write the results"):
            summary = artifacts.write_plan(out, cfg, sol, figures=False)
        if s.figures:
            with clock.part("to draw the figures"):
                artifacts.save_figures(out, artifacts.plan_figures(sol, cfg.problem))
    print(f"{sol.status.value}: {sol.message}")
    print(f"cost {sol.cost:.10g} after {sol.nit} iterations in {summary['wall_time_s']:.3f} s; "
          f"final state {np.array2string(sol.xs[-1], precision=5)}")
    print(f"wrote {s.out}/solution.npz, solution.csv, summary.json, config.toml"
          + (", figures/" if s.figures else ""))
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
    from flexarm.ocp.plans import nominal_plan

    base = cfg.params if cfg.params is not None else nominal_plan(cfg.problem, cfg.preset, None).params
    return config.apply(cfg, {"arm": {**base.to_dict(), **config.parse_assignments(assignments)}}, "arm")


def track(s, clock) -> int:
    """``flexarm track CONTROLLER``: track a plan (a --solution file, or --problem solved here first) by
    TV-LQR or MPC from x0* + delta, or run a board controller (which plans its own swing-up) from rest
    hanging + delta, on the true plant; write trace.npz, trace.csv, summary.json, config.toml and
    (unless --no-figures) figures/ under --out. Prints the run's status, errors, step times and
    benchmark criteria.

    Returns 0 when the run reached its goal, else 1. MPC-only flags given to another controller are a
    ConfigError.
    """
    from flexarm.app import artifacts
    from flexarm.app.presets import track_preset

    flags, written = flag_settings(s)
    if s.solution is not None:
        flags["solution"], written["solution"] = str(Path(s.solution).resolve()), "--solution"
    elif s.problem is not None:
        flags["solution"] = None  # a plan solved here, not a file's that a --config named
    cfg = config.load(track_preset(s.controller), s.config, "track", s.set, flags=flags, written=written)
    if cfg.controller != s.controller:
        where = f"{s.config!r} is a config of" if s.config else "--set names"
        raise ConfigError(f"{where} controller {cfg.controller!r}, not {s.controller!r}")
    cfg = _with_params(cfg, s.param)
    with _output_dir(s, figures=s.figures, solution=cfg.solution) as out:
        trace, wall = _track(cfg, clock)
        with clock.part("to write the results"):
            summary = artifacts.write_track(out, cfg, trace, figures=False)
        if s.figures:
            with clock.part("to draw the figures"):
                artifacts.save_figures(out, artifacts.track_figures(trace, f"{trace.controller}_{trace.solver}"))
    print(f"{trace.status.value}: {trace.message}; final error {summary['final_error']:.3e} "
          f"(tolerance {list(cfg.goal_tolerance)}), RMS error "
          f"{np.array2string(np.array(summary['rms_error']), precision=4)}, max |u| {summary['max_abs_u']:.3f} N m, "
          f"{_step_times(summary)}; the run took {wall:.2f} s")
    if artifacts.is_swingup(trace):
        print_criteria(summary["criteria"])
    print(f"wrote {s.out}/trace.npz, trace.csv, summary.json, config.toml" + (", figures/" if s.figures else ""))
    clock.report()
    return 0 if trace.ok else 1


def _step_times(summary: dict) -> str:
    """A run's controller time per step, in words: a compiled gain schedule's is the run's mean, not timed
    call by call."""
    budget = f"(budget {summary['step_budget_s'] * 1e6:.0f} µs)"
    median = summary["step_time_median_s"] * 1e6
    if summary["solve_time_kind"] == "amortized":
        return f"step time {median:.1f} µs a step, amortized over one compiled run {budget}"
    return f"step time median {median:.1f} µs / p99 {summary['step_time_p99_s'] * 1e6:.1f} µs {budget}"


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


def plot(s, clock) -> int:
    """``flexarm plot DIR``: draw the figures of a run that ``plan`` or ``track`` wrote, from its
    solution.npz or trace.npz, into DIR/figures/ (the same figures, replacing those of the same name);
    nothing is solved or run again. Returns 0."""
    from flexarm.app import artifacts
    from flexarm.ocp.solution import Solution
    from flexarm.sim.trace import Trace

    run, clock = Path(s.dir), clock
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


def score(s, clock) -> int:
    """Print a trace's status and the pendubot benchmark's criteria; exit 1 when the run missed its goal."""
    from flexarm.app import artifacts
    from flexarm.sim.trace import Trace

    trace = Trace.load(s.trace)
    print(f"run status: {trace.status.value} ({trace.message})")
    if not artifacts.is_swingup(trace):
        print("not a swing-up (the trajectory does not end upright): the benchmark's criteria do not apply")
        return 0 if trace.ok else 1
    c = artifacts.criteria_of(trace)
    width = max(len(k) for k in c)
    for k, v in c.items():
        print(f"{k:<{width}}  {v:.6g}" if isinstance(v, float) else f"{k:<{width}}  {v}")
    return 0 if trace.ok else 1


def presets(s, clock) -> int:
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


def robustness(s, clock) -> int:
    """``flexarm robustness``: solve the nominal plan, run the robustness campaign of the chosen
    controllers and criteria (locally, in worker processes, or on a Dask cluster with --scheduler, reached
    before anything is solved), and write scores.json, curves.json, runs.csv, config.toml and figures/ under
    --out. Prints the score table; returns 0."""
    from flexarm._io import save_figure, write_json
    from flexarm.app import artifacts
    from flexarm.app.pipeline import run_robustness
    from flexarm.app.settings import CampaignChoice
    from flexarm.names import is_user_controller
    from flexarm.robustness.campaign import CONTROLLERS, QUICK, Executor, RobustnessConfig, success_curves

    flags, written = flag_settings(s)
    if s.controller:
        if s.controller not in get_args(CampaignChoice) and not is_user_controller(s.controller):
            raise ConfigError(f"--controller {s.controller!r} is not a campaign controller; expected one of "
                              f"{list(get_args(CampaignChoice))}, or path/to/file.py:NAME, package.module:NAME or "
                              "path/to/best.json")
        flags["controllers"] = CONTROLLERS if s.controller == "all" else (_spec_from_here(s.controller),)
        written["controllers"] = "--controller"
    cfg = config.load(QUICK if s.quick else RobustnessConfig(), s.config, "robustness", s.set, flags=flags,
                      written=written)
    cfg = _with_params(cfg, s.param)
    config.refuse_unread(s.unread(cfg), given(s))
    cluster = None
    if s.scheduler:  # a cluster that cannot take the runs is refused before the plan is solved
        with clock.part("to reach the cluster"):
            cluster = Executor(s.scheduler, None)
    try:
        with _output_dir(s) as out:
            with clock.part("to plan"):
                plan, model, sol = _solve_nominal(cfg.problem, cfg.preset, cfg.params)
            if cfg.torque_limit is None and plan.u_max is not None:  # the preset's arm has that limit
                cfg = dataclasses.replace(cfg, torque_limit=plan.u_max)
            t0 = time.perf_counter()
            with clock.part("for the runs"):
                res = run_robustness(cfg, model, sol.xs, sol.us, scheduler=cluster and cluster.client,
                                     workers=s.workers, progress=lambda line: print(f"  {line}", flush=True))
            wall = time.perf_counter() - t0
            res = _labelled(res, cfg.controllers)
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
                    for name in res["scores"]:
                        save_figure(plotting.robustness_region(rows, name), out / "figures" / f"region_{name}.png")
                save_figure(plotting.robustness_bars(res["scores"]), out / "figures" / "scorecard.png")
    finally:
        if cluster is not None:
            cluster.close()
    names = list(res["scores"])
    crit = list(next(iter(res["scores"].values())))
    print(f"{'criterion':<16}" + "".join(f"{n:>12}" for n in names))
    for c in crit:
        print(f"{c:<16}" + "".join(f"{res['scores'][n].get(c, float('nan')):>12.3f}" for n in names))
    print(f"{len(rows)} runs in {wall:.1f} s; wrote {s.out}/scores.json, runs.csv, curves.json, figures/, "
          "config.toml")
    clock.report()
    return 0


def _labelled(res: dict, names) -> dict:
    """A campaign's results with a user's controllers under their labels (``<file stem>.NAME``, as the boards
    name them) rather than their specs, which config.toml keeps; as they are if two labels would be one."""
    from flexarm.benchmark.controllers import user_label
    from flexarm.names import is_user_controller

    labels = {n: user_label(n) for n in names if is_user_controller(n)}
    if not labels or len(set(labels.values()) | (set(names) - set(labels))) < len(names):
        return res
    return {**res, "scores": {labels.get(k, k): v for k, v in res["scores"].items()},
            "runs": [{**r, "controller": labels.get(r["controller"], r["controller"])} for r in res["runs"]]}


def _spec_from_here(spec: str) -> str:
    """A user's ``file.py:NAME`` or design file with the file's absolute path (a worker process, or the config.toml
    read again from elsewhere, finds the same file); any other name as it is."""
    if spec.endswith(".json"):
        return str(Path(spec).resolve())
    where, sep, name = spec.rpartition(":")
    return f"{Path(where).resolve()}{sep}{name}" if where.endswith(".py") else spec


def benchmark(s, clock) -> int:
    """Run a board controller on a RealAIGym board; write row.json (and the runs, a figure)."""
    from flexarm._io import save_figure, write_json
    from flexarm.app import artifacts
    from flexarm.presets import PLANTS, check_benchmark_plant
    from flexarm.benchmark.boards import BOARDS, T_FINAL, board_row, board_trace, robustness_board
    from flexarm.control.designs import CONTROLLERS, build
    from flexarm.benchmark.published import published_rows
    from flexarm.benchmark.robustness_v2 import steps

    if s.list:  # whatever else was given is refused (Benchmark.unread)
        for name, text in CONTROLLERS.items():
            print(f"{name}: {text}")
        return 0
    if s.board is None:
        raise ConfigError(f"name a board: one of {list(BOARDS)} (or --list the controllers)")
    from flexarm.benchmark.controllers import is_user_controller, load_controller

    if s.controller not in CONTROLLERS and not is_user_controller(s.controller):
        raise ConfigError(f"unknown controller {s.controller!r}; expected one of {sorted(CONTROLLERS)}, or "
                          "path/to/file.py:NAME, package.module:NAME or path/to/best.json")
    check_benchmark_plant(s.preset)
    board = robustness_board(s.board, s.grid, s.seed if s.board == "robustness-v2" else None, s.strict)
    preset = PLANTS[s.preset]
    with _output_dir(s) as out:
        t0 = time.perf_counter()
        print(f"building {s.controller} on {s.preset} ...", flush=True)
        with clock.part("to plan and build the controller"):
            n = steps(T_FINAL[s.board], preset.dt)
            controller = (load_controller(s.controller, s.preset, n) if is_user_controller(s.controller)
                          else build(s.controller, s.preset, n))
        built = time.perf_counter() - t0
        if s.board == "robustness-v2" and controller.law() is None:
            print(f"{s.controller} is called once per sample ({board.name}: every run of 5000 samples in "
                  "Python); this takes long, minutes per hundred runs", flush=True)
        with clock.part("for the board"):
            row, res = board_row(s.board, controller, s.preset, board, seed=s.seed if s.board == "global" else None)
        criteria, score = row["criteria"], row["score"]
        with clock.part("to write the results"):
            if s.board == "robustness-v2":
                artifacts.write_table_csv(out / "runs.csv", res["rows"])
            else:
                artifacts.write_timeseries_csv(out / "timeseries.csv", res)
                board_trace(res, s.controller, preset).save(out / "trace.npz")  # for animate, score
            row.update(wall_time_s=time.perf_counter() - t0, build_time_s=built)
            write_json(out / "row.json", row)
        published = {p["controller"] + " (published)": {**p.get("criteria", {}), "overall": p["score"]}
                     for p in published_rows(s.board, preset.params.actuated) if "criteria" in p}
        from flexarm.viz import plotting

        title = f"{s.board} · {s.controller} on {s.preset}: score {score:.3f}"
        if board is not None:
            fig = plotting.robustness_bars({f"flexarm {s.controller}": res["scores"], **published},
                                           title=f"{board.name} on {s.preset}")
        else:
            fig = plotting.board_timeseries(res["time"], res["xs"], res["taus"], preset.torque_limit,
                                            res.get("resetting"), title)
        save_figure(fig, out / "figures" / ("row.png" if board is not None else "timeseries.png"))
        if board is not None:
            save_figure(plotting.board_sweeps(res["rows"], title=f"{board.name} · {s.controller} on {s.preset}"),
                        out / "figures" / "sweeps.png")
        clock.lap("to draw the figures")
    print(f"{s.board} · {s.controller} · {s.preset}: score {score:.3f}")
    for c, v in criteria.items():
        print(f"  {c:<16} {v:.4g}")
    st = row["step_time_us"]
    if st["median"] is not None:
        print(f"  step time median {st['median']:.0f} µs, p99 {st['p99']:.0f} µs, max {st['max']:.0f} µs of the "
              f"{st['budget']:.0f} µs sample; {st['over_budget']} of {st['calls']} calls over it"
              + ("" if st["within_budget"] else ": OVER the real-time budget"))
    if s.compare:
        print("published rows:")
        for p in published_rows(s.board, preset.params.actuated):
            print(f"  {p['controller']:<22} {p['score']:.3f}" + (f" (on {p['plant']})" if "plant" in p else ""))
    written = "runs.csv, figures/" if board is not None else "timeseries.csv, trace.npz (for flexarm animate), figures/"
    print(f"wrote {s.out}/row.json, {written}")
    clock.report()
    return 0


def export(s, clock) -> int:
    """Write a board controller's entry for the suite's leaderboard."""
    from flexarm.control.designs import CONTROLLERS

    if s.controller not in CONTROLLERS:
        raise ConfigError(f"unknown controller {s.controller!r}; expected one of {sorted(CONTROLLERS)}")
    from flexarm.interop.suite import export_suite

    with _output_dir(s, figures=False) as out:
        print(f"building {s.controller} for the {s.arm} ...", flush=True)
        with clock.part("to build the design and write its entry"):
            written = export_suite(s.controller, s.arm, out, username=s.username)
    for path in written:
        print(f"wrote {s.out}/{path.relative_to(out)}")
    clock.report()
    return 0


def tune(s, clock) -> int:
    """``flexarm tune``: search a board design's free numbers on the boards (optuna's TPE), then score the
    best on the full grid with seeds other than the tuning seed; writes history.csv, best.json, the
    holdout rows and figures/search.png."""
    from flexarm._io import save_figure, write_json
    from flexarm.app import artifacts
    from flexarm.presets import PLANTS, check_benchmark_plant
    from flexarm.benchmark import tuning
    from flexarm.control import designs

    check_benchmark_plant(s.preset)
    base = tuning.base_name(s.space, s.preset, s.base)
    fixed = tuning.parse_fixed(config.parse_assignments(s.fix), s.space, designs.DESIGNS[base],
                               PLANTS[s.preset].params.actuated)
    ran_on = artifacts.search_versions()  # before the search: a missing library is known before its minutes
    with _output_dir(s) as out:
        t0 = time.perf_counter()

        def show(h):
            if "final_value" in h:
                print(f"  finalist trial {h['trial']:>3}: robustness {h['final_robustness']:.3f} on the full grid "
                      f"(seed {tuning.FINAL_SEED}), value {h['final_value']:.3f}", flush=True)
                return
            failed = f"  ({h['error']})" if "error" in h else ""
            print(f"  trial {h['trial']:>3}  value {h['value']:.3f}  robustness {_robustness(h)}  "
                  f"performance {h['performance']:.3f}  ({h['seconds']:.1f} s){failed}", flush=True)

        with clock.part("for the search"):
            best, history = tuning.search(s.trials, s.objective, s.preset, s.seed, progress=show,
                                          base=designs.DESIGNS[base], scheduler=s.scheduler, batch=s.batch or 8,
                                          space=s.space, name=s.name, finalists=s.finalists, fixed=fixed)
        artifacts.write_table_csv(out / "history.csv", history)
        seeds = " and ".join(str(seed) for seed in tuning.HOLDOUT_SEEDS)
        print(f"scoring the best on the full grid, seeds {seeds} ...", flush=True)
        with clock.part("for the holdout rows"):
            holdout = tuning.holdout(best, s.preset)
        # the robustness boards a search scored on, if it scored robustness (a performance search does not)
        scored = {} if s.objective == "performance" else {
            "finalists": s.finalists, "final_seed": tuning.FINAL_SEED,
            "tuning_board": {"n_var": tuning.TUNING_GRID.n_var, "repetitions": tuning.TUNING_GRID.repetitions,
                             "n_perturbations": tuning.TUNING_GRID.n_perturbations,
                             "seeds": list(tuning.TUNING_SEEDS[s.space])}}
        write_json(out / "best.json", {"design": designs.design_table(best),
                                       "preset": s.preset, "space": s.space, "base": base,
                                       "objective": s.objective, "seed": s.seed, "trials": s.trials, "fixed": fixed,
                                       **scored,
                                       "best_value": max(h["value"] for h in history), "holdout": holdout,
                                       "versions": ran_on, "wall_time_s": time.perf_counter() - t0})
        from flexarm.viz import plotting

        save_figure(plotting.search_history(history, tuning.best_so_far(history), s.objective),
                    out / "figures" / "search.png")
    best_trial = next(h for h in history if h.get("chosen"))
    print(f"best trial {best_trial['trial']}: robustness {_robustness(best_trial)}, performance "
          f"{best_trial['performance']:.3f} on the tuning board; full grid: "
          + ", ".join(f"seed {seed} {r['score']:.3f}" for seed, r in zip(tuning.HOLDOUT_SEEDS, holdout)))
    print(f"wrote {s.out}/best.json, history.csv, figures/search.png")
    clock.report()
    return 0


def _robustness(trial: dict) -> str:
    """A search trial's robustness as printed: 'not run' for a performance search's (nan)."""
    return "not run" if np.isnan(trial["robustness"]) else f"{trial['robustness']:.3f}"


def animate(s, clock) -> int:
    """``flexarm animate``: show a run (a --trace file; a plan solved and tracked here; or a board
    controller's own swing-up) in a window, or write it to a GIF or MP4 with --save. Returns 0, or 1 when
    the run made here missed its goal (it is shown all the same); no usable display is a ValueError
    (exit code 2) that suggests --save."""
    from flexarm.physics.params import ArmParams
    from flexarm.app.presets import TRACKS
    from flexarm.app.pipeline import run_board_track, run_track
    from flexarm.sim.trace import Trace

    fps = 20 if s.fps is None else s.fps
    realtime = 1.0 if s.realtime is None else s.realtime
    if s.save:
        _check_save(s.save, s.force, fps, realtime)
    controller = s.controller or "tvlqr"
    if s.trace:
        trace = Trace.load(s.trace)
        p = trace.info.get("plant", {}).get("params")
        params = ArmParams(**p) if p else ArmParams()
    elif controller not in TRACKS:  # a board controller: its own swing-up
        from flexarm.app.presets import track_preset
        from flexarm.presets import PLANTS

        if s.problem != "swingup" or s.param:
            raise ValueError(f"the board controller {controller!r} plans its own swing-up on a preset's arm: "
                             "no --problem p1 or --param")
        cfg = track_preset(controller)
        cfg = dataclasses.replace(cfg, preset=s.preset or cfg.preset, delta=s.delta or cfg.delta)
        print(f"{cfg.controller} on {cfg.preset} from rest hanging + {list(cfg.delta)} ...", flush=True)
        with clock.part("to plan and run"):
            trace, params = run_board_track(cfg), PLANTS[cfg.preset].params
    else:
        from flexarm.ocp.plans import nominal_plan

        params = nominal_plan(s.problem, s.preset, None).params.with_overrides(list(s.param))
        with clock.part("to plan"):
            plan, model, sol = _solve_nominal(s.problem, s.preset, params)
        cfg = TRACKS[controller]
        if s.delta is not None:
            cfg = dataclasses.replace(cfg, delta=s.delta)
        print(f"tracking by {controller} from x0* + {list(cfg.delta)} ...", flush=True)
        with clock.part("to track"):
            trace = run_track(cfg, model, sol.xs, sol.us)
        params = model.params
    missed = 0 if s.trace or trace.ok else 1  # a run made here that missed its goal says so
    if not s.trace:
        print(f"{trace.status.value}: {trace.message}")
    if s.save:
        from flexarm.viz.animation import export

        with clock.part("to draw and write the frames"):
            path = export(trace, params, s.save, fps=fps, realtime=realtime,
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


def job(s, clock) -> int:
    """``flexarm all``: the main job, :func:`flexarm.app.report.run_all`; returns its exit code."""
    from flexarm.app.report import run_all

    return run_all(s.out, force=s.force, config_path=s.config, params=s.param, clock=clock)


def _output_dir(args, figures: bool = True, solution: str | None = None):
    """The staging directory of a command's --out (:func:`flexarm.app.artifacts.output_dir`), which may
    not hold the ``solution`` a track reads: its config.toml names that file, so it must stay. (A
    --config may be there: it is read first, and the config.toml written in its place is whole.)"""
    from flexarm.app import artifacts

    return artifacts.output_dir(args.out, args.force, figures=figures, inputs=[solution])
