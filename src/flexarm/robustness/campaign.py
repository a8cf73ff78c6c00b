"""Robustness campaigns: how much model error, noise, torque response, delay and perturbation each of the
report's trackers survives.

The runs are those of the one sweep (:mod:`flexarm.sim.sweep`), in the campaign's preset of it
(:meth:`RobustnessConfig.sweep`), around the plan the trackers follow; a run succeeds by the one success
test of :mod:`flexarm.sim.goal`: its final state strictly within ``eps`` of the goal (angles wrapped), or,
with ``any_time``, some sample after the start.

* model: one parameter at a time, m1r1, I1, m2r2, m2, I2 over 0.75–1.25 × nominal (the benchmark's
  parameterization: inertias about the joints, mass × centre-of-mass products) and the viscous
  frictions b1, b2 over an offset added to the nominal ones; score = successes / runs.
* velocity_noise, torque_noise: Gaussian σ over 0–0.5 rad/s and 0–1.1 N m, ``repetitions`` runs each (the
  same seeds at every level); a σ counts when more than half its runs succeed; score = counted σ / values.
* torque_response: τ_t = τ_{t−1} + k (τ_des − τ_{t−1}), k over 0.1–2.0; score = successes / values.
* delay: measurement delay over 0–0.04 s (rounded to samples); score = successes / values.
* perturbations: ``n_perturbations`` profiles of three Gaussian torque pulses per joint (width σ in
  [0.05, 0.1] s, amplitude 0.5–5 N m with a random sign, centres at least 1 s apart), after the torque limit.
* region: the initial-state grid δθ1 × δθ2 of the P3 kind, reported beside the overall score.

overall = the mean of the first six scores. A controller that declares a compiled law (TV-LQR, LQ-MPC
through its equivalent gains, the constrained MPC solved by the compiled active-set QP, ``mpc-qp``) runs
every run in one kernel; the same MPC solved by OSQP (``mpc-osqp``, its cross-check) runs one by one in
worker processes. ``scheduler='tcp://host:port'`` sends the same runs to a Dask distributed cluster; the
noise is seeded per run, so results are identical either way.
"""
from __future__ import annotations

import concurrent.futures as cf
import math
import multiprocessing as mp
import os
import time
from dataclasses import dataclass, fields
from typing import ClassVar, get_args

import numpy as np

from flexarm.names import CampaignController, is_user_controller
from flexarm.errors import ClusterError
from flexarm.model.angles import wrapped_error
from flexarm.physics.params import ArmParams
from flexarm.presets import TOLERANCE
from flexarm.sim.goal import final_success
from flexarm.sim.loop import run_batch, run_law_batch
from flexarm.sim.sweep import CRITERIA, Sweep, build_runs
from flexarm.sim.sweep import score as sweep_score

CAMPAIGN_MODEL_PARAMETERS = ("m1r1", "I1", "m2r2", "m2", "I2", "b1", "b2")
"""The model parameters the campaign sweeps (the suite's names)."""
CROSS_CHECKS = ("mpc-osqp",)
"""Also selectable by name, never by default: the constrained MPC solved by OSQP, one run at a time, to
check ``mpc-qp`` against (the same law; its default campaign took 481 s when last timed, ``mpc-qp``'s
12–21 s)."""
CONTROLLERS = tuple(c for c in get_args(CampaignController) if c not in CROSS_CHECKS)
"""The campaign's controllers by name; the application layer says what each is (``flexarm.app.presets``)."""

MAX_RUNS = 1_000_000
"""The most runs a campaign accepts per controller (the default has 1099; a million take hours)."""
RENAMED_SETTINGS = {"torque_lag": "torque_response", "n_pushes": "n_perturbations", "seeds": "repetitions",
                    "friction_offset": "viscous_friction", "push_width": "perturbation_width",
                    "push_amplitude": "perturbation_amplitude", "push_gap": "perturbation_gap"}
