"""From a config to results: the controller and the true plant a TrackConfig describes and the tracking run,
and the robustness campaign's trackers (a PlanConfig's problem and solution are :mod:`flexarm.ocp.plans`').
The numbers are :mod:`flexarm.app.presets`'."""
from __future__ import annotations

import dataclasses
import functools

import numpy as np

from flexarm.app.presets import CAMPAIGN, OSQP_BOUND_FACTOR, TrackConfig
from flexarm.model.arm import TwoLinkArm
from flexarm.model.discretize import discretize
from flexarm.presets import PLANTS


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
    from flexarm.benchmark.controllers import board_controller
    from flexarm.benchmark.robustness_v2 import steps
    from flexarm.sim.loop import simulate

    pr = PLANTS[cfg.preset]
    controller, reference = board_controller(cfg.controller, cfg.preset, steps(T_FINAL["performance-v2"], pr.dt))
    if cfg.torque_limit is None:
        cfg = dataclasses.replace(cfg, torque_limit=pr.torque_limit)
    model = discretize(TwoLinkArm(pr.params), pr.dt, pr.integrator)  # the preset's, which the controller is built on
    return simulate(controller, np.asarray(cfg.delta, float), true_plant(cfg, model), cfg.goal_tolerance, reference)


def bounded(cfg: TrackConfig, us_ref) -> TrackConfig:
    """A constrained MPC's config with its bound set, when it has none, to ``OSQP_BOUND_FACTOR`` max |u*|."""
    if cfg.controller != "mpc" or cfg.mpc.solver == "riccati" or cfg.mpc.u_max is not None:
        return cfg
    return dataclasses.replace(cfg, mpc=dataclasses.replace(
        cfg.mpc, u_max=float(OSQP_BOUND_FACTOR * np.max(np.abs(us_ref)))))


def campaign_controllers(names, model, xs_ref, us_ref) -> dict:
    """For the robustness campaign: each controller name of :data:`~flexarm.app.presets.CAMPAIGN` ->
    a picklable function that builds it on the nominal ``model`` along (xs_ref, us_ref)."""
    from flexarm.benchmark.controllers import load_controller
    from flexarm.names import is_user_controller

    unknown = sorted(n for n in set(names) - set(CAMPAIGN) if not is_user_controller(n))
    if unknown:
        raise ValueError(f"unknown controller(s) {unknown}; expected some of {list(CAMPAIGN)}")
    preset = next((name for name, pr in PLANTS.items() if pr.params == model.params and pr.dt == model.dt), None)
    out = {}
    for n in names:
        if is_user_controller(n):  # the user's own object, asked along the plan as a harness asks it
            if preset is None:
                raise ValueError(f"controller {n!r}: a user's controller runs on a preset's arm (--preset); this "
                                 "campaign's arm is none of them")
            out[n] = functools.partial(load_controller, n, preset, xs_ref.shape[0])
        else:
            out[n] = functools.partial(build_controller, bounded(CAMPAIGN[n], us_ref), model, xs_ref, us_ref)
    return out


def run_robustness(cfg, model, xs_ref, us_ref, **kwargs) -> dict:
    """The robustness campaign ``cfg`` (a :class:`~flexarm.robustness.RobustnessConfig`) of its named
    controllers around (xs_ref, us_ref); ``kwargs`` go to :func:`~flexarm.robustness.run_campaign`."""
    from flexarm.robustness.campaign import run_campaign

    controllers = campaign_controllers(cfg.controllers, model, xs_ref, us_ref)
    return run_campaign(cfg, model, xs_ref, us_ref, controllers, **kwargs)
