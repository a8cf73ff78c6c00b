"""Every row of the README's speed table in one run (issue #14's, and the NMPC's against its C), each beside
its reference measured in the same run, as Markdown.

Run: pip install -e '.[bench]' && python bench/run_all.py [--quick]
(about 5 min; --quick skips the whole `flexarm robustness --controller all`). The Newton rows need a C
compiler (their reference is bench/reference/newton_p1.c, built here) and say so when there is none.
"""
import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as bench_newton: idle BLAS threads slow every kernel

sys.path.insert(0, str(Path(__file__).parent))
import bench_cli  # noqa: E402
import bench_mpc  # noqa: E402
import bench_newton  # noqa: E402
import bench_nmpc  # noqa: E402
import numpy as np  # noqa: E402

from flexarm.app.pipeline import campaign_controllers  # noqa: E402
from flexarm.ocp.plans import P2, solve_plan  # noqa: E402
from flexarm.robustness.campaign import RobustnessConfig, run_campaign  # noqa: E402


def newton_rows():
    comparison = bench_newton.c_reference_rows(repeats=100)
    for note in comparison.notes:
        print(note)
    return [(r.work, f"{r.flexarm_ms:.2f} ms", f"C {min(r.reference_ms.values()):.2f} ms (the faster build)",
             f"{r.ratio:.2f}×", "—" if r.target is None else f"≤ {r.target}× C", r.met) for r in comparison.rows]


def nmpc_rows():
    """bench_nmpc.py's rows against its C: the NMPC's call at its shipped grid and at 300 stages, and the RK4
    linearization, replaying the first 6000 states of a global-board run."""
    cs = bench_nmpc.controllers()
    return bench_nmpc.c_rows(cs, np.ascontiguousarray(bench_nmpc.global_states(cs)[:6000]), 3)


def campaign_rows():
    """The constrained MPC's campaign (1100 runs of P2) against the batched TV-LQR's, both warm."""
    problem, sol = solve_plan(P2)
    model = problem.model
    walls = {}
    for name in ("tvlqr", "mpc-qp"):
        cfg = RobustnessConfig(controllers=(name,))
        make = campaign_controllers(cfg.controllers, model, sol.xs, sol.us)
        quick = RobustnessConfig(controllers=(name,), criteria=("delay",), n_values=2)
        run_campaign(quick, model, sol.xs, sol.us, make)  # load (or compile) the kernels
        t0 = time.perf_counter()
        runs = len(run_campaign(cfg, model, sol.xs, sol.us, make)["runs"])
        walls[name] = (time.perf_counter() - t0, runs)
    (t_qp, n_qp), (t_lqr, n_lqr) = walls["mpc-qp"], walls["tvlqr"]
    return [(f"robustness campaign of the constrained MPC ({n_qp} runs, N = 5)", f"{t_qp:.1f} s",
             f"batched TV-LQR {t_lqr:.1f} s ({n_lqr} runs)", f"{t_qp / t_lqr:.0f}×", "≤ 30 s", t_qp <= 30.0)]


def robustness_all_row():
    with tempfile.TemporaryDirectory() as tmp:
        argv = bench_cli.command("robustness", "--controller", "all", "--out", str(Path(tmp) / "rob"))
        wall = bench_cli.seconds(argv)
    return [("the full `flexarm robustness --controller all`", f"{wall:.0f} s", "", "", "≤ 120 s", wall <= 120.0)]


def cli_rows():
    rows = []
    for work, times, target in bench_cli.main(runs=3):
        med = statistics.median(times)
        rows.append((work, f"{med:.2f} s ({min(times):.2f}–{max(times):.2f})", "", "",
                     "—" if target is None else f"≤ {target} s", None if target is None else med <= target))
    return rows


def markdown(rows) -> str:
    lines = ["| work | flexarm | reference, same run | ratio | target | met |", "|---|---|---|---|---|---|"]
    for row in rows:
        *cells, met = [str(c).replace("|", "\\|") if i < 5 else c for i, c in enumerate(row)]
        lines.append("| " + " | ".join(cells) + f" | {'—' if met is None else 'yes' if met else 'no'} |")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the whole `flexarm robustness --controller all`")
    args = parser.parse_args(argv)
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at the start")
    rows = newton_rows() + nmpc_rows() + bench_mpc.mpc_rows() + campaign_rows()
    if not args.quick:
        rows += robustness_all_row()
    rows += cli_rows()
    print(f"\nload average {os.getloadavg()[0]:.2f} at the end\n")
    print(markdown(rows))
    return 0 if all(met is not False for *_, met in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
