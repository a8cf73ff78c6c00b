"""Every figure, drawn from result objects only (never re-running a solver). Each function returns a
matplotlib Figure, built without pyplot so nothing is shown or kept globally; the caller saves it."""
from __future__ import annotations

import re

import numpy as np
from matplotlib import colormaps
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from matplotlib.ticker import LogFormatterSciNotation, MaxNLocator

from flexarm.model.angles import wrap_angles
from flexarm.ocp.solution import Solution

LABELS = ("θ₁ [rad]", "θ₂ [rad]", "θ̇₁ [rad/s]", "θ̇₂ [rad/s]", "u [N m]")
"""Axis labels of the four states and the input, with units."""
STYLE = {"figsize_row": (9.0, 1.7), "ref": dict(ls="--", color="0.35", lw=1.2), "lw": 1.4}
"""Shared look: the size of one row of panels [in], the reference's dashed line, the line width."""


class _PlainLogFormatter(LogFormatterSciNotation):
    """Matplotlib's log-axis labels (10⁵, 2×10³) as plain text: typesetting them as mathtext would take
    a tenth of a second a figure. A label of another form is left as matplotlib writes it."""
    _SUPERSCRIPTS = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")

    def __call__(self, x, pos=None):
        label = super().__call__(x, pos)
        math = re.fullmatch(r"\$\\mathdefault\{(.*)\}\$", label)
        if math is None:
            return label
        body = math.group(1).replace(r"\times", "×")
        return re.sub(r"\^\{(-?\d+)\}", lambda e: e.group(1).translate(self._SUPERSCRIPTS), body)


def _fixed_margins(fig: Figure, rows: int = 1, left: float = 0.95, right: float = 0.15, top: float = 0.45,
                   bottom: float = 0.5, gap: float = 0.2) -> None:
    """Margins and the gap between stacked panels fixed in inches. These figures' labels have a known
    size, and a layout engine would measure every text of a figure on each save: half its drawing time."""
    w, h = fig.get_size_inches()
    panel = (h - top - bottom - (rows - 1) * gap) / rows
    fig.subplots_adjust(left=left / w, right=1 - right / w, bottom=bottom / h, top=1 - top / h, hspace=gap / panel)


def _rows(n: int, title: str) -> tuple[Figure, np.ndarray]:
    w, h = STYLE["figsize_row"]
    fig = Figure(figsize=(w, h * n + 0.6))
    _fixed_margins(fig, n)
    axes = np.atleast_1d(fig.subplots(n, 1, sharex=True))
    fig.suptitle(title)
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    return fig, axes


def _columns(xs, us):
    return [xs[:, i] for i in range(4)] + [us[:, 0]]


def states_and_input(time, xs, us, xs_ref=None, us_ref=None, title: str = "", labels=("trajectory", "reference")
                     ) -> Figure:
    """The four states and the input against time; a reference dashed when given.

    Parameters
    ----------
    time : (T,) ndarray
        Sample times [s].
    xs : (T, 4) ndarray
        States [rad, rad, rad/s, rad/s].
    us : (T, 1) or (T-1, 1) ndarray
        Inputs [N m].
    xs_ref, us_ref : ndarray, optional
        A reference of the same shapes, drawn dashed.
    title : str
    labels : (str, str)
        Legend entries of the trajectory and the reference.

    Returns
    -------
    Figure
        Five rows sharing the time axis.
    """
    fig, axes = _rows(5, title)
    for i, (ax, y) in enumerate(zip(axes, _columns(xs, us))):
        ax.plot(time[: len(y)], y, lw=STYLE["lw"], label=labels[0])
        if xs_ref is not None:
            yr = _columns(xs_ref, us_ref)[i]
            ax.plot(time[: len(yr)], yr, **STYLE["ref"], label=labels[1])
        ax.set_ylabel(LABELS[i])
    if xs_ref is not None:
        axes[0].legend(loc="best", fontsize=8)
    return fig


