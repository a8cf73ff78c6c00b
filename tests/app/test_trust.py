"""Results tell the truth and every input gets a clear answer: statuses, bounds, JSON, config round trips,
bad inputs, nothing left behind."""
import json
from pathlib import Path

import numpy as np
import pytest

from flexarm.control.law import Controller

from flexarm import TwoLinkArm, discretize
from flexarm._io import write_json
from flexarm.app.artifacts import output_dir
from flexarm.app.cli import main
from flexarm.control import TVLQR, MPCOptions, OSQPMPC
from flexarm.errors import SolverError
from flexarm.sim.goal import DEFAULT_TOLERANCE, RunStatus, run_status, within
from flexarm.presets import PLANTS
from flexarm.app.pipeline import run_robustness
from flexarm.robustness.campaign import QUICK
from flexarm.sim.loop import simulate

UPRIGHT = np.array([np.pi, 0.0, 0.0, 0.0])


# ---- the one success test --------------------------------------------------------------------------

def test_within_is_strict_and_wraps_the_angles():
    eps = np.array(DEFAULT_TOLERANCE)
    assert within(UPRIGHT + [2 * np.pi, -2 * np.pi, 0, 0], UPRIGHT, eps)
    assert within(UPRIGHT + [0.349, -0.349, 0.99, -0.99], UPRIGHT, eps)
    assert not within(UPRIGHT + [0.35, 0, 0, 0], UPRIGHT, eps)      # strict, as the benchmark suite's
    assert not within(UPRIGHT + [0, 0, 0, 1.0], UPRIGHT, eps)
    assert not within(np.array([np.nan, 0, 0, 0]), UPRIGHT, eps)


def test_run_status_never_counts_the_start_and_names_each_ending():
    at_goal, away = UPRIGHT, UPRIGHT + [1.0, 0, 0, 0]
    assert run_status([away, at_goal], UPRIGHT) is RunStatus.SUCCESS
    assert run_status([away, away], UPRIGHT) is RunStatus.MISSED
    assert run_status([at_goal, away, away], UPRIGHT, any_time=True) is RunStatus.MISSED  # t = 0 is no success
    assert run_status([away, at_goal, away], UPRIGHT, any_time=True) is RunStatus.SUCCESS
    assert run_status([at_goal], UPRIGHT) is RunStatus.MISSED
    assert run_status([away, [np.nan] * 4], UPRIGHT, stopped_at=1) is RunStatus.DIVERGED
    assert run_status([away, [np.nan] * 4], UPRIGHT, stopped_at=1, solver_failed=True) is RunStatus.SOLVER_FAILED


# ---- simulate() and the controllers ----------------------------------------------------------------

@pytest.fixture(scope="module")
def pendubot_reference():
    """An open-loop trajectory of the benchmark pendubot (RK4, 2 ms): a reference it follows exactly."""
    pr = PLANTS["dp-c1.1"]
    model = discretize(TwoLinkArm(pr.params), pr.dt, pr.integrator)
    us = np.full((600, 1), 0.3)
    return model, model.rollout(np.array([0.2, -0.1, 0.0, 0.0]), us), np.vstack([us, us[-1:]])


def test_simulate_without_a_plant_runs_the_controllers_own_model(pendubot_reference):
    model, xs, us = pendubot_reference
    ctrl = TVLQR(model, xs, us, np.eye(4), 1.0, np.eye(4))
    trace = simulate(ctrl, xs[0])
    assert trace.info["plant"]["integrator"] == "rk4" and trace.info["plant"]["dt"] == model.dt
    assert trace.info["plant"]["params"] == model.params.to_dict()
    np.testing.assert_allclose(trace.xs, xs, atol=1e-9)  # the model's own rollout, so no error at all
    assert trace.ok


