"""The main job: P1..P5 of problems.md with every figure of the report, the data of each stage, the
animation, and one self-contained report.html (figures and animation embedded, no network)."""
from __future__ import annotations

import base64
import dataclasses
import html
import time
from pathlib import Path

import numpy as np

from . import artifacts, config, plotting
from ._io import save_figure, write_json, write_text, write_toml
from .animation import export
from .equilibria import equilibrium_family
from .params import ArmParams
from .presets import (P1, P2, P3, P3_LARGE, P4, P4_SECOND, PLANTS, SimulateConfig, TrackConfig, run_track,
                      solve_plan, with_preset)


class _Progress:
    def __init__(self, total: int):
        self.total, self.done, self.t0 = total, 0, time.perf_counter()

    def __call__(self, text: str) -> None:
        self.done += 1
        print(f"[{self.done}/{self.total}] {text}  ({time.perf_counter() - self.t0:.1f} s)", flush=True)


def tracking_runs() -> dict[str, tuple[str, TrackConfig]]:
    """Every tracking run of the report (chapters 4 and 5): name -> (plan it tracks, config)."""
    runs = {}
    for plan in ("swingup", "p1"):
        runs[f"{plan}_lqr_small"] = (plan, P3)
        runs[f"{plan}_lqr_large"] = (plan, P3_LARGE)
        for wname, base in (("set1", P4), ("set2", P4_SECOND)):
            runs[f"{plan}_mpc_{wname}_report"] = (plan, dataclasses.replace(base, terminal="Q_T"))
            runs[f"{plan}_mpc_{wname}_terminal"] = (plan, base)
    runs["swingup_mpc_osqp_bounded"] = ("swingup", dataclasses.replace(P4, solver="osqp"))  # bound set below
    return runs


