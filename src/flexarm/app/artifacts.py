"""Writing results to a run directory: data (.npz, .csv), summary.json, config.toml and figures; and
the line that says where a long command's time went (:class:`Stopwatch`).

Every file is written atomically; a directory that already holds files is refused unless ``force``.
Matplotlib is imported by the functions that draw (``plan_figures``, ``track_figures``), not here: a
command that writes no figure never loads it.
"""
from __future__ import annotations

import os
import shutil
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from flexarm import __version__
from flexarm.app import config
from flexarm._io import save_figure, write_csv, write_json, write_toml
from flexarm.sim.metrics import tracking_metrics
from flexarm.ocp.solution import Solution


class Stopwatch:
    """Where a command's time goes: the seconds of each named part, timed as it runs, and one line for
    the record when the whole took long.

    Parameters
    ----------
    before : float, optional
        Seconds the process had run before the watch started (Python, numpy and numba starting up),
        counted as the first part, "to start".
    started : float, optional
        The ``time.perf_counter()`` reading it starts from (default: now).

    Examples
    --------
    >>> clock = Stopwatch(before=0.8)
    >>> with clock.part("to plan"):
    ...     solve()  # doctest: +SKIP
    >>> clock.report()  # doctest: +SKIP
    2.9 s in all (0.8 s to start, 1.9 s to plan, 0.2 s other)
    """

    LONG = 2.0
    """A command that took at least this long [s] says where its time went."""

    def __init__(self, before: float | None = None, started: float | None = None):
        self.started = time.perf_counter() if started is None else started
        self.parts: dict[str, float] = {"to start": before} if before else {}
        self._mark = self.started

    @contextmanager
    def part(self, name: str):
        """Time the block as part ``name`` (added to what that part already had)."""
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self._mark = time.perf_counter()
            self.parts[name] = self.parts.get(name, 0.0) + self._mark - t0

    def lap(self, name: str) -> None:
        """Add the time since the previous lap or part (or since the watch started) to part ``name``:
        for a sequence of steps, each named as it ends."""
        now = time.perf_counter()
        self.parts[name] = self.parts.get(name, 0.0) + now - self._mark
        self._mark = now

    def total(self) -> float:
        """Seconds since the watch started, with the start-up before it."""
        return time.perf_counter() - self.started + self.parts.get("to start", 0.0)

    def line(self, at_least: float | None = None) -> str | None:
        """``"2.9 s in all (0.8 s to start, 0.4 s to plan, …)"`` when the total is at least ``at_least``
        seconds (default :attr:`LONG`), else None; time in no part is "other" (parts and other are shown
        from 0.1 s)."""
        total = self.total()
        if total < (self.LONG if at_least is None else at_least):
            return None
        parts = [f"{v:.1f} s {k}" for k, v in self.parts.items() if v >= 0.05]
        other = total - sum(self.parts.values())
        if other >= 0.05:
            parts.append(f"{other:.1f} s other")
        return f"{total:.1f} s in all" + (f" ({', '.join(parts)})" if parts else "")

    def report(self) -> None:
        """Print :meth:`line` when the command took long."""
        line = self.line()
        if line:
            print(line, flush=True)