"""The campaign's settings by their names before the sweep took the suite's vocabulary."""
RENAMED_CRITERIA = {"torque_lag": "torque_response", "pushes": "perturbations"}
"""The same for its criteria (its model parameters f1, f2 are now b1, b2)."""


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
    repetitions: int = 10
    """Noise runs per level (the same seeds at every level)."""
    n_perturbations: int = 50
    eps: tuple[float, ...] = TOLERANCE
    any_time: bool = False
    model_scale: tuple[float, ...] = (0.75, 1.25)
    viscous_friction: tuple[float, ...] = (-0.1, 0.1)
    """The offset added to the nominal viscous frictions b1, b2 [N m s]."""
    velocity_noise_max: float = 0.5
    torque_noise_max: float = 1.1
    torque_response: tuple[float, ...] = (0.1, 2.0)
    delay_max: float = 0.04
    perturbation_width: tuple[float, ...] = (0.05, 0.1)
    perturbation_amplitude: tuple[float, ...] = (0.5, 5.0)
    perturbation_gap: float = 1.0
    region_theta1: tuple[float, ...] = (-1.0, 1.0)
    region_theta2: tuple[float, ...] = (-1.0, 1.0)
    region_n: int = 21
    torque_limit: float | None = None
    """The plant's saturation [N m] (a preset's limit when it has one)."""
    seed: int = 0
    chunk: int = 64
    """Runs per task when the campaign is split over processes or a Dask cluster."""
    renamed: ClassVar[dict[str, str]] = RENAMED_SETTINGS
    """Settings by their old names -> their names now (a config file's old name is refused naming the new)."""

    def __post_init__(self):
        bad = sorted(c for c in set(self.controllers) - set(CONTROLLERS) - set(CROSS_CHECKS) if not is_user_controller(c))
        if bad:
            raise ValueError(f"unknown controller(s) {bad}; expected some of {list(CONTROLLERS + CROSS_CHECKS)}, or "
                             "a user's: path/to/file.py:NAME, package.module:NAME or path/to/best.json")
        twice = sorted({c for c in self.criteria if self.criteria.count(c) > 1})
        if twice:
            raise ValueError(f"criteria {twice} given twice; give each once")
        bad = sorted(set(self.criteria) - set(CRITERIA) - {"region"})
        if bad:
            renamed = [f"{b} is now {RENAMED_CRITERIA[b]}" for b in bad if b in RENAMED_CRITERIA]
            raise ValueError(f"unknown criteria {bad}" + (f" ({'; '.join(renamed)})" if renamed else "")
                             + f"; expected some of {list(CRITERIA) + ['region']}")
        for name in ("n_values", "repetitions", "n_perturbations", "region_n", "chunk"):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise ValueError(f"{name} must be a positive integer, got {v!r}")
        if len(self.eps) != 4 or not all(0 < e < math.inf for e in self.eps):
            raise ValueError(f"eps must be 4 finite positive tolerances, got {self.eps!r}")
        for name in ("model_scale", "viscous_friction", "torque_response", "perturbation_width",
                     "perturbation_amplitude", "region_theta1", "region_theta2"):
            lo_hi = getattr(self, name)  # a swept range: two finite numbers, the low one first
            if len(lo_hi) != 2 or not all(math.isfinite(v) for v in lo_hi) or not lo_hi[0] < lo_hi[1]:
                raise ValueError(f"{name} must be a range low,high of two finite numbers, low < high, got {lo_hi!r}")
        for name in ("velocity_noise_max", "torque_noise_max", "delay_max", "perturbation_gap"):
            v = getattr(self, name)
            if not 0 <= v < math.inf:
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        if self.torque_limit is not None and not 0 < self.torque_limit < math.inf:
            raise ValueError(f"torque_limit must be a finite number > 0 (or none for no limit), got {self.torque_limit!r}")
        if int(self.seed) != self.seed or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        runs = (len(CAMPAIGN_MODEL_PARAMETERS) + 2 * self.repetitions + 2) * self.n_values + self.n_perturbations \
            + self.region_n ** 2
        if runs > MAX_RUNS:
            raise ValueError(f"n_values {self.n_values}, repetitions {self.repetitions}, n_perturbations "
                             f"{self.n_perturbations} and region_n {self.region_n} make about {runs:.3g} runs a "
                             f"controller; at most {MAX_RUNS:.0e} are accepted")
        if min(self.model_scale) <= 0 or min(self.torque_response) <= 0 or min(self.perturbation_width) <= 0:
            raise ValueError("model_scale, torque_response and perturbation_width must be > 0, got "
                             f"{self.model_scale!r}, {self.torque_response!r}, {self.perturbation_width!r}")

    def sweep(self) -> Sweep:
        """The campaign's preset of the one sweep: its grid, and the campaign's choices where the suite's
        differ (values relative to the nominal, m2 r2 held, delays rounded, pulses spread over the run and
        applied on both joints, the noise's seeds shared by the levels)."""
        shared = {f.name for f in fields(Sweep)} & {f.name for f in fields(self)}
        return Sweep(**{k: getattr(self, k) for k in shared}, model_parameters=CAMPAIGN_MODEL_PARAMETERS,
                     model_values="relative", m2_holds_r2=False, delay_samples="round", perturbation_draw="spread",
                     passive_pulses=True, noise_seeds="per-level")


