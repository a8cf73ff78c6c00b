"""Design by campaign: the free numbers of a :class:`~flexarm.control.designs.MarginDesign` searched on
flexarm's boards, which run in about a second where the suite's harness takes hours.

Each trial plans the design's swing-up, builds its controller and scores it on the tuning board
(robustness v2 on a reduced grid with its own seed, and performance v2); optuna's TPE sampler proposes
the next. What is tuned on the tuning seed is to be reported on other seeds and the full grid
(:func:`holdout`), so that an over-fitted design shows.
"""
from __future__ import annotations

from typing import get_args

import dataclasses
import time
import warnings

import numpy as np

from flexarm.names import Objective, Space
from flexarm.presets import PLANTS
from flexarm.control import designs
from flexarm.benchmark.boards import T_FINAL, board_row
from flexarm.benchmark.robustness_v2 import RobustnessV2, steps

TUNING_GRID = RobustnessV2(n_var=7, repetitions=3, n_perturbations=10, seed=1)
"""The board a search scores on: the suite's reduced grid, seed 1 (the reported rows use seed 0)."""
OBJECTIVES = get_args(Objective)
"""'robustness': robustness v2's overall score; 'performance': performance v2's (robustness is not run);
'balanced': the lower of robustness / 0.93 and performance / 0.70 (an earlier issue's targets), so neither is
given up for the other; 'targets': the lower of (performance − 0.70) / 0.01 and (robustness − 0.95) / 0.05,
how far each is above the champion's target in units of its spread over designs (on the acrobot 0.67 and 0.80:
:data:`TARGETS`)."""
SPACES = get_args(Space)
"""The search spaces (:data:`flexarm.names.Space` says what each holds; :func:`propose` proposes in them)."""
BASES = {"margin": "tvlqr-margin", "rate": "tvlqr-rate", "champion": "tvlqr-rate"}
"""The design a space's search starts from (its trial 0); the champion space's on the acrobot is
:data:`ACROBOT_CHAMPION_BASE` (:func:`base_name`)."""
ACROBOT_CHAMPION_BASE = "tvlqr-acrobot-rate"
"""The champion space's base on the acrobot: the acrobot's plan searched for performance v2."""
TUNING_SEEDS = {"margin": (1,), "rate": (1,), "champion": (3, 4)}
"""The seeds of the reduced grid a space's search scores robustness v2 on (the mean): none of the seeds the
designs are reported on (0 and 2; 1-8 and 333 on the global board) but the margin spaces' 1."""
STARTS = {("champion", 1): ({"alpha": 0.58019, "identify_delay": False, "pred": 10, "R_track": 96.903, "R_top": 60.63},
                           {"alpha": 0.3029, "identify_delay": True, "R_track": 85.33, "R_top": 173.2})}
"""Trials a space's search scores after its base, by (space, actuated joint): the pendubot champion's,
tvlqr-robust's estimator on tvlqr-rate's weights,
and the numbers of the champion with a fixed delay (pred 7) with its delay identified instead."""
MARGIN_HORIZONS = (2.5, 3.0, 4.0)
"""The plan's lengths [s] the margin space chooses among (the rate space: any between the first and the last)."""
RATE_RANGE = (1e2, 1e6)
"""The 'rate' space's torque-rate weights (log-uniform)."""
MAX_DELAY = 25
"""The largest measurement delay [samples] a champion-space design that identifies its delay looks for: 50 ms."""
HANDOVER = {1: {"nmpc": "nmpc-recover", "threshold": 0.6}, 2: {"nmpc": "nmpc-acrobot", "threshold": 1.2}}
"""The champion space's hand-over by the actuated joint: to nmpc-recover once an angle is 0.6 rad off the plan on
the pendubot, to nmpc-acrobot (which holds the acrobot's top) 1.2 rad off it on the acrobot."""


