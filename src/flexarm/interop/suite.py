"""flexarm's board controllers as entries of the double_pendulum suite's leaderboard.

The suite's leaderboard folders (``leaderboard/{pendubot,acrobot}/{simulation_v2,robustness_v2,
simulation_v3}``) import every ``con_<name>.py`` beside them and read two names from it: ``controller``,
an initialized subclass of the suite's ``controller/abstract_controller.py:AbstractController`` (``u =
get_control_output(x, t)``, both joints' torques), and ``leaderboard_config`` (``csv_path``, ``name``,
``simple_name``, ``short_description``, ``readme_path``, ``username``); ``readmes/<name>.md`` is copied
beside the run's data. :func:`export_suite` writes such an entry for a flexarm design;
:func:`suite_controller` is what its ``con_`` file calls: the design built through flexarm for the plant
the folder's ``sim_parameters.py`` describes (:func:`preset_of`) and for its run's length.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from flexarm.benchmark.controllers import make_controller
from flexarm.benchmark.robustness_v2 import steps
from flexarm.control.designs import CONTROLLERS, NAMED, ChampionDesign, design_table
from flexarm.control.designs.nmpc import HandOver
from flexarm.presets import BENCHMARK_PLANTS, PLANTS, TRACKING_WEIGHTS

BOARD_PLANTS = {"pendubot": "dp-c1.1", "acrobot": "dp-acrobot-c1.1"}
"""Each arm's plant of the suite's performance and robustness boards."""
FOLDERS = ("simulation_v2", "robustness_v2", "simulation_v3")
"""The leaderboard folders an entry goes in: performance v2, robustness v2, the global board."""


def preset_of(mpar) -> str:
    """The flexarm benchmark preset that is the suite's plant ``mpar`` (its ``model_parameters``: masses,
    lengths, centres of mass, inertias about the joints, damping, Coulomb friction, motor inertia, gear
    ratio, gravity; the actuated joint is the one with a torque limit).

    Raises
    ------
    ValueError
        If no preset is that plant (naming its numbers).
    """
    actuated = int(np.argmax(mpar.tl)) + 1
    theirs = np.array([*mpar.m, *mpar.l, *mpar.r, *mpar.I, *mpar.b, *mpar.cf, mpar.Ir, mpar.gr, mpar.g], float)
    for name in BENCHMARK_PLANTS:
        p = PLANTS[name].params
        J1, J2 = p.joint_inertias()
        ours = np.array([p.m1, p.m2, p.l1, p.l2, p.r1, p.r2, J1, J2, p.f1, p.f2, p.cf1, p.cf2, p.Ir, p.gr, p.g])
        if p.actuated == actuated and np.allclose(ours, theirs, rtol=1e-12, atol=1e-15):
            return name
    raise ValueError(f"no flexarm preset is the suite's plant m={mpar.m}, l={mpar.l}, r={mpar.r}, I={mpar.I}, "
                     f"b={mpar.b}, cf={mpar.cf}, Ir={mpar.Ir}, gr={mpar.gr}, g={mpar.g}, torque on joint {actuated}")


def suite_controller(base: type, name: str, preset: str, t_final: float = 10.0):
    """flexarm's board controller ``name`` for ``preset`` as an instance of the suite's controller class
    ``base`` (its ``AbstractController``, passed in: flexarm does not import the suite): ``init()`` and
    ``reset()`` reset it, ``get_control_output_(x, t)`` returns its torque on the actuated joint and 0 on the
    other. It is built for runs of ``t_final`` seconds (the folder's ``sim_parameters.t_final``)."""
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; expected one of {sorted(CONTROLLERS)}")
    flexarm_controller = make_controller(name, preset=preset, t_final=t_final)
    joint = PLANTS[preset].params.actuated - 1

    class FlexarmController(base):
        """flexarm's design, in the suite's convention."""

        def __init__(self):
            super().__init__()
            self.flexarm = flexarm_controller

        def init_(self):
            self.flexarm.reset()

        def reset_(self):
            self.flexarm.reset()

        def get_control_output_(self, x, t=None):
            u = np.zeros(2)
            u[joint] = self.flexarm(float(t), np.asarray(x, float))
            return u

    FlexarmController.__name__ = FlexarmController.__qualname__ = f"Flexarm_{slug(name)}"
    return FlexarmController()


def slug(name: str) -> str:
    """The design's name as the suite's file names take it: ``tvlqr-rate`` -> ``tvlqr_rate``."""
    return name.replace("-", "_")


def _numbers(name: str, preset: str) -> dict:
    """design.json's table of the design ``name`` for the arm of ``preset``: a design file's (the champion: its
    arm's hand-over, its TV-LQR's and NMPC's numbers written out; the NMPC's ``start``, a design's name, is not read
    in a hand-over, whose TV-LQR starts it), which ``--controller design.json`` runs; the baseline, which is no
    design: P3's tracking weights."""
    if name in NAMED:
        design = NAMED[name]
        design = design.for_preset(preset) if isinstance(design, ChampionDesign) else design
        return {"design": design_table(design, numbers=True)}
    Q, R = TRACKING_WEIGHTS
    return {"numbers": {"Q_diagonal": list(Q), "R": R}}


CON_FILE = '''"""flexarm's `{name}` as an entry of the double_pendulum suite's {arm} leaderboard.

Written by `flexarm export suite {name} --arm {arm}` (flexarm {version}). It goes in
leaderboard/{arm}/simulation_v2, robustness_v2 or simulation_v3 beside that folder's sim_parameters.py:
the design is built through flexarm (installed beside the suite: `pip install .` in flexarm's source tree)
for the plant and the run's length that file gives.
"""
from double_pendulum.controller.abstract_controller import AbstractController
from sim_parameters import mpar, t_final

from flexarm.interop.suite import preset_of, suite_controller

name = "flexarm_{slug}"
leaderboard_config = {{
    "csv_path": name + "/sim_swingup.csv",
    "name": name,
    "simple_name": "flexarm {name}",
    "short_description": {description},
    "readme_path": f"readmes/{{name}}.md",
    "username": {username},
}}

controller = suite_controller(AbstractController, "{name}", preset=preset_of(mpar), t_final=t_final)
controller.init()
'''

ENTRY_README = """# flexarm {name}

{description}

Built by flexarm {version} (`flexarm export suite {name} --arm {arm}`):
the controller is flexarm's design `{name}`, built for the plant of the leaderboard folder it runs in.
Its numbers are in `flexarm_{slug}/design.json`{plan_line}.
"""

PR_README = """# flexarm `{name}` for the {arm} leaderboard

What this directory holds, for a pull request to the double_pendulum suite:

| file | where it goes in the suite |
|---|---|
| `con_flexarm_{slug}.py` | `leaderboard/{arm}/<folder>/` for each folder of {folders} |
| `readmes/flexarm_{slug}.md` | `leaderboard/{arm}/<folder>/readmes/` beside it |
| `flexarm_{slug}/design.json`{plan_row} | the design's numbers{plan_what}: for the reviewers (the entry builds the design by its name){runs_file} |

The entry needs flexarm installed beside the suite (`pip install .` in flexarm's source tree). To score it with the suite's own
code: in `leaderboard/{arm}/simulation_v2` (performance v2) and `simulation_v3` (the global board),
`python calculate_leaderboard_score.py con_flexarm_{slug}.py` simulates the entry and scores it; in
`robustness_v2`, `python benchmark_controller.py con_flexarm_{slug}.py` runs its sweeps, then
`python create_leaderboard.py` scores every entry there. flexarm's own rows for it:
`flexarm benchmark performance-v2 --controller {name} --preset {preset}` (and `robustness-v2`, `global`).
"""


def export_suite(name: str, arm: str, out: Path, username: str = "flexarm") -> list[Path]:
    """Write the suite's leaderboard entry of the design ``name`` for ``arm`` into the directory ``out``:
    ``con_flexarm_<slug>.py``, ``readmes/flexarm_<slug>.md``, ``flexarm_<slug>/design.json`` (the design's
    numbers) and, for a design that tracks a plan, ``flexarm_<slug>/plan.csv`` (the plan on the arm's plant in
    the suite's trajectory CSV format: time, pos1, pos2, vel1, vel2, tau1, tau2), and a README.md for the pull
    request. Returns the files written."""
    from flexarm import __version__

    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; expected one of {sorted(CONTROLLERS)}")
    if arm not in BOARD_PLANTS:
        raise ValueError(f"arm must be one of {list(BOARD_PLANTS)}, got {arm!r}")
    preset, s = BOARD_PLANTS[arm], slug(name)
    description = " ".join(CONTROLLERS[name].replace("`", "").split())
    out = Path(out)
    data = out / f"flexarm_{s}"
    (out / "readmes").mkdir(parents=True, exist_ok=True)
    data.mkdir(parents=True, exist_ok=True)
    written = []

    def write(path: Path, text: str):
        path.write_text(text)
        written.append(path)

    # the suite writes its leaderboard CSV by joining the fields with commas: a short description has none
    short = re.split(r"[,;:(]", description)[0].strip()
    write(out / f"con_flexarm_{s}.py", CON_FILE.format(name=name, arm=arm, version=__version__, slug=s,
                                                      description=json.dumps(short),
                                                      username=json.dumps(username)))
    write(data / "design.json", json.dumps({"controller": name, "arm": arm, "flexarm": __version__,
                                            **_numbers(name, preset)}, indent=2) + "\n")
    controller = make_controller(name, preset=preset)
    reference = controller.reference()
    if reference is None and isinstance(controller, HandOver):  # the plan its tracker follows until it hands over
        reference = controller.tvlqr.reference()
    if reference is not None:
        pr = PLANTS[preset]
        n = steps(10.0, pr.dt) + 1  # a 10 s run's samples
        xs, us = reference[0][:n], reference[1][:n]
        taus = np.zeros((len(us), 2))
        taus[:, pr.params.actuated - 1] = us[:, 0]
        table = np.column_stack([np.arange(len(xs)) * pr.dt, xs, taus])
        path = data / "plan.csv"
        # the suite's utils/csv_trajectory.py: a header line without a comment mark, read back by pandas
        np.savetxt(path, table, delimiter=",", header="time,pos1,pos2,vel1,vel2,tau1,tau2", comments="")
        written.append(path)
    plan = reference is not None
    write(out / "readmes" / f"flexarm_{s}.md", ENTRY_README.format(
        name=name, description=description, version=__version__, arm=arm, slug=s,
        plan_line=" and the plan it tracks on the nominal plant in `flexarm_{}/plan.csv`".format(s) if plan else ""))
    write(out / "README.md", PR_README.format(
        name=name, arm=arm, slug=s, folders=", ".join(FOLDERS), preset=preset,
        plan_row=f", `flexarm_{s}/plan.csv`" if plan else "", plan_what=" and its plan" if plan else "",
        runs_file=f"; `flexarm benchmark BOARD --controller flexarm_{s}/design.json --preset {preset}` runs the numbers "
                  "as they are written" if name in NAMED else ""))
    return written


__all__ = ["BOARD_PLANTS", "FOLDERS", "export_suite", "preset_of", "slug", "suite_controller"]
