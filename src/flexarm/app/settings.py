"""Each command's settings, as a dataclass: the command line is generated from them
(:mod:`flexarm.app.flags`), one argument per field. A field that sets a field of the command's config
says which (``sets``); the run's own config (PlanConfig, TrackConfig, ...) then holds the numbers, and a
config file or ``--set`` reach the same setting. Each declares which of its settings a run does not read
(``unread``), for :func:`flexarm.app.config.refuse_unread` to refuse.

Only light modules are imported here: ``flexarm --help`` and a refused flag load no kernel.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

from flexarm.app.flags import MISSING, arg
from flexarm.names import Arm, Board, CampaignController, Hessian, Integrator, MPCSolver, Objective, Problem, Space, Terminal

State = tuple[float, float, float, float]
"""θ1, θ2 [rad], θ̇1, θ̇2 [rad/s], as comma-separated numbers."""
CampaignChoice = Literal[get_args(CampaignController) + ("all",)]
PARAMS = "m1, m2, l1, l2, r1, r2, I1, I2, g, f1, f2, cf1, cf2, Ir, gr; actuated: 1 or 2"


@dataclass(frozen=True, kw_only=True)
class _Settings:
    def unread(self, config=None) -> dict[str, str]:
        """Setting -> why the run these settings (and the command's ``config``, once loaded) describe does
        not read it; :func:`flexarm.app.config.refuse_unread` refuses those the user gave."""
        return {}


@dataclass(frozen=True, kw_only=True)
class _Arm(_Settings):
    config: str | None = arg("TOML file with [arm] and this command's table (a config.toml that flexarm wrote "
                             "reproduces its run)", metavar="FILE", path="in")
    param: tuple[str, ...] = arg(f"override one arm parameter ({PARAMS})", (), metavar="NAME=VALUE")


@dataclass(frozen=True, kw_only=True)
class _Files(_Arm):
    set: tuple[str, ...] = arg("override any setting of this command's config", (), metavar="KEY=VALUE")
    out: str = arg("output directory", metavar="DIR", path="out")
    force: bool = arg("replace a directory that already has files (its old contents are removed)", False)


@dataclass(frozen=True, kw_only=True)
class Equilibria(_Arm):
    """the four equilibria near θ1, their stability and controllability"""

    theta1: float = arg("angle of link 1 (rad, or deg with --deg)", 0.0)
    deg: bool = arg("angles in degrees", False)


@dataclass(frozen=True, kw_only=True)
class Simulate(_Files):
    """open-loop simulation under a constant torque"""

    x0: State | None = arg("θ1,θ2,θ̇1,θ̇2 [rad, rad/s]", sets="x0")
    u: float | None = arg("constant torque [N m]", sets="u")
    duration: float | None = arg("seconds", sets="duration")
    dt: float | None = arg("step [s]", sets="dt")
    integrator: Integrator | None = arg("the integrator", sets="integrator")
    out: str = arg("output directory", "sim", metavar="DIR", path="out")


@dataclass(frozen=True, kw_only=True)
class Plan(_Files):
    """optimal trajectory by Newton's method: p1 (transition) or swingup"""

    problem: Problem = arg("the problem", MISSING)
    tol: float | None = arg("stop when Σ‖Δu‖² < tol", sets="newton.tol")
    max_iter: int | None = arg("most Newton directions", sets="newton.max_iter")
    hessian: Hessian | None = arg("the Hessian: regularized (the report's) or exact (DDP's)", sets="newton.hessian")
    dt: float | None = arg("step [s]", sets="dt")
    T: int | None = arg("horizon [samples]", flag="--T", sets="T")
    integrator: Integrator | None = arg("the integrator", sets="integrator")
    preset: str | None = arg("plant preset (see 'flexarm presets'): parameters, step, horizon, limit")
    u_max: float | None = arg("torque bound |u| ≤ U inside the optimizer [N m]", sets="u_max")
    velocity_max: float | None = arg("soft bound |θ̇1|, |θ̇2| ≤ V inside the optimizer [rad/s] (penalty: --set "
                                     "velocity_penalty=…)", sets="velocity_max")
    figures: bool = arg("write the data only, no figures/ (quicker; the iterates and the line searches are then not "
                        "kept either)", True, flag="--no-figures")
    out: str = arg("output directory", "plan", metavar="DIR", path="out")


@dataclass(frozen=True, kw_only=True)
class Track(_Files):
    """track an optimal trajectory by TV-LQR or MPC, or run a board controller, on a (perturbed) plant"""

    controller: str = arg("tvlqr or mpc (tracking the plan), or a board controller of 'flexarm benchmark --list' "
                          "or yours, path/to/file.py:NAME, package.module:NAME or a design file path/to/best.json (its own "
                          "swing-up from rest hanging + "
                          "--delta, 10 s)", MISSING)
    problem: Problem | None = arg("solve this plan first (default swingup; --param and --preset change its arm)",
                                  group="plan", sets="problem")
    solution: str | None = arg("a solution.npz written by 'flexarm plan' (it brings its own arm: no "
                               "--param/--preset)", group="plan", metavar="FILE", path="in")
    delta: State | None = arg("initial perturbation δθ1,δθ2,δθ̇1,δθ̇2", sets="delta")
    solver: MPCSolver | None = arg("MPC solver", sets="mpc.solver")
    horizon: int | None = arg("MPC horizon [samples]", sets="mpc.horizon")
    u_max: float | None = arg("MPC torque bound [N m] (active-set, osqp, cvxpy)", sets="mpc.u_max")
    terminal: Terminal | None = arg("MPC terminal cost (Q_T: the report's)", sets="mpc.terminal")
    relinearize: bool | None = arg("MPC real-time iteration (riccati)", sets="mpc.relinearize")
    mismatch: tuple[str, ...] = arg("true plant parameter differing from the model, e.g. m2=1.8", (),
                                    metavar="NAME=VALUE", sets="mismatch")
    measurement_noise: State | None = arg("measurement noise standard deviations", flag="--noise",
                                          metavar="S1,S2,S3,S4", sets="measurement_noise")
    process_noise: State | None = arg("process noise standard deviations", metavar="S1,S2,S3,S4",
                                      sets="process_noise")
    torque_limit: float | None = arg("plant saturation [N m]", sets="torque_limit")
    delay: int | None = arg("input delay [samples]", sets="delay")
    seed: int | None = arg("seed of the noise", sets="seed")
    preset: str | None = arg("plant preset of the plan when solved here with --problem (a board controller's: "
                             "dp-c1.1 by default)", sets="preset")
    figures: bool = arg("write the data only, no figures/ (quicker)", True, flag="--no-figures")
    param: tuple[str, ...] = arg("override one parameter of the nominal arm that the plan is solved on (not with "
                                 f"--solution; the true plant: --mismatch) ({PARAMS})", (), metavar="NAME=VALUE")
    out: str = arg("output directory", "track", metavar="DIR", path="out")


@dataclass(frozen=True, kw_only=True)
class Plot(_Settings):
    """draw a plan's or a tracking run's figures again from its saved results (nothing is re-run)"""

    dir: str = arg("a directory that 'flexarm plan' or 'flexarm track' wrote (or 'flexarm benchmark' on the "
                   "performance or global board: its run)", MISSING, metavar="DIR", path="in")


@dataclass(frozen=True, kw_only=True)
class Score(_Settings):
    """the pendubot benchmark's performance criteria and score of a trace"""

    trace: str = arg("a trace.npz written by 'flexarm track'", "", metavar="FILE", required=True, path="in")


@dataclass(frozen=True, kw_only=True)
class Presets(_Settings):
    """list the plant presets"""


@dataclass(frozen=True, kw_only=True)
class Robustness(_Files):
    """robustness campaign: mismatch, noise, torque response, delay, perturbations, region"""

    problem: Problem | None = arg("the plan tracked (default swingup)", sets="problem")
    controller: str | None = arg(
        f"one of {', '.join(get_args(CampaignChoice))} (mpc: N = 5 with the TV-LQR terminal cost; mpc-report: the "
        "report's Q_T; mpc-qp: constrained, |u| ≤ 1.2 max|u*| (compiled active-set QP); mpc-osqp: the same MPC by "
        "OSQP, its cross-check (slow); all: every one but mpc-osqp), or yours: path/to/file.py:NAME or "
        "package.module:NAME, called once per sample along the plan, or a design file path/to/best.json (flexarm tune's)")
    criteria: str | None = arg("comma-separated: model,velocity_noise,torque_noise,torque_response,delay,"
                               "perturbations,region", sets="criteria")
    quick: bool = arg("the reduced fixed-seed campaign the tests run", False)
    preset: str | None = arg("plant preset (see 'flexarm presets')", sets="preset")
    scheduler: str | None = arg("run on a Dask distributed cluster", metavar="tcp://HOST:PORT")
    workers: int | None = arg("local worker processes for mpc-osqp (run sample by sample)", low=1)
    out: str = arg("output directory", "robustness", metavar="DIR", path="out")

    def unread(self, config=None) -> dict[str, str]:
        if self.scheduler:
            return {"workers": "not read with --scheduler (its cluster runs the controllers)"}
        if config is None:
            return {}
        from flexarm.app.presets import CAMPAIGN  # the config is loaded: the trackers' modules are too

        if all(n in CAMPAIGN and CAMPAIGN[n].compiled for n in config.controllers):  # a user's is called per sample
            return {"workers": f"not read by {', '.join(config.controllers)}: they run in the batched kernels, on "
                               "every core (--workers sets the local processes of mpc-osqp, run sample by sample)"}
        return {}


@dataclass(frozen=True, kw_only=True)
class Animate(_Settings):
    """the arm executing a tracking run: a window (UP, RESTART) or --save"""

    trace: str | None = arg("a trace.npz written by 'flexarm track' or 'flexarm benchmark'", group="run",
                            metavar="FILE", path="in")
    problem: Problem = arg("plan and track it first", "swingup", group="run")
    controller: str | None = arg("tvlqr (default) or mpc (tracking the plan), or a board controller of 'flexarm "
                                 "benchmark --list' or yours, path/to/file.py:NAME, package.module:NAME or a design file "
                                 "path/to/best.json (its own swing-up)")
    delta: State | None = arg("initial perturbation (default P3's; a board controller's: none)")
    preset: str | None = arg("plant preset")
    param: tuple[str, ...] = arg(f"override one arm parameter ({PARAMS})", (), metavar="NAME=VALUE")
    save: str | None = arg("write a GIF or MP4 instead of opening a window", metavar="FILE")
    force: bool = arg("replace an existing --save file", False)
    fps: int | None = arg("frames per second of the export (default 20)", above=0)
    realtime: float | None = arg("playback speed of the export (default 1; 2: twice as fast)", above=0)

    def unread(self, config=None) -> dict[str, str]:
        out = {}
        if self.trace:
            out.update(dict.fromkeys(("controller", "delta", "preset", "param"),
                                     "not read with --trace, which brings its own run"))
        if not self.save:
            out.update(dict.fromkeys(("fps", "realtime", "force"), "only for a --save export (the window plays in "
                                                                   "real time, and writes nothing)"))
        return out


@dataclass(frozen=True, kw_only=True)
class Benchmark(_Settings):
    """a controller on a RealAIGym board (robustness-v2, performance-v2, global): row.json"""

    board: Board | None = arg("the board", positional=True)
    controller: str = arg("a board controller (--list), or yours: path/to/file.py:NAME or package.module:NAME (an "
                          "object or a factory; flexarm's protocol, the suite's get_control_output(x, t), or reset() "
                          "with tau = c(t, x)), or a design file path/to/best.json (what flexarm tune found)", "tvlqr-baseline")
    preset: str = arg("the benchmark plant (see 'flexarm presets')", "dp-c1.1")
    grid: tuple[int, int, int] | None = arg("robustness-v2's grid (default the suite's 21,10,50; its reduced one: "
                                            "7,3,10)", metavar="N_VAR,REPS,N_PERTURBATIONS")
    seed: int | None = arg("robustness-v2: seed of the noise and of the pulse profiles (default 0); global: the "
                           "suite's numpy seed of the resets (default 333)", low=0, high=2**32 - 1)
    strict: bool = arg("robustness-v2 with the joint-2 pulses applied (flexarm's variant, not the suite's)", False)
    compare: bool = arg("print the published leaderboard rows beside flexarm's", False)
    list: bool = arg("list the board controllers", False)
    out: str = arg("output directory", "benchmark", metavar="DIR", path="out")
    force: bool = arg("replace a directory that already has files", False)

    def unread(self, config=None) -> dict[str, str]:
        if self.list:
            return {name: "not read by --list, which prints the board controllers and runs nothing"
                    for name in ("board", "controller", "preset", "grid", "seed", "strict", "compare", "out", "force")}
        out = {}
        if self.board not in (None, "robustness-v2"):
            out.update(dict.fromkeys(("grid", "strict"), f"robustness-v2's, not read by {self.board}"))
        if self.board == "performance-v2":
            out["seed"] = "not read by performance-v2, which has no random draws"
        return out


@dataclass(frozen=True, kw_only=True)
class Export(_Settings):
    """a board controller as an entry of the double_pendulum suite's leaderboard (con_flexarm_NAME.py, its readme, its numbers and plan)"""

    target: Literal["suite"] = arg("what to export to: suite (the double_pendulum suite's leaderboard)", MISSING,
                                      metavar="TARGET")
    controller: str = arg("the board controller (see 'flexarm benchmark --list')", MISSING)
    arm: Arm = arg("the leaderboard's arm", "pendubot")
    username: str = arg("the leaderboard_config's username", "flexarm")
    out: str = arg("output directory", "suite_entry", metavar="DIR", path="out")
    force: bool = arg("replace a directory that already has files", False)


@dataclass(frozen=True, kw_only=True)
class Tune(_Settings):
    """search a board design's weights, margin and estimator on the boards (optuna)"""

    trials: int = arg("trials of the search (about 3 s each; a first run compiles its kernels for a minute or two "
                      "more)", 60, low=1)
    objective: Objective = arg("robustness or performance (that v2 board's score), balanced (the lower of "
                               "robustness / 0.93 and performance / 0.70), or targets (the lower of (performance - "
                               "0.70) / 0.01 and (robustness - 0.95) / 0.05; on an acrobot 0.67 and 0.80)", "robustness")
    space: Space = arg("the numbers searched: margin (the plan's, the feedback's and the estimator's, from "
                       "tvlqr-margin), rate (those, the plan's torque-rate weight, its final weight's scale, its "
                       "guess's amplitude and any horizon in 2.5-4 s, from tvlqr-rate), or champion (the estimator, "
                       "its delay fixed or identified, and torque weights on tvlqr-rate's plan, handing over to "
                       "nmpc-recover at 0.6 rad; on an acrobot preset the state weights and the filter's correction "
                       "by the angles too, on tvlqr-acrobot-rate's plan, handing over to nmpc-acrobot at 1.2 rad; "
                       "robustness on seeds 3 and 4)",
                       "margin")
    name: str = arg("the name best.json gives the design found", "tuned")
    base: str | None = arg("the TV-LQR design the search starts from (its trial 0, with any --fix numbers; default: "
                           "the space's, above); "
                           "in the rate space a base without a rate weight starts at its least, 100", metavar="DESIGN")
    fix: tuple[str, ...] = arg("hold one of the space's numbers at a value, in trial 0 too (repeatable; the names "
                               "are those of history.csv's parameter columns, e.g. --fix horizon=3 --fix Q_angle=1)",
                               (), metavar="NAME=VALUE")
    finalists: int = arg("score the best N trials (and any tied with the N-th) again on robustness v2's full grid "
                         "(seed 3) and keep the best of "
                         "them (targets: of those at the arm's robustness target there, the one most above both targets); 0: the "
                         "search's best as it is", 0, low=0)
    preset: str = arg("the benchmark plant", "dp-c1.1")
    seed: int = arg("seed of the sampler", 0, low=0)
    scheduler: str | None = arg("a Dask scheduler (tcp://host:port): the trials run on its workers, --batch at a "
                                "time", metavar="ADDRESS")
    batch: int | None = arg("trials proposed and scored together on --scheduler (default 8)", low=1)
    out: str = arg("output directory", "tune", metavar="DIR", path="out")
    force: bool = arg("replace a directory that already has files", False)

    def unread(self, config=None) -> dict[str, str]:
        out = {} if self.scheduler else {"batch": "not read without --scheduler (the trials run one by one)"}
        if self.objective == "performance":
            out["finalists"] = "not read by a performance search (the finalists are scored on robustness v2)"
        return out


@dataclass(frozen=True, kw_only=True)
class All(_Arm):
    """the main job: P1..P5 with every figure and report.html"""

    config: str | None = arg("TOML file with [arm], [plans.p1], [plans.swingup] and [tracking.<run>] tables (a "
                             "config.toml that flexarm wrote reproduces its run)", metavar="FILE", path="in")
    out: str = arg("output directory", "results", metavar="DIR", path="out")
    force: bool = arg("replace a directory that already has files (its old contents are removed)", False)