def optimal_vs_desired(sol: Solution, title: str = "Optimal trajectory vs desired curve") -> Figure:
    """Report §2.3.3 / §3.2.1: the optimal state-input trajectory (solid) and the desired curve (dashed)."""
    return states_and_input(sol.time, sol.xs, sol.us, sol.xs_ref, sol.us_ref, title, ("optimal", "desired"))


def snapshot_iterations(sol: Solution, max_lines: int = 5) -> list[int]:
    """Which iterations have snapshots to draw: up to max_lines spread over the history."""
    have = [i for i, h in enumerate(sol.history) if h.xs is not None]
    if len(have) <= max_lines:
        return have
    return [have[i] for i in np.unique(np.linspace(0, len(have) - 1, max_lines).round().astype(int))]


def iterations(sol: Solution, which: list[int] | None = None,
               title: str = "Trajectories along the iterations") -> Figure:
    """Report §2.3.4 / §3.2.2: chosen intermediate iterates, the optimum and the desired curve."""
    which = snapshot_iterations(sol) if which is None else which
    fig, axes = _rows(5, title)
    cmap = colormaps["viridis"]
    for k, it in enumerate(which):
        h = sol.history[it]
        if h.xs is None:
            raise ValueError(f"iteration {it} has no snapshot (solve with keep_iterates=True)")
        color = cmap(0.85 * k / max(1, len(which) - 1))
        for ax, y in zip(axes, _columns(h.xs, h.us)):
            ax.plot(sol.time[: len(y)], y, color=color, lw=1.0, alpha=0.8, label=f"iteration {it}")
    for i, (ax, y, yr) in enumerate(zip(axes, _columns(sol.xs, sol.us), _columns(sol.xs_ref, sol.us_ref))):
        ax.plot(sol.time, y, color="tab:red", lw=STYLE["lw"], label="optimal")
        ax.plot(sol.time, yr, **STYLE["ref"], label="desired")
        ax.set_ylabel(LABELS[i])
    axes[0].legend(loc="best", fontsize=7, ncol=3)
    return fig


def convergence(sol: Solution, title: str = "Descent direction norm and cost along the iterations") -> Figure:
    """Report §2.3.5 / §3.2.3: Σ‖Δu‖² and the cost per iteration on log scales; continuation stages marked."""
    fig = Figure(figsize=(9.0, 5.0))
    _fixed_margins(fig, 2)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    k = np.arange(len(sol.history))
    ax1.semilogy(k, sol.du_squared, "o-", ms=3)
    ax1.set_ylabel("Σₜ ‖Δuₜ‖²")
    tol = sol.info.get("options", {}).get("tol")
    if tol:
        ax1.axhline(tol, color="0.5", ls=":", label=f"tolerance {tol:g}")
        ax1.legend(fontsize=8)
    ax2.semilogy(k, sol.costs, "o-", ms=3, color="tab:orange")
    ax2.set_ylabel("cost J")
    ax2.set_xlabel("iteration (one Newton direction each, numbered from 0)")
    ax2.xaxis.set_major_locator(MaxNLocator(integer=True))
    start = 0
    kept = [s for s in sol.info.get("stages", []) if s.get("in_history", True)]
    for s in kept[:-1]:
        start += s["directions"]
        for ax in (ax1, ax2):
            ax.axvline(start - 0.5, color="0.7", lw=0.8)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3, which="both")
        ax.yaxis.set_major_formatter(_PlainLogFormatter())
        ax.yaxis.set_minor_formatter(_PlainLogFormatter(labelOnlyBase=False))
    fig.suptitle(title)
    return fig


