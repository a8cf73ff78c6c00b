"""From a config to results: the problem a PlanConfig describes and its solution, the controller and
the true plant a TrackConfig describes and the tracking run. The numbers are :mod:`flexarm.app.presets`'."""
from __future__ import annotations

import dataclasses
import functools

import numpy as np

from flexarm.app.presets import CAMPAIGN, OSQP_BOUND_FACTOR, PLANTS, PROBLEMS, PlanConfig, TrackConfig, with_preset
from flexarm.model.arm import TwoLinkArm
from flexarm.model.discretize import discretize
from flexarm.model.equilibria import equilibrium
from flexarm.model.params import ArmParams
from flexarm.ocp.cost import TrackingCost
from flexarm.ocp.newton import solve_continuation, solve_newton, solve_regularized_then_exact
from flexarm.ocp.problem import OCProblem
from flexarm.ocp.reference import resonant_swing_up, point_to_point, swing_up


def build_problem(cfg: PlanConfig) -> OCProblem:
    """The OCProblem a PlanConfig describes: its discretized arm, reference curve (P1's blend between
    two equilibria or P2's swing-up), tracking cost and bounds.

    Raises
    ------
    ValueError
        If P1's n_before + n_transition exceeds T, or the reference cannot be built from the config.
    """
    arm = TwoLinkArm(cfg.params)
    model = discretize(arm, cfg.dt, cfg.integrator)
    if cfg.problem == "p1":
        start = equilibrium(arm, np.deg2rad(cfg.theta1_start_deg))
        end = equilibrium(arm, np.deg2rad(cfg.theta1_end_deg))
        n_after = cfg.T - cfg.n_before - cfg.n_transition
        if n_after < 0:
            raise ValueError(f"n_before + n_transition = {cfg.n_before + cfg.n_transition} exceeds T = {cfg.T}")
        ref = point_to_point(start, end, cfg.n_before, cfg.n_transition, n_after, cfg.shape)
    elif cfg.params.actuated == 2:
        ref = resonant_swing_up(cfg.params, cfg.dt, cfg.T)
    else:
        ref = swing_up(cfg.params, cfg.dt, cfg.T, cfg.n_rest, cfg.n_range)
    Q = np.diag(cfg.Q)
    Q_T = Q if cfg.Q_T is None else np.diag(cfg.Q_T)
    return OCProblem(model, ref, TrackingCost(Q, np.array([[cfg.R]]), Q_T), name=cfg.problem, u_max=cfg.u_max,
                     velocity_max=cfg.velocity_max, velocity_penalty=cfg.velocity_penalty)


def continuation_horizons(problem: OCProblem, tails) -> list[int]:
    """P2's stages: the horizon cut ``tail`` samples after the transition, then the full T."""
    end = problem.reference.transition[1] + 1
    return [h for h in (end + int(t) for t in tails) if h < problem.T] + [problem.T]


def solve_plan(cfg: PlanConfig, progress=None, figures: bool = False):
    """Solve P1 (Newton from the held first reference sample) or P2 (continuation over the horizon,
    started from the reference's model-consistent curve with a closed-loop rollout), as docs/problems.md says.

    Parameters
    ----------
    cfg : PlanConfig
    progress : called with (stage, iteration, IterationRecord) after each direction, or None
    figures : collect what the plan's figures draw, as ``cfg.newton`` says: each iterate's (xs, us)
        (``keep_iterates``) and the cost sampled along each line search (``armijo_curve_points``, one
        extra rollout a sample: about two thirds of P1's solve time). False (the default): neither is
        collected; the iterates, costs and solution are the same, to the bit.

    Returns
    -------
    (problem, solution)
    """
    problem = build_problem(cfg)
    options = cfg.newton if figures else dataclasses.replace(cfg.newton, keep_iterates=False, armijo_curve_points=0)
    if cfg.problem == "p1":
        cb = None if progress is None else (lambda it, rec: progress(0, it, rec))
        return problem, solve_newton(problem, options, progress=cb)
    ref = problem.reference
    if cfg.params.actuated == 2:
        return problem, solve_regularized_then_exact(problem, options, progress=progress)
    horizons = continuation_horizons(problem, cfg.tails)
    return problem, solve_continuation(problem, horizons, options, guess=(ref.xs_model, ref.us_model),
                                       progress=progress)