def base_name(space: str, preset: str, base: str | None = None) -> str:
    """The name of the design a search in ``space`` on ``preset`` starts from: ``base`` if given (a TV-LQR design
    of :data:`~flexarm.control.designs.DESIGNS`, else ValueError naming it), else the space's."""
    if base is not None:
        if base not in designs.DESIGNS:
            raise ValueError(f"--base {base!r} is not a TV-LQR design a search can start from; expected one of "
                             f"{sorted(designs.DESIGNS)}")
        horizon = designs.DESIGNS[base].horizon
        if space == "margin" and horizon not in MARGIN_HORIZONS:
            raise ValueError(f"--base {base!r} plans {horizon} s, not one of the margin space's lengths "
                             f"{MARGIN_HORIZONS}: search from it in the rate space (--space rate), whose lengths are any in "
                             f"{MARGIN_HORIZONS[0]}-{MARGIN_HORIZONS[-1]} s")
        return base
    if space == "champion" and PLANTS[preset].params.actuated == 2:
        return ACROBOT_CHAMPION_BASE
    return BASES[space]


def propose(trial, base: designs.MarginDesign, space: str = "margin", name: str | None = None, arm: int = 1):
    """The design a trial proposes: every free number of the plan, the feedback and the estimator; in the
    'rate' space also the plan's torque-rate weight, the scale of its final weight and its guess's amplitude,
    its horizon any length between the margin space's three; in the 'champion' space a hand-over
    (:class:`~flexarm.control.designs.HandOverDesign`, :data:`HANDOVER`'s for the ``arm``, the actuated joint)
    whose TV-LQR is the base's plan with the trial's estimator (a fixed delay, or one identified up to
    :data:`MAX_DELAY`) and torque weights, on the acrobot its state weights (in the margin space's ranges: its
    base's were searched for performance alone) and the estimator's correction by the angles (beta) too. Named
    ``name`` (the base's by default)."""
    name = name or base.name
    if space == "champion":
        identify = trial.suggest_categorical("identify_delay", [False, True])
        if arm == 1:
            feedback = {"alpha": trial.suggest_float("alpha", 0.2, 1.0),
                        "pred": 0 if identify else trial.suggest_int("pred", 0, 12),
                        "R_track": trial.suggest_float("R_track", 30.0, 300.0, log=True),
                        "R_top": trial.suggest_float("R_top", 20.0, 200.0, log=True)}
        else:
            feedback = _feedback_numbers(trial) | {"pred": 0 if identify else trial.suggest_int("pred", 0, 12)}
        tvlqr = dataclasses.replace(base, name=name, max_delay=MAX_DELAY if identify else 0, **feedback)
        return designs.HandOverDesign(name=name, tvlqr=tvlqr, **HANDOVER[arm])
    qa, qv, ta, tv = _state_weights(trial)
    return dataclasses.replace(
        base,
        name=name,
        u_plan=trial.suggest_float("u_plan", 1.5, 5.5),
        R=trial.suggest_float("R", 0.5, 50.0, log=True),
        Q=(trial.suggest_float("Q_angle", 0.1, 10.0, log=True),) * 2
          + (trial.suggest_float("Q_velocity", 0.01, 2.0, log=True),) * 2,
        horizon=(trial.suggest_float("horizon", MARGIN_HORIZONS[0], MARGIN_HORIZONS[-1]) if space == "rate"
                 else trial.suggest_categorical("horizon", list(MARGIN_HORIZONS))),
        Q_track=(qa, qa, qv, qv),
        R_track=trial.suggest_float("R_track", 0.1, 100.0, log=True),
        Q_top=(ta, ta, tv, tv),
        R_top=trial.suggest_float("R_top", 0.1, 100.0, log=True),
        alpha=trial.suggest_float("alpha", 0.05, 1.0),
        pred=trial.suggest_int("pred", 0, 12),
        **(_rate_numbers(trial, base) if space == "rate" else {}))


def _state_weights(trial) -> tuple[float, float, float, float]:
    """The tracking's and the top's state weights on the angles and the velocities (the margin space's, in this
    order: a search's samples depend on it)."""
    return (trial.suggest_float("Q_track_angle", 10.0, 1e5, log=True),
            trial.suggest_float("Q_track_velocity", 1.0, 1e3, log=True),
            trial.suggest_float("Q_top_angle", 10.0, 1e5, log=True),
            trial.suggest_float("Q_top_velocity", 1.0, 1e3, log=True))


