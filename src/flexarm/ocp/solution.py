"""Result objects of the trajectory optimizer: the Solution a Newton solve returns, the record of each
iteration and line search, the statuses it can end with, and the Solution's .npz file format."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

import numpy as np

from flexarm._io import plain, read_npz, write_npz


class Status(str, Enum):
    """How a Newton solve ended."""

    def __str__(self) -> str:
        return self.value

    CONVERGED = "converged"
    """Σ_t ‖Δu_t‖² of an undamped direction fell below the tolerance."""
    MAX_ITERATIONS = "max_iterations"
    """The direction cap was reached first."""
    LINE_SEARCH_FAILED = "line_search_failed"
    """No step gave sufficient decrease, or the direction was not one of descent."""
    DIVERGED = "diverged"
    """A rollout blew up, or the LQ step had no minimum even with the largest damping."""


@dataclass(frozen=True)
class ArmijoRecord:
    """One line search: the steps tried and their costs, φ(0) = J, the slope ∇J·Δu, the accepted step
    (0 if none), and optionally the cost on a grid of steps (``curve_steps``, ``curve_costs``) for the
    report's Armijo figures."""

    steps_tried: np.ndarray
    costs_tried: np.ndarray
    phi0: float
    slope: float
    accepted: float
    c: float
    curve_steps: np.ndarray | None = None
    curve_costs: np.ndarray | None = None


@dataclass(frozen=True)
class IterationRecord:
    """One Newton iteration, taken at the iterate (xs, us): its cost, Σ_t‖Δu_t‖², the step taken."""

    cost: float
    """J at the iterate."""
    du_squared: float
    """Σ_t ‖Δu_t‖² of the Newton direction computed there (the stopping test's number)."""
    step: float
    """The step γ taken along it (0: none)."""
    armijo: ArmijoRecord | None
    xs: np.ndarray | None = field(default=None, repr=False)
    us: np.ndarray | None = field(default=None, repr=False)


