"""`flexarm export suite`: the entry imports against a stand-in for the suite's base class and a leaderboard
folder's sim_parameters, and stepped by a loop written as the suite's simulator steps it gives flexarm's own
performance v2 row; the plant of a folder picks the preset; refusals are one line."""
import dataclasses
import importlib.util
import json
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from flexarm._kernels.plant import plant_step
from flexarm.app.cli import main
from flexarm.benchmark import performance
from flexarm.benchmark.controllers import load_controller
from flexarm.benchmark.robustness_v2 import steps
from flexarm.control import designs
from flexarm.interop.suite import preset_of
from flexarm.presets import PLANTS
from golden import BOARD_ROWS

STANDIN = Path(__file__).parents[1] / "data" / "suite_standin.py"


def suite_mpar(preset: str, **change):
    """A leaderboard folder's ``mpar`` as the suite's model_parameters holds it (inertias about the joints)."""
    p = PLANTS[preset].params
    J1, J2 = p.joint_inertias()
    tl = [6.0, 0.0] if p.actuated == 1 else [0.0, 6.0]
    values = dict(m=[p.m1, p.m2], l=[p.l1, p.l2], r=[p.r1, p.r2], I=[J1, J2], b=[p.f1, p.f2], cf=[p.cf1, p.cf2],
                  Ir=p.Ir, gr=p.gr, g=p.g, tl=tl)
    values.update(change)
    return types.SimpleNamespace(**values)


@pytest.fixture
def suite_folder(tmp_path, monkeypatch):
    """A leaderboard folder: the suite's base class (the stand-in) importable as the suite's module, and a
    sim_parameters.py for the pendubot's performance board."""
    pkg = tmp_path / "suite" / "double_pendulum" / "controller"
    pkg.mkdir(parents=True)
    (pkg.parent / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "abstract_controller.py").write_text(STANDIN.read_text())
    monkeypatch.syspath_prepend(str(tmp_path / "suite"))
    for name in [m for m in sys.modules if m == "sim_parameters" or m.startswith("double_pendulum")]:
        monkeypatch.delitem(sys.modules, name)
    yield tmp_path


def test_the_exported_entry_gives_flexarms_performance_row(suite_folder, tmp_path, monkeypatch):
    out = tmp_path / "entry"
    assert main(["export", "suite", "tvlqr-rate", "--arm", "pendubot", "--out", str(out)]) == 0
    con = out / "con_flexarm_tvlqr_rate.py"
    assert {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()} == {
        "con_flexarm_tvlqr_rate.py", "readmes/flexarm_tvlqr_rate.md", "flexarm_tvlqr_rate/design.json",
        "flexarm_tvlqr_rate/plan.csv", "README.md"}
    design = json.loads((out / "flexarm_tvlqr_rate" / "design.json").read_text())
    assert design["controller"] == "tvlqr-rate" and design["arm"] == "pendubot"
    assert designs.load_design(str(out / "flexarm_tvlqr_rate" / "design.json")) == designs.DESIGNS["tvlqr-rate"]
    plan = np.loadtxt(out / "flexarm_tvlqr_rate" / "plan.csv", delimiter=",", skiprows=1)
    assert plan.shape == (5001, 7) and plan[-1, 0] == pytest.approx(10.0)  # a 10 s run, as the suite saves one
    assert np.all(plan[:, 6] == 0) and np.max(np.abs(plan[:, 5])) <= 6.0
    assert (out / "flexarm_tvlqr_rate" / "plan.csv").read_text().startswith("time,pos1,pos2,vel1,vel2,tau1,tau2\n")

    params = types.ModuleType("sim_parameters")
    params.mpar, params.t_final, params.dt = suite_mpar("dp-c1.1"), 10.0, 0.002
    monkeypatch.setitem(sys.modules, "sim_parameters", params)
    spec = importlib.util.spec_from_file_location("con_flexarm_tvlqr_rate", con)
    entry = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(entry)
    assert entry.leaderboard_config["name"] == "flexarm_tvlqr_rate"
    assert entry.leaderboard_config["csv_path"] == "flexarm_tvlqr_rate/sim_swingup.csv"
    assert "," not in entry.leaderboard_config["short_description"]  # the suite's CSV is joined by commas
    assert type(entry.controller).__mro__[1].__module__ == "double_pendulum.controller.abstract_controller"

    # the suite's Simulator.simulate: while t < tf, u = get_control_output(x, t) (both joints), clipped to
    # the torque limits [6, 0], one RK4 step; its CSV, which the leaderboard scores, keeps the first n rows
    pr = PLANTS["dp-c1.1"]
    p, dt, t, x = pr.params.vector(), params.dt, 0.0, np.zeros(4)
    T, X, U = [t], [x.copy()], []
    while t < params.t_final:
        u = np.clip(entry.controller.get_control_output(x.copy(), t), [-6.0, 0.0], [6.0, 0.0])
        plant_step(x, float(u[0]), 0.0, 0.0, p, dt, 1, 1)
        t += dt
        T.append(t), X.append(x.copy()), U.append(u)
    n = len(U)
    T, X, U = np.array(T[:n]), np.array(X[:n]), np.array(U)
    c = performance.criteria(T, X, U, pr.params.l1, pr.params.l2)
    ours = BOARD_ROWS["performance-v2", "tvlqr-rate", "dp-c1.1"][0]
    assert performance.score(c, T[-1]) == pytest.approx(ours, abs=1e-9)


