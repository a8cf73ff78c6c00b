"""A closed-loop run as data: the Trace the simulator returns, and its .npz file format."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flexarm._io import plain, read_npz, write_npz
from flexarm.sim.goal import RunStatus


@dataclass(frozen=True)
class Trace:
    """A closed-loop run.

    Attributes
    ----------
    time : (T,) ndarray
        [s].
    xs : (T, 4) ndarray
        True states.
    us : (T, 1) ndarray
        Applied torques (the last row repeats).
    xs_ref, us_ref : ndarray
        The trajectory tracked.
    solve_time : (T-1,) ndarray
        Controller time per step [s].
    controller, solver : str
        Names.
    status : RunStatus
        How the run ended, by the one success test of :mod:`flexarm.sim.goal`.
    stopped_at : int
        The first sample without a valid state (the run diverged, or its solver failed), or -1.
    message : str
        Why it ended so, in words.
    info : dict
        The plant and controller settings, as plain data.
    """

    time: np.ndarray
    xs: np.ndarray
    us: np.ndarray
    xs_ref: np.ndarray
    us_ref: np.ndarray
    solve_time: np.ndarray
    controller: str
    solver: str = ""
    status: RunStatus = RunStatus.SUCCESS
    stopped_at: int = -1
    message: str = ""
    info: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """The run reached its goal."""
        return self.status is RunStatus.SUCCESS

    def save(self, path: str | Path) -> None:
        """Write .npz (atomically): ``time, xs, us, xs_ref, us_ref, solve_time`` and ``meta`` (controller,
        solver, status, stopped_at, message, info) as JSON."""
        meta = {"controller": self.controller, "solver": self.solver, "status": self.status.value,
                "stopped_at": self.stopped_at, "message": self.message, "info": self.info}
        write_npz(path, time=self.time, xs=self.xs, us=self.us, xs_ref=self.xs_ref, us_ref=self.us_ref,
                  solve_time=self.solve_time, meta=np.array(json.dumps(meta, default=plain)))

    @classmethod
    def load(cls, path: str | Path) -> "Trace":
        """Read what :meth:`save` wrote; refuses anything else with a message naming the file."""
        data = read_npz(path, {"time", "xs", "us", "xs_ref", "us_ref", "solve_time", "meta"}, "trace")
        try:
            meta = json.loads(str(data.pop("meta")))
            meta["status"] = RunStatus(meta["status"])
            trace = cls(**data, **meta)
        except (ValueError, TypeError, KeyError) as exc:
            raise ValueError(f"{str(path)!r} is not a flexarm trace ({exc})") from None
        T = trace.time.shape
        if (len(T) != 1 or T[0] < 2 or trace.xs.shape != (T[0], 4) or trace.us.shape != (T[0], 1)
                or trace.xs_ref.shape != (T[0], 4) or trace.solve_time.shape != (T[0] - 1,)):
            raise ValueError(f"{str(path)!r} is not a flexarm trace: its arrays' shapes do not fit together")
        return trace
