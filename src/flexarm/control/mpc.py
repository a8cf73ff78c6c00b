"""Model predictive tracking (report §5.1) on the linearization along the trajectory.

At sample t, from the measured deviation Δx_t = y_t − x̄_t, each MPC solves over the window
τ = t … e−1 (e = min(t + N, T − 1): the window shrinks at the end of the trajectory)

    min Σ_τ ½ Δx_τᵀ Q Δx_τ + ½ Δu_τᵀ R Δu_τ + ½ Δx_eᵀ P_e Δx_e
    s.t. Δx_{τ+1} = A_τ Δx_τ + B_τ Δu_τ   [and, for the QP variants, u_min ≤ ū_τ + Δu_τ ≤ u_max,
                                            optional bounds on the states]

and applies u_t = ū_t + Δu_t. The terminal weight P_e is by default the TV-LQR cost-to-go of the same
weights (``terminal='tvlqr'``), which makes the short report horizon N = 5 hold the swing-up;
``terminal='Q_T'`` uses Q_T, the report's choice. Three solvers: the shared Riccati sweep (one compiled
call per sample, no constraints), OSQP on the condensed QP in the pre-stabilized inputs (built once per
window length, updated and warm-started every sample; see :class:`OSQPMPC`), and the report's cvxpy
formulation (with Parameters, so it is not rebuilt each sample).

``relinearize=True`` (Riccati only) is the real-time-iteration idea: each sample linearizes along the
trajectory predicted from y_t under the previous feedback and takes one Newton step on the window.
"""
from __future__ import annotations

from typing import get_args

from dataclasses import dataclass

import numpy as np

from flexarm.names import MPCSolver, Terminal
from flexarm.ocp.cost import as_weight
from flexarm.errors import SolverError
from flexarm.ocp.lq import solve_lq
from flexarm.control.law import GainLaw, QPLaw
from flexarm.control.tracker import Tracker
from flexarm._kernels.mpc import (condense_window, free_response_gains, mpc_gain_schedule, mpc_riccati_step,
                                  mpc_rti_step, qp_mpc_step, qp_work)

SOLVERS = get_args(MPCSolver)
MAX_HORIZON = 10_000
"""The longest window an MPC accepts [samples] (20 s at 2 ms; a billion asked for 30 GB)."""


@dataclass(frozen=True)
class MPCOptions:
    """The settings of every MPC variant; :func:`make_mpc` picks the class by ``solver``.

    Raises
    ------
    ValueError
        If horizon is not a positive integer, terminal or solver is unknown, relinearize is asked of a
        QP solver, u_max or velocity_max is not a finite positive number, eps is not a finite positive
        number, or Q or Q_T is not a diagonal of 4 numbers.
    """

    horizon: int = 5
    """Prediction horizon N [samples] (the report's: 5)."""
    Q: tuple[float, ...] = (1e4, 1e4, 100.0, 100.0)
    """Diagonal of the state weight (docs/problems.md P4, first set)."""
    R: float = 1e-3
    """Input weight."""
    Q_T: tuple[float, ...] | None = None
    """Diagonal of the terminal weight (None: Q), used when terminal = 'Q_T' and by the TV-LQR cost-to-go."""
    terminal: str = "tvlqr"
    """'tvlqr': the TV-LQR cost-to-go P_{t+N} as terminal cost (default); 'Q_T': the report's."""
    solver: str = "riccati"
    """'riccati', 'active-set' (the compiled QP solver), 'osqp' or 'cvxpy'."""
    u_max: float | None = None
    """Torque bound |u| ≤ u_max enforced by the QP solvers (active-set, osqp, cvxpy)."""
    velocity_max: float | None = None
    """Optional bound |θ̇1|, |θ̇2| ≤ velocity_max on the predicted states (QP solvers)."""
    relinearize: bool = False
    """Real-time iteration: re-linearize along the predicted trajectory each sample (Riccati only)."""
    eps: float = 1e-8
    """Absolute and relative tolerance of the QP solvers."""
    shortcut: bool = True
    """OSQP: skip the QP when its unconstrained optimum (the Riccati input) already meets every bound,
    which is then exactly the QP's solution; False always calls the solver (as the benchmark does)."""

    @property
    def compiled(self) -> bool:
        """Whether the MPC these options build declares a compiled law (it runs in the batched kernels)."""
        return MPC_CLASSES[self.solver].compiled and not self.relinearize

    def __post_init__(self):
        if int(self.horizon) != self.horizon or not 1 <= self.horizon <= MAX_HORIZON:
            raise ValueError(f"MPCOptions.horizon must be a positive integer of at most {MAX_HORIZON} samples (its "
                             f"window's matrices grow with it), got {self.horizon!r}")
        if self.terminal not in get_args(Terminal):
            raise ValueError(f"MPCOptions.terminal must be 'tvlqr' or 'Q_T', got {self.terminal!r}")
        if self.solver not in SOLVERS:
            raise ValueError(f"MPCOptions.solver must be one of {SOLVERS}, got {self.solver!r}")
        if self.relinearize and self.solver != "riccati":
            raise ValueError("MPCOptions.relinearize works with solver='riccati' only")
        for name in ("u_max", "velocity_max"):
            value = getattr(self, name)
            if value is not None and not 0 < value < np.inf:
                raise ValueError(f"MPCOptions.{name} must be a finite number > 0 or None, got {value!r}")
        if not 0 < self.eps < np.inf:
            raise ValueError(f"MPCOptions.eps must be a finite number > 0, got {self.eps!r}")
        if len(self.Q) != 4 or (self.Q_T is not None and len(self.Q_T) != 4):
            raise ValueError(f"MPCOptions.Q and Q_T are diagonals of 4 numbers, got {self.Q!r}, {self.Q_T!r}")