def _feedback_numbers(trial) -> dict:
    """The acrobot champion space's tracking weights and velocity filter, in the margin space's ranges, and the
    filter's correction by the measured angles (beta)."""
    qa, qv, ta, tv = _state_weights(trial)
    return {"Q_track": (qa, qa, qv, qv), "R_track": trial.suggest_float("R_track", 0.1, 100.0, log=True),
            "Q_top": (ta, ta, tv, tv), "R_top": trial.suggest_float("R_top", 0.1, 100.0, log=True),
            "alpha": trial.suggest_float("alpha", 0.05, 1.0), "beta": trial.suggest_float("beta", 0.0, 1.0)}


def _rate_numbers(trial, base: designs.MarginDesign) -> dict:
    """The 'rate' space's numbers beyond the margin's (the base's Q_T scaled as a whole)."""
    scale = trial.suggest_float("Q_T_scale", 0.1, 10.0, log=True)
    return {"rate": trial.suggest_float("rate", *RATE_RANGE, log=True),
            "Q_T": tuple(scale * q for q in base.Q_T),
            "guess_amplitude": trial.suggest_float("guess_amplitude", 0.5, 1.5)}


class _Recorder:
    """A stand-in trial for :func:`space_ranges`: records each number a space proposes with its range, and
    proposes the value ``given`` holds for it, else the range's first."""

    def __init__(self, given: dict):
        self.given, self.ranges = given, {}

    def suggest_float(self, name, low, high, **_):
        self.ranges[name] = (float(low), float(high))
        return self.given.get(name, float(low))

    def suggest_int(self, name, low, high, **_):
        self.ranges[name] = (int(low), int(high))
        return self.given.get(name, int(low))

    def suggest_categorical(self, name, choices):
        self.ranges[name] = list(choices)
        return self.given.get(name, choices[0])


def space_ranges(space: str, base: designs.MarginDesign, arm: int = 1, given: dict | None = None) -> dict:
    """The numbers a search in ``space`` from ``base`` proposes when those of ``given`` take its values, each with
    its range: (low, high) of a float or an integer, or a list of choices. A number proposed only for some choices
    of another (the champion space's fixed delay, for a delay not identified) is there if it is for one of the
    choices ``given`` leaves open."""
    given = dict(given or {})
    first = _Recorder(given)
    propose(first, base, space, arm=arm)
    ranges = dict(first.ranges)
    for name, span in first.ranges.items():
        if isinstance(span, list) and name not in given:
            for choice in span:
                ranges |= space_ranges(space, base, arm, given | {name: choice})
    return ranges


def parse_fixed(assignments: dict[str, str], space: str, base: designs.MarginDesign, arm: int = 1) -> dict:
    """``{NAME: VALUE}`` as text (``flexarm tune --fix``) as the numbers a search holds fixed, each of the space's
    kind and in its range, and each one the space proposes with the others fixed; ValueError naming the value and
    what it takes otherwise."""
    ranges, fixed = space_ranges(space, base, arm), {}
    for name, text in assignments.items():
        if name not in ranges:
            raise ValueError(f"--fix {name}: not a number of the {space} space; expected one of {sorted(ranges)}")
        span = ranges[name]
        if isinstance(span, list):
            value = next((c for c in span if str(c).lower() == text.lower()
                          or (not isinstance(c, bool) and _number(text) == c)), None)
            if value is None:
                raise ValueError(f"--fix {name}={text}: the {space} space takes one of {span}")
        else:
            value = _number(text)
            if value is None or (isinstance(span[0], int) and value != int(value)):
                raise ValueError(f"--fix {name}={text}: expected {'a whole' if isinstance(span[0], int) else 'a'} "
                                 "number")
            value = type(span[0])(value) + 0  # + 0: -0 is 0
            if not span[0] <= value <= span[1]:
                raise ValueError(f"--fix {name}={text}: outside the {space} space's range {span[0]}-{span[1]}")
        fixed[name] = value
    for name in unproposed(fixed, space, base, arm)[:1]:
        others = ", ".join(f"{k}={v}" for k, v in fixed.items() if k != name)
        raise ValueError(f"--fix {name}: not proposed with {others} (the design does not read it)")
    return fixed