def armijo(sol: Solution, iteration: int) -> Figure:
    """Report §2.3.7 / §3.2.4: the cost along the step size, the Armijo line φ(0) + c γ φ'(0), the tangent
    φ(0) + γ φ'(0), and the steps tried (the accepted one filled)."""
    rec = sol.history[iteration].armijo
    if rec is None:
        raise ValueError(f"iteration {iteration} has no line search (it met the tolerance)")
    fig = Figure(figsize=(7.0, 4.0))
    _fixed_margins(fig, top=0.35)
    ax = fig.subplots()
    top = rec.curve_steps.max() if rec.curve_steps is not None else max(rec.steps_tried.max(initial=1.0), 1.0)
    g = np.linspace(0.0, top, 50)
    if rec.curve_steps is not None:
        ax.plot(rec.curve_steps, rec.curve_costs, "-", color="tab:green", lw=1.8, label="J(u + γ d)")
    ax.plot(g, rec.phi0 + rec.c * g * rec.slope, "--", color="tab:blue", label=f"Armijo line (c = {rec.c:g})")
    ax.plot(g, rec.phi0 + g * rec.slope, "-", color="tab:red", lw=1.0, label="tangent")
    rejected = rec.steps_tried != rec.accepted
    ax.plot(rec.steps_tried[rejected], rec.costs_tried[rejected], "x", color="k", label="rejected steps")
    if rec.accepted > 0:
        ax.plot([rec.accepted], [rec.costs_tried[~rejected][0]], "o", color="k", label="accepted step")
    ax.plot([0.0], [rec.phi0], "o", mfc="w", color="k")
    lo = min(np.min(rec.curve_costs) if rec.curve_costs is not None else rec.phi0, rec.phi0 + rec.slope * top)
    span = rec.phi0 - lo
    finite = rec.costs_tried[np.isfinite(rec.costs_tried)]
    hi = max(rec.phi0, finite.max(initial=rec.phi0)) if rec.curve_costs is None else \
        max(rec.phi0, np.nanmax(np.where(np.isfinite(rec.curve_costs), rec.curve_costs, np.nan)))
    ax.set_ylim(lo - 0.1 * span, min(hi, rec.phi0 + 2 * span) + 0.1 * span)
    ax.set_xlabel("step size γ")
    ax.set_ylabel("cost")
    ax.set_title(f"Armijo line search, iteration {iteration}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def armijo_iterations(sol: Solution, max_plots: int = 4) -> list[int]:
    """Iterations with a line search to draw: the first, the last, and some between."""
    have = [i for i, h in enumerate(sol.history) if h.armijo is not None and h.armijo.curve_steps is not None]
    if len(have) <= max_plots:
        return have
    return [have[i] for i in np.unique(np.linspace(0, len(have) - 1, max_plots).round().astype(int))]


def tracking(trace, title: str = "") -> Figure:
    """Report §4.2 / §5.2: real state-input trajectory (solid) against the optimal one (dashed)."""
    title = title or f"{trace.controller} ({trace.solver}) tracking"
    return states_and_input(trace.time, trace.xs, trace.us, trace.xs_ref, trace.us_ref, title,
                            ("real", "optimal"))


def tracking_errors(trace, title: str = "") -> Figure:
    """Report §4.2 / §5.2: the tracking errors x_t − x*_t and u_t − u*_t."""
    title = title or f"{trace.controller} ({trace.solver}) tracking error"
    fig, axes = _rows(5, title)
    errs = _columns(trace.xs - trace.xs_ref, trace.us - trace.us_ref)
    for i, (ax, e) in enumerate(zip(axes, errs)):
        ax.plot(trace.time[: len(e)], e, lw=STYLE["lw"], color="tab:purple")
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_ylabel("Δ" + LABELS[i])
    return fig


def compare_controllers(traces: dict, title: str = "Controllers on one perturbation") -> Figure:
    """The tracking errors of several runs of the same trajectory, overlaid (θ1, θ2 and the input)."""
    fig, axes = _rows(3, title)
    for name, tr in traces.items():
        err = tr.xs - tr.xs_ref
        axes[0].plot(tr.time, err[:, 0], lw=1.2, label=name)
        axes[1].plot(tr.time, err[:, 1], lw=1.2, label=name)
        axes[2].plot(tr.time, tr.us[:, 0], lw=1.0, label=name)
    first = next(iter(traces.values()))
    axes[2].plot(first.time, first.us_ref[:, 0], **STYLE["ref"], label="optimal u*")
    axes[0].set_ylabel("θ₁ − θ₁* [rad]")
    axes[1].set_ylabel("θ₂ − θ₂* [rad]")
    axes[2].set_ylabel(LABELS[4])
    axes[0].legend(fontsize=8, ncol=2)
    axes[2].legend(fontsize=8, ncol=3)
    return fig


SWEEP_AXES = {
    "model:m1r1": "m₁ r₁ [× nominal]", "model:I1": "J₁ about the joint [× nominal]",
    "model:m2r2": "m₂ r₂ [× nominal]", "model:m2": "m₂ [× nominal]",
    "model:I2": "J₂ about the joint [× nominal]", "model:b1": "b₁ − nominal [N m s/rad]",
    "model:b2": "b₂ − nominal [N m s/rad]", "velocity_noise": "velocity measurement noise σ [rad/s]",
    "torque_noise": "torque noise σ [N m]", "torque_response": "torque response gain k (1: immediate) [–]",
    "delay": "measurement delay [s]", "perturbations": "perturbation profile (drawn at random, in no order)"}
"""The x-axis of each criterion of the robustness campaign, with its unit."""

OUTCOME_COLORS = {"reached the goal": "#1a9850", "missed": "#d73027"}
"""The colours of a run's outcome in the robustness figures (and their key)."""
_OUTCOME_CMAP = ListedColormap([OUTCOME_COLORS["missed"], OUTCOME_COLORS["reached the goal"]])
SEEDED = ("velocity_noise", "torque_noise")
"""Criteria with several seeded runs per value (the others have one run per value)."""


def robustness_curves(curves: dict, criterion: str) -> Figure:
    """The outcomes of one criterion of a robustness campaign (for 'model', a panel per parameter).

    The noise criteria draw, per controller, the fraction of seeds that reach the goal at each noise
    level (a level counts when it is above one half). The others have one run per value: each run is
    a cell, green when it reached the goal and red when it missed, a row per controller, so that no
    outcome hides behind another controller's; the perturbations' cells are their random profiles, in no order.
    """
    keys = sorted({k for c in curves.values() for k in c if k.split(":")[0] == criterion})
    names = [n for n, c in curves.items() if any(k in c for k in keys)]
    seeded = criterion in SEEDED
    panel = 2.2 if seeded else 0.32 * len(names) + 0.9
    fig = Figure(figsize=(9.0, panel * len(keys) + 0.9), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(keys), 1))
    for ax, key in zip(axes, keys):
        if seeded:
            for i, name in enumerate(names):  # thinner lines later, so that one on top of another shows
                ax.plot(curves[name][key]["values"], curves[name][key]["success"], marker="os^dv"[i % 5], ms=4,
                        lw=max(3.0 - 0.9 * i, 0.8), label=name)
            ax.axhline(0.5, color="0.5", ls=":", lw=1.0, label="a level counts above this")
            ax.set_ylim(-0.05, 1.05)
            ax.set_ylabel("fraction of seeds\nreaching the goal")
            ax.grid(alpha=0.3)
        else:
            _outcome_cells(ax, {n: curves[n][key] for n in names if key in curves[n]}, ordered=criterion != "perturbations")
        ax.set_xlabel(SWEEP_AXES.get(key, key))
    if seeded:
        fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=4, fontsize=8,
                   title="controller")
    else:
        _outcome_key(fig)
    fig.suptitle(f"Robustness: {criterion.replace('_', ' ')}")
    return fig