def refuse_riccati_bounds(options: MPCOptions) -> None:
    """The Riccati MPC has no constraints: a bound given to it is refused (ValueError), not ignored."""
    if options.solver == "riccati":
        bounds = [n for n in ("u_max", "velocity_max") if getattr(options, n) is not None]
        if bounds:
            raise ValueError(f"{', '.join(bounds)} bound{'s' if len(bounds) == 1 else ''} the QP solvers (active-set, "
                             "osqp, cvxpy); the Riccati MPC would ignore it")


class _MPC(Tracker):
    """Shared set-up: weights, the terminal weights P_e for every window end, the window bounds."""

    name = "mpc"

    def __init__(self, model, xs_ref, us_ref, options: MPCOptions):
        super().__init__(model, xs_ref, us_ref)
        self.options = options
        self.N = int(options.horizon)
        self.Q = as_weight(np.asarray(options.Q, float), (4, 4), "Q")
        self.R = np.array([[float(options.R)]])
        self.Q_T = self.Q if options.Q_T is None else as_weight(np.asarray(options.Q_T, float), (4, 4), "Q_T")
        # the window's stage weights and, filled by each sample's sweep, its gains and cost-to-go
        self._Qs, self._Rs = self.Q[None].copy(), self.R[None].copy()
        self._K, self._P = np.empty((self.N, 1, 4)), np.empty((self.N + 1, 4, 4))
        if options.terminal == "tvlqr":
            self.P_end = solve_lq(self.As, self.Bs, self.Q, self.R, self.Q_T).P  # (T, 4, 4)
        else:
            self.P_end = np.ascontiguousarray(np.broadcast_to(self.Q_T, (self.T, 4, 4)))

    def _bounded(self, u: float) -> float:
        """The torque sent to the plant: a QP solver meets its bound only to its tolerance, an actuator
        exactly, so the solver's input is clipped to ±u_max."""
        ub = self.options.u_max
        return float(u) if ub is None else float(min(max(u, -ub), ub))

    def window(self, t: int) -> tuple[int, int]:
        """(t, e): the window of sample t, e = min(t + N, T − 1) (exclusive)."""
        return t, min(t + self.N, self.T - 1)

    def describe(self) -> dict:
        o = self.options
        return {"controller": self.name, "solver": self.solver, "horizon": self.N, "terminal": o.terminal,
                "Q": list(o.Q), "R": o.R, "Q_T": None if o.Q_T is None else list(o.Q_T), "u_max": o.u_max,
                "velocity_max": o.velocity_max, "relinearize": o.relinearize}


