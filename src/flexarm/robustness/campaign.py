"""Robustness campaigns: how much model error, noise, lag, delay and push each controller survives.

The criteria are those of the robustness benchmark of the open double-pendulum (pendubot/acrobot)
benchmark suite, implemented for this package's plants and controllers. Each criterion sweeps one
disturbance over ``n_values`` values with the controller always built on the nominal model; a run
succeeds by the one success test of :mod:`flexarm.sim.goal`: its final state strictly within ``eps`` of
the goal (angles wrapped), or, with ``any_time``, some sample after the start.

* model: one parameter at a time, m1r1, I1, m2r2, m2, I2 over 0.75–1.25 × nominal (the benchmark's
  parameterization: inertias about the joints, mass × centre-of-mass products) and the viscous
  frictions f1, f2 over an additive range; score = successes / runs.
* velocity_noise, torque_noise: Gaussian σ over 0–0.5 rad/s and 0–1.1 N m, ``seeds`` runs each; a σ
  counts when more than half its seeds succeed; score = counted σ / values.
* torque_lag: τ_t = τ_{t−1} + κ (τ_des − τ_{t−1}), κ over 0.1–2.0; score = successes / values.
* delay: measurement delay over 0–0.04 s; score = successes / values.
* pushes: ``n_pushes`` profiles of three Gaussian torque pulses per joint (width σ in [0.05, 0.1] s,
  amplitude 0.5–5 N m with a random sign, centres at least 1 s apart), after the torque limit.
* region: the initial-state grid δθ1 × δθ2 of the P3 kind, reported beside the overall score.

overall = the mean of the first six scores. Runs of a gain-schedule controller (TV-LQR, and LQ-MPC
through its equivalent gains) go through one compiled kernel over the whole batch, and so do those of
the constrained MPC solved by the compiled active-set QP (``mpc-qp``); the same MPC solved by OSQP
(``mpc-osqp``, its cross-check) runs one by one in worker processes. ``scheduler='tcp://host:port'``
sends the same runs to a Dask distributed cluster; the noise is seeded per run, so results are
identical either way.
"""
from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import dataclasses
import math
import os
import time
from dataclasses import dataclass

import numpy as np

from flexarm.model.angles import wrapped_error
from flexarm.sim.goal import final_success
from flexarm.physics.params import ArmParams
from flexarm.presets import TOLERANCE
from flexarm.sim.loop import run_batch, run_law_batch
from flexarm.sim.plant import Plant, PlantArrays

CRITERIA = ("model", "velocity_noise", "torque_noise", "torque_lag", "delay", "pushes")
MODEL_PARAMS = ("m1r1", "I1", "m2r2", "m2", "I2", "f1", "f2")
CONTROLLERS = ("tvlqr", "mpc", "mpc-report", "mpc-qp")
"""The campaign's controllers by name; the application layer says what each is (``flexarm.app.presets``)."""
CROSS_CHECKS = ("mpc-osqp",)
"""Also selectable by name, never by default: the constrained MPC solved by OSQP, one run at a time, to
check ``mpc-qp`` against (the same law; its default campaign took 481 s when last timed, ``mpc-qp``'s
12–21 s)."""