@contextmanager
def output_dir(out: str | Path, force: bool, figures: bool = True, inputs=()):
    """Where a command writes its results: yields a fresh staging directory beside ``out`` (with a
    ``figures/`` subdirectory unless ``figures`` is False) that becomes ``out`` when the block ends
    without an exception.

    A directory ``out`` that already has files is refused unless ``force``, which replaces it whole
    (no old figure stays beside new ones), and it is refused when it holds one of the command's
    ``inputs`` (paths; None skipped), which replacing it would delete. If the block fails or is
    interrupted, the staging directory and any parent directories made for it are removed: nothing is
    left at ``out``.
    """
    if not str(out).strip():
        raise ValueError("the output directory must be named (--out DIR), got an empty path")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"output path {str(out)!r} exists and is not a directory")
    here = Path.cwd().resolve()
    if out.resolve() == here or out.resolve() in here.parents:
        raise ValueError(f"output directory {str(out)!r} holds the working directory; it cannot be replaced")
    if out.is_dir() and any(out.iterdir()) and not force:
        raise ValueError(f"output directory {str(out)!r} already has files; pass --force to replace them")
    for given in (i for i in inputs if i is not None):
        if out.resolve() in Path(given).resolve().parents:
            raise ValueError(f"output directory {str(out)!r} holds this command's input {str(given)!r}, which "
                             "replacing it would delete; write the results elsewhere")
    made = [p for p in [out.parent, *out.parent.parents] if not p.exists()]
    existing = next(p for p in [out.parent, *out.parent.parents] if p.exists())
    if not existing.is_dir():
        raise ValueError(f"cannot write the output directory {str(out)!r}: {str(existing)!r} is not a directory")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.partial-"))
        os.chmod(stage, 0o777 & ~_umask())  # mkdtemp makes 0700; a results directory is an ordinary one
        if figures:
            (stage / "figures").mkdir()
    except OSError as exc:
        _remove_empty(made)
        raise ValueError(f"cannot write the output directory {str(out)!r}: {exc.strerror or exc}") from None
    try:
        yield stage
        if out.is_dir():
            old = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.old-"))
            out.rename(old / "dir")
            stage.rename(out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            stage.rename(out)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        _remove_empty(made)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _remove_empty(dirs) -> None:
    """Remove the directories ``dirs`` (deepest first) where they are empty."""
    for d in dirs:
        try:
            d.rmdir()
        except OSError:
            break


def versions(*more: str) -> dict[str, str]:
    """The versions of flexarm, numpy, scipy, numba and matplotlib (the ``[versions]`` of config.toml), and of the
    distributions ``more`` names, read from the installed distributions' metadata, so that recording them imports
    none of them."""
    from importlib.metadata import PackageNotFoundError, version

    def installed(name: str) -> str:
        try:
            return version(name)
        except PackageNotFoundError:
            return "not installed"

    return {"flexarm": __version__, "numpy": np.__version__,
            **{name: installed(name) for name in ("scipy", "numba", "matplotlib", *more)}}


def search_versions() -> dict[str, str]:
    """:func:`versions` with optuna's, and each loaded BLAS with its kernels (OpenBLAS picks them by the CPU), named
    by the directory of its library (numpy's and scipy's each bring one): what a search's path depends on besides
    its own settings (best.json's ``versions``)."""
    import scipy.linalg  # noqa: F401  (loads scipy's BLAS, which a search's boards use, before the count)
    from threadpoolctl import threadpool_info

    blas = sorted(f"{Path(i['filepath']).parent.name}: {i['internal_api']} {i['version']} {i.get('architecture', '')}"
                  .strip() for i in threadpool_info() if i["user_api"] == "blas")
    return {**versions("optuna"), "blas": ", ".join(blas) or "none found"}


def write_config(out: Path, cfg, section: str) -> None:
    """Write ``out/config.toml``: ``[arm]`` (when the config has an arm), the config as table
    ``[section]`` and ``[versions]``; ``flexarm <command> --config`` reads it back."""
    data = config.to_dict(cfg)
    arm = data.pop("arm", None)
    write_toml(out / "config.toml", {**({"arm": arm} if arm else {}), section: data,
                                     "versions": versions()})


def trajectory_csv(path, time, xs, us, xs_ref=None, us_ref=None) -> None:
    """Write a trajectory as CSV: columns time [s], θ1, θ2 [rad], θ̇1, θ̇2 [rad/s], u [N m], then the same
    five of the reference (``_ref``) when given.

    Parameters
    ----------
    path : str or Path
    time : (T,) ndarray
    xs : (T, 4) ndarray
    us : (≥ T, 1) ndarray
        Only the first T rows are written.
    xs_ref, us_ref : (T, 4), (T, 1) ndarray, optional
    """
    cols = [time[:, None], xs, us[: len(time)]]
    header = ["time", "theta1", "theta2", "dtheta1", "dtheta2", "u"]
    if xs_ref is not None:
        cols += [xs_ref, us_ref]
        header += ["theta1_ref", "theta2_ref", "dtheta1_ref", "dtheta2_ref", "u_ref"]
    write_csv(path, header, np.hstack(cols))


def write_table_csv(path, rows: list[dict]) -> None:
    """Rows of plain values as CSV with a header: every key any row has, in the order first met (a search's
    failed trial has an error and no criteria); a cell a row does not have is empty."""
    import csv
    import io

    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(dict.fromkeys(k for row in rows for k in row)))
    writer.writeheader()
    writer.writerows(rows)
    from flexarm._io import write_text

    write_text(path, buf.getvalue())


def write_timeseries_csv(path, run: dict) -> None:
    """A board's run (``time``, ``xs``, ``taus`` and, where the board has them, ``resetting`` flags) as
    CSV, one row per sample, as the suite saves its runs: t, q1, q2, dq1, dq2, tau1, tau2[, reset]."""
    header = ["t", "q1", "q2", "dq1", "dq2", "tau1", "tau2"]
    cols = [run["time"][:, None], run["xs"], run["taus"]]
    if "resetting" in run:
        header.append("reset")
        cols.append(run["resetting"][:, None].astype(float))
    write_csv(path, header, np.hstack(cols))