def _outcome_cells(ax, rows: dict, ordered: bool) -> None:
    """One row of outcome cells per controller; columns at the swept values (``ordered``) or numbered."""
    values = np.asarray(next(iter(rows.values()))["values"], dtype=float)
    grid = np.array([r["success"] for r in rows.values()], dtype=float)
    if ordered and len(values) > 1:
        mid = (values[1:] + values[:-1]) / 2
        edges = np.concatenate([[2 * values[0] - mid[0]], mid, [2 * values[-1] - mid[-1]]])
    else:
        edges = np.arange(len(values) + 1) - 0.5
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.pcolormesh(edges, np.arange(len(rows) + 1) - 0.5, grid, cmap=_OUTCOME_CMAP, vmin=0, vmax=1,
                  edgecolors="w", linewidth=0.5)
    ax.set_yticks(range(len(rows)), [f"{n} ({g.mean():.0%})" for n, g in zip(rows, grid)])
    ax.set_ylim(len(rows) - 0.5, -0.5)  # the first controller on top


def _outcome_key(fig: Figure) -> None:
    """The key of the outcome colours, below the figure."""
    fig.legend([Patch(color=c) for c in OUTCOME_COLORS.values()], list(OUTCOME_COLORS), loc="outside lower right",
               ncol=2, fontsize=8)