def test_constrained_mpc_sends_exactly_the_bound(pendubot_reference):
    model, xs, us = pendubot_reference
    ctrl = OSQPMPC(model, xs, us, MPCOptions(solver="osqp", horizon=20, u_max=0.35, R=1e-2, shortcut=False))
    trace = simulate(ctrl, xs[0] + [0.3, -0.3, 0, 0])
    assert np.max(np.abs(trace.us)) == 0.35  # the bound was active, and met exactly


class _FailsAt(Controller):
    """A controller whose solver fails at sample ``k``."""

    name, solver = "failing", "test"

    def __init__(self, inner, k):
        self.inner, self.k = inner, k
        self.model, self.dt = inner.model, inner.dt

    def reference(self):
        return self.inner.reference()

    def control(self, t, y):
        if t == self.k:
            raise SolverError(f"QP infeasible at sample {t}")
        return self.inner.control(t, y)


def test_a_solver_failure_ends_the_run_with_a_failed_status(pendubot_reference):
    model, xs, us = pendubot_reference
    trace = simulate(_FailsAt(TVLQR(model, xs, us, np.eye(4), 1.0, np.eye(4)), 100), xs[0])
    assert trace.status is RunStatus.SOLVER_FAILED and not trace.ok
    assert trace.stopped_at == 101 and "QP infeasible at sample 100" in trace.message
    assert np.all(np.isfinite(trace.xs[:101])) and np.all(np.isnan(trace.xs[101:]))


def test_strict_json_writes_null_for_infinity(tmp_path):
    write_json(tmp_path / "s.json", {"swingup_time": float("inf"), "x": [1.0, float("nan")], "y": np.inf})

    def refuse(name):
        raise ValueError(name)

    data = json.loads((tmp_path / "s.json").read_text(), parse_constant=refuse)
    assert data == {"swingup_time": None, "x": [1.0, None], "y": None}


# ---- output directories ----------------------------------------------------------------------------

def test_a_failing_block_leaves_nothing_behind(tmp_path):
    out = tmp_path / "a" / "b" / "out"
    with pytest.raises(KeyboardInterrupt):
        with output_dir(out, force=False) as stage:
            (stage / "figures" / "half.png").write_text("x")
            raise KeyboardInterrupt
    assert not (tmp_path / "a").exists()
    assert list(tmp_path.iterdir()) == []


