"""flexarm's board controllers as another harness runs them: :func:`make_controller` builds one (of
:data:`flexarm.control.designs.CONTROLLERS`) callable as the suite's controllers are called,
``c.reset(); tau = c(t, x)`` with x = [q1, q2, q̇1, q̇2] (q1 from hanging down, q2 relative to link 1) and
tau the torque on the actuated joint [N m]; :func:`board_controller` builds one with the reference a
run of it is judged against; :func:`load_controller` brings in a user's, from a file, a module or a design
file (what ``flexarm tune`` writes).
"""
from __future__ import annotations

import importlib
import importlib.util
import inspect
import math
import sys
from pathlib import Path

import numpy as np

from flexarm.benchmark.robustness_v2 import steps
from flexarm.control.designs import build, build_design, goal_reference, load_design
from flexarm.control.law import CalledController, Controller, SuiteController, TorqueError
from flexarm.errors import SolverError
from flexarm.names import is_user_controller
from flexarm.presets import PLANTS


def board_controller(name: str, preset: str, n_steps: int):
    """The board controller ``name`` on plant ``preset`` over ``n_steps`` steps, with the reference a run of it
    is judged against: its own (its plan, then the goal) or, for one called per sample, the goal. ``name`` may
    be a user's (``path/to/file.py:NAME``, ``package.module:NAME``, ``path/to/best.json``: :func:`load_controller`)."""
    c = load_controller(name, preset, n_steps) if is_user_controller(name) else build(name, preset, n_steps)
    reference = c.reference()
    return c, goal_reference(n_steps) if reference is None else reference


def make_controller(name: str, preset: str = "dp-c1.1", t_final: float = 10.0):
    """The board controller ``name`` for plant ``preset``, callable as ``tau = c(t, x)`` by any harness."""

    if preset not in PLANTS:
        raise ValueError(f"unknown preset {preset!r}; expected one of {sorted(PLANTS)}")

    # one step more than a board's run: a harness may ask for the torque at t_final itself
    return build(name, preset, steps(t_final, PLANTS[preset].dt) + 1)


def user_label(spec: str) -> str:
    """The name rows, tables and figures give a user's controller: ``<file stem or module>.NAME``, or a design
    file's design's own name (the ``--name`` of the search that wrote it)."""
    if spec.endswith(".json"):
        return load_design(spec).name
    where, _, name = spec.rpartition(":")
    return f"{Path(where).stem if where.endswith('.py') else where}.{name}"


def load_controller(spec: str, preset: str, n_steps: int) -> Controller:
    """The user's controller ``spec`` = ``path/to/file.py:NAME`` or ``package.module:NAME`` in the protocol,
    NAME a controller object or a factory called with no arguments; or ``path/to/best.json``, a design's numbers
    (:func:`~flexarm.control.designs.load_design`), built as flexarm's designs are. What it declares says its convention, in
    this order: flexarm's protocol (a :class:`~flexarm.control.law.Controller`, or ``control(k, y)`` with
    ``law()``), the suite's (``get_control_output(x, t)``, both joints' torques), or ``reset()`` with
    ``tau = c(t, x)``. It is asked once, hanging at rest at t = 0, and reset: a torque that is not one finite
    number fails here, not in the board's first run. Named ``<file stem or module>.NAME`` (rows, figures); a
    design file's controller by its design's name.

    Raises
    ------
    ValueError
        One line naming the cause: no such file or module, no such name, an object of none of the
        conventions, a factory that fails, or a first torque of the wrong shape or not finite; for a design
        file, what :func:`~flexarm.control.designs.load_design` refuses or the design's build does (its plan
        does not converge, a size it refuses), naming the file.
    """
    if spec.endswith(".json"):  # a design's numbers (flexarm tune's best.json): flexarm's own controller
        design = load_design(spec, preset)
        try:
            return build_design(design, preset, n_steps)
        except ValueError as exc:  # the design's own refusal (a plan that does not converge, a bad size)
            raise ValueError(f"design file {spec!r}: {exc}") from None
    where, _, name = spec.rpartition(":")
    if not where or not name:
        raise ValueError(f"controller {spec!r}: expected path/to/file.py:NAME, package.module:NAME or "
                         "path/to/best.json")
    module = _import(where, spec)
    if not hasattr(module, name):
        raise ValueError(f"controller {spec!r}: {where} has no name {name!r}")
    obj = getattr(module, name)
    if inspect.isclass(obj) or inspect.isfunction(obj):  # a factory
        try:
            obj = obj()
        except Exception as exc:  # the user's code: whatever it raises is reported in one line
            raise ValueError(f"controller {spec!r}: the factory {name}() failed: {type(exc).__name__}: {exc}") from None
    pr = PLANTS[preset]
    c = UserController(_in_protocol(obj, pr.dt, pr.params.actuated, spec), user_label(spec))
    c.reset()
    c.control(0, np.zeros(4))
    c.reset()
    return c


