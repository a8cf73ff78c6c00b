"""flexarm: optimal control of an underactuated planar two-link arm (a pendubot).

The package root owns only the public entry points of the model layer (re-exported from
:mod:`flexarm.model` and :mod:`flexarm.errors`) and the choice of numba's cache directory, made on
import before any kernel is compiled (:mod:`flexarm._cache`). Problems and solvers are in
:mod:`flexarm.ocp`, controllers in :mod:`flexarm.control`, closed loops in :mod:`flexarm.sim`,
robustness campaigns in :mod:`flexarm.robustness`, the command line and report in :mod:`flexarm.app`.

The model's names are imported on first use (``flexarm.ArmParams``, ``from flexarm import discretize``),
not by ``import flexarm``: the command line's ``--help`` and its refusals of a bad flag then define
no kernel.
"""
from typing import TYPE_CHECKING

from flexarm._cache import use_versioned_cache

use_versioned_cache()  # before any kernel is defined

from flexarm.errors import ConfigError, ShapeError  # noqa: E402  (after the cache is chosen)

__version__ = "0.1.0"

_LAZY = {"DiscreteModel": "flexarm.model.discretize", "Integrator": "flexarm.model.discretize",
         "discretize": "flexarm.model.discretize", "euler": "flexarm.model.discretize",
         "rk4": "flexarm.model.discretize", "Equilibrium": "flexarm.model.equilibria",
         "equilibrium": "flexarm.model.equilibria", "equilibrium_family": "flexarm.model.equilibria",
         "TwoLinkArm": "flexarm.model.arm", "ArmParams": "flexarm.physics.params"}
"""Public name -> the module it is imported from on first use."""

if TYPE_CHECKING:
    from flexarm.model.arm import TwoLinkArm
    from flexarm.model.discretize import DiscreteModel, Integrator, discretize, euler, rk4
    from flexarm.model.equilibria import Equilibrium, equilibrium, equilibrium_family
    from flexarm.physics.params import ArmParams


def __getattr__(name: str):
    """Import a model name of ``__all__`` on first use (PEP 562) and keep it in the module."""
    if name not in _LAZY:
        raise AttributeError(f"module 'flexarm' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(_LAZY[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "ArmParams", "TwoLinkArm", "DiscreteModel", "Integrator", "euler", "rk4", "discretize",
    "Equilibrium", "equilibrium", "equilibrium_family", "ConfigError", "ShapeError",
]