def test_force_replaces_the_old_results(tmp_path):
    out = tmp_path / "out"
    (out / "figures").mkdir(parents=True)
    (out / "figures" / "old.png").write_text("old")
    with pytest.raises(ValueError, match="already has files"):
        with output_dir(out, force=False):
            pass
    with output_dir(out, force=True) as stage:
        (stage / "new.txt").write_text("new")
    assert sorted(p.name for p in out.rglob("*")) == ["figures", "new.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


# ---- the command line ------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def p1_files(tmp_path_factory):
    """A P1 plan and a TV-LQR run of it written by the CLI, with broken files beside them."""
    d = tmp_path_factory.mktemp("cli")
    assert main(["plan", "p1", "--set", "newton.tol=1e-3", "--out", str(d / "p1")]) == 0
    assert main(["track", "tvlqr", "--solution", str(d / "p1" / "solution.npz"), "--out", str(d / "tr")]) == 0
    raw = (d / "p1" / "solution.npz").read_bytes()
    (d / "trunc.npz").write_bytes(raw[: len(raw) // 2])
    np.save(d / "arr.npy", np.zeros(3))
    with np.load(d / "tr" / "trace.npz") as z:
        np.savez(d / "short.npz", **{k: (z[k][:1] if k != "meta" else z[k]) for k in z.files})
    with np.load(d / "p1" / "solution.npz") as z:  # every array a solution has, one of them pickled
        np.savez(d / "pickled.npz", **{**{k: z[k] for k in z.files}, "meta": np.array([{"a": 1}], dtype=object)})
    (d / "bad.toml").write_text("[plan\nx = 1\n")
    (d / "bad.json").write_text("{design")
    (d / "typo.toml").write_text("[plan]\ntoll = 1\n")
    (d / "booleanT.toml").write_text("[plan]\nT = true\n")
    (d / "adir").mkdir()
    (d / "afile").write_text("x")
    return d


BAD = [  # (argv with {d} for the fixture's directory, a part of the message)
    ("equilibria --theta1 nan", "--theta1 = 'nan' is not a finite number"),
    ("equilibria --param m1=abc", "'m1' must be a number"),
    ("equilibria --config {d}/adir", "cannot be read"),
    ("simulate --x0 1,2,3", "--x0 must have 4 comma-separated values, got '1,2,3'"),
    ("simulate --out /dev/null/x", "is not a directory"),
    ("simulate --out {d}/afile", "is not a directory"),
    ("simulate --config {d}/bad.toml", "not valid TOML"),
    ("plan p1 --T 1000000000", "GB of memory"),
    ("plan p1 --u-max 0", "u_max must be > 0"),
    ("plan p1 --config {d}/typo.toml", "unknown setting 'toll'"),
    ("plan swingup --config {d}/p1/config.toml", "config of problem 'p1'"),
    ("track tvlqr --solution {d}/trunc.npz", "not a readable flexarm solution"),
    ("track tvlqr --solution {d}/tr/trace.npz", "it is a trace"),
    ("track tvlqr --solution {d}/arr.npy", "not an .npz archive"),
    ("track tvlqr --solution {d}/p1/solution.npz --param m1=abc", "m1 = 'abc' is not a number"),
    ("track tvlqr --solution {d}/p1/solution.npz --param m1=2", "brings its own arm"),
    ("track tvlqr --solution {d}/p1/solution.npz --preset dp-c1.1", "brings its own arm"),
    ("track mpc --solution {d}/p1/solution.npz --u-max 0", "u_max must be a finite number > 0"),
    ("track mpc --solution {d}/p1/solution.npz --horizon 0", "horizon must be a positive integer"),
    ("track tvlqr --solution {d}/p1/solution.npz --torque-limit 0", "torque_limit must be > 0"),
    ("track tvlqr --solution {d}/p1/solution.npz --relinearize", "--relinearize is for the MPC, which 'track tvlqr' does not run"),
    ("score --trace {d}/p1/solution.npz", "it is a solution"),
    ("animate --trace {d}/short.npz --save {d}/a.gif", "shapes do not fit"),
    ("robustness --quick --workers 0", "--workers must be >= 1"),
    ("all --config {d}/adir", "cannot be read"),
    ("equilibria --config {d}/p1/solution.npz", "is not a text (TOML) file"),
    ("track tvlqr --solution {d}/pickled.npz", "holds pickled Python objects"),
    ("track tvlqr --solution {d}/bad.toml", "not an .npz archive"),  # once called a pickle by numpy
    ("tune --batch 0", "--batch must be >= 1"),
    ("tune --base nmpc-global", "--base 'nmpc-global' is not a TV-LQR design a search can start from"),
    ("benchmark performance-v2 --controller {d}/nothing.json", "design file '{d}/nothing.json' cannot be read"),
    ("benchmark global --controller {d}/bad.json", "design file '{d}/bad.json' is not JSON"),
    ("track {d}/nothing.json", "design file '{d}/nothing.json' cannot be read"),
    ("robustness --quick --controller {d}/bad.json", "is not JSON"),
    ("robustness --controller mpc-qp --set u_max=1", "unknown setting"),
    ("simulate --set dt=2 --duration 1", "gives 0 steps"),
    ("plan p1 --tol 1e-4 --set newton.tol=1e-3", "given both by a flag and by --set"),
    ("simulate --out .", "holds the working directory"),
    ("track tvlqr-x", "or a board controller"),
    ("track tvlqr-robust --preset report", "is not a benchmark plant"),
    ("animate --trace {d}/tr/trace.npz --fps 1000 --save {d}/a.gif", "at most 50 frames per second"),
    ("track tvlqr-robust --mismatch m2=0.7 --mismatch m2=0.8", "m2 is given twice (m2=0.7, m2=0.8)"),
    ("track tvlqr-robust --mismatch actuated=2", "not a parameter the true plant may mismatch"),
    ("animate --trace {d}/tr/trace.npz --delta 1,0,0,0 --save {d}/a.gif", "--delta is not read with --trace, which brings its own run"),
    ("track tvlqr-robust --problem p1", "plans its own swing-up"),
    ("track tvlqr-robust --param m1=2", "plans its own swing-up"),
    ("track tvlqr-robust --horizon 5 --u-max 3", "--horizon, --u-max are for TV-LQR or the MPC; the board controller 'tvlqr-robust'"),
    ("track tvlqr-robust --set R=3", "R is for TV-LQR or the MPC; the board controller"),
    ("track tvlqr-robust --set mpc.horizon=5", "mpc.horizon is for TV-LQR or the MPC"),  # the default value: still not read
    ("animate --controller tvlqr-robust --problem p1 --save {d}/a.gif", "plans its own swing-up"),
    ("animate --trace {d}/tr/trace.npz --save {d}/afile", "exists; pass --force to replace it"),
    ("animate --trace {d}/tr/trace.npz --save {d}/adir", "is a directory"),
    ("animate --trace {d}/tr/trace.npz --save {d}/afile/a.gif", "'{d}/afile' is not a directory"),
    ("animate --trace {d}/tr/trace.npz --save /proc/a.gif", "cannot write --save '/proc/a.gif'"),
    ("animate --trace {d}/tr/trace.npz --save {d}/a.png", "must end in .gif or .mp4"),
    ("track tvlqr --solution {d}/p1/solution.npz --delay 19999", "would never act on the arm"),
    ("simulate --duration inf", "--duration = 'inf' is not a finite number"),
    ("simulate --dt 0.3 --duration 1", "is not a whole number of steps of dt = 0.3 s (the nearest: 0.9 s)"),
    ("plan p1 --tol inf", "--tol = 'inf' is not a finite number"),
    ("track mpc --solution {d}/p1/solution.npz --u-max 40", "the Riccati MPC would ignore it"),
    ("track mpc --solution {d}/p1/solution.npz --solver active-set --u-max inf", "--u-max = 'inf' is not a finite number"),
    ("track mpc --solution {d}/p1/solution.npz --solver osqp --u-max 40 --set mpc.eps=-1", "eps must be a finite"),
    ("track tvlqr --solution {d}/p1/solution.npz --out {d}/p1 --force", "holds this command's input"),
    ("equilibria --theta1 -20 --deg --param actuated=2", "the acrobot has no equilibrium with θ1 = -0.349066"),
    ("robustness --quick --controller tvlqr --workers 2", "--workers is not read by tvlqr: they run in the batched kernels"),
    ("tune --trials 2 --batch 4", "--batch is not read without --scheduler"),
    ("tune --trials 2 --objective performance --finalists 4", "--finalists is not read by a performance search"),
    ("tune --trials 2 --fix horizon=3.5", "--fix horizon=3.5: the margin space takes one of [2.5, 3.0, 4.0]"),
    ("tune --trials 2 --fix gain=1", "--fix gain: not a number of the margin space"),
    ("tune --trials 2 --space champion --fix identify_delay=true --fix pred=3", "--fix pred: not proposed with identify_delay=True"),
    ("plan p1 --set tails=100,200", "tails is not read by this plan"),
    ("plan swingup --set theta1_end_deg=45", "theta1_end_deg is not read by this plan"),
    ("plan p1 --set velocity_penalty=1", "velocity_penalty is not read by this plan"),
    ("plan p1 --config {d}/booleanT.toml", "T = True is not a valid value"),
    ("robustness --quick --set perturbation_gap=-1", "perturbation_gap must be a finite number >= 0"),
    ("robustness --quick --set push_gap=1", "'push_gap' is now called 'perturbation_gap'"),
    ("robustness --quick --set torque_limit=-1", "torque_limit must be a finite number > 0"),
    ("robustness --quick --set torque_limit=nan", "torque_limit = 'nan' is not a finite number"),
    ("robustness --quick --set seed=-1", "seed must be an integer >= 0, got -1"),
    ("robustness --quick --set repetitions=1e9", "repetitions 1000000000"),
    ("benchmark robustness-v2 --grid 100001,100,1", "the grid 100001,100,1 makes about"),
    ("robustness --quick --set model_scale=1.5,0.5", "model_scale must be a range low,high"),
    ("robustness --quick --set delay_max=nan", "delay_max = 'nan' is not a finite number"),
    ("robustness --quick --set region_theta1=1,-1", "region_theta1 must be a range low,high"),
    ("animate --trace {d}/tr/trace.npz --save {d}/a.gif --fps 0", "--fps must be a finite number > 0, got 0"),
    ("animate --trace {d}/tr/trace.npz --save {d}/a.gif --realtime inf", "--realtime = 'inf' is not a finite number"),
    ("animate --trace {d}/tr/trace.npz --fps 5", "--fps is only for a --save export"),
    ("track tvlqr --problem p1 --set mpc.horizon=3", "mpc.horizon is for the MPC, which 'track tvlqr' does not run"),
    ("track mpc --problem p1 --set Q=1,1,1,1", "Q is TV-LQR's weights; the MPC reads its own"),
    ("track tvlqr --set solution={d}/p1/solution.npz --out {d}/p1 --force", "holds this command's input"),
    ("track tvlqr --problem p1 --set plant_integrator=", "plant_integrator is empty"),
    ("plan p1 --set dt=0.001 --set dt=0.002", "dt is given twice"),
    ("benchmark --list --controller foo", "--controller, --out are not read by --list, which prints the board controllers and runs nothing"),
    ("benchmark performance-v2 --list", "--out, BOARD are not read by --list"),
    ("plan p1 --tol none", "--tol = 'none' is not a valid value"),
    ("animate --trace {d}/tr/trace.npz --fps none", "--fps = 'none' is no value"),
    ("simulate --u 1 --u 2", "--u is given twice (1, 2)"),
    ("benchmark global --seed 99999999999", "--seed must be <= 4294967295, got 99999999999"),
    ("benchmark global --grid 7,3,10", "--grid is robustness-v2's, not read by global"),
    ("benchmark performance-v2 --seed 3", "--seed is not read by performance-v2"),
    ("track mpc --problem p1 --horizon 1000000000", "at most 10000 samples"),
    ("robustness --quick --criteria model,model", "criteria ['model'] given twice"),
    ("equilibria --theta1 -inf", "--theta1 = '-inf' is not a finite number"),
    ("track tvlqr --problem p1 --noise -1,0,0,0", "measurement_noise must be 4 standard deviations >= 0"),
]


@pytest.mark.parametrize("argv, message", BAD, ids=[a for a, _ in BAD])
def test_bad_input_is_one_line_exit_2_and_nothing_written(p1_files, tmp_path, capsys, argv, message):
    args = argv.format(d=p1_files).split()
    out = tmp_path / "out"
    if args[0] not in ("equilibria", "score", "animate") and "--out" not in args:
        args += ["--out", str(out)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert message.format(d=p1_files) in err and err.count("\n") == 1 and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv", [["plan", "p1", "--preset", ""], ["robustness", "--criteria", " "], ["plot", ""],
                                  ["animate", "--save", ""], ["plan", "p1", "--param", ""]])
def test_an_empty_value_is_refused_not_taken_for_the_default(tmp_path, capsys, monkeypatch, argv):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "is empty; give it a value or leave it out" in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_a_setting_made_read_by_another_is_accepted_and_an_older_config_toml_reads_back(p1_files, tmp_path,
                                                                                          capsys):
    """The check for settings a run would not read looks at the resulting config: velocity_penalty is
    read once velocity_max is given with it. A config.toml of an older flexarm, holding every field,
    reads back; a file's setting the run does not read, changed, is named on stderr as ignored."""
    assert main(["plan", "p1", "--set", "velocity_max=5", "--set", "velocity_penalty=10", "--max-iter", "1",
                 "--no-figures", "--out", str(tmp_path / "v")]) in (0, 1)
    old = (p1_files / "p1" / "config.toml").read_text().replace("[plan]\n", "[plan]\ntails = [400, 800, 1600, "
                                                                 "3200, 6400]\nn_rest = 7500\n")
    (tmp_path / "old.toml").write_text(old)
    capsys.readouterr()
    assert main(["plan", "p1", "--config", str(tmp_path / "old.toml"), "--no-figures", "--out", str(tmp_path / "o")]) == 0
    assert "note" not in capsys.readouterr().err
    (tmp_path / "changed.toml").write_text(old.replace("n_rest = 7500", "n_rest = 100"))
    assert main(["plan", "p1", "--config", str(tmp_path / "changed.toml"), "--no-figures",
                 "--out", str(tmp_path / "c")]) == 0
    assert "note: n_rest in [plan] is not read by this plan" in capsys.readouterr().err


def test_an_empty_out_is_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "--duration", "0.01", "--out", ""]) == 2
    assert "--out is empty" in capsys.readouterr().err and list(tmp_path.iterdir()) == []
    from flexarm.app.artifacts import output_dir

    with pytest.raises(ValueError, match="must be named"):  # the library's own check, for its callers
        with output_dir(" ", force=False):
            pass


