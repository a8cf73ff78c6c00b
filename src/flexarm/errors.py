"""Exceptions a user can cause. Each is a ValueError whose message names the bad value."""


class ConfigError(ValueError):
    """A config file, override or command-line value that is malformed or unknown."""


class ShapeError(ValueError):
    """An array of the wrong shape, or holding NaN or inf."""