class LQMPC(_MPC):
    """Unconstrained MPC by the shared Riccati sweep: one compiled call per sample.

    Parameters
    ----------
    model : DiscreteModel
        The controller's nominal model.
    xs_ref, us_ref : (T, 4), (T or T-1, 1) ndarray
        The trajectory tracked [rad, rad/s; N m].
    options : MPCOptions
        Its u_max and velocity_max are not enforced here (no constraints: see :class:`OSQPMPC`).
    """

    name = "mpc"
    solver = "riccati"
    compiled = True
    """Its law runs in the compiled loops (but for ``relinearize``)."""

    def __init__(self, model, xs_ref, us_ref, options: MPCOptions = MPCOptions()):
        refuse_riccati_bounds(options)
        super().__init__(model, xs_ref, us_ref, options)
        self._law = None
        if options.relinearize:
            self._tvlqr_K = solve_lq(self.As, self.Bs, self.Q, self.R, self.Q_T).K
            self._p = model.params.vector()
            self._method = model.integrator.code

    def law(self) -> GainLaw | None:
        """This MPC as its equivalent time-varying gains (T-1, 1, 4) (runners run them compiled). None for
        ``relinearize=True``, whose law depends on the state."""
        if self.options.relinearize:
            return None
        if self._law is None:  # its gains take a sweep per sample: computed once
            out = np.empty((self.T - 1, 1, 4))
            mpc_gain_schedule(self.As, self.Bs, self._Qs, self._Rs, self.P_end, self.N, out)
            self._law = GainLaw(self.xs_ref, self.us_ref, out, self.limit)
        return self._law

    def control(self, t: int, y) -> float:
        """The torque [N m] at sample t from the measured state y (4,): ū_t + the first input of the
        window's LQ solution (after a real-time iteration with ``relinearize``)."""
        if self.options.relinearize:
            e = min(t + self.N, self.T - 1)
            return float(mpc_rti_step(self.xs_ref, self.us_ref, self._Qs, self._Rs, self.P_end, t, self.N,
                                      np.asarray(y, dtype=float),
                                      self._tvlqr_K[t:e], self._p, self.dt, self._method, self._K, self._P))
        return mpc_riccati_step(self.As, self.Bs, self._Qs, self._Rs, self.P_end, self.xs_ref, self.us_ref, t,
                                self.N, y, self._K, self._P)