@dataclass(frozen=True)
class RobustnessConfig:
    """A campaign; every number is the benchmark suite's default unless noted."""

    problem: str = "swingup"
    preset: str | None = None
    params: ArmParams | None = None
    """The nominal arm the plan is solved on (None: the problem's or the preset's)."""
    controllers: tuple[str, ...] = CONTROLLERS
    criteria: tuple[str, ...] = CRITERIA + ("region",)
    n_values: int = 21
    seeds: int = 10
    n_pushes: int = 50
    eps: tuple[float, ...] = TOLERANCE
    any_time: bool = False
    model_scale: tuple[float, ...] = (0.75, 1.25)
    friction_offset: tuple[float, ...] = (-0.1, 0.1)
    velocity_noise_max: float = 0.5
    torque_noise_max: float = 1.1
    torque_lag: tuple[float, ...] = (0.1, 2.0)
    delay_max: float = 0.04
    push_width: tuple[float, ...] = (0.05, 0.1)
    push_amplitude: tuple[float, ...] = (0.5, 5.0)
    push_gap: float = 1.0
    region_theta1: tuple[float, ...] = (-1.0, 1.0)
    region_theta2: tuple[float, ...] = (-1.0, 1.0)
    region_n: int = 21
    torque_limit: float | None = None
    """The plant's saturation [N m] (a preset's limit when it has one)."""
    seed: int = 0
    chunk: int = 64
    """Runs per task when the campaign is split over processes or a Dask cluster."""

    def __post_init__(self):
        bad = sorted(set(self.controllers) - set(CONTROLLERS) - set(CROSS_CHECKS))
        if bad:
            raise ValueError(f"unknown controller(s) {bad}; expected some of {list(CONTROLLERS + CROSS_CHECKS)}")
        bad = sorted(set(self.criteria) - set(CRITERIA) - {"region"})
        if bad:
            raise ValueError(f"unknown criteria {bad}; expected some of {list(CRITERIA) + ['region']}")
        for name in ("n_values", "seeds", "n_pushes", "region_n", "chunk"):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise ValueError(f"{name} must be a positive integer, got {v!r}")
        if len(self.eps) != 4 or not all(0 < e < math.inf for e in self.eps):
            raise ValueError(f"eps must be 4 finite positive tolerances, got {self.eps!r}")
        for name in ("model_scale", "friction_offset", "torque_lag", "push_width", "push_amplitude",
                     "region_theta1", "region_theta2"):
            lo_hi = getattr(self, name)  # a swept range: two finite numbers, the low one first
            if len(lo_hi) != 2 or not all(math.isfinite(v) for v in lo_hi) or not lo_hi[0] < lo_hi[1]:
                raise ValueError(f"{name} must be a range low,high of two finite numbers, low < high, got {lo_hi!r}")
        for name in ("velocity_noise_max", "torque_noise_max", "delay_max", "push_gap"):
            v = getattr(self, name)
            if not 0 <= v < math.inf:
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        if min(self.model_scale) <= 0 or min(self.torque_lag) <= 0 or min(self.push_width) <= 0:
            raise ValueError("model_scale, torque_lag and push_width must be > 0, got "
                             f"{self.model_scale!r}, {self.torque_lag!r}, {self.push_width!r}")


QUICK = RobustnessConfig(controllers=("tvlqr", "mpc", "mpc-report"), n_values=5, seeds=3, n_pushes=6, region_n=5)


def derived_vector(params: ArmParams, factor: dict[str, float] | None = None,
                   offset: dict[str, float] | None = None) -> np.ndarray:
    """The kernels' parameter vector (12,) of ``params`` in the benchmark's parameterization
    (:class:`~flexarm.physics.params.JointParams`), with some of its parameters scaled by ``factor`` or
    shifted by ``offset``, keyed as in MODEL_PARAMS: 'I1', 'I2' are the benchmark's names of J1, J2."""
    joint = params.joint_params()
    v = dataclasses.asdict(joint)
    field = {"I1": "J1", "I2": "J2"}
    for k, f in (factor or {}).items():
        v[field.get(k, k)] *= f
    for k, o in (offset or {}).items():
        v[field.get(k, k)] += o
    return dataclasses.replace(joint, **v).vector()


def push_profiles(n: int, T_end: float, cfg: RobustnessConfig, rng) -> list[tuple]:
    """n profiles of three pulses per joint, centres in [0.5, T_end − 0.5] s at least push_gap apart."""
    out = []
    for _ in range(n):
        pulses = []
        for joint in (1, 2):
            while True:
                centres = np.sort(rng.uniform(0.5, T_end - 0.5, 3))
                if np.all(np.diff(centres) >= cfg.push_gap):
                    break
            for c in centres:
                amp = rng.uniform(*cfg.push_amplitude) * rng.choice([-1.0, 1.0])
                pulses.append((float(joint), float(c), float(rng.uniform(*cfg.push_width)), float(amp)))
        out.append(tuple(pulses))
    return out


@dataclass
class Runs:
    """The campaign's runs, one row each: labels and the plant and start of every run."""

    criterion: list
    label: list      # the swept parameter (model) or ''
    value: list      # the swept value
    seed: list
    x0: list
    plants: list
    p: list


