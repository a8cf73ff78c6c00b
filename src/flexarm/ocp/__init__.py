"""Optimal control problems and their solvers: reference curves, the problem and its cost, the one
Riccati (LQ) solver, the regularized or exact Newton method with Armijo line search, the continuation
over the horizon, and the Solution it returns."""
from flexarm.ocp.lq import LQSolution, solve_lq
from flexarm.ocp.newton import NewtonOptions, solve_continuation, solve_newton
from flexarm.ocp.problem import OCProblem
from flexarm.ocp.solution import Solution, Status

__all__ = ["LQSolution", "solve_lq", "NewtonOptions", "solve_newton", "solve_continuation", "OCProblem",
           "Solution", "Status"]