def plan_summary(cfg, sol: Solution) -> dict:
    """The summary.json of a plan: problem, iterations taken and directions computed, cost, status and
    message, final state, wall time [s] and the continuation stages (None for P1)."""
    return {"problem": cfg.problem, "iterations": sol.nit, "directions": len(sol.history),
            "cost": sol.cost, "converged": sol.success, "status": sol.status.value, "message": sol.message,
            "final_state": sol.xs[-1].tolist(), "wall_time_s": sol.info.get("wall_time_s"),
            "stages": sol.info.get("stages")}


def plan_figures(sol: Solution, prefix: str) -> dict[str, object]:
    """Every figure of the report's chapters 2-3 for one solution: name -> Figure."""
    from flexarm.viz import plotting

    figs = {f"{prefix}_optimal_vs_desired": plotting.optimal_vs_desired(sol),
            f"{prefix}_convergence": plotting.convergence(sol)}
    if plotting.snapshot_iterations(sol):
        figs[f"{prefix}_iterations"] = plotting.iterations(sol)
    for it in plotting.armijo_iterations(sol):
        figs[f"{prefix}_armijo_{it:02d}"] = plotting.armijo(sol, it)
    return figs


def save_figures(out: Path, figs: dict) -> list[Path]:
    """Save each Figure of ``figs`` (name -> Figure) as ``out/figures/<name>.png``; returns the paths."""
    paths = []
    for name, fig in figs.items():
        path = out / "figures" / f"{name}.png"
        save_figure(fig, path)
        paths.append(path)
    return paths


def write_plan(out: Path, cfg, sol: Solution, figures: bool = True) -> dict:
    """solution.npz, solution.csv, summary.json, config.toml and figures/ for one plan."""
    sol.save(out / "solution.npz")
    trajectory_csv(out / "solution.csv", sol.time, sol.xs, sol.us, sol.xs_ref, sol.us_ref)
    summary = plan_summary(cfg, sol)
    write_json(out / "summary.json", summary)
    write_config(out, cfg, "plan")
    if figures:
        save_figures(out, plan_figures(sol, cfg.problem))
    return summary


NULL_MEANS = {
    "final_error": "the run stopped early (diverged, or its solver failed): no final state",
    "criteria.swingup_time": "the tip never stayed above 0.9 (l1 + l2) until the end: no swing-up",
    "stopped_at_s": "the run went to its end"}
"""What a null in a summary.json stands for (JSON has no infinity)."""


def is_swingup(trace) -> bool:
    """Whether the trajectory a trace tracked ends upright (tip above 0.9 (l1 + l2)): only then do the
    pendubot benchmark's swing-up criteria mean anything."""
    p = trace.info.get("plant", {}).get("params")
    if p is None:
        return False
    x = trace.xs_ref[-1]
    tip_y = -p["l1"] * np.cos(x[0]) - p["l2"] * np.cos(x[0] + x[1])
    return bool(tip_y > 0.9 * (p["l1"] + p["l2"]))


def criteria_of(trace) -> dict:
    """The benchmark criteria of a trace, with the link lengths and the actuated joint of the plant it ran on."""
    from flexarm.benchmark.performance import benchmark_criteria  # the boards' modules: not for a plan (0.2 s)

    p = trace.info.get("plant", {}).get("params")
    if p is None:
        raise ValueError("the trace does not record its plant's parameters (l1, l2) for the criteria")
    return benchmark_criteria(trace, p["l1"], p["l2"], p.get("actuated", 1))


def track_figures(trace, prefix: str) -> dict:
    """The two figures of a tracking run (states and torque against the optimum, and the errors):
    name -> Figure."""
    from flexarm.viz import plotting

    return {f"{prefix}_tracking": plotting.tracking(trace), f"{prefix}_errors": plotting.tracking_errors(trace)}


def write_track(out: Path, cfg, trace, figures: bool = True) -> dict:
    """trace.npz, trace.csv, summary.json, config.toml and figures/ for one tracking run."""
    trace.save(out / "trace.npz")
    trajectory_csv(out / "trace.csv", trace.time, trace.xs, trace.us, trace.xs_ref, trace.us_ref)
    summary = {**tracking_metrics(trace), "criteria": criteria_of(trace)}
    write_json(out / "summary.json", {**summary, "null_means": NULL_MEANS})
    write_config(out, cfg, "track")
    if figures:
        save_figures(out, track_figures(trace, f"{trace.controller}_{trace.solver}"))
    return summary
