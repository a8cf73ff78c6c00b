"""A quick command line: what ``flexarm`` loads before it needs it, the data-only runs (--no-figures),
figures drawn again from saved results without re-running anything, and the line that says where a
long command's time went."""
import json
import subprocess
import sys

import pytest

from flexarm.app.artifacts import Stopwatch
from flexarm.app.cli import main

HEAVY = ("matplotlib", "scipy.signal", "scipy.sparse", "cvxpy", "osqp", "dask", "pygame", "optuna", "casadi")
"""Modules that only the commands using them may import."""


def _loaded_after(code: str) -> dict:
    """Run ``code`` in a fresh interpreter; which of HEAVY it left in sys.modules, and its output."""
    probe = (f"import sys\n{code}\n"
             f"print('LOADED', [m for m in {HEAVY!r} if m in sys.modules])")
    run = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    last = run.stdout.strip().splitlines()[-1]
    assert last.startswith("LOADED "), run.stdout
    return {"loaded": eval(last[len("LOADED "):]), "stdout": run.stdout, "stderr": run.stderr}


def test_importing_the_command_line_loads_no_heavy_module():
    r = _loaded_after("import flexarm.app.cli")
    assert r["loaded"] == []


def test_help_and_a_refused_flag_load_no_heavy_module_nor_a_kernel_module():
    """--help and argparse's refusals define no kernel; a refused setting loads no heavy module."""
    r = _loaded_after("from flexarm.app.cli import main\n"
                      "assert main(['--help']) == 0\n"
                      "assert main(['track', 'mpc', '--horizon', 'x']) == 2\n"
                      "print('KERNELS', any(m.startswith('flexarm._kernels') for m in sys.modules))\n"
                      "assert main(['plan', 'p1', '--set', 'newton.tol=abc']) == 2")
    assert r["loaded"] == []
    assert "usage: flexarm" in r["stdout"] and "KERNELS False" in r["stdout"]
    errors = r["stderr"].strip().splitlines()
    assert len(errors) == 2 and "--horizon" in errors[0] and "tol = 'abc'" in errors[1]


def test_a_plan_without_figures_never_loads_matplotlib(tmp_path):
    r = _loaded_after("from flexarm.app.cli import main\n"
                      f"assert main(['plan', 'p1', '--no-figures', '--out', {str(tmp_path / 'p1')!r}]) == 0")
    assert r["loaded"] == []
    assert sorted(p.name for p in (tmp_path / "p1").iterdir()) == ["config.toml", "solution.csv", "solution.npz",
                                                                  "summary.json"]
    assert "figures/" not in r["stdout"]


def test_plot_draws_a_runs_figures_again_without_solving_or_running(tmp_path, capsys, monkeypatch):
    plan, track = tmp_path / "p1", tmp_path / "tvlqr"
    assert main(["plan", "p1", "--out", str(plan)]) == 0
    assert main(["track", "tvlqr", "--solution", str(plan / "solution.npz"), "--no-figures", "--out", str(track)]) == 0
    assert not (track / "figures").exists()
    drawn = sorted(p.name for p in (plan / "figures").iterdir())
    for p in (plan / "figures").iterdir():
        p.unlink()
    from flexarm.app import pipeline
    from flexarm.ocp import plans

    def never(*args, **kwargs):
        raise AssertionError("plot re-ran a solve or a run")

    monkeypatch.setattr(plans, "solve_plan", never)
    monkeypatch.setattr(pipeline, "run_track", never)
    capsys.readouterr()
    assert main(["plot", str(plan)]) == 0
    assert sorted(p.name for p in (plan / "figures").iterdir()) == drawn  # the same figures as the plan drew
    assert main(["plot", str(track)]) == 0
    assert sorted(p.name for p in (track / "figures").iterdir()) == ["tvlqr_riccati_errors.png",
                                                                    "tvlqr_riccati_tracking.png"]
    assert "wrote 2 figures" in capsys.readouterr().out


def test_plot_of_a_plan_solved_without_figures_draws_what_it_kept(tmp_path, capsys):
    plan = tmp_path / "p1"
    assert main(["plan", "p1", "--no-figures", "--out", str(plan)]) == 0
    assert json.loads((plan / "summary.json").read_text())["converged"]
    capsys.readouterr()
    assert main(["plot", str(plan)]) == 0
    out = capsys.readouterr().out
    assert "kept no iterates" in out
    assert sorted(p.name for p in (plan / "figures").iterdir()) == ["p1_convergence.png", "p1_optimal_vs_desired.png"]


