"""The main job (``flexarm all``): P1..P5 of docs/problems.md with every figure of the report, the data
of each stage, the animation, and one self-contained report.html (figures and animation embedded, no
network).

What it runs is a :class:`JobConfig`: the arm, the two plans and the tracking runs, read from a TOML
file of the shape of the ``config.toml`` it writes (:func:`job_config`), so that file reproduces the
run. The benchmark pendubot and the robustness campaign use their presets' settings. Every number in
the report's prose and tables is taken from these configs or from the results.
"""
from __future__ import annotations

import base64
import concurrent.futures as cf
import contextlib
import dataclasses
import html
import math
import multiprocessing as mp
import os
import signal
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexarm.app import artifacts, config
from flexarm.viz import plotting
from flexarm._io import save_figure, write_json, write_text, write_toml
from flexarm.viz.animation import export, frame_plan
from flexarm.model.discretize import discretize
from flexarm.model.equilibria import equilibrium_family
from flexarm.errors import ConfigError
from flexarm.model.arm import TwoLinkArm
from flexarm.physics.params import ArmParams, read_toml
from flexarm.app.pipeline import bounded, run_robustness, run_track
from flexarm.ocp.plans import solve_plan
from flexarm.app.presets import OSQP_BOUND_FACTOR, P3, P3_LARGE, P4, P4_SECOND, SimulateConfig, TrackConfig
from flexarm.ocp.plans import P1, P2, PlanConfig, with_preset
from flexarm.presets import PLANTS
from flexarm.benchmark.boards import BOARDS, T_FINAL, board_row, board_trace
from flexarm.benchmark.robustness_v2 import steps
from flexarm.robustness.campaign import RobustnessConfig, success_curves

PLAN_CFG = {"p1": P1, "swingup": P2}
"""The plans of the main job, by name (each the config of that problem)."""
BOUNDED_RUN = "swingup_mpc_osqp_bounded"
"""The constrained MPC run; unless its config sets ``mpc.u_max``, the bound is ``OSQP_BOUND_FACTOR`` max |u*|."""
ANIMATION_FPS = 15
"""Frames per second asked of the report's GIF (played as the nearest whole-centisecond delay)."""


def tracking_runs() -> dict[str, TrackConfig]:
    """Every tracking run of the report (chapters 4 and 5) by name; each tracks the plan named by its
    config's ``problem``."""
    runs = {}
    for plan in ("swingup", "p1"):
        runs[f"{plan}_lqr_small"] = dataclasses.replace(P3, problem=plan)
        runs[f"{plan}_lqr_large"] = dataclasses.replace(P3_LARGE, problem=plan)
        for wname, base in (("set1", P4), ("set2", P4_SECOND)):
            runs[f"{plan}_mpc_{wname}_report"] = dataclasses.replace(
                base, problem=plan, mpc=dataclasses.replace(base.mpc, terminal="Q_T"))
            runs[f"{plan}_mpc_{wname}_terminal"] = dataclasses.replace(base, problem=plan)
    runs[BOUNDED_RUN] = dataclasses.replace(P4, problem="swingup", mpc=dataclasses.replace(P4.mpc, solver="osqp"))
    return runs


def may_miss(cfg: TrackConfig) -> bool:
    """Whether a run of the main job may miss its goal without failing the job: the report's MPC (its
    terminal weight Q_T) on the swing-up, which loses it (docs/problems.md P4). Every other run must
    reach its goal."""
    return cfg.problem == "swingup" and cfg.controller == "mpc" and cfg.mpc.terminal == "Q_T"


@dataclass(frozen=True)
class JobConfig:
    """What ``flexarm all`` runs: the arm, the plans by name and the tracking runs by name.

    Attributes
    ----------
    arm : the arm of every plan and run;  plans : 'p1', 'swingup' -> PlanConfig
    tracking : run name (as :func:`tracking_runs`) -> TrackConfig
    """

    arm: ArmParams
    plans: dict[str, PlanConfig]
    tracking: dict[str, TrackConfig]


_NOT_IN_ALL = dict.fromkeys(("preset", "solution", "arm"), "not read by 'flexarm all': each run tracks its plan of "
                                                              "[plans], on [arm]")
"""TrackConfig settings that ``all`` does not read, and why."""


def job_config(path=None, params=()) -> JobConfig:
    """The main job's configuration: P1, P2 and :func:`tracking_runs`, changed by a TOML file's tables
    and then by ``params``.

    Parameters
    ----------
    path : str or Path, optional
        A TOML file with any of ``[arm]`` (arm parameters), ``[plans.p1]``, ``[plans.swingup]``
        (PlanConfig fields) and ``[tracking.<run>]`` (TrackConfig fields of the run of that name):
        the shape of the config.toml that :func:`run_all` writes. ``[versions]`` is provenance and is
        ignored.
    params : sequence of str
        ``NAME=VALUE`` arm parameters, applied after the file.

    Raises
    ------
    ConfigError
        For any other table, an unknown plan or run, a key that is not a field of its config or a
        value that does not fit it, an arm or plant preset in a plan's or run's table (the arm is
        [arm]'s), an MPC setting in a TV-LQR run's table, or a ``problem`` (``controller``) that is
        not the plan's (run's) own.
    ValueError
        For an arm parameter out of its range (ArmParams').
    """
    data = read_toml(path) if path is not None else {}
    unknown = sorted(set(data) - {"arm", "plans", "tracking", "versions"})
    if unknown:
        raise ConfigError(f"unknown table(s) {unknown} in {str(path)!r}; 'flexarm all' reads [arm], [plans.p1], "
                          "[plans.swingup] and [tracking.<run>] (and ignores [versions])")
    arm_table = data.get("arm", {})
    if not isinstance(arm_table, dict):
        raise ConfigError(f"[arm] in {str(path)!r} must be a table of arm parameters")
    arm = ArmParams.from_dict(arm_table).with_overrides(list(params))
    plans = {}
    given = _tables(data, "plans", PLAN_CFG)
    for name, base in PLAN_CFG.items():
        table = given.get(name, {})
        if "arm" in table:
            raise ConfigError(f"[plans.{name}] cannot set the arm: 'flexarm all' plans on [arm]")
        plans[name] = _apply(dataclasses.replace(base, params=arm), table, f"plans.{name}", "problem")
    runs = tracking_runs()
    given = _tables(data, "tracking", runs)
    tracking = {}
    for name, base in runs.items():
        table = given.get(name, {})
        written = {k: f"{k} in [tracking.{name}]" for k in table}
        config.refuse_unread(_NOT_IN_ALL, written)
        config.refuse_unread(config.unread(base), written)
        tracking[name] = _apply(base, table, f"tracking.{name}", "problem", "controller")
    return JobConfig(arm, plans, tracking)