QUICK = RobustnessConfig(controllers=("tvlqr", "mpc", "mpc-report"), n_values=5, repetitions=3, n_perturbations=6,
                         region_n=5)


def _chunk(job):
    """Run one chunk of a controller's runs; a plain function so processes and Dask workers can call it.
    ``job`` = (kind, what, X0, plants, goal, eps, reference): kind 'law', what the controller's compiled law; or
    kind 'make', what the picklable function that builds a controller with none (here, or in a worker process):
    it is then called sample by sample along the plan ``reference`` (xs, us), and a run whose solver fails stops
    there and counts as failed."""
    kind, what, X0, a, goal, eps, reference = job
    if kind == "make":
        return run_batch(what(), X0, a, goal, eps, reference=reference)[:3]
    return run_law_batch(what, X0, a, goal, eps)


PROGRESS_EVERY = 5.0
"""Seconds between progress lines of a campaign."""
SCHEDULER_TIMEOUT = 10
"""Seconds to wait for a Dask scheduler to answer before giving up."""
WORKER_TIMEOUT = 30
"""Seconds a Dask cluster may be without a worker (none joined yet, or all died during a run) before giving up."""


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
                try:
                    self.client.wait_for_workers(1, timeout=WORKER_TIMEOUT)
                except (OSError, TimeoutError):
                    self.client.close()
                    raise ValueError(f"the Dask scheduler at {scheduler!r} has no worker: none joined within "
                                     f"{WORKER_TIMEOUT} s") from None
            else:
                self.client = scheduler

    def close(self) -> None:
        if self.owned:
            self.client.close()

    def _map_on_cluster(self, fn, jobs, tick):
        """The jobs on the cluster, watched: a job that keeps killing its workers (Dask's KilledWorker), or a
        cluster without a worker for WORKER_TIMEOUT seconds, ends the map with ClusterError (its other jobs
        cancelled) instead of waiting for workers forever."""
        from distributed import wait
        from distributed.scheduler import KilledWorker

        futures = self.client.map(fn, jobs, pure=False)
        pending, without_workers = set(futures), None
        try:
            while pending:
                try:
                    done, pending = wait(pending, timeout=1.0, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    done = set()
                for f in done:
                    if f.status == "error" and isinstance(f.exception(), KilledWorker):
                        raise ClusterError(f"a job of the run killed every Dask worker it ran on ({f.exception()}); "
                                           f"the run failed after {len(futures) - len(pending)} of {len(futures)} jobs")
                    tick(None)
                if not self.client.scheduler_info().get("workers"):
                    without_workers = without_workers or time.perf_counter()
                    if time.perf_counter() - without_workers > WORKER_TIMEOUT:
                        raise ClusterError(f"the Dask cluster lost its workers: none for {WORKER_TIMEOUT} s; the run "
                                           f"failed after {len(futures) - len(pending)} of {len(futures)} jobs")
                else:
                    without_workers = None
        except BaseException:
            self.client.cancel(list(pending))
            raise
        return self.client.gather(futures)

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
            return self._map_on_cluster(fn, jobs, tick)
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
    runs = build_runs(cfg.sweep(), model.params, model.dt, model.integrator.value, cfg.torque_limit,
                      xs_ref[0].copy(), (T - 1) * model.dt)
    R = len(runs.criterion)
    arrays, X0 = runs.plants, runs.x0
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
        what = ("make", controllers[name]) if law is None else ("law", law)
        jobs = [(*what, X0[c], arrays.select(c), goal, eps, (xs_ref, us_ref)) for c in chunks]
        # a compiled law's chunks run one after the other here: its kernel already uses every core
        parts = exe.map(_chunk, jobs, threaded=law is not None, progress=tick)
        final, stopped, reached = (np.concatenate([p[k] for p in parts]) for k in range(3))
        success = reached if cfg.any_time else final_success(final, stopped, goal, eps)
        err = np.linalg.norm(wrapped_error(final, goal), axis=1)
        for i in range(R):
            rows.append({"controller": name, "criterion": str(runs.criterion[i]), "parameter": str(runs.label[i]),
                         "value": float(runs.value[i]), "seed": int(runs.seed[i]), "success": bool(success[i]),
                         "final_error": float(err[i]) if stopped[i] < 0 else float("inf")})
        scores[name] = score([r for r in rows if r["controller"] == name])
    exe.close()
    return {"runs": rows, "scores": scores}


def score(rows: list[dict]) -> dict:
    """The criteria scores of one controller's rows (:func:`flexarm.sim.sweep.score`)."""
    return sweep_score([r["criterion"] for r in rows], [r["value"] for r in rows], [r["success"] for r in rows])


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