@pytest.mark.parametrize("what", ["missing", "empty", "file"])
def test_plot_refuses_a_directory_without_results_in_one_line(tmp_path, capsys, what):
    target = tmp_path / "run"
    if what == "empty":
        target.mkdir()
    elif what == "file":
        target.write_text("x")
    assert main(["plot", str(target)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    named = "does not exist" if what == "missing" else "holds no solution.npz or trace.npz"
    assert len(err) == 1 and named in err[0] and str(target) in err[0]


def test_stopwatch_says_where_the_time_went_only_when_it_was_long():
    clock = Stopwatch(before=0.8, started=0.0)  # started long ago: the total is far above LONG
    clock.parts["to plan"] = 1.5
    clock.parts["to draw the figures"] = 0.01
    line = clock.line()
    total = float(line.split(" s in all")[0])  # read back: the clock runs on between line() and total()
    assert abs(total - clock.total()) < 0.2
    assert line.startswith(f"{total:.1f} s in all (0.8 s to start, 1.5 s to plan, ")
    assert "figures" not in line and line.endswith(" s other)")  # a part under 0.05 s is not shown
    quick = Stopwatch()
    with quick.part("to plan"):
        pass
    quick.lap("to write the results")
    assert quick.line() is None and set(quick.parts) == {"to plan", "to write the results"}
    assert quick.parts["to plan"] + quick.parts["to write the results"] <= quick.total()


def test_the_kernel_cache_is_chosen_without_importing_numba_and_numba_uses_it(tmp_path):
    """import flexarm names the versioned cache in NUMBA_CACHE_DIR (numba is not imported for that);
    numba, imported after, caches there; a user's own NUMBA_CACHE_DIR is left alone."""
    import os

    probe = ("import os, sys, flexarm; before = 'numba' in sys.modules; import numba; "
             "print(before, os.environ['NUMBA_CACHE_DIR'] == numba.config.CACHE_DIR, os.environ['NUMBA_CACHE_DIR'])")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    run = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env, timeout=120)
    before, same, where = run.stdout.split()
    assert (before, same) == ("False", "True") and where.startswith(str(tmp_path / "flexarm" / "numba"))
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "mine")
    run = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env, timeout=120)
    assert run.stdout.split()[1:] == ["True", str(tmp_path / "mine")]


def test_the_kernel_cache_key_covers_what_kernels_reach_and_not_the_command_line(tmp_path):
    """The cache's key hashes the files that define a kernel and every flexarm module they import,
    transitively (a package's __init__ too), and no other: an edit to the figures keeps the kernels."""
    from pathlib import Path

    import flexarm
    from flexarm._cache import kernel_sources

    pkg = tmp_path / "flexarm"
    (pkg / "sub").mkdir(parents=True)
    files = {"__init__.py": "", "kernels.py": "from numba import njit\nfrom flexarm.consts import (\n    A,\n    B)\n",
             "consts.py": "from flexarm.sub import helper\nimport flexarm.more, flexarm.other\nA = B = 1\n",
             "sub/__init__.py": "", "sub/helper.py": "", "more.py": "", "other.py": "",
             "vec.py": "import numba\n", "cli.py": "import flexarm.kernels  # numba kernels\n", "plots.py": ""}
    for name, text in files.items():
        (pkg / name).write_text(text)
    assert {p.relative_to(pkg).as_posix() for p in kernel_sources(pkg)} == {
        "__init__.py", "kernels.py", "consts.py", "sub/__init__.py", "sub/helper.py", "more.py", "other.py", "vec.py"}
    real = {p.relative_to(Path(flexarm.__file__).parent).as_posix() for p in kernel_sources(
        Path(flexarm.__file__).parent)}
    assert {"_kernels/riccati.py", "_kernels/loop.py", "physics/_generated.py", "ocp/rate.py"} <= real
    assert not real & {"viz/plotting.py", "app/cli.py", "app/artifacts.py", "sim/loop.py", "control/mpc.py"}