def _tables(data: dict, key: str, known) -> dict:
    """The tables ``[key.<name>]`` of a file, each name one of ``known``."""
    tables = data.get(key, {})
    if not isinstance(tables, dict) or not all(isinstance(t, dict) for t in tables.values()):
        raise ConfigError(f"[{key}] holds one table per name, like [{key}.{next(iter(known))}]")
    unknown = sorted(set(tables) - set(known))
    if unknown:
        raise ConfigError(f"unknown {key} {unknown}: [{key}.<name>] takes a name of {list(known)}")
    return tables


def _apply(cfg, table: dict, section: str, *fixed: str):
    """``config.apply``, refusing a change of the ``fixed`` fields, which name what the table is for."""
    new = config.apply(cfg, table, section, strict=False)
    for name in fixed:
        if getattr(new, name) != getattr(cfg, name):
            raise ConfigError(f"[{section}] {name} = {getattr(new, name)!r} is not this entry's own "
                              f"({getattr(cfg, name)!r})")
    return new


def job_toml(job: JobConfig) -> dict:
    """The plain data of config.toml for ``job``, which :func:`job_config` reads back to the same job
    (a setting that is None is written as "none", so a default that is not None cannot come back)."""
    def explicit(d: dict, skip=()) -> dict:
        return {k: "none" if v is None else explicit(v) if isinstance(v, dict) else v
                for k, v in d.items() if k not in skip}

    return {"arm": job.arm.to_dict(),
            "plans": {k: explicit(config.to_dict(c), ("arm",)) for k, c in job.plans.items()},
            "tracking": {k: explicit(config.to_dict(c), ("preset", "solution", "params"))  # to_dict skips the unread
                         for k, c in job.tracking.items()},
            "versions": artifacts.versions()}


class _Progress:
    """Prints numbered progress lines ``[done/total] text (elapsed s)``, and adds the time of each step
    to the part of ``clock`` it names."""

    def __init__(self, total: int, clock: artifacts.Stopwatch):
        self.total, self.done, self.t0, self.clock = total, 0, time.perf_counter(), clock

    def __call__(self, text: str, part: str) -> None:
        self.done += 1
        self.clock.lap(part)
        print(f"[{self.done}/{self.total}] {text}  ({time.perf_counter() - self.t0:.1f} s)", flush=True)


