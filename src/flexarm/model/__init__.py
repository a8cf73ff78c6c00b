"""The arm: continuous dynamics with exact derivatives, discretizations and equilibria, on the parameters
and the one physics source of :mod:`flexarm.physics`.

``arm`` (TwoLinkArm: f, M, C, G, F, energy, kinematics), ``discretize`` (Euler, RK4: steps, Jacobians,
Hessians, rollouts) and ``equilibria``; ``ArmParams`` is re-exported from :mod:`flexarm.physics.params`.
"""
from flexarm.model.arm import TwoLinkArm
from flexarm.model.discretize import DiscreteModel, Integrator, discretize, euler, rk4
from flexarm.model.equilibria import Equilibrium, equilibrium, equilibrium_family
from flexarm.physics.params import ArmParams

__all__ = ["ArmParams", "TwoLinkArm", "DiscreteModel", "Integrator", "discretize", "euler", "rk4",
           "Equilibrium", "equilibrium", "equilibrium_family"]
