"""flexarm: optimal control of an underactuated planar two-link arm (a pendubot).

The package root owns only the public entry points of the model layer (re-exported from
:mod:`flexarm.model` and :mod:`flexarm.errors`) and the choice of numba's cache directory, made on
import before any kernel is compiled (:mod:`flexarm._cache`). Problems and solvers are in
:mod:`flexarm.ocp`, controllers in :mod:`flexarm.control`, closed loops in :mod:`flexarm.sim`,
robustness campaigns in :mod:`flexarm.robustness`, the command line and report in :mod:`flexarm.app`.
"""
from flexarm._cache import use_versioned_cache

use_versioned_cache()  # before any kernel is defined

from flexarm.model.discretize import DiscreteModel, Integrator, discretize, euler, rk4
from flexarm.model.equilibria import Equilibrium, equilibrium, equilibrium_family
from flexarm.errors import ConfigError, ShapeError
from flexarm.model.arm import TwoLinkArm
from flexarm.model.params import ArmParams

__version__ = "0.1.0"

__all__ = [
    "ArmParams", "TwoLinkArm", "DiscreteModel", "Integrator", "euler", "rk4", "discretize",
    "Equilibrium", "equilibrium", "equilibrium_family", "ConfigError", "ShapeError",
]