def run_all(out, force: bool = False, config_path=None, params=(), clock=None) -> int:
    """Run P1..P5 and write everything under ``out``.

    Parameters
    ----------
    out : str or Path
        The results directory: written whole when the job ends, or not at all
        (:func:`flexarm.app.artifacts.output_dir`).
    force : bool
        Replace an ``out`` that already has files.
    config_path : str or Path, optional
        A TOML file for :func:`job_config` (a config.toml that this wrote reproduces its run).
    params : sequence of str
        ``NAME=VALUE`` arm parameters, applied after the file.
    clock : flexarm.app.artifacts.Stopwatch, optional
        Times the job's steps (default: a new one); the job ends with its line of where the time went.

    Returns
    -------
    int
        0 when every plan converged and every run that must reach its goal did (all but those of
        :func:`may_miss`), else 1. The runs that missed are counted on the output.

    Notes
    -----
    The benchmark pendubot's plan, tracking and boards, the board controllers' gallery, the animation and
    every other figure are made in one worker process (multiprocessing's spawn) beside the rest: a script that calls this needs the ``if __name__ ==
    "__main__":`` guard that multiprocessing asks for.
    """
    job = job_config(config_path, params)
    arm, runs = job.arm, dict(job.tracking)
    clock = artifacts.Stopwatch() if clock is None else clock
    progress = _Progress(10 + len(runs), clock)
    figs: dict[str, dict[str, tuple]] = {}
    # The benchmark pendubot's plan and boards and the gallery need nothing of the job, the animation only its
    # run: they are made in a process of their own beside the rest (much of which, the plans, the tracking and
    # the figures, uses one core), and collected before the report; their times are taken while the rest runs,
    # as the report says.
    with artifacts.output_dir(out, force) as stage, _worker() as worker:
        started = time.perf_counter()
        pendubot_run = worker.submit(run_pendubot, stage)
        gallery_run = worker.submit(_timed, run_gallery, stage / "benchmark")

        # Task 0: equilibria and an open-loop run.
        p1 = job.plans["p1"]
        fam = {f"{th:g}°": equilibrium_family(arm, np.deg2rad(th))
               for th in (p1.theta1_start_deg, p1.theta1_end_deg)}
        sim = SimulateConfig(params=arm)
        dm = discretize(TwoLinkArm(arm), sim.dt, sim.integrator)
        n = int(round(sim.duration / sim.dt))
        xs = dm.rollout(np.array(sim.x0), np.full((n, 1), sim.u))
        tt = np.arange(n + 1) * sim.dt
        us0 = np.full((n + 1, 1), sim.u)
        (stage / "task0").mkdir()
        artifacts.trajectory_csv(stage / "task0" / "open_loop.csv", tt, xs, us0)
        figs["task0"] = {"task0_open_loop": (
            plotting.states_and_input(tt, xs, us0, title=f"Open loop from x0 = {_vec(sim.x0)}, u = {_num(sim.u)} "
                                                         f"N m ({sim.integrator}, dt = {_num(sim.dt * 1e3)} ms)"),
            f"The arm released from x0 = {_vec(sim.x0)} with a constant torque u = {_num(sim.u)} N m: the four "
            f"states and the input over {_num(sim.duration)} s ({sim.integrator}, dt = {_num(sim.dt * 1e3)} ms).")}
        progress("task 0: equilibria and an open-loop simulation", "for task 0")

        # Tasks 1 and 2: the plans.
        plans, problems = {}, {}
        for name, cfg in job.plans.items():
            problem, sol = solve_plan(cfg, figures=True)  # the report draws its iterates and line searches
            problems[name], plans[name] = problem, sol
            (stage / name).mkdir()
            artifacts.write_plan(stage / name, cfg, sol, figures=False)
            figs[name] = {k: (f, _plan_caption(k, name, cfg, sol))
                          for k, f in artifacts.plan_figures(sol, name).items()}
            progress(f"{name}: {sol.status.value} after {len(sol.history)} iterations ({sol.nit} steps), cost "
                     f"{sol.cost:.8g}, {sol.info['wall_time_s']:.2f} s", "to plan")

        # Tasks 3 and 4: tracking.
        traces, summaries = {}, {}
        for name, cfg in runs.items():
            sol = plans[cfg.problem]
            if name == BOUNDED_RUN:
                cfg = runs[name] = bounded(cfg, sol.us)
            trace = traces[name] = run_track(cfg, problems[cfg.problem].model, sol.xs, sol.us)
            d = stage / "track" / name
            d.mkdir(parents=True)
            # The run's own config.toml names the arm, so 'flexarm track --config' tracks the same plan.
            summaries[name] = {**artifacts.write_track(d, dataclasses.replace(cfg, params=arm), trace, figures=False),
                               "delta": list(cfg.delta), "plan": cfg.problem, "config": config.to_dict(cfg)}
            progress(f"track {name}: {trace.status.value}, final error {summaries[name]['final_error']:.3g}",
                     "to track")
        missed = [n for n, t in traces.items() if not t.ok]
        unexpected = [n for n in missed if not may_miss(runs[n])]
        figs["task3"], figs["task4"] = {}, {}
        for name, trace in traces.items():
            cfg = runs[name]
            key = "task3" if cfg.controller == "tvlqr" else "task4"
            title = _title(cfg)
            figs[key][f"{name}_tracking"] = (plotting.tracking(trace, title=title), (
                f"{title}: the real states and torque (solid) and the optimal trajectory (dashed), from x0* + "
                f"{_vec(cfg.delta)}; {trace.status.value}: {trace.message}."))
            figs[key][f"{name}_errors"] = (plotting.tracking_errors(trace, title=title + ": error"),
                                           f"{title}: the tracking errors x − x* and u − u* of the run above.")
        # TV-LQR from the MPC runs' start, beside them.
        mpcs = ("swingup_mpc_set1_report", "swingup_mpc_set1_terminal", BOUNDED_RUN)
        start = runs[mpcs[1]].delta
        lqr = dataclasses.replace(runs["swingup_lqr_small"], delta=start)
        compare = {_short(lqr): run_track(lqr, problems["swingup"].model, plans["swingup"].xs, plans["swingup"].us)}
        compare.update({_short(runs[r]): traces[r] for r in mpcs})
        figs["task4"]["swingup_compare"] = (plotting.compare_controllers(
            compare, title=f"Swing-up from x0* + {_vec(start)}: TV-LQR and the MPC variants"),
            f"The swing-up tracked from x0* + {_vec(start)} by TV-LQR and by the MPC variants above: the errors "
            "in θ1 and θ2 and the torque applied, against the optimal torque (dashed).")

        # Task 5: the animation.
        anim = stage / "animation.gif"
        anim_run = worker.submit(export, traces["swingup_lqr_small"], arm, anim, fps=ANIMATION_FPS, realtime=1.0,
                                 size=(420, 320))

        # Beyond the report: the robustness scorecard of the campaign's controllers on the swing-up.
        rcfg = RobustnessConfig()
        rob = run_robustness(rcfg, problems["swingup"].model, plans["swingup"].xs, plans["swingup"].us)
        rdir = stage / "robustness"
        rdir.mkdir()
        curves = success_curves(rcfg, rob["runs"])
        write_json(rdir / "scores.json", rob["scores"])
        write_json(rdir / "curves.json", curves)
        artifacts.write_table_csv(rdir / "runs.csv", rob["runs"])
        figs["robustness"] = {"robustness_scorecard": (plotting.robustness_bars(rob["scores"]), (
            "Each controller's score per criterion (the fraction of the sweep it survives; for the noise "
            "criteria, of the noise levels where most seeds succeed) and overall, the mean of the six "
            "benchmark criteria; region, the fraction of the grid of starts that reach the goal, is beside it."))}
        for c in rcfg.criteria:
            if c != "region":
                figs["robustness"][f"robustness_{c}"] = (plotting.robustness_curves(curves, c),
                                                         _robustness_caption(c, rcfg))
        for name in rcfg.controllers:
            figs["robustness"][f"robustness_region_{name}"] = (plotting.robustness_region(rob["runs"], name), (
                f"{name}: which starts x0* + (δθ1, δθ2, 0, 0) on the {rcfg.region_n} × {rcfg.region_n} grid reach "
                "the goal (green) or miss it (red)."))
        progress(f"robustness: {len(rob['runs'])} runs; overall " + ", ".join(
            f"{n} {s['overall']:.2f}" for n, s in rob["scores"].items()), "for robustness")

        bench_cfg, bench_sol, bench_track, bench_trace, bench_summary, boards = pendubot_run.result()
        bench_ok = bench_sol.success and bench_trace.ok
        progress(f"pendubot dp-c1.1 (beside the rest): {bench_sol.status.value}, max |u| "
                 f"{np.max(np.abs(bench_sol.us)):.3f} N m, tracking {bench_trace.status.value}, score "
                 f"{bench_summary['criteria']['score']:.3f}", "waiting for the pendubot")
        progress("boards (beside the rest): " + ", ".join(f"{b} {row['score']:.3f} ({row['wall_time_s']:.1f} s)"
                                                          for b, row in boards.items()), "waiting for the pendubot")
        on = f"{bench_cfg.integrator}, dt = {_num(bench_cfg.dt * 1e3)} ms"
        figs["pendubot"] = {
            "pendubot_optimal_vs_desired": (plotting.optimal_vs_desired(
                bench_sol, title=f"Benchmark pendubot (dp-c1.1): swing-up with |u| ≤ {_num(bench_cfg.u_max)} N m"),
                f"The benchmark pendubot's swing-up planned with |u| ≤ {_num(bench_cfg.u_max)} N m inside the "
                f"optimizer ({on}): the optimal states and torque (solid), the desired curve (dashed)."),
            "pendubot_tvlqr_tracking": (plotting.tracking(
                bench_trace, title=f"TV-LQR on the benchmark pendubot ({on}), saturated at "
                                   f"{_num(bench_track.torque_limit)} N m"),
                f"TV-LQR tracking that swing-up from rest on the plant that saturates at "
                f"{_num(bench_track.torque_limit)} N m: real (solid) and optimal (dashed); "
                f"{bench_trace.status.value}.")}

        paths, drawn = {}, []
        for i, (chapter, name, (fig, caption)) in enumerate((c, n, v) for c, g in figs.items() for n, v in g.items()):
            path = stage / "figures" / f"{name}.png"
            if i % 2:  # every other figure is the worker's, after its gallery and animation
                drawn.append(worker.submit(save_figure, fig, path))
            else:
                save_figure(fig, path)
            paths.setdefault(chapter, []).append((path, caption))
        clock.lap("to draw the figures")
        # the worker's jobs in the order it runs them
        gallery, gallery_s = gallery_run.result()
        progress(f"gallery ({gallery_s:.1f} s, beside the rest): " + "; ".join(
            f"{c} " + ", ".join(f"{b} {r['score']:.3f}" for b, r in rows.items()) for c, rows in gallery.items()),
            "waiting for the gallery")
        anim_run.result()
        progress(f"task 5: animation of TV-LQR on the swing-up, δ = {_vec(runs['swingup_lqr_small'].delta)} "
                 f"({anim.stat().st_size / 1e6:.1f} MB, beside the rest)", "waiting for the animation")
        for f in drawn:
            f.result()
        progress(f"figures: {sum(len(v) for v in paths.values())} written", "to draw the figures")

        wall = time.perf_counter() - started
        write_toml(stage / "config.toml", job_toml(dataclasses.replace(job, tracking=runs)))
        summary = {"plans": {k: artifacts.plan_summary(job.plans[k], s) for k, s in plans.items()},
                   "tracking": summaries, "missed": missed,
                   "pendubot": {"plan": artifacts.plan_summary(bench_cfg, bench_sol), "track": bench_summary},
                   "robustness": rob["scores"], "boards": boards, "gallery": gallery, "wall_time_s": wall,
                   "versions": artifacts.versions()}
        write_json(stage / "summary.json", summary)
        page = _Page(job=dataclasses.replace(job, tracking=runs), fam=fam, sim=sim, plans=plans, tracks=summaries,
                     traces=traces, figures=paths, anim=anim, wall=wall, bench_cfg=bench_cfg,
                     bench_track=bench_track, pendubot=summary["pendubot"], rcfg=rcfg, robustness=rob["scores"],
                     boards=boards, gallery=gallery, global_gif=stage / "benchmark" / "global.gif",
                     config_text=(stage / "config.toml").read_text())
        write_text(stage / "report.html", page.html())
        progress(f"report.html written; all done in {wall:.1f} s", "to write the report")
    allowed = [n for n in missed if n not in unexpected]
    print(f"tracking: {len(missed)} of {len(traces)} runs missed their goal"
          + (f"; allowed to (the report's terminal Q_T loses the swing-up): {', '.join(allowed)}" if allowed else "")
          + (f"; must have reached it: {', '.join(unexpected)}" if unexpected else ""))
    ok = all(s.success for s in plans.values()) and bench_ok and not unexpected
    print(f"open {Path(out) / 'report.html'}")
    clock.report()
    return 0 if ok else 1