def build_controller(cfg: TrackConfig, model, xs_ref, us_ref):
    """The controller a TrackConfig describes, on the nominal model along (xs_ref, us_ref)."""
    from flexarm.control import TVLQR, make_mpc

    if cfg.controller == "tvlqr":
        Q = np.diag(cfg.Q)
        return TVLQR(model, xs_ref, us_ref, Q, cfg.R, Q if cfg.Q_T is None else np.diag(cfg.Q_T))
    return make_mpc(model, xs_ref, us_ref, cfg.mpc)


def true_plant(cfg: TrackConfig, model):
    """The plant of a run: the model's parameters with ``mismatch`` applied, and the noise settings."""
    from flexarm.sim.plant import Plant

    return Plant(params=model.params.with_overrides(list(cfg.mismatch)), dt=model.dt,
                 integrator=cfg.plant_integrator or model.integrator.value, substeps=cfg.substeps,
                 process_noise=cfg.process_noise, measurement_noise=cfg.measurement_noise,
                 torque_limit=cfg.torque_limit, delay=cfg.delay, seed=cfg.seed)


def run_track(cfg: TrackConfig, model, xs_ref, us_ref):
    """Track (xs_ref, us_ref) from xs_ref[0] + delta on the true plant. Returns the Trace."""
    from flexarm.sim.loop import simulate

    controller = build_controller(cfg, model, xs_ref, us_ref)
    return simulate(controller, xs_ref[0] + np.asarray(cfg.delta), true_plant(cfg, model), cfg.goal_tolerance)


def run_board_track(cfg: TrackConfig):
    """The board controller ``cfg.controller`` on ``cfg``'s true plant (with the preset's torque limit
    unless it sets one) from rest hanging + delta, for the performance board's 10 s. Returns the Trace;
    its reference is the controller's plan, then the goal."""
    from flexarm.benchmark.boards import T_FINAL
    from flexarm.benchmark.controllers import board_tracker
    from flexarm.benchmark.robustness_v2 import steps
    from flexarm.sim.loop import simulate

    pr = PLANTS[cfg.preset]
    tracker = board_tracker(cfg.controller, cfg.preset, steps(T_FINAL["performance-v2"], pr.dt))
    if cfg.torque_limit is None:
        cfg = dataclasses.replace(cfg, torque_limit=pr.torque_limit)
    return simulate(tracker, np.asarray(cfg.delta, float), true_plant(cfg, tracker.model), cfg.goal_tolerance)


def nominal_plan(problem: str, preset: str | None = None, params: ArmParams | None = None) -> PlanConfig:
    """The canonical plan ``problem`` moved onto plant ``preset`` (None: the report's arm), on ``params``
    when given: the plan that ``track`` and ``robustness`` solve before tracking it."""
    if problem not in PROBLEMS:
        raise ValueError(f"unknown problem {problem!r}; expected one of {list(PROBLEMS)}")
    cfg = PROBLEMS[problem] if preset is None else with_preset(PROBLEMS[problem], preset)
    return cfg if params is None else dataclasses.replace(cfg, params=params)


def bounded(cfg: TrackConfig, us_ref) -> TrackConfig:
    """A constrained MPC's config with its bound set, when it has none, to ``OSQP_BOUND_FACTOR`` max |u*|."""
    if cfg.controller != "mpc" or cfg.mpc.solver == "riccati" or cfg.mpc.u_max is not None:
        return cfg
    return dataclasses.replace(cfg, mpc=dataclasses.replace(
        cfg.mpc, u_max=float(OSQP_BOUND_FACTOR * np.max(np.abs(us_ref)))))


def campaign_controllers(names, model, xs_ref, us_ref) -> dict:
    """For the robustness campaign: each controller name of :data:`~flexarm.app.presets.CAMPAIGN` ->
    a picklable function that builds it on the nominal ``model`` along (xs_ref, us_ref)."""
    unknown = sorted(set(names) - set(CAMPAIGN))
    if unknown:
        raise ValueError(f"unknown controller(s) {unknown}; expected some of {list(CAMPAIGN)}")
    return {n: functools.partial(build_controller, bounded(CAMPAIGN[n], us_ref), model, xs_ref, us_ref) for n in names}


def run_robustness(cfg, model, xs_ref, us_ref, **kwargs) -> dict:
    """The robustness campaign ``cfg`` (a :class:`~flexarm.robustness.RobustnessConfig`) of its named
    controllers around (xs_ref, us_ref); ``kwargs`` go to :func:`~flexarm.robustness.run_campaign`."""
    from flexarm.robustness.campaign import run_campaign

    controllers = campaign_controllers(cfg.controllers, model, xs_ref, us_ref)
    return run_campaign(cfg, model, xs_ref, us_ref, controllers, **kwargs)