def unproposed(fixed: dict, space: str, base: designs.MarginDesign, arm: int = 1) -> list[str]:
    """The names of ``fixed`` the space does not propose while all of ``fixed`` take their values (a design built
    from such a search would not read them), sorted."""
    return sorted(set(fixed) - set(space_ranges(space, base, arm, fixed)))


def _number(text: str) -> float | None:
    if "_" in text:  # float() reads 1_0 as 10
        return None
    try:
        value = float(text)
    except ValueError:
        return None
    return value if np.isfinite(value) else None


def base_params(base: designs.MarginDesign, space: str, arm: int = 1) -> dict:
    """The trial parameters that :func:`propose` turns into ``base`` (a search's trial 0)."""
    top, r_top = base.Q_top or base.Q_track, base.R_track if base.R_top is None else base.R_top
    if space == "champion":
        delay = {"identify_delay": True} if base.max_delay > 0 else {"identify_delay": False, "pred": base.pred}
        weights = {} if arm == 1 else {"Q_track_angle": base.Q_track[0], "Q_track_velocity": base.Q_track[2],
                                       "Q_top_angle": top[0], "Q_top_velocity": top[2], "beta": base.beta}
        return {"alpha": base.alpha, **delay, "R_track": base.R_track, "R_top": r_top, **weights}
    params = {"Q_track_angle": base.Q_track[0], "Q_track_velocity": base.Q_track[2], "u_plan": base.u_plan,
              "R": base.R, "Q_velocity": base.Q[2], "R_track": base.R_track, "alpha": base.alpha, "pred": base.pred,
              "Q_top_angle": top[0], "Q_top_velocity": top[2], "R_top": r_top, "Q_angle": base.Q[0],
              "horizon": base.horizon}
    if space == "rate":  # a base without a rate weight starts at the space's least
        params.update(Q_T_scale=1.0, rate=max(base.rate, RATE_RANGE[0]), guess_amplitude=base.guess_amplitude)
    return params


def tuning_boards(space: str) -> tuple[RobustnessV2, ...]:
    """The reduced grids, one per seed of :data:`TUNING_SEEDS`, a space's search scores robustness v2 on."""
    return tuple(dataclasses.replace(TUNING_GRID, seed=s) for s in TUNING_SEEDS[space])


def evaluate(design, preset: str, boards: tuple[RobustnessV2, ...] = (TUNING_GRID,)) -> dict:
    """The design's (a margin or a hand-over design) robustness v2 score, the mean over ``boards`` (none: not
    run, nan), and its performance v2 score (a plan that does not converge scores 0 on both)."""
    try:
        ctrl = designs.build_design(design, preset, steps(T_FINAL["robustness-v2"], PLANTS[preset].dt))
    except ValueError as exc:
        return {"robustness": 0.0, "performance": 0.0, "error": str(exc)}
    perf, _ = board_row("performance-v2", ctrl, preset)
    if not boards:
        return {"robustness": float("nan"), "performance": perf["score"]}
    rows = [board_row("robustness-v2", ctrl, preset, board)[0] for board in boards]
    return {"robustness": float(np.mean([r["score"] for r in rows])), "performance": perf["score"],
            **{f"r_{k}": float(np.mean([r["criteria"][k] for r in rows])) for k in rows[0]["criteria"]}}


def objective_value(scores: dict, objective: str, arm: int = 1) -> float:
    if objective in ("robustness", "performance"):
        return scores[objective]
    if objective == "targets":
        return min((scores["performance"] - TARGETS[arm]["performance"]) / 0.01,
                   (scores["robustness"] - TARGETS[arm]["robustness"]) / 0.05)
    return min(scores["robustness"] / 0.93, scores["performance"] / 0.70)


def _timed_evaluate(job) -> tuple[dict, float]:
    """evaluate(*job) and its wall time [s]: a plain function, so that a Dask worker can run it."""
    t0 = time.perf_counter()
    return evaluate(*job), time.perf_counter() - t0