def _board_row(board: str, make, path: Path, runs: dict | None = None) -> dict:
    """The row of the controller ``make(n_steps)`` builds on ``board`` (the build's time in its wall
    time), written to ``path/row.json``; the run itself is kept in ``runs[board]`` when a dict is given."""
    t0 = time.perf_counter()
    ctrl = make(steps(T_FINAL[board], PLANTS["dp-c1.1"].dt))
    built = time.perf_counter() - t0
    row, res = board_row(board, ctrl, "dp-c1.1")
    row["wall_time_s"] += built
    path.mkdir(parents=True)
    write_json(path / "row.json", row)
    if runs is not None:
        runs[board] = res
    return row


def run_pendubot(stage: Path) -> tuple:
    """Beyond the report, on the benchmark pendubot: its swing-up planned with a torque limit inside the
    optimizer and tracked by TV-LQR (written to ``stage/pendubot``), and the TV-LQR baseline's rows on the
    suite's three boards (``stage/benchmark/<board>``): (plan config, solution, track config, trace, track
    summary, board rows)."""
    bench_cfg = with_preset(P2, "dp-c1.1")
    bench_problem, bench_sol = solve_plan(bench_cfg)
    d = stage / "pendubot"
    d.mkdir()
    artifacts.write_plan(d, bench_cfg, bench_sol, figures=False)
    bench_track = dataclasses.replace(P3, problem="swingup", preset="dp-c1.1", delta=(0.0, 0.0, 0.0, 0.0),
                                      torque_limit=bench_cfg.u_max)
    bench_trace = run_track(bench_track, bench_problem.model, bench_sol.xs, bench_sol.us)
    (d / "track").mkdir()
    bench_summary = artifacts.write_track(d / "track", bench_track, bench_trace, figures=False)
    boards = run_boards(stage / "benchmark", (bench_problem, bench_sol))
    return bench_cfg, bench_sol, bench_track, bench_trace, bench_summary, boards


def run_boards(out: Path, plan) -> dict:
    """The rows of the TV-LQR baseline on the benchmark pendubot's three boards (robustness v2 on the full
    grid, performance v2, global), tracking ``plan`` = (problem, solution), the preset's swing-up; each row
    is written to ``out/<board>/row.json``."""
    from flexarm.control.designs import build

    return {b: _board_row(b, lambda n: build("tvlqr-baseline", "dp-c1.1", n, plan=plan), out / b) for b in BOARDS}


GALLERY = {"champion": BOARDS, "tvlqr-robust": BOARDS, "tvlqr-rate": BOARDS,
           "nmpc-global": ("performance-v2", "global"), "nmpc-recover": ("performance-v2", "global"),
           "tvlqr-nmpc": ("performance-v2", "global")}
"""The board controllers the report shows beside the baseline, the champion first, and their boards: the champion
and the specialists of each board (tvlqr-margin and tvlqr-smooth, which the champion outscores on every board, are
left to ``flexarm benchmark``, as are robustness v2 of the NMPCs and of tvlqr-nmpc, 16–100 s each)."""


GLOBAL_GIF = ("nmpc-global", 20.0)
"""The gallery's animation: this controller's run of the global board, its first seconds."""


@contextlib.contextmanager
def _worker():
    """A process of its own that runs the jobs submitted to it in turn while the caller goes on. Leaving waits
    for them; leaving on an error (Ctrl-C included) stops it first, so that nothing is left writing into the
    caller's files and the error is not kept waiting for the jobs still queued."""
    # spawn, not fork: the parent's compiled kernels run OpenMP threads, which fork would break
    pool = cf.ProcessPoolExecutor(1, mp_context=mp.get_context("spawn"))
    pid = pool.submit(os.getpid)  # the worker's, to stop it by
    try:
        yield pool
    except BaseException:
        if pid.done() and not pid.cancelled() and pid.exception() is None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid.result(), signal.SIGTERM)
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _timed(job, *args):
    """(job(*args), the seconds it took)."""
    t0 = time.perf_counter()
    return job(*args), time.perf_counter() - t0


def run_gallery(out: Path) -> dict:
    """controller -> board -> row of each :data:`GALLERY` entry on the benchmark pendubot; each row is
    written to ``out/<controller>/<board>/row.json`` (a design's plan is solved once for all its rows), and
    the first seconds of :data:`GLOBAL_GIF`'s global board to ``out/global.gif``."""
    from flexarm.control.designs import build

    kept = {}
    rows = {name: {b: _board_row(b, lambda n, name=name: build(name, "dp-c1.1", n), out / name / b,
                                 kept if name == GLOBAL_GIF[0] else None) for b in boards}
            for name, boards in GALLERY.items()}
    pendubot = PLANTS["dp-c1.1"]
    export(board_trace(kept["global"], GLOBAL_GIF[0], pendubot, GLOBAL_GIF[1]), pendubot.params, out / "global.gif",
           fps=10, realtime=1.0, size=(360, 280))
    return rows


