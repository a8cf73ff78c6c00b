"""flexarm's board controllers as another harness runs them: :func:`make_controller` builds one (of
:data:`flexarm.control.designs.CONTROLLERS`) callable as the suite's controllers are called,
``c.reset(); tau = c(t, x)`` with x = [q1, q2, q̇1, q̇2] (q1 from hanging down, q2 relative to link 1) and
tau the torque on the actuated joint [N m]; :func:`board_controller` builds one with the reference a
run of it is judged against.
"""
from __future__ import annotations


from flexarm.benchmark.robustness_v2 import steps
from flexarm.control.designs import build, goal_reference
from flexarm.presets import PLANTS


def board_controller(name: str, preset: str, n_steps: int):
    """The board controller ``name`` on plant ``preset`` over ``n_steps`` steps, with the reference a run of it
    is judged against: its own (its plan, then the goal) or, for one called per sample, the goal."""
    c = build(name, preset, n_steps)
    reference = c.reference()
    return c, goal_reference(n_steps) if reference is None else reference


def make_controller(name: str, preset: str = "dp-c1.1", t_final: float = 10.0):
    """The board controller ``name`` for plant ``preset``, callable as ``tau = c(t, x)`` by any harness."""

    if preset not in PLANTS:
        raise ValueError(f"unknown preset {preset!r}; expected one of {sorted(PLANTS)}")

    # one step more than a board's run: a harness may ask for the torque at t_final itself
    return build(name, preset, steps(t_final, PLANTS[preset].dt) + 1)