TARGETS = {1: {"performance": 0.70, "robustness": 0.95}, 2: {"performance": 0.67, "robustness": 0.80}}
"""The champion's targets on performance v2 and robustness v2 (the 'targets' objective's), by the actuated joint."""


def target_margin(performance: float, robustness: float, arm: int = 1) -> float:
    """How far a design is above both targets, summed in the 'targets' objective's units: the finalists' choice
    once the robustness target is met on the full grid (their performances often differ in the sixth digit only,
    where the full grid's robustness does not)."""
    goal = TARGETS[arm]
    return (performance - goal["performance"]) / 0.01 + (robustness - goal["robustness"]) / 0.05


FINAL_SEED = 3
"""The seed of the full grid a search's finalists are scored on (a design seed: not one the rows are reported on)."""


def search(trials: int, objective: str = "robustness", preset: str = "dp-c1.1", seed: int = 0,
           base: designs.MarginDesign | None = None, progress=None, scheduler=None,
           batch: int = 8, space: str = "margin", name: str = "tuned",
           finalists: int = 0, fixed: dict | None = None) -> tuple[designs.MarginDesign, list[dict]]:
    """Run ``trials`` trials of TPE over ``space`` (:data:`SPACES`) from ``base`` (the space's
    :func:`base_name` design by default, which trial 0 scores); returns the best design, named ``name``, and the
    history, one dict per trial (its parameters, scores, value, time).

    With a Dask ``scheduler`` ('tcp://host:port' or a Client) the trials run on its workers ``batch``
    at a time: TPE proposes a batch, the workers score it, the scores return in order (so a search is
    reproducible for a given batch, though not the same as one trial at a time). Without one, trials run
    here one after another (each board run already uses every core).

    ``fixed`` ({name: value}, :func:`parse_fixed`'s): numbers of the space held at those values, in trial 0 too
    (optuna's PartialFixedSampler); TPE proposes the others as it would in the space without them (the same
    proposals, to the bit, as a space that never had them: tvlqr-robust's, before the margin space proposed the
    plan's angle weight and length).

    ``finalists`` > 0: the best that many trials by the objective (and those tied with the last of them:
    :func:`finalist_trials`) are scored again with robustness v2 on the full
    grid, seed :data:`FINAL_SEED` (their history rows get ``final_robustness`` and ``final_value``), and the best
    of them by the objective with that score is kept, as the margin designs were chosen by hand before; for the
    'targets' objective, of those that meet the robustness target there the one most above both targets
    (:func:`target_margin`, the champion's choice). The trial kept is marked ``chosen`` in the history."""
    import optuna

    if objective not in OBJECTIVES:
        raise ValueError(f"unknown objective {objective!r}; expected one of {list(OBJECTIVES)}")
    if space not in SPACES:
        raise ValueError(f"unknown search space {space!r}; expected one of {list(SPACES)}")
    if not name.strip():
        raise ValueError("the name of the design found is empty")
    if int(finalists) != finalists or finalists < 0:
        raise ValueError(f"finalists must be an integer >= 0, got {finalists!r}")
    arm = PLANTS[preset].params.actuated
    base = base or designs.DESIGNS[base_name(space, preset)]
    fixed = dict(fixed or {})
    unread = unproposed(fixed, space, base, arm)
    if unread:
        raise ValueError(f"fixed {unread}: not numbers the {space} space proposes with the others fixed")
    # errors only: a trial's own failures are scored (a plan that does not converge scores 0), and optuna's warning
    # of a trial stopped by an interrupt would print its traceback before flexarm's one line
    optuna.logging.set_verbosity(optuna.logging.ERROR)
    sampler = optuna.samplers.TPESampler(seed=seed)
    if fixed:
        with warnings.catch_warnings():  # "experimental" since optuna 2.4
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            sampler = optuna.samplers.PartialFixedSampler(fixed, sampler)
    study = optuna.create_study(direction="maximize", sampler=sampler)
    study.enqueue_trial(base_params(base, space, arm) | fixed)
    for start in STARTS.get((space, arm), ()):
        study.enqueue_trial(start | fixed)
    history = []
    board = () if objective == "performance" else tuning_boards(space)

    def record(trial, scores, seconds):
        value = objective_value(scores, objective, arm)
        history.append({"trial": trial.number, **trial.params, **scores, "value": value, "seconds": seconds})
        if progress is not None:
            progress(history[-1])
        return value

    if scheduler is None:
        study.optimize(lambda trial: record(trial, *_timed_evaluate((propose(trial, base, space, arm=arm), preset, board))),
                       n_trials=trials)
    else:
        from flexarm.robustness.campaign import Executor

        if int(batch) != batch or batch < 1:
            raise ValueError(f"batch must be a positive integer, got {batch!r}")
        exe = Executor(scheduler, None)
        try:
            while len(history) < trials:
                asked = [study.ask() for _ in range(min(batch, trials - len(history)))]
                jobs = [(propose(t, base, space, arm=arm), preset, board) for t in asked]
                for trial, (scores, seconds) in zip(asked, exe.map(_timed_evaluate, jobs, threaded=False)):
                    study.tell(trial, record(trial, scores, seconds))
        finally:
            exe.close()
    params = {t.number: t.params for t in study.trials}
    chosen = max(history, key=lambda h: h["value"])
    if finalists > 0 and objective != "performance":
        full = (RobustnessV2(seed=FINAL_SEED),)
        for h in finalist_trials(history, finalists):
            scores = evaluate(propose(optuna.trial.FixedTrial(params[h["trial"]]), base, space, arm=arm), preset, full)
            h.update(final_robustness=scores["robustness"], final_value=objective_value(scores, objective, arm))
            if progress is not None:
                progress(h)
        final = [h for h in history if "final_value" in h]
        chosen = max(final, key=lambda h: h["final_value"], default=chosen)  # none: every trial failed
        meet = [h for h in final if h["final_robustness"] >= TARGETS[arm]["robustness"]]
        if objective == "targets" and meet:  # the robustness target is met on the full grid: the most margin
            chosen = max(meet, key=lambda h: target_margin(h["performance"], h["final_robustness"], arm))
    chosen["chosen"] = True
    best = propose(optuna.trial.FixedTrial(params[chosen["trial"]]), base, space, name=name, arm=arm)
    return best, history