class OSQPMPC(_MPC):
    """Constrained MPC (input bounds, optional velocity bounds) solved by OSQP; the QP is set up once
    per window length, then updated and warm-started every sample. Parameters as :class:`LQMPC`'s;
    needs ``osqp``.

    Each sample first runs the window's Riccati sweep (compiled), giving gains K_τ and the
    cost-to-go P_τ. With Δu_τ = K_τ Δx_τ + v_τ the window cost is exactly ½ Δx_tᵀ P_t Δx_t + Σ ½ W_τ v_τ²,
    W_τ = R + B_τᵀ P_{τ+1} B_τ (completing squares), and the inputs and predicted velocities are affine in
    v (``condense_window``). The QP, in the scaled w_τ = √W_τ v_τ, is

        min ½‖w‖²  s.t.  bounds on  ū + g + G W^{-1/2} w  (and on the velocities),

    whose unconstrained optimum w = 0 is the Riccati MPC's input. This form was chosen over the sparse
    one in (Δx, Δu) because on this arm (dt = 1e-3, Q = 1e4, R = 1e-3) OSQP on the sparse form needs
    thousands of iterations at N = 50, stops short of the optimum, and reports false infeasibility.
    """

    name = "mpc"
    solver = "osqp"
    compiled = False

    def __init__(self, model, xs_ref, us_ref, options: MPCOptions = MPCOptions(solver="osqp")):
        super().__init__(model, xs_ref, us_ref, options)
        import osqp
        import scipy.sparse as sp

        self._osqp, self._sp = osqp, sp
        self._solved = osqp.SolverStatus.OSQP_SOLVED
        self._usable = {osqp.SolverStatus.OSQP_SOLVED_INACCURATE, osqp.SolverStatus.OSQP_MAX_ITER_REACHED}
        self.reset()  # one QP per window length (only the last N samples shrink it), built on demand

    def _build(self, n: int):
        """Set up the QP of an n-stage window: constraint rows are the n inputs, then (optionally) the 2n
        velocities; entry (s, c) is present for c ≤ s (v_c acts from stage c on)."""
        vel = self.options.velocity_max is not None
        rows = n + (2 * n if vel else 0)
        r, c = [], []
        for s in range(n):
            for j in range(s + 1):
                r.append(s); c.append(j)
                if vel:
                    r += [n + 2 * s, n + 2 * s + 1]; c += [j, j]
        r, c = np.array(r), np.array(c)
        label = self._sp.csc_matrix((np.arange(1, len(r) + 1, dtype=float), (r, c)), shape=(rows, n))
        order = label.data.astype(int) - 1
        qp = {"n": n, "rows": r[order], "cols": c[order], "ij": (label.indices, label.indptr), "nrows": rows,
              "G": np.zeros((n, n)), "g": np.zeros(n), "V": np.zeros((2 * n, n)), "vg": np.zeros(2 * n)}
        Ax, lo, hi = self._data(qp, 0, np.zeros(4))
        solver = self._osqp.OSQP()
        solver.setup(P=self._sp.identity(n, format="csc"), q=np.zeros(n),
                     A=self._sp.csc_matrix((Ax, *qp["ij"]), shape=(rows, n)), l=lo, u=hi,
                     eps_abs=self.options.eps, eps_rel=self.options.eps, polishing=False, verbose=False,
                     warm_starting=True, max_iter=4000)
        qp["solver"] = solver
        return qp

    def _data(self, qp, t, dx):
        """The constraint matrix's data (CSC order) and the bounds at sample t from the deviation dx."""
        n = qp["n"]
        mpc_riccati_step(self.As, self.Bs, self._Qs, self._Rs, self.P_end, self.xs_ref, self.us_ref, t, self.N,
                         self.xs_ref[t], self._K, self._P)
        K, B = self._K[:n], self.Bs[t:t + n]
        W = self.R[0, 0] + np.einsum("si,sij,sj->s", B[:, :, 0], self._P[1:n + 1], B[:, :, 0])
        condense_window(self.As[t:t + n], B, K, dx, qp["G"], qp["g"], qp["V"], qp["vg"], np.empty((n, 4, 4)))
        scale = 1.0 / np.sqrt(W)
        M = np.vstack([qp["G"], qp["V"]]) if qp["nrows"] > n else qp["G"]
        Ax = M[qp["rows"], qp["cols"]] * scale[qp["cols"]]
        ub = np.inf if self.options.u_max is None else self.options.u_max
        u_free = self.us_ref[t:t + n, 0] + qp["g"]
        lo, hi = -ub - u_free, ub - u_free
        if qp["nrows"] > n:
            vm = self.options.velocity_max
            v_free = self.xs_ref[t + 1:t + n + 1, 2:].ravel() + qp["vg"]
            lo, hi = np.r_[lo, -vm - v_free], np.r_[hi, vm - v_free]
        qp["scale"] = scale
        return Ax, lo, hi

    def control(self, t: int, y) -> float:
        """The torque [N m] at sample t from the measured state y (4,), clipped to ±u_max.

        Raises
        ------
        SolverError
            If OSQP finds the QP infeasible or returns no usable iterate (an inaccurate solve or one
            stopped at its iteration cap is used and counted in ``inaccurate``).
        """
        t0, e = self.window(t)
        n = e - t0
        qp = self._solvers.get(n) or self._solvers.setdefault(n, self._build(n))
        Ax, lo, hi = self._data(qp, t, np.asarray(y, float) - self.xs_ref[t])
        solver = qp["solver"]
        if self.options.shortcut and np.all(lo <= 0.0) and np.all(hi >= 0.0):
            solver.warm_start(x=np.zeros(n), y=np.zeros(qp["nrows"]))  # w = 0 is the optimum
            self.skipped += 1
            return self._bounded(self.us_ref[t, 0] + qp["g"][0])
        solver.update(Ax=Ax, l=lo, u=hi)
        res = solver.solve(raise_error=False)
        if res.info.status_val != self._solved:  # an inaccurate or unfinished solve's iterate is used and
            usable = res.info.status_val in self._usable  # counted; an infeasible QP ends the run
            if not usable or res.x is None or not np.all(np.isfinite(res.x)):
                raise SolverError(f"OSQP failed at sample {t}: {res.info.status}")
            self.inaccurate += 1
        # Warm-start the next sample from this solution with its tiny entries set to zero: where the
        # bounds are inactive the optimum is w = 0, and ADMM iterates decaying towards it become
        # subnormal floats, which made each solve many times slower.
        solver.warm_start(x=np.where(np.abs(res.x) < 1e-150, 0.0, res.x),
                          y=np.where(np.abs(res.y) < 1e-150, 0.0, res.y))
        v0 = res.x[0] * qp["scale"][0]
        return self._bounded(self.us_ref[t, 0] + qp["g"][0] + v0)

    def reset(self) -> None:
        """Drop the QPs and their warm starts, and zero the ``inaccurate`` and ``skipped`` counts."""
        self._solvers = {}
        self.inaccurate = 0  # samples at which OSQP stopped before its tolerance (its last iterate applied)
        self.skipped = 0     # samples whose unconstrained optimum met the bounds (no QP solved)

    def describe(self) -> dict:
        """The settings as plain data, with the counts of inaccurate solves and of skipped QPs."""
        return {**super().describe(), "inaccurate_solves": self.inaccurate, "qp_skipped": self.skipped}


