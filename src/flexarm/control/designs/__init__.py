"""flexarm's board controllers, by name: the designs and their numbers (one table per kind), and
:func:`build`, which builds one for a plant preset. Each speaks the controller protocol of
:mod:`flexarm.control.law`; :func:`flexarm.benchmark.make_controller` hands one to another harness."""
from __future__ import annotations

from flexarm.control.designs.champion import CHAMPION, ChampionDesign, build_champion
from flexarm.control.designs.files import design_table, load_design
from flexarm.control.designs.margin import DESIGNS, MarginDesign, plan
from flexarm.control.designs.margin import build as build_margin
from flexarm.control.designs.nmpc import (HANDOVER_DESIGNS, NMPC_DESIGNS, HandOverDesign, NMPCDesign, build_handover,
                                          build_nmpc)
from flexarm.control.designs.schedule import GOAL, GainScheduleController, goal_reference, schedule
from flexarm.ocp.plans import nominal_plan, solve_plan
from flexarm.presets import PLANTS, TRACKING_WEIGHTS

CONTROLLERS = {
    "tvlqr-baseline": "the plan of `flexarm plan swingup --preset PRESET` (within the preset's torque limit), "
                      "tracked by TV-LQR with P3's weights, then LQR at the top; command clipped to the limit",
    "tvlqr-margin": "a 3 s swing-up planned for the boards (torque, velocity and the distance from the top "
                    "weighed; planned within 3 of the 6 N m), TV-LQR into the LQR at the top "
                    "(flexarm.control.designs)",
    "tvlqr-robust": "the same design with the weights, margin and estimator (velocity filter α = 0.58, 20 ms "
                    "of delay compensated) that a search on the boards chose for robustness",
    "tvlqr-smooth": "the same design as a search chose it for performance v2",
    "tvlqr-rate": "tvlqr-smooth's design with the plan's torque rate weighed (½ W Σ Δu² in its cost), searched "
                  "again for performance v2",
    "tvlqr-acrobot": "the same design as a search on the acrobot's boards chose it for robustness (for "
                     "--preset dp-acrobot-c1.1)",
    "tvlqr-acrobot-rate": "tvlqr-rate's design searched again on the acrobot for performance v2 (for --preset "
                          "dp-acrobot-c1.1)",
    "nmpc-global": "real-time-iteration NMPC (flexarm's Newton step, 0.6 s window of 30 stages, box on the torque) "
                   "towards the nearest upright, warm-started along tvlqr-robust's plan; swings up again after a "
                   "reset. Compiled into the runner",
    "nmpc-recover": "nmpc-global that, after a surprise (a reset, a push), plans a 0.7 s recovery to upright at rest "
                    "over its next 20 samples and tracks it (flexarm.control.recovery), then hands the plan's rest to "
                    "nmpc-global's window; compiled into the runner",
    "nmpc-acrobot": "nmpc-global with a final weight five times heavier, which holds the acrobot's top, and two "
                    "real-time iterations a sample, warm-started along tvlqr-acrobot-rate's plan (for --preset "
                    "dp-acrobot-c1.1)",
    "tvlqr-nmpc": "tvlqr-robust along its plan, handing over to nmpc-global once an angle is 0.6 rad off the plan",
    "champion": "one design per arm for all three boards: on the pendubot tvlqr-rate's plan tracked with the "
                "measurement delay identified online and compensated, handing over to nmpc-recover once an angle is 0.6 rad off the plan; on the "
                "acrobot tvlqr-acrobot-rate's, its delay identified too and its velocities corrected by the measured angles, "
                "handing over to nmpc-acrobot 1.2 rad off it",
}
"""The board controllers (``flexarm benchmark --list``)."""

NAMED = {**DESIGNS, **NMPC_DESIGNS, **HANDOVER_DESIGNS, "champion": CHAMPION}
"""Every design by name, of whichever kind."""
_BUILDERS = {MarginDesign: build_margin, NMPCDesign: build_nmpc, HandOverDesign: build_handover,
             ChampionDesign: build_champion}


def build_design(design, preset: str, n_steps: int):
    """The board controller of ``design`` (a MarginDesign, NMPCDesign, HandOverDesign or ChampionDesign) over
    ``n_steps`` steps."""
    return _BUILDERS[type(design)](design, preset, n_steps)


def build_named(name: str, preset: str, n_steps: int):
    """The board controller of the design ``name`` (see :data:`NAMED`) over ``n_steps`` steps."""
    return build_design(NAMED[name], preset, n_steps)


def build(name: str, preset: str, n_steps: int, plan=None) -> GainScheduleController:
    """The board controller ``name`` on plant ``preset`` over ``n_steps`` control steps. The baseline tracks
    ``plan`` = (problem, solution) of the preset's swing-up, or else that plan solved here on the preset's arm;
    the other designs plan their own."""

    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; expected one of {sorted(CONTROLLERS)} (flexarm benchmark --list)")
    if name in NAMED:
        return build_named(name, preset, n_steps)
    problem, sol = plan if plan is not None else solve_plan(nominal_plan("swingup", preset))
    if not sol.success:
        raise ValueError(f"the swing-up plan on {preset!r} did not converge ({sol.message})")
    Q, R = TRACKING_WEIGHTS  # P3's
    return schedule(problem.model, sol.xs, sol.us, Q, R, n_steps, PLANTS[preset].torque_limit, name, Q_T=Q)


__all__ = ["CHAMPION", "CONTROLLERS", "ChampionDesign", "DESIGNS", "GOAL", "HANDOVER_DESIGNS", "NAMED", "NMPC_DESIGNS", "GainScheduleController",
           "HandOverDesign", "MarginDesign", "NMPCDesign", "build", "build_champion", "build_design", "build_handover", "build_margin", "build_named",
           "build_nmpc", "design_table", "goal_reference", "load_design", "plan", "schedule"]
