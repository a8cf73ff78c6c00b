"""A user's controller from a file or a module on the boards (`--controller path/to/file.py:NAME`): each
convention gives the row flexarm's own controller gives, and every wrong one one line and exit 2, with
nothing written."""
import json
from pathlib import Path

import pytest

from flexarm.app.cli import main
from golden import BOARD_ROWS

FILE = Path(__file__).parent.parent / "data" / "user_controllers.py"
ROBUST = BOARD_ROWS["performance-v2", "tvlqr-robust", "dp-c1.1"][0]


@pytest.mark.parametrize("name", ["protocol", "Declared", "SuiteStyle", "called"])
def test_each_convention_gives_flexarms_row(name, tmp_path):
    out = tmp_path / "row"
    assert main(["benchmark", "performance-v2", "--controller", f"{FILE}:{name}", "--out", str(out)]) == 0
    row = json.loads((out / "row.json").read_text())
    assert row["score"] == pytest.approx(ROBUST, rel=1e-9) and row["controller"] == f"user_controllers.{name}"
    assert {p.name for p in (out / "figures").iterdir()} and not list(FILE.parent.glob("*.png"))
    from flexarm.benchmark import score

    api = score("performance-v2", f"{FILE}:{name}")  # the API, given the same file, gives the same row
    assert row["score"] == pytest.approx(api["score"], rel=0, abs=1e-12)
    assert row["criteria"] == pytest.approx(api["criteria"], rel=0, abs=1e-12)


def test_a_module_on_the_path_names_a_controller(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(FILE.parent))
    out = tmp_path / "row"
    assert main(["benchmark", "performance-v2", "--controller", "user_controllers:called", "--out", str(out)]) == 0
    assert json.loads((out / "row.json").read_text())["score"] == pytest.approx(ROBUST, rel=1e-9)


@pytest.mark.parametrize("spec, says", [
    ("missing.py:called", "no file missing.py"),
    (f"{FILE}:absent", "has no name 'absent'"),
    ("no_such_module_here:called", "no module no_such_module_here"),
    (f"{FILE}:Nothing", "speaks none of the conventions"),
    (f"{FILE}:failing_factory", "failing_factory() failed: RuntimeError: no hardware found"),
    (f"{FILE}:ThreeTorques", "shape (3,)"),
    (f"{FILE}:NaNAfterASecond", "torque at t = 1.002 s is nan"),
    (f"{FILE}:SuiteNaN", "torque at t = 1.002 s is nan"),
    (f"{FILE}:NoneTorque", "its torque at t = 0.000 s is None, not one number"),
    (f"{FILE}:RaisesMidRun", "at t = 0.502 s: ZeroDivisionError: the user's own bug"),
    (f"{FILE}:DeclaredNaN", "torque at t = 0.202 s is nan"),
    (".relative:called", "no module .relative"),
])
def test_a_wrong_controller_is_one_line_and_exit_2(spec, says, tmp_path, capsys):
    out = tmp_path / "row"
    assert main(["benchmark", "performance-v2", "--controller", spec, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0], err
    assert not out.exists()


def test_track_runs_a_users_controller_and_refuses_a_wrong_one(tmp_path, capsys):
    out = tmp_path / "track"
    assert main(["track", f"{FILE}:SuiteStyle", "--out", str(out)]) == 0
    assert (out / "figures" / "user_controllers.SuiteStyle_per-sample_tracking.png").is_file()
    assert not list(FILE.parent.glob("*.png"))  # the figures are the run's, under --out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["criteria"]["score"] == pytest.approx(ROBUST, rel=1e-9)
    capsys.readouterr()
    assert main(["track", f"{FILE}:Nothing", "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "speaks none of the conventions" in err[0] and not (tmp_path / "bad").exists()


def test_the_python_api_reads_the_same_conventions_with_the_same_checks(monkeypatch):
    """flexarm.benchmark.score takes the suite's convention too, and checks every torque as the command does."""
    import importlib.util
    import sys

    from flexarm.benchmark import score

    monkeypatch.syspath_prepend(str(FILE.parent))
    spec = importlib.util.spec_from_file_location("user_controllers_api", FILE)
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, module)  # its dataclass looks itself up there
    spec.loader.exec_module(module)
    assert score("performance-v2", module.SuiteStyle())["score"] == pytest.approx(ROBUST, rel=1e-9)
    with pytest.raises(ValueError, match="torque at t = 1.002 s is nan"):
        score("performance-v2", module.NaNAfterASecond())
    with pytest.raises(ValueError, match="speaks none of the conventions"):
        score("performance-v2", module.Nothing())


def test_robustness_runs_a_users_controller_as_the_compiled_law_of_flexarms_own(tmp_path):
    """`robustness --controller file.py:NAME`: the user's object (tvlqr-robust behind reset() + c(t, x)), asked
    once per sample along the plan, scores what flexarm's own tvlqr-robust scores in the batched kernel on the
    same runs; the config names the file by its absolute path, so the campaign can be run again from it."""
    import dataclasses
    import functools

    from flexarm.control.designs import build
    from flexarm.ocp.plans import nominal_plan, solve_plan
    from flexarm.robustness.campaign import QUICK, run_campaign

    out = tmp_path / "campaign"
    argv = ["robustness", "--quick", "--preset", "dp-c1.1", "--controller", f"{FILE}:called", "--criteria",
            "torque_response,delay", "--out", str(out)]
    assert main(argv) == 0
    scores = json.loads((out / "scores.json").read_text())
    spec = f"{FILE.resolve()}:called"
    assert spec in (out / "config.toml").read_text()  # the file by its path, the rows by the controller's label
    assert list(scores) == ["user_controllers.called", "wall_time_s", "runs"]
    assert "user_controllers.called" in (out / "runs.csv").read_text() and spec not in (out / "runs.csv").read_text()
    plan, sol = solve_plan(nominal_plan("swingup", "dp-c1.1"))
    cfg = dataclasses.replace(QUICK, preset="dp-c1.1", controllers=("tvlqr",), criteria=("torque_response", "delay"),
                              torque_limit=6.0)
    own = run_campaign(cfg, plan.model, sol.xs, sol.us,  # flexarm's own, under a campaign name, compiled
                       {"tvlqr": functools.partial(build, "tvlqr-robust", "dp-c1.1", sol.xs.shape[0])})
    assert build("tvlqr-robust", "dp-c1.1", 10).law() is not None
    assert scores["user_controllers.called"] == pytest.approx(own["scores"]["tvlqr"], abs=1e-12)


def test_robustness_refuses_a_name_that_is_neither_one_line(tmp_path, capsys):
    out = tmp_path / "campaign"
    assert main(["robustness", "--quick", "--controller", "lqr", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--controller 'lqr' is not a campaign controller" in err[0] and not out.exists()