class QPMPC(_MPC):
    """Constrained MPC (input bounds, optional velocity bounds) on the same window QP as
    :class:`OSQPMPC`, solved in compiled code by the dual active-set method of
    :mod:`flexarm._kernels.qp`, warm-started from the previous sample's active bounds: exact to
    round-off, one compiled call per sample, and run inside the batched campaign kernel through
    :meth:`law`. Parameters as :class:`LQMPC`'s."""

    name = "mpc"
    solver = "active-set"
    compiled = True

    def __init__(self, model, xs_ref, us_ref, options: MPCOptions = MPCOptions(solver="active-set")):
        super().__init__(model, xs_ref, us_ref, options)
        self.command_limit = options.u_max
        vel = options.velocity_max is not None
        self._Gam = np.empty((self.T - 1, self.N, 4))
        self._Psi = np.empty((self.T - 1, 2 * self.N, 4) if vel else (1, 1, 4))
        free_response_gains(self.As, self.Bs, self._Qs, self._Rs, self.P_end, self.N, vel, self._Gam, self._Psi)
        self.reset()

    def law(self) -> QPLaw:
        """What the compiled loops need of this law."""
        o = self.options
        return QPLaw(self.xs_ref, self.us_ref, self.As, self.Bs, self._Qs, self._Rs, self.P_end, self.N,
                     np.inf if o.u_max is None else float(o.u_max),
                     np.inf if o.velocity_max is None else float(o.velocity_max), self._Gam, self._Psi)

    def control(self, t: int, y) -> float:
        """The torque [N m] at sample t from the measured state y (4,), clipped to ±u_max.

        Raises
        ------
        SolverError
            If the window's QP is infeasible (only velocity bounds can make it so) or the solver stops
            at its cap on iterations.
        """
        As, Bs, Q, R, P_end, N, u_max, v_max, Gam, Psi = self._law.args
        u = qp_mpc_step(As, Bs, Q, R, P_end, self.xs_ref, self.us_ref, t, N, np.asarray(y, float), u_max, v_max,
                        Gam, Psi, self.work)
        if not np.isfinite(u):
            raise SolverError(f"the active-set QP {'is infeasible' if np.isnan(u) else 'hit its iteration cap'}"
                              f" at sample {t}")
        return self._bounded(u)

    def reset(self) -> None:
        """Forget the warm start."""
        self.work = qp_work(self.N)
        self._law = self.law()