def test_the_champions_design_file_holds_all_its_numbers_and_runs_as_the_champion(tmp_path):
    """The acrobot champion's design.json writes out its hand-over's parts, the NMPC's numbers too (its NMPC is
    known by name in flexarm): read back, it is the champion's design to the last field, and the controller built
    from it hands over to an NMPC of those numbers."""
    out = tmp_path / "entry"
    assert main(["export", "suite", "champion", "--arm", "acrobot", "--out", str(out)]) == 0
    path = out / "flexarm_champion" / "design.json"
    table = json.loads(path.read_text())["design"]
    assert table["kind"] == "HandOverDesign" and table["nmpc"]["Q_T"] == [5e4, 5e4, 5e3, 5e3]
    loaded = designs.load_design(str(path))
    acrobot = designs.CHAMPION.acrobot
    assert loaded == dataclasses.replace(acrobot, nmpc=designs.NMPC_DESIGNS[acrobot.nmpc])
    with pytest.raises(ValueError, match=r"was made for the acrobot, not 'dp-c1.1''s arm: give --preset one of"):
        load_controller(str(path), "dp-c1.1", 5001)
    built = designs.build_design(loaded, "dp-acrobot-c1.1", steps(10.0, 0.002))
    assert built.threshold == 1.2 and built.nmpc.iterations == 2 and built.nmpc.m == 10
    assert np.array_equal(built.nmpc.QT, [5e4, 5e4, 5e3, 5e3])


def test_a_folders_plant_picks_the_preset():
    assert preset_of(suite_mpar("dp-c1.1")) == "dp-c1.1"
    assert preset_of(suite_mpar("dp-acrobot-c1.1")) == "dp-acrobot-c1.1"
    assert preset_of(suite_mpar("dp-acrobot-v3")) == "dp-acrobot-v3"  # friction, damping and motor inertia kept
    with pytest.raises(ValueError, match=r"no flexarm preset is the suite's plant .*cf=\[0.1, 0.0\]"):
        preset_of(suite_mpar("dp-c1.1", cf=[0.1, 0.0]))


@pytest.mark.parametrize("argv, says", [
    (["export", "suite", "nope"], "unknown controller 'nope'"),
    (["export", "suite", "tests/data/user_controllers.py:called"], "unknown controller"),
    (["export", "gym", "champion"], "invalid choice: 'gym'"),
    (["export", "suite", "champion", "--arm", "cartpole"], "invalid choice: 'cartpole'"),
])
def test_a_bad_export_is_one_line_and_writes_nothing(argv, says, tmp_path, capsys):
    out = tmp_path / "entry"
    assert main(argv + ["--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert says in err and "\n" not in err
    assert not out.exists()