def in_protocol(obj, preset: str) -> Controller:
    """Any controller object in the protocol for the plant ``preset``: flexarm's own as it is, anyone else's
    (of the conventions :func:`load_controller` reads) under :class:`UserController`'s checks."""
    if isinstance(obj, Controller):
        return obj
    pr = PLANTS[preset]
    return UserController(_in_protocol(obj, pr.dt, pr.params.actuated, type(obj).__name__),
                          str(getattr(obj, "name", type(obj).__name__)))


def _import(where: str, spec: str):
    """The module of a controller spec: a file (``.py``, imported as a script is run: its directory first on
    the path, the module registered, so that its dataclasses and its own imports work) or a module."""
    if where.endswith(".py"):
        path = Path(where).resolve()
        if not path.is_file():
            raise ValueError(f"controller {spec!r}: no file {where}")
        name = f"flexarm_user_{path.stem}"
        mod_spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(mod_spec)
        if str(path.parent) not in sys.path:
            sys.path.insert(0, str(path.parent))
        sys.modules[name] = module
        try:
            mod_spec.loader.exec_module(module)
        except Exception as exc:
            del sys.modules[name]
            raise ValueError(f"controller {spec!r}: {where} failed to load: {type(exc).__name__}: {exc}") from None
        return module
    try:
        return importlib.import_module(where)
    except Exception as exc:
        raise ValueError(f"controller {spec!r}: no module {where} ({type(exc).__name__}: {exc})") from None


def _in_protocol(obj, dt: float, actuated: int, spec: str) -> Controller:
    """``obj`` in the protocol, by what it declares (see :func:`load_controller`)."""
    if isinstance(obj, Controller):
        return obj
    if callable(getattr(obj, "control", None)) and callable(getattr(obj, "law", None)):
        return _Declared(obj, dt)
    if callable(getattr(obj, "get_control_output", None)):
        return SuiteController(obj, dt, actuated)
    if callable(obj) and callable(getattr(obj, "reset", None)):
        return CalledController(obj, dt)
    raise ValueError(f"controller {spec!r}: a {type(obj).__name__} speaks none of the conventions: flexarm's "
                     "(control(k, y) and law()), the suite's (get_control_output(x, t)), or reset() with tau = c(t, x)")


class _Declared(Controller):
    """An object that declares flexarm's protocol without deriving from its base: its own control and law,
    and its reset, reference, dt and command limit where it has them."""

    def __init__(self, c, dt: float):
        self.c, self.dt = c, float(getattr(c, "dt", dt))
        self.solver = getattr(c, "solver", "per-sample")
        self.command_limit = getattr(c, "command_limit", None)

    def reset(self) -> None:
        if callable(getattr(self.c, "reset", None)):
            self.c.reset()

    def control(self, k: int, y) -> float:
        return self.c.control(k, y)

    def law(self):
        return self.c.law()

    def reference(self):
        return self.c.reference() if callable(getattr(self.c, "reference", None)) else None


class UserController(Controller):
    """A user's controller in the protocol, under its own name: every torque it is asked for sample by sample
    is checked (one finite number), and whatever its code raises is one line naming it (a compiled law's
    torques are the law's). The user's object itself is left as it was."""

    def __init__(self, c: Controller, name: str):
        self.c, self.name, self.dt = c, name, c.dt
        self.solver, self.command_limit = c.solver, c.command_limit

    def reset(self) -> None:
        self._ask(0.0, self.c.reset, torque=False)

    def law(self):
        return self.c.law()

    def reference(self):
        return self.c.reference()

    def control(self, k: int, y) -> float:
        return self._ask(k * self.dt, lambda: self.c.control(k, y))

    def __call__(self, t: float, x) -> float:
        return self._ask(t, lambda: self.c(t, x))

    def _ask(self, t: float, ask, torque: bool = True):
        try:
            tau = ask()
        except SolverError:  # a solver's failure: the board's status, as for flexarm's own
            raise
        except TorqueError as exc:  # the convention's answer is not one torque: named as a torque, not a crash
            raise ValueError(f"controller {self.name!r}: its torque at t = {t:.3f} s is {exc}") from None
        except Exception as exc:
            raise ValueError(f"controller {self.name!r} at t = {t:.3f} s: {type(exc).__name__}: {exc}") from None
        if not torque:
            return None
        try:
            value = float(tau) if np.ndim(tau) == 0 else math.nan
        except (TypeError, ValueError):
            value = math.nan
        if not math.isfinite(value):
            shown = value if np.ndim(tau) == 0 and isinstance(tau, (int, float, np.number)) else tau
            raise ValueError(f"controller {self.name!r}: its torque at t = {t:.3f} s is {shown!r}, not one finite "
                             "number")
        return value