@dataclass(frozen=True)
class Solution:
    """An optimal (or best found) trajectory.

    Attributes
    ----------
    xs : (T, 4) ndarray
        States.
    us : (T, 1) ndarray
        Inputs (the last row repeats us[T-2] and enters no cost).
    K : (T-1, 1, 4) ndarray
        The last LQ feedback gains (sign: Δu = K Δx + σ).
    sigma : (T-1, 1) ndarray
        Feed-forward.
    xs_ref, us_ref : ndarray
        The reference.
    dt : float
        [s].
    cost : float
        J at xs, us.
    status, message, nit : Status, str, int
        How the solve ended, in words, and the number of steps taken.
    history : tuple of IterationRecord
        One per direction computed (the last is the one that met the tolerance).
    info : dict
        The options, parameters and problem name that produced it, as plain data.
    """

    xs: np.ndarray
    us: np.ndarray
    K: np.ndarray
    sigma: np.ndarray
    xs_ref: np.ndarray
    us_ref: np.ndarray
    dt: float
    cost: float
    status: Status
    message: str
    nit: int
    history: tuple[IterationRecord, ...] = ()
    info: dict = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """The solve converged."""
        return self.status is Status.CONVERGED

    @property
    def time(self) -> np.ndarray:
        """Sample times (T,) [s] from 0."""
        return np.arange(self.xs.shape[0]) * self.dt

    @property
    def costs(self) -> np.ndarray:
        """J at the iterate of each direction (n_directions,)."""
        return np.array([h.cost for h in self.history])

    @property
    def du_squared(self) -> np.ndarray:
        """Σ_t ‖Δu_t‖² of each direction (n_directions,)."""
        return np.array([h.du_squared for h in self.history])

    @property
    def steps(self) -> np.ndarray:
        """The step γ taken along each direction (n_directions,); 0 for none (the converged one)."""
        return np.array([h.step for h in self.history])

    def save(self, path: str | Path, n_iterates: int = 6) -> None:
        """Write .npz (atomically): ``time, xs, us, xs_ref, us_ref, K, sigma``, per direction ``cost,
        du_squared, step``, up to ``n_iterates`` iterate snapshots spread over the history
        (``iterate_index, iterate_length, iterate_xs, iterate_us``, NaN-padded to T) and ``meta``: dt,
        final cost, status, message, nit, info and the Armijo records, as JSON."""
        snaps = [(i, h) for i, h in enumerate(self.history) if h.xs is not None]
        if len(snaps) > n_iterates:
            keep = np.unique(np.linspace(0, len(snaps) - 1, n_iterates).round().astype(int))
            snaps = [snaps[i] for i in keep]
        armijo = [None if h.armijo is None else {k: plain(v) for k, v in h.armijo.__dict__.items()}
                  for h in self.history]
        meta = {"dt": self.dt, "final_cost": self.cost, "status": self.status.value, "message": self.message,
                "nit": self.nit, "info": self.info, "armijo": armijo}
        T = self.xs.shape[0]
        it_xs, it_us = np.full((len(snaps), T, 4), np.nan), np.full((len(snaps), T, 1), np.nan)
        for k, (_, h) in enumerate(snaps):  # continuation stages have shorter iterates: NaN-padded
            it_xs[k, : len(h.xs)], it_us[k, : len(h.us)] = h.xs, h.us
        write_npz(path, time=self.time, xs=self.xs, us=self.us, xs_ref=self.xs_ref, us_ref=self.us_ref,
                  K=self.K, sigma=self.sigma, cost=self.costs, du_squared=self.du_squared, step=self.steps,
                  iterate_index=np.array([i for i, _ in snaps], dtype=int),
                  iterate_length=np.array([len(h.xs) for _, h in snaps], dtype=int),
                  iterate_xs=it_xs, iterate_us=it_us, meta=np.array(json.dumps(meta, default=plain)))

    @classmethod
    def load(cls, path: str | Path) -> "Solution":
        """Read what :meth:`save` wrote (iterate snapshots come back on their iterations); refuses
        anything else with a message naming the file."""
        required = {"xs", "us", "xs_ref", "us_ref", "K", "sigma", "cost", "du_squared", "step", "iterate_index",
                    "iterate_length", "iterate_xs", "iterate_us", "meta"}
        data = read_npz(path, required, "solution")
        try:
            meta = json.loads(str(data["meta"]))
            snaps = {int(i): (x[:n], u[:n]) for i, n, x, u in
                     zip(data["iterate_index"], data["iterate_length"], data["iterate_xs"], data["iterate_us"])}
            history = []
            for i, (c, d, s) in enumerate(zip(data["cost"], data["du_squared"], data["step"])):
                a = meta["armijo"][i]
                rec = None if a is None else ArmijoRecord(**{k: (np.array(v) if isinstance(v, list) else v)
                                                             for k, v in a.items()})
                x, u = snaps.get(i, (None, None))
                history.append(IterationRecord(float(c), float(d), float(s), rec, x, u))
            sol = cls(xs=data["xs"], us=data["us"], K=data["K"], sigma=data["sigma"], xs_ref=data["xs_ref"],
                      us_ref=data["us_ref"], dt=float(meta["dt"]), cost=float(meta["final_cost"]),
                      status=Status(meta["status"]), message=meta["message"], nit=int(meta["nit"]),
                      history=tuple(history), info=meta["info"])
        except (ValueError, TypeError, KeyError, IndexError) as exc:
            raise ValueError(f"{str(path)!r} is not a flexarm solution ({exc})") from None
        T = sol.xs.shape[0]
        if sol.xs.shape != (T, 4) or T < 2 or sol.us.shape != (T, 1) or sol.xs_ref.shape != (T, 4):
            raise ValueError(f"{str(path)!r} is not a flexarm solution: its arrays' shapes do not fit together")
        return sol