def test_argparse_errors_are_one_line_too(capsys):
    assert main(["simulate", "--integrator", "rk5"]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_vectors_may_start_with_a_minus_sign(tmp_path):
    out = tmp_path / "sim"
    assert main(["simulate", "--x0", "-0.5,0.5,0,0", "--duration", "0.01", "--out", str(out)]) == 0
    with np.load(out / "trajectory.npz") as z:
        assert z["xs"][0].tolist() == [-0.5, 0.5, 0.0, 0.0]


def test_a_lost_run_says_so_and_exits_1(p1_files, tmp_path, capsys):
    out = tmp_path / "weak"
    argv = ["track", "tvlqr", "--solution", str(p1_files / "p1" / "solution.npz"), "--torque-limit", "0.5",
            "--out", str(out)]
    assert main(argv) == 1
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] in ("missed", "diverged") and s["status"] in capsys.readouterr().out
    assert s["final_error"] is None or s["final_error"] > 0.35


def _summary(path: Path) -> dict:
    return json.loads((path / "summary.json").read_text())


def test_every_config_written_reproduces_its_run(p1_files, tmp_path):
    sol = str(p1_files / "p1" / "solution.npz")
    runs = {
        "simulate": ["simulate", "--x0", "-0.5,0.5,0,0", "--duration", "0.5", "--integrator", "rk4",
                     "--param", "m2=1.3"],
        "plan": ["plan", "p1", "--set", "newton.tol=1e-3", "--param", "m2=1.2", "--set", "R=2"],
        "track": ["track", "mpc", "--solution", sol, "--delta", "-0.1,0.2,0,0", "--mismatch", "m2=1.1",
                  "--noise", "0,0,0.01,0.01", "--seed", "3", "--horizon", "7"],
        "track-plan": ["track", "tvlqr", "--problem", "p1", "--param", "m1=1.1", "--delta", "0.2,0,0,0"],
        "robustness": ["robustness", "--quick", "--problem", "p1", "--controller", "tvlqr", "--criteria",
                       "delay,torque_noise", "--param", "m2=1.1"],
    }
    for name, argv in runs.items():
        first, again = tmp_path / name, tmp_path / f"{name}-again"
        assert main(argv + ["--out", str(first)]) == 0, name
        assert main([argv[0]] + ([argv[1]] if argv[0] in ("plan", "track") else [])
                    + ["--config", str(first / "config.toml"), "--out", str(again)]) == 0, name
        if name == "simulate":
            with np.load(first / "trajectory.npz") as a, np.load(again / "trajectory.npz") as b:
                assert np.array_equal(a["xs"], b["xs"])
        elif name == "robustness":
            a, b = (json.loads((p / "scores.json").read_text()) for p in (first, again))
            assert a["tvlqr"] == b["tvlqr"]
        else:
            a, b = _summary(first), _summary(again)
            keys = ("cost", "final_state") if name == "plan" else ("final_error", "rms_error", "max_abs_u")
            assert {k: a[k] for k in keys} == {k: b[k] for k in keys}, name