def finalist_trials(history: list[dict], n: int) -> list[dict]:
    """The best ``n`` trials by their value, and every other trial of the same value as the n-th (to
    :data:`TIE`): the reduced grid's scores are whole numbers of its runs, so trials often tie, and which of equal
    trials to leave out would be the sort's choice, not the search's (tvlqr-robust is its recorded search's trial
    114, tied with six others at the cut of eight). A trial whose design could not be built (its plan did not
    converge) is none: it would score 0 again."""
    ranked = sorted((h for h in history if "error" not in h), key=lambda h: -h["value"])
    if n <= 0:
        return []
    if len(ranked) <= n:
        return ranked
    return [h for h in ranked if h["value"] >= ranked[n - 1]["value"] - TIE]


TIE = 1e-9
"""Values this close are the same score: one fraction of runs, summed over the criteria in another order, can
differ in its last bits (0.7857142857142856 and ...57 in tvlqr-acrobot's search)."""


HOLDOUT_SEEDS = (0, 2)
"""The seeds a search's best is reported on (0: the board's default), neither the tuning seed."""


def holdout(design, preset: str = "dp-c1.1", seeds=HOLDOUT_SEEDS) -> list[dict]:
    """The design's full-grid robustness v2 rows on ``seeds`` (none of them a tuning seed)."""
    ctrl = designs.build_design(design, preset, steps(T_FINAL["robustness-v2"], PLANTS[preset].dt))
    return [board_row("robustness-v2", ctrl, preset, RobustnessV2(seed=s))[0] for s in seeds]


def best_so_far(history: list[dict]) -> np.ndarray:
    """The running maximum of the trials' objective values."""
    return np.maximum.accumulate([h["value"] for h in history])
