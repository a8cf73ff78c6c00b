"""The `flexarm` command end to end: each subcommand writes what it says, and user errors exit 2."""
import json

import numpy as np
import pytest

from golden import P1_COST

from flexarm.app.cli import main


def test_equilibria_prints_the_four_family_members(capsys):
    assert main(["equilibria", "--theta1", "-20", "--deg"]) == 0
    out = capsys.readouterr().out
    for name in ("down-down", "down-up", "up-down", "up-up"):
        assert name in out
    assert "-7.5492" in out


def test_simulate_writes_data_plot_and_config(tmp_path, capsys):
    out = tmp_path / "sim"
    assert main(["simulate", "--x0", "0.5,-0.5,0,0", "--duration", "1", "--integrator", "rk4", "--out", str(out)]) == 0
    with np.load(out / "trajectory.npz") as z:
        assert z["xs"].shape == (1001, 4)
    assert (out / "trajectory.csv").exists() and (out / "figures" / "simulation.png").exists()
    assert 'integrator = "rk4"' in (out / "config.toml").read_text()


def test_plan_track_score_chain(tmp_path, capsys):
    plan, track = tmp_path / "p1", tmp_path / "tvlqr"
    assert main(["plan", "p1", "--out", str(plan), "--set", "newton.tol=1e-6"]) == 0
    s = json.loads((plan / "summary.json").read_text())
    assert s["converged"] and s["problem"] == "p1" and s["cost"] == pytest.approx(P1_COST, rel=1e-6)
    assert {"iterations", "final_state", "wall_time_s", "status"} <= set(s)
    assert (plan / "figures" / "p1_armijo_00.png").exists() and "tol = 1e-06" in (plan / "config.toml").read_text()
    assert main(["track", "tvlqr", "--solution", str(plan / "solution.npz"), "--delta", "0.3,-0.4,0,0",
                 "--out", str(track)]) == 0
    t = json.loads((track / "summary.json").read_text())
    assert t["status"] == "success" and t["final_error"] < 1e-3 and "criteria" in t
    with np.load(track / "trace.npz") as z:
        assert {"time", "xs", "us", "xs_ref", "us_ref", "solve_time"} <= set(z.files)
    capsys.readouterr()
    assert main(["score", "--trace", str(track / "trace.npz")]) == 0
    assert "not a swing-up" in capsys.readouterr().out  # P1 ends at +30°: no swing-up criteria


def test_presets_and_quick_robustness(tmp_path, capsys):
    assert main(["presets"]) == 0
    assert "dp-c1.1" in capsys.readouterr().out
    out = tmp_path / "rob"
    assert main(["robustness", "--quick", "--controller", "tvlqr", "--criteria", "delay,torque_response", "--out", str(out)]) == 0
    scores = json.loads((out / "scores.json").read_text())
    assert set(scores["tvlqr"]) == {"delay", "torque_response", "overall"}
    assert (out / "runs.csv").read_text().startswith("controller,criterion,parameter,value,seed,success")
    assert (out / "figures" / "scorecard.png").exists()


@pytest.mark.parametrize("argv, message", [
    (["plan", "p1", "--set", "newton.tol=abc"], "tol = 'abc'"),
    (["plan", "p1", "--set", "tolerance=1"], "unknown setting 'tolerance'"),
    (["plan", "p1", "--param", "m1=-1"], "m1 must be > 0"),
    (["plan", "swingup", "--preset", "acrobot"], "unknown preset 'acrobot'"),
    (["track", "tvlqr", "--solution", "no/such/solution.npz"], "--solution 'no/such/solution.npz' does not exist"),
    (["score", "--trace", "missing.npz"], "--trace 'missing.npz' does not exist"),
    (["simulate", "--dt", "-1"], "dt"),
])
def test_user_errors_are_one_line_and_exit_2(tmp_path, capsys, argv, message):
    assert main(argv + ["--out", str(tmp_path / "x")] if argv[0] not in ("score",) else argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("flexarm: error:") and message in err and err.count("\n") == 1


def test_a_robustness_config_with_the_old_names_is_refused_naming_the_new(tmp_path, capsys):
    """The campaign took the suite's vocabulary: a config.toml an older flexarm wrote (torque_lag, pushes,
    n_pushes, seeds, ...) gets one line naming the setting's new name, and nothing is written."""
    old = tmp_path / "old.toml"
    for setting, new in (("n_pushes = 6", "n_perturbations"), ("seeds = 3", "repetitions"),
                         ("torque_lag = [0.1, 2.0]", "torque_response")):
        old.write_text(f"[robustness]\n{setting}\n")
        assert main(["robustness", "--quick", "--config", str(old), "--out", str(tmp_path / "r")]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and f"is now called '{new}'" in err, err
        assert not (tmp_path / "r").exists()
    assert main(["robustness", "--quick", "--criteria", "pushes", "--out", str(tmp_path / "r")]) == 2
    assert "pushes is now perturbations" in capsys.readouterr().err


def test_tune_writes_a_design_file_that_benchmark_runs(tmp_path):
    """best.json names the search's base and holds the design found under its --name, in the file format that
    --controller reads back: here trial 0, tvlqr-smooth with the rate space's least rate weight (and names no
    robustness board, which a performance search does not score)."""
    import dataclasses

    from flexarm.benchmark import tuning
    from flexarm.control import designs

    out = tmp_path / "tune"
    assert main(["tune", "--space", "rate", "--base", "tvlqr-smooth", "--objective", "performance", "--trials", "1",
                 "--name", "mine", "--out", str(out)]) == 0
    best = json.loads((out / "best.json").read_text())
    assert best["base"] == "tvlqr-smooth" and best["space"] == "rate" and best["preset"] == "dp-c1.1"
    assert len(best["holdout"]) == 2
    assert "tuning_board" not in best and "final_seed" not in best  # a performance search scores no robustness
    assert best["versions"]["optuna"] and best["versions"]["blas"] != "none found"  # its path depends on them too
    smooth = designs.DESIGNS["tvlqr-smooth"]
    assert designs.load_design(str(out / "best.json")) == dataclasses.replace(smooth, name="mine",
                                                                             rate=tuning.RATE_RANGE[0])
    assert main(["benchmark", "performance-v2", "--controller", str(out / "best.json"), "--out", str(tmp_path / "b")]) == 0
    row = json.loads((tmp_path / "b" / "row.json").read_text())
    assert row["controller"] == "mine" and row["score"] == pytest.approx(best["best_value"], abs=1e-12)