def test_the_campaign_reports_progress_with_the_time_left(pendubot_reference):
    model, xs, us = pendubot_reference
    import dataclasses

    lines = []
    cfg = dataclasses.replace(QUICK, controllers=("tvlqr",), criteria=("delay", "torque_response"), chunk=2)
    run_robustness(cfg, model, xs, us, progress=lines.append)
    assert lines and "left" in lines[-1] and lines[-1].startswith("tvlqr: ")


def test_version_flag(capsys):
    assert main(["--version"]) == 0 and capsys.readouterr().out.startswith("flexarm ")


def test_python_dash_m_runs_the_command():
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "flexarm", "plan", "nope"], capture_output=True, text=True)
    assert done.returncode == 2 and "nope" in done.stderr and "Traceback" not in done.stderr


def test_the_package_says_what_it_is():
    from importlib.metadata import metadata

    import flexarm

    meta = metadata("flexarm")
    assert meta["License-Expression"] == "MIT" and "Topic :: Scientific/Engineering" in meta.get_all("Classifier")
    assert (Path(flexarm.__file__).parent / "py.typed").exists()
    assert str(flexarm.ocp.solution.Status.CONVERGED) == "converged" and str(RunStatus.MISSED) == "missed"


def test_an_infeasible_velocity_bound_fails_the_run_not_the_command(pendubot_reference):
    model, xs, us = pendubot_reference
    ctrl = OSQPMPC(model, xs, us, MPCOptions(solver="osqp", horizon=10, velocity_max=1e-3))
    trace = simulate(ctrl, xs[0] + [0, 0, 0.5, 0.5])
    assert trace.status is RunStatus.SOLVER_FAILED and "infeasible" in trace.message