def _short(cfg: TrackConfig) -> str:
    """A run's controller in a few words (legends)."""
    if cfg.controller == "tvlqr":
        return "TV-LQR"
    m = cfg.mpc
    term = "TV-LQR terminal" if m.terminal == "tvlqr" else "report's Q_T"
    bound = f", {m.solver.upper()} |u| ≤ {_num(m.u_max)}" if m.u_max is not None else ""
    return f"MPC N = {m.horizon}, {term}{bound}"


def _title(cfg: TrackConfig) -> str:
    """A tracking run's figure title: controller, plan and settings."""
    plan = "swing-up" if cfg.problem == "swingup" else "P1 transition"
    if cfg.controller == "tvlqr":
        return f"TV-LQR on the {plan}, δ = {_vec(cfg.delta)}"
    m = cfg.mpc
    term = "TV-LQR terminal cost" if m.terminal == "tvlqr" else "the report's terminal Q_T"
    extra = f", {m.solver.upper()} |u| ≤ {_num(m.u_max)}" if m.u_max is not None else ""
    return f"MPC (N = {m.horizon}, R = {_num(m.R)}, Q = {_diag(m.Q)}, {term}{extra}) on the {plan}"


def _plan_caption(fig: str, plan: str, cfg: PlanConfig, sol) -> str:
    """The caption of plan figure ``fig`` (named as :func:`~flexarm.app.artifacts.plan_figures` names it)."""
    label = {"p1": "P1", "swingup": "P2 (swing-up)"}[plan]
    kind = fig[len(plan) + 1:]
    if kind == "optimal_vs_desired":
        return (f"{label}: the optimal states and torque (solid) and the desired curve (dashed) over the "
                f"{_num((cfg.T - 1) * cfg.dt)} s horizon.")
    if kind == "iterations":
        which = ", ".join(str(i) for i in plotting.snapshot_iterations(sol))
        return (f"{label}: the trajectories at iterations {which} (light to dark), the optimum (red) and the "
                "desired curve (dashed).")
    if kind == "convergence":
        stages = " Grey lines separate the continuation stages." if sol.info.get("stages") else ""
        return (f"{label}: Σ‖Δu‖² of the Newton direction of each of the {len(sol.history)} iterations "
                f"(numbered from 0; the dotted line is the tolerance {_num(cfg.newton.tol)}) and the cost J, on log "
                f"scales.{stages}")
    it = int(kind.split("_")[-1])
    return (f"{label}, iteration {it}: the cost J(u + γ d) along the Newton direction d (green), the Armijo line "
            f"J + c γ ∇J·d with c = {_num(cfg.newton.armijo.c)} (dashed) and the tangent (red); crosses are the steps "
            "rejected, the dot the one accepted.")


_SWEPT = {"model": "each model parameter scaled (or, for the frictions, shifted) away from the controller's",
          "velocity_noise": "Gaussian noise on the measured velocities", "torque_noise": "Gaussian noise on the torque",
          "torque_response": "a first-order response of the torque", "delay": "a delay of the measurement"}


def _robustness_caption(criterion: str, rcfg: RobustnessConfig) -> str:
    """The caption of the robustness figure of ``criterion``."""
    if criterion == "perturbations":
        return (f"The outcome of each of the {rcfg.n_perturbations} random perturbation profiles (three torque pulses per joint) "
                "for each controller: green reached the goal, red missed it; the fraction is beside the name.")
    per = f" (the fraction of {rcfg.repetitions} seeds)" if criterion.endswith("noise") else ""
    return (f"Whether each controller reaches the goal{per} under {_SWEPT[criterion]}, over the "
            f"{rcfg.n_values} values of the sweep.")


_ARM = {"m1": ("kg", "mass of link 1"), "m2": ("kg", "mass of link 2"), "l1": ("m", "length of link 1"),
        "l2": ("m", "length of link 2"), "r1": ("m", "joint 1 to the centre of mass of link 1"),
        "r2": ("m", "joint 2 to the centre of mass of link 2"),
        "I1": ("kg m²", "inertia of link 1 about its centre of mass"),
        "I2": ("kg m²", "inertia of link 2 about its centre of mass"), "g": ("m/s²", "gravity"),
        "f1": ("N m s/rad", "viscous friction of joint 1"), "f2": ("N m s/rad", "viscous friction of joint 2")}
_DERIVED = {"a": ("kg m²", "I1 + I2 + m1 r1² + m2 (l1² + r2²)"), "b": ("kg m²", "m2 l1 r2"),
            "c": ("kg m²", "I2 + m2 r2²"), "d": ("N m", "g (m1 r1 + m2 l1)"), "e": ("N m", "g m2 r2")}
_CRITERIA = {"swingup_time": ("swing-up time", "s"), "success": ("swung up (the benchmark's test)", ""),
             "max_torque": ("max |τ|", "N m"), "energy": ("energy Σ|Δq1 u|", "J"),
             "integrated_torque": ("integrated torque Σ|u| dt", "N m s"),
             "torque_cost": ("torque cost Σu² dt", "N² m² s"),
             "torque_smoothness": ("torque smoothness std(Δu)", "N m"),
             "velocity_cost": ("velocity cost Σ q̇ᵀq̇ dt", "rad²/s"), "score": ("score", "")}


class _Raw(str):
    """Text that is already HTML."""


def _num(v, sig: int = 6) -> str:
    """A number for reading: ``sig`` significant digits without trailing zeros, plain from 0.001 to
    99999 and like 3.1e-14 beyond; integers whole; ∞ for infinity."""
    if isinstance(v, (int, np.integer)):
        return str(v)
    v = float(v)
    if not math.isfinite(v):
        return "∞" if v > 0 else "-∞" if v < 0 else "NaN"
    if v == 0:
        return "0"
    e = math.floor(math.log10(abs(float(f"{v:.{sig - 1}e}"))))  # the exponent after rounding
    if -3 <= e < 5:
        text = f"{v:.{max(0, sig - 1 - e)}f}"
        return text.rstrip("0").rstrip(".") if "." in text else text
    mantissa, exponent = f"{v:.{sig - 1}e}".split("e")
    mantissa = mantissa.rstrip("0").rstrip(".") if "." in mantissa else mantissa
    return f"{mantissa}e{int(exponent)}"


def _vec(v, sig: int = 6) -> str:
    return "(" + ", ".join(_num(x, sig) for x in v) + ")"


def _diag(v) -> str:
    return "diag" + _vec(v)


def _capital(text: str) -> str:
    return text[:1].upper() + text[1:]


