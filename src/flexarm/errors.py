"""Exceptions a user can cause. Each is a ValueError whose message names the bad value."""


class ConfigError(ValueError):
    """A config file, override or command-line value that is malformed or unknown."""


class ShapeError(ValueError):
    """An array of the wrong shape, or holding NaN or inf."""


class ClusterError(RuntimeError):
    """A cluster that lost its workers during a run: the run failed (exit 1), not the user's mistake."""


class SolverError(RuntimeError):
    """A solver that could not give an answer (a QP it cannot solve, an infeasible bound): not the user's
    mistake, so a run that meets one ends with a failed status and this message instead of a traceback."""