def test_a_table_whose_rows_differ_keeps_every_column(tmp_path):
    # a search's failed trial has an error and no criteria; once the whole search was lost at the end for it
    from flexarm.app.artifacts import write_table_csv

    write_table_csv(tmp_path / "h.csv", [{"trial": 0, "value": 0.5, "r_model": 0.9}, {"trial": 1, "value": 0.0, "error": "x"}])
    assert (tmp_path / "h.csv").read_text().splitlines() == ["trial,value,r_model,error", "0,0.5,0.9,", "1,0.0,,x"]


def test_an_interrupt_a_library_turned_into_its_own_error_is_an_interrupt(monkeypatch, capsys):
    """Ctrl-C while numba compiles comes back as numba's RuntimeError ("no compiled object yet"): the run was
    interrupted all the same, exit 130 (143 for SIGTERM) with the interrupt's line, not an internal error."""
    import signal

    from flexarm.app import cli

    for signum, code in ((signal.SIGINT, 130), (signal.SIGTERM, 143)):
        def presets(s, clock, signum=signum):
            try:
                signal.raise_signal(signum)
            except KeyboardInterrupt:  # as a library catches it, to fail on later
                raise RuntimeError("no compiled object yet") from None

        monkeypatch.setitem(cli.COMMANDS, "presets", (cli.COMMANDS["presets"][0], presets))
        monkeypatch.setattr(cli, "_INTERRUPTS", [])
        assert main(["presets"]) == code
        assert "interrupted" in capsys.readouterr().err