def _nowrap(text: str) -> _Raw:
    return _Raw(f'<span class="nw">{html.escape(text)}</span>')


def _name(text: str) -> _Raw:
    """A run's name, which may break after its underscores."""
    return _Raw(html.escape(text).replace("_", "_<wbr>"))


def _status(text: str) -> _Raw:
    cls = "ok" if text in ("success", "converged") else "bad"
    return _Raw(f'<span class="{cls}">{html.escape(text)}</span>')


def _table(header, rows, sig: int = 3) -> str:
    """An HTML table; a number cell shows ``sig`` significant digits, right-aligned."""
    def cell(c) -> str:
        if isinstance(c, _Raw):
            return f"<td>{c}</td>"
        if isinstance(c, (bool, np.bool_)):
            return f"<td>{'yes' if c else 'no'}</td>"
        if isinstance(c, str):
            return f"<td>{html.escape(c)}</td>"
        return f'<td class="n">{_num(c, sig)}</td>'

    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(cell(c) for c in r) + "</tr>" for r in rows)
    return f'<div class="table"><table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div>'


def _img(path: Path, caption: str) -> str:
    """A PNG or GIF embedded as a data URI in a <figure> with its caption."""
    data = base64.b64encode(path.read_bytes()).decode()
    kind = "gif" if path.suffix == ".gif" else "png"
    text = html.escape(caption)
    return f'<figure><img alt="{text}" src="data:image/{kind};base64,{data}"><figcaption>{text}</figcaption></figure>'


CSS = ("body{font-family:system-ui,sans-serif;max-width:1000px;margin:2em auto;padding:0 1em;color:#222;"
       "line-height:1.45}.table{overflow-x:auto}table{border-collapse:collapse;margin:1em 0;font-size:0.85em}"
       "td,th{border:1px solid #ccc;padding:3px 6px;text-align:left;vertical-align:top}"
       "td.n{text-align:right;white-space:nowrap}"
       "th{background:#eef}.nw{white-space:nowrap}.bad{color:#b00}.ok{color:#060}figure{margin:1.5em 0}"
       "img{max-width:100%;height:auto}figcaption{font-size:0.85em;color:#444}"
       "pre{background:#f6f6f6;padding:1em;overflow-x:auto;font-size:0.8em}"
       "@media (max-width:700px){body{margin:1em auto;padding:0 0.5em}table{font-size:0.75em}"
       "td,th{padding:2px 3px}}")