class CvxpyMPC(_MPC):
    """The report's cvxpy formulation, with Parameters for the dynamics, the terminal weight's
    Cholesky factor, the initial state and the bounds, so the problem is built once per window length.

    Parameters as :class:`LQMPC`'s. Raises ValueError if cvxpy is not installed.
    """

    name = "mpc"
    solver = "cvxpy"
    compiled = False

    def __init__(self, model, xs_ref, us_ref, options: MPCOptions = MPCOptions(solver="cvxpy")):
        super().__init__(model, xs_ref, us_ref, options)
        try:
            import cvxpy
        except ImportError:
            raise ValueError("the cvxpy MPC needs cvxpy: pip install 'flexarm[cvxpy]' (in a clone: pip install '.[cvxpy]')") from None
        self._cp = cvxpy
        self._problems = {}

    def _build(self, n: int):
        cp = self._cp
        dx = cp.Variable((4, n + 1))
        du = cp.Variable((1, n))
        A = [cp.Parameter((4, 4)) for _ in range(n)]
        B = [cp.Parameter((4, 1)) for _ in range(n)]
        L = cp.Parameter((4, 4))
        x0 = cp.Parameter(4)
        lo, hi = cp.Parameter(n), cp.Parameter(n)
        qh = np.sqrt(np.diag(self.Q))
        cost = 0.5 * cp.sum_squares(np.diag(qh) @ dx[:, :n]) + 0.5 * self.R[0, 0] * cp.sum_squares(du) \
            + 0.5 * cp.sum_squares(L @ dx[:, n])
        cons = [dx[:, 0] == x0] + [dx[:, s + 1] == A[s] @ dx[:, s] + B[s] @ du[:, s] for s in range(n)]
        if self.options.u_max is not None:
            cons += [du[0, :] >= lo, du[0, :] <= hi]
        if self.options.velocity_max is not None:
            vm = self.options.velocity_max
            self._vref = cp.Parameter((2, n))
            cons += [cp.abs(dx[2:, 1:] + self._vref) <= vm]
        prob = cp.Problem(cp.Minimize(cost), cons)
        return {"prob": prob, "A": A, "B": B, "L": L, "x0": x0, "lo": lo, "hi": hi, "du": du, "n": n}

    def control(self, t: int, y) -> float:
        """The torque [N m] at sample t from the measured state y (4,), by Clarabel, clipped to ±u_max.

        Raises
        ------
        SolverError
            If the solve ends neither optimal nor optimal_inaccurate.
        """
        t0, e = self.window(t)
        n = e - t0
        qp = self._problems.get(n) or self._problems.setdefault(n, self._build(n))
        for s in range(n):
            qp["A"][s].value = self.As[t + s]
            qp["B"][s].value = self.Bs[t + s]
        Pe = self.P_end[e]
        qp["L"].value = np.linalg.cholesky(0.5 * (Pe + Pe.T) + 1e-12 * np.eye(4)).T
        qp["x0"].value = np.asarray(y, float) - self.xs_ref[t]
        if self.options.u_max is not None:
            qp["lo"].value = -self.options.u_max - self.us_ref[t:e, 0]
            qp["hi"].value = self.options.u_max - self.us_ref[t:e, 0]
        if self.options.velocity_max is not None:
            self._vref.value = self.xs_ref[t + 1:e + 1, 2:].T
        qp["prob"].solve(solver=self._cp.CLARABEL, tol_gap_abs=self.options.eps, tol_gap_rel=self.options.eps,
                         tol_feas=self.options.eps)
        if qp["prob"].status not in ("optimal", "optimal_inaccurate"):
            raise SolverError(f"cvxpy failed at sample {t}: {qp['prob'].status}")
        return self._bounded(self.us_ref[t, 0] + qp["du"].value[0, 0])

    def reset(self) -> None:
        """Drop the built problems (they are rebuilt on demand)."""
        self._problems = {}


def make_mpc(model, xs_ref, us_ref, options: MPCOptions):
    """The MPC of ``options.solver`` ('riccati': LQMPC, 'active-set': QPMPC, 'osqp': OSQPMPC, 'cvxpy':
    CvxpyMPC) on the nominal ``model`` along xs_ref (T, 4), us_ref (T or T-1, 1)."""
    return MPC_CLASSES[options.solver](model, xs_ref, us_ref, options)


MPC_CLASSES = {"riccati": LQMPC, "active-set": QPMPC, "osqp": OSQPMPC, "cvxpy": CvxpyMPC}
"""The MPC of each solver (:data:`SOLVERS`)."""