def run_all(out, force: bool = False, config_path=None, sets=(), params=()) -> int:
    """Run P1..P5 and write everything under ``out``. Returns 0 when every stage did what it should."""
    out = artifacts.prepare_dir(out, force)
    arm = ArmParams.load(config_path) if config_path else ArmParams()
    arm = arm.with_overrides(list(params))
    if sets:
        raise ValueError("'flexarm all' takes --param and --config [arm]; use 'flexarm plan/track' for --set")
    runs = tracking_runs()
    progress = _Progress(7 + len(runs) + 2)
    figs: dict[str, dict] = {}
    tables: dict[str, object] = {}
    started = time.perf_counter()

    # Task 0: equilibria and an open-loop run.
    fam = {name: equilibrium_family(arm, np.deg2rad(th)) for name, th in (("-20°", -20.0), ("+30°", 30.0))}
    tables["equilibria"] = [[label, name, *np.rad2deg(eq.x[:2]).round(4).tolist(), round(float(eq.u[0]), 6),
                             "yes" if eq.stable else "no", "yes" if eq.controllable else "no",
                             round(float(eq.eigenvalues.real.max()), 4)]
                            for label, f in fam.items() for name, eq in f.items()]
    sim = SimulateConfig(params=arm)
    from .discretize import discretize
    from .model import TwoLinkArm

    dm = discretize(TwoLinkArm(arm), sim.dt, sim.integrator)
    n = int(sim.duration / sim.dt)
    xs = dm.rollout(np.array(sim.x0), np.zeros((n, 1)))
    tt = np.arange(n + 1) * sim.dt
    us0 = np.zeros((n + 1, 1))
    (out / "task0").mkdir(exist_ok=True)
    artifacts.trajectory_csv(out / "task0" / "open_loop.csv", tt, xs, us0)
    figs["task0"] = {"task0_open_loop": plotting.states_and_input(tt, xs, us0, title="Open loop from "
                                                                  f"{list(sim.x0)}, u = 0 (Euler, dt = 1 ms)")}
    progress("task 0: equilibria and an open-loop simulation")

    # Tasks 1 and 2: the plans.
    plans, problems = {}, {}
    for name, base in (("p1", P1), ("swingup", P2)):
        cfg = dataclasses.replace(base, params=arm)
        problem, sol = solve_plan(cfg)
        problems[name], plans[name] = problem, sol
        d = out / name
        d.mkdir(exist_ok=True)
        artifacts.write_plan(d, cfg, sol, figures=False)
        figs[name] = artifacts.plan_figures(sol, name)
        progress(f"{name}: {sol.status.value} after {sol.nit} iterations, cost {sol.cost:.8g}, "
                 f"{sol.info['wall_time_s']:.2f} s")
    ok = all(s.success for s in plans.values())

    # Tasks 3 and 4: tracking.
    traces, summaries = {}, {}
    for name, (plan, cfg) in runs.items():
        sol = plans[plan]
        if name.endswith("osqp_bounded"):
            cfg = dataclasses.replace(cfg, u_max=float(1.2 * np.max(np.abs(sol.us))))
        trace = run_track(cfg, problems[plan].model, sol.xs, sol.us)
        traces[name] = trace
        d = out / "track" / name
        d.mkdir(parents=True, exist_ok=True)
        summaries[name] = artifacts.write_track(d, cfg, trace, figures=False)
        summaries[name]["delta"] = list(cfg.delta)
        summaries[name]["plan"] = plan
        summaries[name]["config"] = config.to_dict(cfg)
        progress(f"track {name}: {trace.status}, final error {summaries[name]['final_error']:.3g}")
    figs["task3"], figs["task4"] = {}, {}
    for name, trace in traces.items():
        key = "task3" if "_lqr_" in name else "task4"
        figs[key][f"{name}_tracking"] = plotting.tracking(trace, title=_title(name, runs[name][1]))
        figs[key][f"{name}_errors"] = plotting.tracking_errors(trace, title=_title(name, runs[name][1]) + ": error")
    figs["task4"]["swingup_compare"] = plotting.compare_controllers(
        {"TV-LQR": run_track(dataclasses.replace(P3, delta=P4.delta), problems["swingup"].model,
                             plans["swingup"].xs, plans["swingup"].us),
         "MPC N=5, report's Q_T": traces["swingup_mpc_set1_report"],
         "MPC N=5, TV-LQR terminal": traces["swingup_mpc_set1_terminal"],
         "MPC N=5, OSQP |u| bounded": traces["swingup_mpc_osqp_bounded"]},
        title="Swing-up from x0* + [0.1, -0.1, 0, 0]: TV-LQR and the MPC variants")

    # Beyond the report: a torque limit inside the optimizer, on the benchmark pendubot.
    bench_cfg = with_preset(P2, "dp-c1.1")
    bench_problem, bench_sol = solve_plan(bench_cfg)
    d = out / "pendubot"
    d.mkdir(exist_ok=True)
    artifacts.write_plan(d, bench_cfg, bench_sol, figures=False)
    bench_track = dataclasses.replace(P3, delta=(0.0, 0.0, 0.0, 0.0), torque_limit=bench_cfg.u_max)
    bench_trace = run_track(bench_track, bench_problem.model, bench_sol.xs, bench_sol.us)
    (d / "track").mkdir(exist_ok=True)
    bench_summary = artifacts.write_track(d / "track", bench_track, bench_trace, figures=False)
    figs["pendubot"] = {"pendubot_optimal_vs_desired": plotting.optimal_vs_desired(
        bench_sol, title=f"Benchmark pendubot (dp-c1.1): swing-up with |u| ≤ {bench_cfg.u_max:g} N m"),
        "pendubot_tvlqr_tracking": plotting.tracking(bench_trace, title="TV-LQR on the benchmark pendubot, "
                                                     "RK4 at 2 ms, saturated at 6 N m")}
    ok = ok and bench_sol.success and bench_summary["criteria"]["success"]
    progress(f"pendubot dp-c1.1: {bench_sol.status.value}, max |u| {np.max(np.abs(bench_sol.us)):.3f} N m, "
             f"TV-LQR score {bench_summary['criteria']['score']:.3f}")

    # Beyond the report: the robustness scorecard of the gain-schedule controllers on the swing-up.
    from .robustness import RobustnessConfig, run_campaign, success_curves

    rcfg = RobustnessConfig(controllers=("lqr", "mpc", "mpc-report"))
    rob = run_campaign(rcfg, problems["swingup"].model, plans["swingup"].xs, plans["swingup"].us)
    rdir = out / "robustness"
    rdir.mkdir(exist_ok=True)
    curves = success_curves(rcfg, rob["runs"])
    write_json(rdir / "scores.json", rob["scores"])
    write_json(rdir / "curves.json", curves)
    artifacts.write_table_csv(rdir / "runs.csv", rob["runs"])
    figs["robustness"] = {"robustness_scorecard": plotting.robustness_bars(rob["scores"]),
                          **{f"robustness_{c}": plotting.robustness_curves(curves, c) for c in rcfg.criteria
                             if c != "region"},
                          **{f"robustness_region_{n}": plotting.robustness_region(rob["runs"], n)
                             for n in rcfg.controllers}}
    progress(f"robustness: {len(rob['runs'])} runs; overall " + ", ".join(
        f"{n} {s['overall']:.2f}" for n, s in rob["scores"].items()))

    # Task 5: the animation.
    anim = out / "animation.gif"
    export(traces["swingup_lqr_small"], arm, anim, fps=15, realtime=1.0, size=(420, 320))
    progress(f"task 5: animation of TV-LQR on the swing-up, δ = {list(P3.delta)} ({anim.stat().st_size / 1e6:.1f} MB)")

    paths = {}
    for chapter, group in figs.items():
        for name, fig in group.items():
            path = out / "figures" / f"{name}.png"
            save_figure(fig, path)
            paths.setdefault(chapter, []).append(path)
    progress(f"figures: {sum(len(v) for v in paths.values())} written")

    wall = time.perf_counter() - started
    summary = {"plans": {k: artifacts.plan_summary(PLAN_CFG[k], s) for k, s in plans.items()},
               "tracking": summaries, "wall_time_s": wall, "versions": artifacts.versions()}
    write_json(out / "summary.json", summary)
    write_toml(out / "config.toml", {"arm": arm.to_dict(), "versions": artifacts.versions(),
                                     "plans": {k: config.to_dict(dataclasses.replace(v, params=arm))
                                               for k, v in PLAN_CFG.items()},
                                     "tracking": {k: config.to_dict(c) for k, (_, c) in runs.items()}})
    summary["pendubot"] = {"plan": artifacts.plan_summary(bench_cfg, bench_sol), "track": bench_summary}
    summary["robustness"] = rob["scores"]
    write_json(out / "summary.json", summary)
    write_text(out / "report.html", _html(arm, tables, plans, summaries, paths, anim, wall, summary["pendubot"],
                                          rob["scores"]))
    progress(f"report.html written; all done in {wall:.1f} s")
    ok = ok and traces["swingup_lqr_small"].ok and traces["swingup_mpc_set1_terminal"].ok
    print(f"open {out / 'report.html'}")
    return 0 if ok else 1