def robustness_region(rows: list[dict], controller: str) -> Figure:
    """Which starts x0* + (δθ1, δθ2, 0, 0) of the campaign's grid reach the goal: green and red cells,
    with their key."""
    rs = [r for r in rows if r["controller"] == controller and r["criterion"] == "region"]
    d1 = sorted({r["value"] for r in rs})
    d2 = sorted({float(r["parameter"]) for r in rs})
    grid = np.zeros((len(d2), len(d1)))
    for r in rs:
        grid[d2.index(float(r["parameter"])), d1.index(r["value"])] = r["success"]
    fig = Figure(figsize=(5.0, 4.6), layout="constrained")
    ax = fig.subplots()
    h1 = (d1[-1] - d1[0]) / (len(d1) - 1) if len(d1) > 1 else 1.0
    h2 = (d2[-1] - d2[0]) / (len(d2) - 1) if len(d2) > 1 else 1.0
    ax.imshow(grid, origin="lower", cmap=_OUTCOME_CMAP, vmin=0, vmax=1, aspect="auto", interpolation="nearest",
              extent=(d1[0] - h1 / 2, d1[-1] + h1 / 2, d2[0] - h2 / 2, d2[-1] + h2 / 2))
    ax.set_xlabel("δθ₁ of the start [rad]")
    ax.set_ylabel("δθ₂ of the start [rad]")
    ax.set_title(f"{controller}: start x0* + (δθ1, δθ2, 0, 0); {grid.mean():.0%} reach the goal", fontsize=10)
    _outcome_key(fig)
    return fig


