"""The arm: its parameters, continuous dynamics with exact derivatives, discretizations and equilibria.

``params`` (ArmParams), ``arm`` (TwoLinkArm: f, M, C, G, F, energy, kinematics), ``_generated`` (the one
physics source, written by tools/generate_derivatives.py), ``discretize`` (Euler, RK4: steps,
Jacobians, Hessians, rollouts) and ``equilibria``.
"""
from flexarm.model.arm import TwoLinkArm
from flexarm.model.discretize import DiscreteModel, Integrator, discretize, euler, rk4
from flexarm.model.equilibria import Equilibrium, equilibrium, equilibrium_family
from flexarm.model.params import ArmParams

__all__ = ["ArmParams", "TwoLinkArm", "DiscreteModel", "Integrator", "discretize", "euler", "rk4",
           "Equilibrium", "equilibrium", "equilibrium_family"]