@dataclass
class _Page:
    """Everything report.html shows."""

    job: JobConfig
    fam: dict
    sim: SimulateConfig
    plans: dict
    tracks: dict
    traces: dict
    figures: dict
    anim: Path
    wall: float
    bench_cfg: PlanConfig
    bench_track: TrackConfig
    pendubot: dict
    rcfg: RobustnessConfig
    robustness: dict
    boards: dict
    gallery: dict
    global_gif: Path
    config_text: str

    def figs(self, chapter: str) -> str:
        return "".join(_img(p, caption) for p, caption in self.figures.get(chapter, []))

    def html(self) -> str:
        parts = [f"<!doctype html><html><head><meta charset='utf-8'>"
                 "<meta name='viewport' content='width=device-width, initial-scale=1'>"
                 f"<title>flexarm report</title><style>{CSS}</style></head><body>",
                 "<h1>Optimal control of a flexible robotic arm — flexarm report</h1>",
                 f"<p>Every number below was computed by this run (total {self.wall:.1f} s) for the problems of "
                 "docs/problems.md, with the configuration at the end of the page (the run's config.toml).</p>"]
        parts += self.task0() + self.plan_sections() + self.tracking_sections() + self.pendubot_section()
        parts += self.boards_section() + self.robustness_section() + self.animation_section()
        parts += ["<h2>Configuration and versions</h2>",
                  "<p><code>flexarm all --config config.toml</code> runs this job again.</p>",
                  f"<pre>{html.escape(self.config_text)}</pre>", "</body></html>"]
        return "\n".join(parts)

    def task0(self) -> list[str]:
        arm, sim = self.job.arm, self.sim
        rows = [[_Raw(f"<i>{k}</i>"), getattr(arm, k), unit, meaning] for k, (unit, meaning) in _ARM.items()]
        rows += [[_Raw(f"<i>{k}</i>"), getattr(arm, k), unit, f"= {formula}"]
                 for k, (unit, formula) in _DERIVED.items()]
        eq = [[label, name, *np.rad2deg(e.x[:2]).tolist(), float(e.u[0]), e.stable, e.controllable,
               float(e.eigenvalues.real.max())] for label, f in self.fam.items() for name, e in f.items()]
        return ["<h2>Task 0 — the model and its equilibria</h2>",
                "<p>M(θ) θ̈ + C(θ, θ̇) + F θ̇ + G(θ) = [u, 0]ᵀ with the torque u on joint 1 only, exact "
                "derivatives generated symbolically; each problem below says how it is discretized. The arm's "
                "parameters and the constants of the model:</p>",
                _table(["", "value", "unit", "meaning"], rows, sig=4),
                "<p>The equilibria near the two ends of P1 (zero velocity, θ1 + θ2 = kπ, held by u_E = d sin θ1) "
                "and their linearization's stability and controllability:</p>",
                _table(["near θ1", "configuration", "θ1 [deg]", "θ2 [deg]", "u_E [N m]", "stable", "controllable",
                        "max Re λ [1/s]"], eq, sig=4),
                f"<p>An open-loop run: {sim.integrator} at dt = {_num(sim.dt * 1e3)} ms from x0 = {_vec(sim.x0)}, "
                f"u = {_num(sim.u)} N m, for {_num(sim.duration)} s.</p>", self.figs("task0")]

    def plan_sections(self) -> list[str]:
        out = []
        for key, title in (("p1", "Task 1 — point-to-point transition (P1)"),
                           ("swingup", "Task 2 — swing-up (P2)")):
            s, cfg = self.plans[key], self.job.plans[key]
            rows = [[key, _status(s.status.value), len(s.history), s.nit, _nowrap(_num(s.cost)),
                     s.info["wall_time_s"]]]
            out += [f"<h2>{title}</h2>", f"<p>{html.escape(_plan_text(cfg))}</p>",
                    _table(["problem", "status", "iterations", "steps taken", "cost J", "solve time [s]"], rows),
                    f"<p>Iterations are numbered from 0 in the figures; each computes a Newton direction, and the "
                    f"last {'of each stage ' if s.info.get('stages') else ''}meets the tolerance, so takes no step. "
                    f"Final state {_vec(s.xs[-1], 4)}, desired {_vec(s.xs_ref[-1], 4)} "
                    "[rad, rad, rad/s, rad/s].</p>"]
            if s.info.get("stages"):
                out += ["<p>Continuation over the horizon (docs/problems.md P2):</p>",
                        _table(["stage", "horizon T [samples]", "iterations", "status", "cost J"],
                               [[i + 1, st["T"], st["directions"], st["status"], _nowrap(_num(st["cost"]))]
                                for i, st in enumerate(s.info["stages"])])]
            out.append(self.figs(key))
        return out

    def tracking_sections(self) -> list[str]:
        runs = self.job.tracking
        eps = _vec(runs["swingup_lqr_small"].goal_tolerance)
        common = (f"A run succeeds when its final state is within {eps} (|θ1|, |θ2| [rad], |θ̇1|, |θ̇2| [rad/s], "
                  "angles wrapped) of the trajectory's last state; the final error is the norm of that "
                  "difference (∞ when the run stopped early). The score is the pendubot benchmark's score of a "
                  "swing-up, so P1 rows have none.")
        out = []
        for chapter, title, controller, text in (
                ("task3", "Task 3 — tracking by TV-LQR (P3)", "tvlqr",
                 "TV-LQR: gains from the difference Riccati equation along each optimal trajectory, applied to "
                 "the nonlinear arm from x0* + δ."),
                ("task4", "Task 4 — tracking by MPC (P4)", "mpc",
                 "MPC on the linearization along the trajectory, from x0* + δ. With the report's terminal weight "
                 "Q_T it is expected to lose the swing-up, as the report found (those runs may miss without "
                 "failing the job); with the TV-LQR cost-to-go as terminal weight, to hold it with the same "
                 "horizon.")):
            names = [n for n, c in runs.items() if c.controller == controller]
            settings = {}
            for n in names:
                settings.setdefault(_settings(runs[n]), []).append(n)
            # One set of settings goes in the text; several get a key each, beside the run's name.
            keys = {n: chr(ord("A") + i) for i, group in enumerate(settings.values()) for n in group}
            if len(settings) == 1:
                legend, keys = f"<p>Settings: {html.escape(next(iter(settings)))}.</p>", dict.fromkeys(keys, "")
            else:
                legend = "<p>Settings:</p><ul>" + "".join(f"<li>{keys[group[0]]}: {html.escape(s)}</li>"
                                                          for s, group in settings.items()) + "</ul>"
            rows = []
            for n in names:
                t = self.tracks[n]
                score = t["criteria"]["score"] if runs[n].problem == "swingup" else "—"
                rows.append([_Raw(_name(n) + (f" ({keys[n]})" if keys[n] else "")), _nowrap(_vec(t["delta"])),
                             _status(t["status"]), t["final_error"],
                             _nowrap(f"{_num(t['rms_error'][0], 2)}, {_num(t['rms_error'][1], 2)}"), t["max_abs_u"],
                             _nowrap(f"{_num(t['step_time_median_s'] * 1e6, 2)} / "
                                     f"{_num(t['step_time_p99_s'] * 1e6, 2)}"),
                             score])
            head = "run (settings)" if len(settings) > 1 else "run"
            out += [f"<h2>{title}</h2>", f"<p>{html.escape(text)} {html.escape(common)}</p>",
                    _table([head, "δ", "status", "final error", "RMS error θ1, θ2 [rad]", "max |u| [N m]",
                            "step time median / p99 [µs]", "score"], rows),
                    legend, self.figs(chapter)]
        return out

    def pendubot_section(self) -> list[str]:
        cfg, track, p = self.bench_cfg, self.bench_track, self.pendubot
        crit = [[label, p["track"]["criteria"][k], unit] for k, (label, unit) in _CRITERIA.items()]
        return ["<h2>Beyond the report — a torque limit inside the optimizer, on the benchmark pendubot</h2>",
                f"<p>{html.escape(_capital(PLANTS['dp-c1.1'].description))}. The swing-up ({cfg.T} samples, "
                f"{cfg.integrator} at dt = {_num(cfg.dt * 1e3)} ms) is planned with |u| ≤ {_num(cfg.u_max)} N m "
                "enforced inside Newton's method (box-constrained LQ step, clipped update), then tracked by TV-LQR "
                f"(Q = {_diag(track.Q)}, R = {_num(track.R)}) from rest on the plant that saturates at "
                f"{_num(track.torque_limit)} N m.</p>",
                _table(["plan status", "iterations", "steps taken", "cost J", "tracking status",
                        "max |u| applied [N m]"],
                       [[_status(p["plan"]["status"]), p["plan"]["directions"], p["plan"]["iterations"],
                         _nowrap(_num(p["plan"]["cost"])), _status(p["track"]["status"]), p["track"]["max_abs_u"]]]),
                "<p>The benchmark suite's criteria of the tracked run:</p>",
                _table(["criterion", "value", "unit"], crit), self.figs("pendubot")]

    def boards_section(self) -> list[str]:
        from flexarm.benchmark.published import PUBLISHED

        parts = ["<h2>Beyond the report — the RealAIGym boards, with the double_pendulum suite's semantics</h2>",
                 "<p>The TV-LQR baseline (the pendubot's swing-up planned within 6 N m, tracked by TV-LQR with "
                 "P3's weights, LQR at the top) on the suite's boards, run by <code>flexarm benchmark</code> with "
                 "the suite's definitions, read from its code; the published rows beside.</p>"]
        for board, row in self.boards.items():
            tvlqr = next((p for p in PUBLISHED[board] if p["controller"] == "TVLQR"), {})
            crit = [[c, row["criteria"][c], tvlqr.get("criteria", {}).get(c, "—")] for c in row["criteria"]]
            crit.append(["score", row["score"], tvlqr.get("score", "—")])
            grid = row.get("grid")
            where = {"robustness-v2": f"{grid['n_var']} values per sweep, {grid['repetitions']} noise repetitions, "
                                      f"{grid['n_perturbations']} pulse profiles; {row['runs']} runs" if grid else "",
                     "performance-v2": "one swing-up from rest",
                     "global": "60 s with 15 resets to random states (the suite's draws, seed 333); uptime "
                               "[s] above the line, swing-ups counted; the suite counts a spinning arm's passes "
                               f"too; run {row.get('status')}"}[board]
            parts += [f"<h3>{board}</h3><p>{where}, {_num(row['wall_time_s'], 3)} s in all (in the job's second "
                      "process, beside the rest of it).</p>",
                      _table(["criterion", "flexarm tvlqr-baseline", "published TVLQR"], crit, sig=3),
                      "<p>Published: " + ", ".join(f"{p['controller']} {p['score']}" for p in PUBLISHED[board]) + ".</p>"]
        return parts + self.gallery_section()

    def gallery_section(self) -> list[str]:
        from flexarm.control.designs import CONTROLLERS
        from flexarm.benchmark.published import PUBLISHED

        boards = BOARDS
        rows = []
        first, *rest = self.gallery  # the champion, then the baseline and the specialists
        shown = {first: self.gallery[first], "tvlqr-baseline": self.boards, **{n: self.gallery[n] for n in rest}}
        for name, by_board in shown.items():
            cells = [by_board[b]["score"] if b in by_board else "not run here (16–100 s; see the README)"
                     for b in boards]
            p99 = max((r["step_time_us"]["p99"] or 0.0) for r in by_board.values())
            rows.append([f"flexarm {name}", *cells, p99])
        for b in boards:
            for p in PUBLISHED[b]:
                rows.append([f"{p['controller']} (published)"] + [p["score"] if x == b else "" for x in boards] + [""])
        desc = "".join(f"<li><code>{html.escape(n)}</code>: {html.escape(CONTROLLERS[n])}</li>"
                       for n in shown)
        return ["<h3>Controller gallery</h3>",
                "<p>flexarm's board controllers on the three boards of the benchmark pendubot (robustness v2 on "
                "the suite's full grid, seed 0), with the slowest call's p99 [µs] of the 2000 µs sample (timed "
                "while the rest of this job ran beside them, in another process), beside the published leaderboard "
                "rows. Each controller gets the nominal model, the time and the measured state only; the designs "
                "were tuned on other seeds (see the README).</p>",
                _table(["controller", *boards, "p99 step [µs]"], rows, sig=3), f"<ul>{desc}</ul>",
                f"<p>The global board's first {_num(GLOBAL_GIF[1])} s under <code>{GLOBAL_GIF[0]}</code>: every few "
                "seconds the suite's PID drives the arm to a random state for 0.2 s (both joints, 6 N m), then the "
                "controller swings it up again; the grey arm is the goal.</p>",
                _img(self.global_gif, f"{GLOBAL_GIF[0]} swinging up again after each reset of the global board "
                                      "(animated GIF).")]

    def robustness_section(self) -> list[str]:
        r, scores = self.rcfg, self.robustness
        lqr, mpc = P3, P4
        rows = [[c] + [scores[n].get(c) for n in scores] for c in next(iter(scores.values()))]
        return ["<h2>Beyond the report — robustness of the controllers on the swing-up</h2>",
                "<p>The criteria of the double-pendulum benchmark suite's robustness benchmark, with the "
                f"controllers built on the nominal model: {r.n_values} values per sweep, {r.repetitions} seeds per noise "
                f"level, {r.n_perturbations} perturbation profiles, a {r.region_n} × {r.region_n} grid of starts; a run succeeds "
                f"when its final state is within {_vec(r.eps)} of upright (angles wrapped). tvlqr: TV-LQR "
                f"(Q = {_diag(lqr.Q)}, R = {_num(lqr.R)}); mpc: N = {mpc.mpc.horizon}, Q = {_diag(mpc.mpc.Q)}, "
                f"R = {_num(mpc.mpc.R)}, the TV-LQR terminal cost; mpc-report: the same with the report's terminal "
                f"Q_T; mpc-qp: mpc with |u| ≤ {OSQP_BOUND_FACTOR} max |u*|, its window QP solved exactly by the "
                "compiled active-set solver (the same inputs as OSQP's to 1e-6; OSQP's own campaign, "
                "<code>flexarm robustness --controller mpc-osqp</code>, takes minutes).</p>",
                _table(["criterion"] + list(scores), rows, sig=2), self.figs("robustness")]

    def animation_section(self) -> list[str]:
        cfg, trace = self.job.tracking["swingup_lqr_small"], self.traces["swingup_lqr_small"]
        _, durations = frame_plan(trace.time, ANIMATION_FPS, 1.0, gif=True)
        return ["<h2>Task 5 — animation of the arm executing task 3</h2>",
                f"<p>TV-LQR on the swing-up from x0* + {_vec(cfg.delta)} (run swingup_lqr_small): the real arm in "
                "colour, the optimal reference in grey, the tip's trail in orange; "
                f"{_num(trace.time[-1] - trace.time[0], 4)} s in real time at {_num(1000 / durations[0], 3)} "
                "frames per second.</p>",
                _img(self.anim, "The arm executing TV-LQR tracking of the swing-up (animated GIF).")]