def robustness_bars(scores: dict, title: str = "Robustness scorecard (region is reported beside the overall "
                                                "score)") -> Figure:
    """The criterion scores of each controller (name -> {criterion: score}) side by side, with the overall
    score."""
    names = list(scores)
    criteria = [c for c in next(iter(scores.values())) if c != "overall"] + ["overall"]
    fig = Figure(figsize=(9.0, 4.0), layout="constrained")
    ax = fig.subplots()
    width = 0.8 / max(1, len(names))
    x = np.arange(len(criteria))
    for i, name in enumerate(names):
        ax.bar(x + (i - (len(names) - 1) / 2) * width, [scores[name].get(c, np.nan) for c in criteria], width,
               label=name)
    ax.set_xticks(x, [c.replace("_", "\n") for c in criteria], fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("score (0: none survive, 1: all)")
    ax.grid(alpha=0.3, axis="y")
    fig.legend(*ax.get_legend_handles_labels(), loc="outside right upper", fontsize=8, title="controller")
    ax.set_title(title)
    return fig


def board_timeseries(time, xs, taus, torque_limit: float, resetting=None, title: str = "") -> Figure:
    """A board's run as the suite plots it (``plot_timeseries``): joint angles (wrapped into [−π, π)) with
    lines at −π, 0, π,
    velocities, and joint torques with the limit's lines; the board's reset phases shaded.

    Parameters
    ----------
    time : (N,) [s];  xs : (N, 4) states;  taus : (N, 2) joint torques [N m]
    torque_limit : the actuated joint's limit [N m];  resetting : (N,) bool, optional
    """
    fig, axes = _rows(3, title)
    wrapped = wrap_angles(xs[:, :2])  # readable even when the arm spins
    panels = ((wrapped, ("q₁", "q₂"), "q, wrapped [rad]", (-np.pi, 0.0, np.pi)),
              (xs[:, 2:], ("q̇₁", "q̇₂"), "velocity [rad/s]", (0.0,)),
              (taus, ("τ₁", "τ₂"), "torque [N m]", (-torque_limit, 0.0, torque_limit)))
    for ax, (ys, names, label, lines) in zip(axes, panels):
        for y, name in zip(ys.T, names):
            ax.plot(time, y, lw=1.0, label=name)
        for v in lines:
            ax.axhline(v, color="0.5", ls=":", lw=0.8)
        ax.set_ylabel(label)
        ax.legend(loc="upper right", fontsize=8, ncols=2)
    if resetting is not None and np.any(resetting):
        edges = np.flatnonzero(np.diff(np.concatenate([[0], np.asarray(resetting, int), [0]])))
        for a, b in zip(edges[::2], edges[1::2]):
            for ax in axes:
                ax.axvspan(time[a], time[min(b, len(time) - 1)], color="tab:red", alpha=0.2, lw=0)
        axes[0].legend(handles=[*axes[0].get_legend_handles_labels()[0],
                                Patch(color="tab:red", alpha=0.2, label="reset (controller off)")],
                       loc="upper right", fontsize=8, ncols=3)
    return fig


def board_sweeps(rows: list[dict], title: str = "") -> Figure:
    """Robustness v2's runs as the suite plots them (``benchmark_plot``): the success rate against each
    sweep's value, one panel per criterion, the model's sweep one line per parameter.

    Parameters
    ----------
    rows : the board's runs, dicts with criterion, parameter, value, success (``runs.csv``)
    """
    names = ("model", "velocity_noise", "torque_noise", "torque_response", "delay", "perturbations")
    units = {"model": "position in the sweep (−1 low, +1 high)", "velocity_noise": "σ [rad/s]",
             "torque_noise": "σ [N m]", "torque_response": "k", "delay": "delay [s]",
             "perturbations": "profile"}
    fig = Figure(figsize=(10.0, 6.2), layout="constrained")
    axes = fig.subplots(2, 3).ravel()
    fig.suptitle(title)
    for ax, name in zip(axes, names):
        runs = [r for r in rows if r["criterion"] == name]
        groups = sorted({r["parameter"] for r in runs})
        for g in groups:
            pts = {}
            for r in runs:
                if r["parameter"] == g:
                    pts.setdefault(r["value"], []).append(r["success"])
            v = np.array(sorted(pts))
            rate = np.array([np.mean(pts[x]) for x in v])
            if name == "model":  # each parameter on its sweep's position: −1 low end, 0 middle, +1 high end
                v = np.linspace(-1.0, 1.0, len(v))
            ax.plot(v, rate, marker="o", ms=3, lw=1.0, label=g or None)
        ax.set_title(name.replace("_", " "), fontsize=10)
        ax.set_xlabel(units[name], fontsize=8)
        ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
        if name == "model":
            ax.legend(fontsize=6, ncols=2)
    axes[0].set_ylabel("success rate")
    axes[3].set_ylabel("success rate")
    return fig


def search_history(history: list[dict], best, objective: str) -> Figure:
    """A design search: each trial's objective, robustness and performance, and the best so far."""
    fig, axes = _rows(2, f"Design search ({objective}): {len(history)} trials")
    n = np.arange(len(history))
    axes[0].plot(n, [h["value"] for h in history], "o", ms=3, label="trial")
    axes[0].plot(n, best, "-", lw=1.4, label="best so far")
    axes[0].set_ylabel("objective")
    axes[0].legend(fontsize=8)
    axes[1].plot(n, [h["robustness"] for h in history], "o", ms=3, label="robustness v2 (tuning grid)")
    axes[1].plot(n, [h["performance"] for h in history], "s", ms=3, label="performance v2")
    axes[1].set_ylabel("score")
    axes[1].legend(fontsize=8)
    axes[-1].set_xlabel("trial")
    return fig
