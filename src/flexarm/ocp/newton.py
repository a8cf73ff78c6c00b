"""Regularized (and exact-Hessian) Newton's method for optimal control, closed-loop update (report §2.3).

Notes
-----
At a feasible iterate (x^k, u^k) the direction solves the LQ problem of ``lq.py`` on the linearization
A_t, B_t with the cost gradients q_t = Q(x_t − x̄_t), r_t = R(u_t − ū_t) and, as Hessian, the cost's own
(Q_t, R_t, Q_T): the *regularized* Newton of the report. The *exact* variant adds the dynamics'
second derivatives as DDP does, inside the Riccati sweep: stage t's Hessian gets Σ_i p_{t+1,i} ∇²F_i,
weighted by the value function's gradient p_{t+1} of the stage after (``lq.py``), not by the open-loop
co-state, which round-off blows up along P2's unstable tail (‖λ_8000‖ ≈ 4e16 against ‖p_8000‖ ≈ 1e7 at
its optimum). Stage Hessians are left as they are, indefinite or not; where some Q_uu,t is not positive
the sweep is restarted with a Levenberg–Marquardt damping μ added to every R_t (raised until the sweep
succeeds, lowered after each accepted step; Tassa, Erez & Todorov 2012), which makes the step
−(H + μI)⁻¹∇J, H the LQ model's Hessian in the inputs. The μ of each direction is in
``Solution.info['mu']``. The update is the closed-loop one,

    u⁺_t = u_t + γ σ_t + K_t (x⁺_t − x_t),   x⁺_{t+1} = F(x⁺_t, u⁺_t),   x⁺_0 = x_0,

with γ from Armijo on the true cost. The Armijo slope ∇J·Δu is computed as
Σ q_tᵀΔx_t + r_tᵀΔu_t + q_Tᵀ Δx_T from the LQ solution's own (stable, closed-loop) Δx, Δu: never from
the co-state, which round-off amplifies along an unstable tail (docs/problems.md, P2). Iteration stops when
Σ_t ‖Δu_t‖² < tol with μ = 0 (a damped step is short, not zero).

With a torque bound (``OCProblem.u_max``) the LQ step boxes its feed-forward so that u + σ stays within
the bound and zeroes the feedback of clamped stages (control-limited DDP, Tassa et al. 2014), and the
update clips u⁺ to the bound: every iterate, and so the solution, respects it exactly.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field, replace
from typing import Callable, Literal, Sequence, get_args

import numpy as np

from flexarm.names import Hessian
from flexarm import _kernels as _k
from flexarm._kernels.riccati import jacobian_width, newton_backward, newton_forward
from flexarm._kernels.trajectories import closed_loop_cost
from flexarm.ocp.linesearch import ArmijoOptions, armijo
from flexarm.ocp.lq import LQSolution, NotConvexError, solve_lq
from flexarm.ocp.problem import OCProblem
from flexarm.ocp.solution import IterationRecord, Solution, Status

Progress = Callable[[int, IterationRecord], None]


@dataclass(frozen=True)
class NewtonOptions:
    """The settings of :func:`solve_newton` (and of each stage of :func:`solve_continuation`).

    Raises
    ------
    ValueError
        If tol ≤ 0, max_iter is not a positive integer, hessian or initial_rollout is unknown, or
        fixed_step ≤ 0.
    """

    tol: float = 1e-5
    """Stop when Σ_t ‖Δu_t‖² of an undamped step falls below this."""
    max_iter: int = 100
    """Most directions computed before giving up with status max_iterations."""
    hessian: Hessian = "regularized"
    """'regularized': the cost Hessian only (the report's); 'exact': plus the dynamics' curvature, DDP's."""
    fixed_step: float | None = None
    """A constant step γ instead of Armijo."""
    armijo: ArmijoOptions = field(default_factory=ArmijoOptions)
    """The line search's γ0, β, c and trial cap."""
    initial_rollout: Literal["open_loop", "closed_loop"] = "open_loop"
    """How the guess becomes a feasible trajectory: roll its inputs out open loop, or track it with the
    LQ gains of its own linearization (u = ū + K (x − x̄)), for guesses along unstable motions."""
    keep_iterates: bool = True
    """Keep each iterate's (xs, us) in the history, for the 'trajectories along iterations' figures."""
    armijo_curve_points: int = 0
    """If > 0, also sample the cost on this many steps in [0, γ0] each iteration, for the Armijo figures."""

    def __post_init__(self):
        if not 0 < self.tol < np.inf:
            raise ValueError(f"NewtonOptions.tol must be a finite number > 0, got {self.tol!r}")
        if int(self.max_iter) != self.max_iter or self.max_iter < 1:
            raise ValueError(f"NewtonOptions.max_iter must be a positive integer, got {self.max_iter!r}")
        if self.hessian not in get_args(Hessian):
            raise ValueError(f"NewtonOptions.hessian must be 'regularized' or 'exact', got {self.hessian!r}")
        if self.initial_rollout not in ("open_loop", "closed_loop"):
            raise ValueError(f"NewtonOptions.initial_rollout must be 'open_loop' or 'closed_loop', "
                             f"got {self.initial_rollout!r}")
        if self.fixed_step is not None and not self.fixed_step > 0:
            raise ValueError(f"NewtonOptions.fixed_step must be > 0, got {self.fixed_step!r}")


class _Workspace:
    """Arrays reused across iterations: fresh multi-megabyte arrays cost page faults at every call."""

    def __init__(self, T: int, exact: bool, method: int | None = None):
        """``method``: the model's integrator code for the fused direction's kernels (its Jacobians go
        into ``jac``, see ``jacobian_width``), or None for the direction by passes (As, Bs)."""
        N = T - 1
        fused = method is not None
        M = 1 if fused else T  # the fused direction keeps P, p and Δx at t = 0 only: it needs no more
        if fused:
            self.jac = np.empty((N, jacobian_width(method)))
        else:
            self.As, self.Bs = np.empty((N, 4, 4)), np.empty((N, 4, 1))
        self.q, self.r, self.qT = np.empty((N, 4)), np.empty((N, 1)), np.empty(4)
        self.hess = np.empty((4, 5, 5)) if exact else None  # the fused sweep's per-stage ∂²F/∂z²
        self.exact = exact
        self._F_zz = None
        self.lq = LQSolution(K=np.empty((N, 1, 4)), sigma=np.empty((N, 1)), P=np.empty((M, 4, 4)),
                             p=np.empty((M, 4)), dxs=np.empty((M, 4)), dus=np.empty((N, 1)))

    @property
    def F_zz(self) -> np.ndarray | None:
        """(N, 4, 5, 5) for the unfused exact sweep (made on first use: the fused one needs none)."""
        if self.exact and self._F_zz is None:
            self._F_zz = np.empty((self.lq.K.shape[0], 4, 5, 5))
        return self._F_zz


class _Damping:
    """The Levenberg–Marquardt μ ≥ 0 added to every R_t, with Tassa, Erez & Todorov's (2012) schedule:
    the factor itself grows while μ is raised, so a large μ is reached in a few restarts, and μ drops to 0
    once below ``mu_min``. μ is in the units of R; ``scale`` (the largest R_t) sets its range."""

    factor = 2.0

    def __init__(self, scale: float):
        # The μ needed can be many decades above R (4e13 R seen on a short arm problem far from its
        # optimum): the ceiling only stops a sweep whose numbers no finite damping fixes.
        self.mu_min, self.mu_max = 1e-6 * scale, 1e20 * scale
        self.mu, self._delta = 0.0, 1.0

    def increase(self) -> bool:
        """Raise μ; False once it passes mu_max."""
        self._delta = max(self.factor, self._delta * self.factor)
        self.mu = max(self.mu_min, self.mu * self._delta)
        return self.mu <= self.mu_max

    def decrease(self) -> None:
        """Lower μ after an accepted step; to 0 once it would fall below mu_min."""
        self._delta = min(1.0 / self.factor, self._delta / self.factor)
        self.mu = self.mu * self._delta if self.mu * self._delta >= self.mu_min else 0.0


def _direction(problem: OCProblem, xs, us, exact: bool, work: _Workspace | None = None,
               damping: _Damping | None = None) -> tuple[LQSolution, float, float]:
    """The Newton direction at the feasible (xs, us[:T-1]), the slope ∇J·Δu and Σ_t ‖Δu_t‖².

    Parameters
    ----------
    xs : (T, 4);  us : (T or T-1, 1);  exact : add the dynamics' curvature (DDP's)
    work : arrays to reuse, or None
    damping : the Levenberg–Marquardt state: its μ is added to every R_t, and raised (the sweep restarted)
        while some Q_uu,t is not positive. None: no damping.

    Raises
    ------
    NotConvexError
        If some Q_uu,t is not positive (with ``damping``: even at its largest μ).

    Notes
    -----
    On a :class:`~flexarm.model.discretize.DiscreteModel` (which has ``kernel_params``) the direction
    takes two compiled walks down the trajectory: the backward one linearizes each stage, takes its cost
    gradients and updates the Riccati recursion while the numbers are in registers; the forward one
    rolls out Δx, Δu and sums the slope and Σ‖Δu_t‖². Any other SolverModel (a test double) gets the same
    arithmetic as separate passes: ``linearize_into``, the cost's gradients, :func:`solve_lq`, the slope.
    """
    kernel = getattr(problem.model, "kernel_params", None)
    if kernel is None:
        return _direction_by_passes(problem, xs, us, exact, work, damping)
    p, dt, method = kernel
    work = work if work is not None else _Workspace(problem.T, exact, method)
    if work.lq.P.shape[0] != 1 or work.jac.shape != (problem.T - 1, jacobian_width(method)):
        raise ValueError("the fused direction takes a _Workspace made for this horizon with the model's method")
    u = us[: problem.T - 1]
    ref, lq = problem.reference, work.lq
    Qs, Rs = problem.weights
    vmax, rho = problem.soft_bound
    while True:
        mu = 0.0 if damping is None else damping.mu
        bad = newton_backward(xs, u, ref.xs, ref.us, Qs, Rs, problem.cost.Q_T, vmax, rho, mu, problem.bound, p, dt,
                              method, work.jac, work.q, work.r, work.qT, lq.K, lq.sigma, lq.P, lq.p,
                              work.hess if exact else None)
        if bad < 0:
            break
        if damping is None or not damping.increase():
            raise NotConvexError(bad)
    slope, descent = newton_forward(work.jac, dt, method, lq.K, lq.sigma, work.q, work.r, work.qT, lq.dxs, lq.dus)
    return lq, slope, descent


def _direction_by_passes(problem: OCProblem, xs, us, exact: bool, work: _Workspace | None,
                         damping: _Damping | None) -> tuple[LQSolution, float, float]:
    """:func:`_direction` for a model without compiled kernels: one pass each (linearization, gradients,
    the LQ solve, the slope)."""
    model = problem.model
    u = us[: problem.T - 1]
    N = u.shape[0]
    if work is not None and not hasattr(work, "As"):
        raise ValueError("the direction by passes takes a _Workspace made with method None")
    As, Bs = (np.empty((N, 4, 4)), np.empty((N, 4, 1))) if work is None else (work.As, work.Bs)
    model.linearize_into(xs, u, As, Bs)
    q, r, q_T = problem.gradients(xs, u)
    Qs, Rs = problem.weights
    Q_T = problem.cost.Q_T
    curv = problem.velocity_curvature(xs)
    if curv is not None and curv.any():  # the soft velocity bound's curvature where it is active
        Qs = np.repeat(Qs, u.shape[0], axis=0) if Qs.shape[0] == 1 else Qs.copy()
        Qs[:, 2, 2] += curv[:-1, 0]
        Qs[:, 3, 3] += curv[:-1, 1]
        Q_T = Q_T + np.diag([0.0, 0.0, curv[-1, 0], curv[-1, 1]])
    F_zz = _dynamics_curvature(model, xs, u, None if work is None else work.F_zz) if exact else None
    box = None
    if problem.u_max is not None:  # the feed-forward keeps u + σ inside the bound (control-limited DDP)
        box = (-problem.u_max - u, problem.u_max - u)
    out = None if work is None else work.lq
    while True:
        mu = 0.0 if damping is None else damping.mu
        try:
            lq = solve_lq(As, Bs, Qs, Rs + mu if mu else Rs, Q_T, q=q, r=r, q_T=q_T, out=out, du_bounds=box,
                          F_zz=F_zz)
            break
        except NotConvexError:
            if damping is None or not damping.increase():
                raise
    slope = _k.linear_cost(q, r, q_T, lq.dxs, lq.dus)
    # Not `dus @ dus`: that is OpenBLAS's threaded dot at this length, whose spinning workers then
    # slowed the compiled passes beside them 4-fold on a busy 2-core machine (80 against 19 ms a solve).
    return lq, slope, float(np.square(lq.dus).sum())


def _dynamics_curvature(model, xs, u, out: np.ndarray | None) -> np.ndarray:
    """∂²F_i/∂z² along the trajectory, (T-1, 4, 5, 5) (into ``out`` if given)."""
    if out is None:
        out = np.empty((u.shape[0], 4, 5, 5))
    model.hessians_into(xs, u, out)
    return out


def feasible_guess(problem: OCProblem, xs_guess, us_guess, mode: str) -> tuple[np.ndarray, np.ndarray, int]:
    """Make a guess dynamically feasible from problem.x0: open-loop rollout of its inputs, or closed-loop
    tracking of it with the gains of the LQ problem on its linearization.

    Parameters
    ----------
    problem : OCProblem
    xs_guess : (T, 4) ndarray
        Guess states (used by ``mode='closed_loop'`` only).
    us_guess : (T or T-1, 1) ndarray
        Guess inputs [N m].
    mode : {'open_loop', 'closed_loop'}

    Returns
    -------
    xs : (T, 4) ndarray
    us : (T-1, 1) ndarray
        The feasible trajectory, inputs clipped to ``problem.u_max``.
    bad : int
        The first non-finite sample, or -1.
    """
    model = problem.model
    T = problem.T
    us_guess = np.ascontiguousarray(us_guess[: T - 1], dtype=float)
    if mode == "closed_loop":
        xs_new, us_new = np.empty((T, 4)), np.empty((T - 1, 1))
        xs_guess = np.ascontiguousarray(xs_guess, dtype=float)
        As, Bs = np.empty((T - 1, 4, 4)), np.empty((T - 1, 4, 1))
        model.linearize_into(xs_guess, us_guess, As, Bs)
        Qs, Rs = problem.weights
        lq = solve_lq(As, Bs, Qs, Rs, problem.cost.Q_T)
        track = xs_guess.copy()
        track[0] = problem.x0
        bad = model.closed_loop_into(track, us_guess, lq.K, lq.sigma, 0.0, xs_new, us_new, problem.bound)
    else:  # the inputs clipped and rolled out: the closed-loop update with no gains, without its zero arrays
        us_new = np.clip(us_guess, -problem.bound, problem.bound)
        xs_new = model.rollout(problem.x0, us_new)
        # A DiscreteModel's step x⁺ = x + dt (…) keeps a state that is not finite so: its last row tells. Any
        # other model (one might saturate its state) has every row looked at.
        rows = xs_new[-1:] if getattr(model, "kernel_params", None) is not None else xs_new
        bad = -1 if np.isfinite(rows).all() else int(np.argmin(np.isfinite(xs_new).all(axis=1)))
        if bad >= 0:  # as the closed-loop update leaves a blow-up
            xs_new[bad + 1:], us_new[bad:] = np.nan, np.nan
    return xs_new, us_new, bad


def trial_cost(problem: OCProblem, xs, us, lq: LQSolution, gamma: float, xs_try, us_try) -> float:
    """J after the closed-loop update with step γ from the feasible (xs (T, 4), us[:T-1]) along ``lq``
    (inf if it blows up); the update is left in xs_try (T, 4), us_try (T-1, 1)."""
    u = us[: problem.T - 1]
    kernel = getattr(problem.model, "kernel_params", None)
    if kernel is not None:  # the rollout and its cost in one compiled walk
        p, dt, method = kernel
        ref = problem.reference
        Qs, Rs = problem.weights
        bad, J = closed_loop_cost(xs, u, lq.K, lq.sigma, gamma, p, dt, method, xs_try, us_try, problem.bound, ref.xs,
                                  ref.us, Qs, Rs, problem.cost.Q_T, *problem.soft_bound)
        return np.inf if bad >= 0 else J
    if problem.model.closed_loop_into(xs, u, lq.K, lq.sigma, gamma, xs_try, us_try, problem.bound) >= 0:
        return np.inf
    return problem.cost_of(xs_try, us_try)


def solve_newton(problem: OCProblem, options: NewtonOptions | None = None, guess=None,
                 progress: Progress | None = None) -> Solution:
    """Minimize the problem's cost by Newton's method from ``guess``.

    Parameters
    ----------
    problem : OCProblem
        The problem (model, reference, cost, x0).
    options : NewtonOptions, optional
        The solver's settings (None: the defaults).
    guess : tuple, optional
        None (hold the first reference state and input: an equilibrium in P1), or a pair
        (xs (T, 4) or None, us (T or T-1, 1)) made feasible as ``options.initial_rollout`` says.
    progress : callable, optional
        Called after each direction with (iteration, IterationRecord).

    Returns
    -------
    Solution
        With status converged / max_iterations / line_search_failed / diverged.
    """
    options = options or NewtonOptions()
    T = problem.T
    ref = problem.reference
    if guess is None:
        xs_g, us_g = np.repeat(ref.xs[:1], T, axis=0), np.repeat(ref.us[:1], T, axis=0)
    else:
        xs_g, us_g = guess
        us_g = np.asarray(us_g, dtype=float).reshape(-1, 1)
        if us_g.shape[0] < T - 1:
            raise ValueError(f"guess inputs have {us_g.shape[0]} rows; the horizon needs {T - 1}")
        if xs_g is None:
            if options.initial_rollout == "closed_loop":
                raise ValueError("a closed-loop initial rollout needs guess states, got None")
            xs_g = np.zeros((T, 4))
        elif np.shape(xs_g) != (T, 4):
            raise ValueError(f"guess states must have shape {(T, 4)}, got {np.shape(xs_g)}")
    started = time.perf_counter()
    xs, us, bad = feasible_guess(problem, xs_g, us_g, options.initial_rollout)
    params = problem.model.params
    info = {"problem": problem.name, "options": asdict(options), "T": T, "dt": problem.dt,
            "params": None if params is None else params.to_dict(), "u_max": problem.u_max,
            "velocity_max": problem.velocity_max,
            "integrator": problem.model.integrator.value, "mu": []}
    if bad >= 0:
        return _finish(problem, xs, us, None, np.inf, Status.DIVERGED,
                       f"initial guess blows up at sample {bad}", 0, [], info, started)

    cost = problem.cost_of(xs, us)
    xs_try, us_try = np.empty_like(xs), np.empty_like(us)
    history: list[IterationRecord] = []
    lq = None
    exact = options.hessian == "exact"
    kernel = getattr(problem.model, "kernel_params", None)
    work = _Workspace(T, exact, None if kernel is None else kernel[2])
    damping = _Damping(float(np.abs(problem.weights[1]).max()))
    mus = info["mu"]  # the Levenberg–Marquardt μ of each direction
    status, message = Status.MAX_ITERATIONS, f"no convergence in {options.max_iter} directions"
    for it in range(options.max_iter):
        try:
            lq, slope, descent = _direction(problem, xs, us, exact, work, damping)
        except NotConvexError as exc:
            return _finish(problem, xs, us, None, cost, Status.DIVERGED,
                           f"{exc} at iteration {it}, even with μ = {damping.mu:.3g}", it, history, info, started)
        mus.append(damping.mu)
        converged = descent < options.tol and damping.mu == 0.0

        def phi(gamma):
            return trial_cost(problem, xs, us, lq, gamma, xs_try, us_try)

        if converged:
            record, step = None, 0.0
        else:
            record = armijo(phi, cost, slope, options.armijo, options.armijo_curve_points, options.fixed_step)
            step = record.accepted
        keep = options.keep_iterates
        rec = IterationRecord(cost=cost, du_squared=descent, step=step, armijo=record,
                              xs=xs.copy() if keep else None, us=_pad(us) if keep else None)
        history.append(rec)
        if progress is not None:
            progress(it, rec)
        if converged:
            status, message = Status.CONVERGED, f"Σ‖Δu‖² = {descent:.3g} < tol = {options.tol:g}"
            break
        if step == 0.0:
            status = Status.LINE_SEARCH_FAILED
            message = (f"no sufficient decrease after {options.armijo.max_trials} trials at iteration {it}"
                       if slope < 0 else f"not a descent direction at iteration {it} (slope {slope:.3g})")
            break
        new_cost = record.costs_tried[-1]  # the last φ evaluated: xs_try, us_try hold that update
        if not np.isfinite(new_cost):
            return _finish(problem, xs, us, lq, cost, Status.DIVERGED,
                           f"the update with fixed step {step} blows up at iteration {it}", it, history, info,
                           started)
        xs, xs_try = xs_try, xs
        us, us_try = us_try, us
        cost = new_cost
        damping.decrease()
    return _finish(problem, xs, us, lq, cost, status, message, len(history) - (status is Status.CONVERGED),
                   history, info, started)


def _pad(us) -> np.ndarray:
    """Inputs (T-1, 1) as (T, 1), repeating the last for plotting (it enters no cost)."""
    return np.vstack([us, us[-1:]])


def _finish(problem, xs, us, lq, cost, status, message, nit, history, info, started) -> Solution:
    T = problem.T
    us_full = _pad(us[: T - 1])
    info = dict(info, wall_time_s=time.perf_counter() - started)
    K = lq.K if lq is not None else np.zeros((T - 1, 1, 4))
    sigma = lq.sigma if lq is not None else np.zeros((T - 1, 1))
    return Solution(xs=xs, us=us_full, K=K, sigma=sigma, xs_ref=problem.reference.xs,
                    us_ref=problem.reference.us, dt=problem.dt, cost=float(cost), status=status,
                    message=message, nit=int(nit), history=tuple(history), info=info)


def solve_continuation(problem: OCProblem, horizons: Sequence[int], options: NewtonOptions | None = None,
                       guess=None, progress: Callable[[int, int, IterationRecord], None] | None = None,
                       max_splits: int = 4) -> Solution:
    """Solve on growing horizons, each stage started from the previous solution extended by the reference.

    ``horizons`` must increase and end at ``problem.T``. A stage that fails (diverges or stalls) is
    retried after a stage halfway between it and the last solved horizon, up to ``max_splits`` times in
    a row: the extension then asks less of the closed-loop rollout. ``progress`` gets (stage, iteration,
    record). The returned Solution is the last stage's, with the history of every solved stage
    concatenated and ``info['stages']`` giving each attempted stage's horizon, directions, status,
    whether its directions are in the history (``in_history``; a retried stage's are not) and its
    largest Levenberg–Marquardt μ (``mu_max``).
    """
    pending = [int(h) for h in horizons]
    if not pending or pending[-1] != problem.T or any(b <= a for a, b in zip(pending, pending[1:])):
        raise ValueError(f"horizons must increase and end at T = {problem.T}, got {pending}")
    options = options or NewtonOptions()
    ref = problem.reference
    history, stages = [], []
    started = time.perf_counter()
    sol, splits = None, 0
    while pending:
        Th = pending[0]
        if sol is None:
            g = None if guess is None else (None if guess[0] is None else guess[0][:Th], guess[1][:Th])
        else:
            Tp = sol.xs.shape[0]
            g = (np.vstack([sol.xs, ref.xs[Tp:Th]]), np.vstack([sol.us[: Tp - 1], ref.us[Tp - 1: Th]]))
        s = len(stages)
        cb = None if progress is None else (lambda it, rec, s=s: progress(s, it, rec))
        attempt = solve_newton(problem.truncated(Th), options, guess=g, progress=cb)
        stages.append({"T": Th, "directions": len(attempt.history), "status": attempt.status.value,
                       "cost": attempt.cost, "in_history": True, "mu_max": max(attempt.info["mu"], default=0.0)})
        last = sol.xs.shape[0] if sol is not None else None
        if attempt.success:
            sol, splits = attempt, 0
            history.extend(attempt.history)
            pending.pop(0)
            continue
        if last is None or Th - last < 2 or splits >= max_splits:
            sol = attempt
            history.extend(attempt.history)
            break
        stages[-1].update(status=stages[-1]["status"] + " (retried after a shorter stage)", in_history=False)
        pending.insert(0, (last + Th) // 2)
        splits += 1
    solved = [st for st in stages if st["status"] == "converged"]
    info = dict(sol.info, stages=stages, wall_time_s=time.perf_counter() - started)
    return Solution(xs=sol.xs, us=sol.us, K=sol.K, sigma=sol.sigma, xs_ref=sol.xs_ref, us_ref=sol.us_ref,
                    dt=sol.dt, cost=sol.cost, status=sol.status,
                    message=f"{len(solved)} stages solved, last T = {stages[-1]['T']}: {sol.message}",
                    nit=len(history) - len(solved), history=tuple(history), info=info)


def solve_regularized_then_exact(problem: OCProblem, options: NewtonOptions | None = None, guess=None,
                                 progress: Callable[[int, int, IterationRecord], None] | None = None) -> Solution:
    """From a guess far from the optimum (default: the reference's ``us_model``, rolled out open loop):
    regularized Newton for at most ``options.max_iter`` directions (robust far away, but only linear near
    the optimum), then the exact Hessian from where it got (quadratic there, too curved to start from the
    guess). The Solution is the second stage's, with both stages' history and ``info['stages']``;
    ``progress`` gets (stage, iteration, record)."""
    options = options or NewtonOptions()
    guess = guess if guess is not None else (None, problem.reference.us_model)
    first = solve_newton(problem, replace(options, initial_rollout="open_loop", hessian="regularized"), guess=guess,
                         progress=None if progress is None else (lambda it, rec: progress(0, it, rec)))
    if first.status is Status.DIVERGED:
        return first
    sol = solve_newton(problem, replace(options, initial_rollout="open_loop", hessian="exact"),
                       guess=(first.xs, first.us),
                       progress=None if progress is None else (lambda it, rec: progress(1, it, rec)))
    stages = [{"T": problem.T, "hessian": h, "directions": len(s.history), "status": s.status.value, "cost": s.cost}
              for h, s in (("regularized", first), ("exact", sol))]
    return replace(sol, history=first.history + sol.history, info={**sol.info, "stages": stages})