def _settings(cfg: TrackConfig) -> str:
    """A tracking run's controller settings in words (the legend of the tracking tables)."""
    w = cfg if cfg.controller == "tvlqr" else cfg.mpc  # whose weights
    q_t = "Q" if w.Q_T is None else _diag(w.Q_T)
    text = f"Q = {_diag(w.Q)}, R = {_num(w.R)}"
    if cfg.controller == "tvlqr":
        return f"TV-LQR, {text}, Q_T = {q_t}"
    m = cfg.mpc
    term = "the TV-LQR cost-to-go" if m.terminal == "tvlqr" else f"the report's Q_T = {q_t}"
    bound = f", |u| ≤ {_num(m.u_max, 4)} N m" if m.u_max is not None else ""
    return f"MPC, N = {m.horizon}, {text}, terminal weight {term}; {m.solver}{bound}"


def _plan_text(cfg: PlanConfig) -> str:
    """What a plan solves, in words, from its config."""
    grid = (f"T = {cfg.T} samples ({_num((cfg.T - 1) * cfg.dt)} s, {cfg.integrator} at dt = "
            f"{_num(cfg.dt * 1e3)} ms)")
    weights = f"Q = {_diag(cfg.Q)}, R = {_num(cfg.R)}, Q_T = {'Q' if cfg.Q_T is None else _diag(cfg.Q_T)}"
    bound = f"; |u| ≤ {_num(cfg.u_max)} N m inside the optimizer" if cfg.u_max is not None else ""
    n = cfg.newton
    newton = (f"{n.hessian} Newton with an Armijo line search (β = {_num(n.armijo.beta)}, c = {_num(n.armijo.c)}), "
              f"stopped when Σ‖Δu‖² < {_num(n.tol)}")
    if cfg.problem == "p1":
        return (f"From the equilibrium at θ1 = {_num(cfg.theta1_start_deg)}° to the one at "
                f"{_num(cfg.theta1_end_deg)}° (θ2 = −θ1): the reference holds {cfg.n_before} samples, moves "
                f"along a {cfg.shape} for {cfg.n_transition} and holds to the end; {grid}. {weights}{bound}; "
                f"{newton}.")
    return (f"From hanging at rest to upright at rest: {cfg.n_rest} samples at rest, then a transition whose "
            f"length is searched over {cfg.n_range[0]}…{cfg.n_range[1]} samples; {grid}. {weights}{bound}; "
            f"{newton}, by continuation over the horizon: first cut {', '.join(map(str, cfg.tails))} samples after "
            "the transition, then the whole horizon.")