def build_runs(cfg: RobustnessConfig, params: ArmParams, dt: float, integrator: str, x0: np.ndarray,
               T_end: float) -> Runs:
    """Every run of the campaign (deterministic in cfg.seed)."""
    rng = np.random.default_rng(cfg.seed)
    base = Plant(params=params, dt=dt, integrator=integrator, torque_limit=cfg.torque_limit)
    nominal = derived_vector(params)
    runs = Runs([], [], [], [], [], [], [])

    def add(criterion, label, value, seed, plant, p=nominal, start=x0):
        runs.criterion.append(criterion); runs.label.append(label); runs.value.append(float(value))
        runs.seed.append(int(seed)); runs.x0.append(np.asarray(start, float)); runs.plants.append(plant)
        runs.p.append(p)

    n = cfg.n_values
    seeds = rng.integers(1, 2**62, size=cfg.seeds)
    for criterion in cfg.criteria:
        if criterion == "model":
            for name in MODEL_PARAMS:
                friction = name in ("f1", "f2")
                values = np.linspace(*(cfg.friction_offset if friction else cfg.model_scale), n)
                for v in values:
                    p = derived_vector(params, offset={name: v}) if friction else derived_vector(params, {name: v})
                    add("model", name, v, 0, base, p)
        elif criterion in ("velocity_noise", "torque_noise"):
            top = cfg.velocity_noise_max if criterion == "velocity_noise" else cfg.torque_noise_max
            for v in np.linspace(0.0, top, n):
                for s in seeds:
                    plant = (dataclasses.replace(base, measurement_noise=(0.0, 0.0, v, v), seed=int(s))
                             if criterion == "velocity_noise" else
                             dataclasses.replace(base, torque_noise=float(v), seed=int(s)))
                    add(criterion, "", v, s, plant)
        elif criterion == "torque_lag":
            for v in np.linspace(*cfg.torque_lag, n):
                add(criterion, "", v, 0, dataclasses.replace(base, torque_lag=float(v)))
        elif criterion == "delay":
            for v in np.linspace(0.0, cfg.delay_max, n):
                add(criterion, "", v, 0, dataclasses.replace(base, measurement_delay=int(round(v / dt))))
        elif criterion == "pushes":
            for i, prof in enumerate(push_profiles(cfg.n_pushes, T_end, cfg, rng)):
                add(criterion, "", i, 0, dataclasses.replace(base, pushes=prof))
        elif criterion == "region":
            for d1 in np.linspace(*cfg.region_theta1, cfg.region_n):
                for d2 in np.linspace(*cfg.region_theta2, cfg.region_n):
                    add(criterion, f"{d2:.6g}", d1, 0, base, start=x0 + np.array([d1, d2, 0.0, 0.0]))
    return runs


# ---- running a campaign -----------------------------------------------------------------------------

def _chunk(job):
    """Run one chunk of a controller's runs; a plain function so processes and Dask workers can call it.
    ``job``'s first item is the controller's compiled law, or for a controller with none the picklable
    function that builds it (here, or in a worker process): it is then called sample by sample, and a
    run whose solver fails stops there and counts as failed."""
    law_or_make, X0, a, goal, eps = job
    if callable(law_or_make):
        return run_batch(law_or_make(), X0, a, goal, eps)[:3]
    return run_law_batch(law_or_make, X0, a, goal, eps)


PROGRESS_EVERY = 5.0
"""Seconds between progress lines of a campaign."""
SCHEDULER_TIMEOUT = 10
"""Seconds to wait for a Dask scheduler to answer before giving up."""


class Executor:
    """Where chunks of work run: this process's threads (the kernel's), local processes, or the Dask
    cluster at ``scheduler`` ('tcp://host:port', or a distributed Client); the campaigns and the design
    search (:mod:`flexarm.benchmark.tuning`) share it."""

    def __init__(self, scheduler: str | None, workers: int | None):
        self.scheduler, self.workers = scheduler, workers or os.cpu_count() or 1
        self.client, self.owned = None, False
        if scheduler:
            try:
                from distributed import Client
            except ImportError:
                raise ValueError("--scheduler needs Dask distributed: pip install 'flexarm[dask]' (in a clone: pip install '.[dask]')") from None
            self.owned = isinstance(scheduler, str)
            if self.owned:
                try:
                    self.client = Client(scheduler, timeout=SCHEDULER_TIMEOUT)
                except (OSError, TimeoutError, ValueError) as exc:
                    raise ValueError(f"no Dask scheduler answered at {scheduler!r} within "
                                     f"{SCHEDULER_TIMEOUT} s ({type(exc).__name__})") from None
            else:
                self.client = scheduler

    def close(self) -> None:
        if self.owned:
            self.client.close()

    def map(self, fn, jobs, threaded: bool, progress=None):
        """[fn(job) for job in jobs], in order; ``progress(done, total)`` after each job."""
        done = 0

        def tick(result):
            nonlocal done
            done += 1
            if progress:
                progress(done, len(jobs))
            return result

        if self.client is not None:
            from distributed import as_completed

            futures = self.client.map(fn, jobs, pure=False)
            for _ in as_completed(futures):
                tick(None)
            return self.client.gather(futures)
        if threaded or self.workers == 1 or len(jobs) == 1:  # the kernel already uses every core
            return [tick(fn(j)) for j in jobs]
        # spawn, not fork: the parent's compiled kernels run OpenMP threads, which fork would break
        with cf.ProcessPoolExecutor(self.workers, mp_context=mp.get_context("spawn")) as pool:
            return [tick(r) for r in pool.map(fn, jobs)]