PLAN_CFG = {"p1": P1, "swingup": P2}


def _title(name: str, cfg: TrackConfig) -> str:
    plan = "swing-up" if name.startswith("swingup") else "P1 transition"
    if cfg.controller == "lqr":
        return f"TV-LQR on the {plan}, δ = {list(cfg.delta)}"
    term = "TV-LQR terminal cost" if cfg.terminal == "tvlqr" else "the report's terminal Q_T"
    extra = f", OSQP |u| ≤ {cfg.u_max:.1f}" if cfg.solver == "osqp" and cfg.u_max else ""
    return f"MPC (N = {cfg.horizon}, R = {cfg.R:g}, Q = {list(cfg.Q)}, {term}{extra}) on the {plan}"


def _img(path: Path, alt: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode()
    kind = "gif" if path.suffix == ".gif" else "png"
    return f'<figure><img alt="{html.escape(alt)}" src="data:image/{kind};base64,{data}"><figcaption>{html.escape(alt)}</figcaption></figure>'


def _table(header, rows) -> str:
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(_fmt(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def _html(arm, tables, plans, tracks, paths, anim, wall, pendubot, robustness) -> str:
    css = ("body{font-family:system-ui,sans-serif;max-width:1000px;margin:2em auto;padding:0 1em;color:#222}"
           "table{border-collapse:collapse;margin:1em 0;font-size:0.9em}td,th{border:1px solid #ccc;padding:3px 8px}"
           "th{background:#eef}figure{margin:1em 0}img{max-width:100%}figcaption{font-size:0.85em;color:#555}"
           "pre{background:#f6f6f6;padding:1em;overflow-x:auto;font-size:0.8em}")
    figs = lambda ch: "".join(_img(p, p.stem.replace("_", " ")) for p in paths.get(ch, []))
    p = arm
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>flexarm report</title><style>{css}</style></head><body>",
             "<h1>Optimal control of a flexible robotic arm — flexarm report</h1>",
             f"<p>Every number below was computed by this run (total {wall:.1f} s). Problems as in problems.md.</p>",
             "<h2>Task 0 — the model and its equilibria</h2>",
             "<p>M(θ) θ̈ + C(θ, θ̇) + F θ̇ + G(θ) = [u, 0]ᵀ, forward Euler with dt = 1 ms; exact derivatives "
             "generated symbolically.</p>",
             _table(list(p.to_dict()) + ["a", "b", "c", "d", "e"],
                    [list(p.to_dict().values()) + [p.a, p.b, p.c, p.d, p.e]]),
             _table(["near θ1", "configuration", "θ1 [deg]", "θ2 [deg]", "u_E [N m]", "stable", "controllable",
                     "max Re λ"], tables["equilibria"]),
             figs("task0")]
    for key, title in (("p1", "Task 1 — point-to-point transition (P1)"), ("swingup", "Task 2 — swing-up (P2)")):
        s = plans[key]
        rows = [[key, s.status.value, s.nit, len(s.history), s.cost, f"{s.info['wall_time_s']:.3f}",
                 np.array2string(s.xs[-1], precision=5)]]
        parts += [f"<h2>{title}</h2>",
                  _table(["problem", "status", "iterations", "directions", "final cost J", "solver time [s]",
                          "final state"], rows)]
        if s.info.get("stages"):
            parts.append("<p>Continuation over the horizon (problems.md P2):</p>")
            parts.append(_table(["stage horizon T", "directions", "status", "cost"],
                                [[st["T"], st["directions"], st["status"], st["cost"]] for st in s.info["stages"]]))
        parts.append(figs(key))
    cols = ["run", "plan", "δ", "status", "final error", "RMS θ1", "RMS θ2", "max |u|", "step median [µs]",
            "step p99 [µs]", "benchmark score"]
    def rows_for(pred):
        return [[n, t["plan"], t["delta"], t["status"], t["final_error"], t["rms_error"][0], t["rms_error"][1],
                 t["max_abs_u"], t["step_time_median_s"] * 1e6, t["step_time_p99_s"] * 1e6, t["criteria"]["score"]]
                for n, t in tracks.items() if pred(n)]
    parts += ["<h2>Task 3 — tracking by TV-LQR (P3)</h2>", _table(cols, rows_for(lambda n: "_lqr_" in n)), figs("task3"),
              "<h2>Task 4 — tracking by MPC (P4)</h2>",
              "<p>'report' runs use the report's terminal weight Q_T (and lose the swing-up, as the report found); "
              "'terminal' runs use the TV-LQR cost-to-go as terminal weight, which holds it with the same horizon "
              "N = 5. Set 1: Q = diag(1e4, 1e4, 100, 100), R = 1e-3; set 2: Q = diag(1e5, 1e5, 0.1, 0.1), "
              "R = 1e-3, Q_T = 10 Q.</p>",
              _table(cols, rows_for(lambda n: "_mpc_" in n)), figs("task4"),
              "<h2>Beyond the report — a torque limit inside the optimizer, on the benchmark pendubot</h2>",
              f"<p>{html.escape(PLANTS['dp-c1.1'].description)}. The swing-up is planned with |u| ≤ 6 N m "
              "enforced inside Newton's method (box-constrained LQ step, clipped update), then tracked by "
              "TV-LQR from rest on the plant that saturates at 6 N m. The benchmark suite's criteria:</p>",
              _table(["plan status", "iterations", "cost", "tracking status", "max |u| applied [N m]"],
                     [[pendubot["plan"]["status"], pendubot["plan"]["iterations"], pendubot["plan"]["cost"],
                       pendubot["track"]["status"], pendubot["track"]["max_abs_u"]]]),
              _table(list(pendubot["track"]["criteria"]), [list(pendubot["track"]["criteria"].values())]),
              figs("pendubot"),
              "<h2>Beyond the report — robustness of the controllers on the swing-up</h2>",
              "<p>The criteria of the double-pendulum benchmark suite's robustness benchmark (21 values per "
              "sweep, 10 seeds per noise level, 50 push profiles; success: the final state within "
              "[0.35, 0.35, 1, 1] of upright). lqr: TV-LQR (P3 weights); mpc: N = 5 with the TV-LQR terminal "
              "cost; mpc-report: N = 5 with the report's terminal Q_T (P4 weights). The constrained (OSQP) MPC's "
              "campaign takes minutes: <code>flexarm robustness --controller mpc-osqp</code>.</p>",
              _table(["criterion"] + list(robustness),
                     [[c] + [robustness[n].get(c) for n in robustness] for c in next(iter(robustness.values()))]),
              figs("robustness"),
              "<h2>Task 5 — animation of the arm executing task 3</h2>",
              "<p>TV-LQR on the swing-up from x0* + [0.3, −0.4, 0, 0]: the real arm in colour, the optimal "
              "reference in grey, the tip's trail in orange.</p>", _img(anim, "animation"),
              "<h2>Configuration and versions</h2>",
              f"<pre>{html.escape((Path(anim).parent / 'config.toml').read_text())}</pre>", "</body></html>"]
    return "\n".join(parts)