def run_campaign(cfg: RobustnessConfig, model, xs_ref, us_ref, controllers: dict, progress=None,
                 scheduler=None, workers: int | None = None) -> dict:
    """Run every controller of ``cfg`` on the campaign's runs. Returns {'runs': rows, 'scores': ...}.

    ``controllers`` maps each name of ``cfg.controllers`` to a picklable function of no arguments that
    builds the controller on the nominal ``model`` along (xs_ref, us_ref). One that declares a compiled
    law runs in the batched kernel; any other runs sample by sample, in worker processes (or on the Dask
    cluster of ``scheduler``).
    """
    missing = sorted(set(cfg.controllers) - set(controllers))
    if missing:
        raise ValueError(f"no controller given for {missing}")
    T = xs_ref.shape[0]
    goal, eps = xs_ref[-1].copy(), np.asarray(cfg.eps, float)
    runs = build_runs(cfg, model.params, model.dt, model.integrator.value, xs_ref[0].copy(), (T - 1) * model.dt)
    R = len(runs.criterion)
    arrays = PlantArrays.stack(runs.plants, p=np.array(runs.p))
    X0 = np.array(runs.x0)
    exe = Executor(scheduler, workers)
    chunks = [slice(i, min(i + cfg.chunk, R)) for i in range(0, R, cfg.chunk)]
    rows, scores = [], {}
    started, shown = time.perf_counter(), [0.0]
    for k, name in enumerate(cfg.controllers):
        phase = time.perf_counter()

        def tick(done, total, k=k, name=name, phase=phase):
            # the time left is this controller's own rate times its chunks left: controllers differ by 100×
            now = time.perf_counter()
            if progress and (done == total or now - started - shown[0] >= PROGRESS_EVERY):
                shown[0] = now - started
                left = (now - phase) / done * (total - done)
                more = len(cfg.controllers) - k - 1
                progress(f"{name}: {done}/{total} chunks of {cfg.chunk} runs; {now - started:.0f} s elapsed, "
                         f"about {left:.0f} s left for {name}" + (f", then {more} more controller(s)" if more else ""))
        law = controllers[name]().law()
        jobs = [(controllers[name] if law is None else law, X0[c], arrays.select(c), goal, eps) for c in chunks]
        # a compiled law's chunks run one after the other here: its kernel already uses every core
        parts = exe.map(_chunk, jobs, threaded=law is not None, progress=tick)
        final, stopped, reached = (np.concatenate([p[k] for p in parts]) for k in range(3))
        success = reached if cfg.any_time else final_success(final, stopped, goal, eps)
        err = np.linalg.norm(wrapped_error(final, goal), axis=1)
        for i in range(R):
            rows.append({"controller": name, "criterion": runs.criterion[i], "parameter": runs.label[i],
                         "value": runs.value[i], "seed": runs.seed[i], "success": bool(success[i]),
                         "final_error": float(err[i]) if stopped[i] < 0 else float("inf")})
        scores[name] = score(cfg, [r for r in rows if r["controller"] == name])
    exe.close()
    return {"runs": rows, "scores": scores}


def score(cfg: RobustnessConfig, rows: list[dict]) -> dict:
    """The criteria scores of one controller's rows, their mean ``overall`` over the six benchmark
    criteria present, and the region's success fraction beside it."""
    out = {}
    for criterion in cfg.criteria:
        rs = [r for r in rows if r["criterion"] == criterion]
        if not rs:
            continue
        if criterion in ("velocity_noise", "torque_noise"):
            values = sorted({r["value"] for r in rs})
            counted = [np.mean([r["success"] for r in rs if r["value"] == v]) > 0.5 for v in values]
            out[criterion] = float(np.mean(counted))
        else:
            out[criterion] = float(np.mean([r["success"] for r in rs]))
    present = [out[c] for c in CRITERIA if c in out]
    out["overall"] = float(np.mean(present)) if present else float("nan")
    return out


def success_curves(cfg: RobustnessConfig, rows: list[dict]) -> dict:
    """Per controller and criterion (and model parameter): swept values and success fraction — the data
    behind the figures, plain lists (JSON)."""
    curves = {}
    for name in dict.fromkeys(r["controller"] for r in rows):
        mine = [r for r in rows if r["controller"] == name]
        c = {}
        for criterion in cfg.criteria:
            if criterion == "region":
                continue
            rs = [r for r in mine if r["criterion"] == criterion]
            keys = sorted({r["parameter"] for r in rs})
            for key in keys:
                sub = [r for r in rs if r["parameter"] == key]
                values = sorted({r["value"] for r in sub})
                c[criterion + (f":{key}" if key else "")] = {
                    "values": values, "success": [float(np.mean([r["success"] for r in sub if r["value"] == v]))
                                                  for v in values]}
        curves[name] = c
    return curves
