"""Configuration: TOML files and ``--set key=value`` overrides onto the frozen config dataclasses.

A config file has an ``[arm]`` table (ArmParams) and one table per command (``[plan]``, ...), each key a
field of that command's config dataclass; the solver options nested in a config are sub-tables
(``[plan.newton]``, ``[plan.newton.armijo]``, ``[track.mpc]``). Unknown keys are refused by name.
"""
from __future__ import annotations

import dataclasses
import math
import sys
import typing
from pathlib import Path
from types import UnionType
from typing import Literal, Union, get_args, get_origin

from flexarm.errors import ConfigError
from flexarm.physics.params import ArmParams, read_toml


def coerce(name: str, value, annotation):
    """A TOML value or a command line's text as the type ``annotation`` says (``float``, ``int``,
    ``bool``, ``str``, a ``Literal``, a tuple of them, each optionally ``| None``); ConfigError naming
    ``name`` (as the user wrote it) and the value otherwise."""
    kinds = get_args(annotation) if get_origin(annotation) in (Union, UnionType) else (annotation,)
    kind = next(k for k in kinds if k is not type(None))
    if isinstance(value, str) and not value.strip():
        raise ConfigError(f"{name} is empty; give it a value (none, where a setting may be none)")
    if type(None) in kinds and (value is None or isinstance(value, str) and value.strip().lower() == "none"):
        return None
    try:
        return _convert(value, kind)
    except _NotFinite:
        raise ConfigError(f"{name} = {value!r} is not a finite number") from None
    except _Count as exc:
        raise ConfigError(f"{name} must have {exc} comma-separated values, got {value!r}") from None
    except (TypeError, ValueError, KeyError):
        choices = f"one of {list(get_args(kind))}" if get_origin(kind) is Literal else f"a {_NAMES.get(kind, kind)}"
        raise ConfigError(f"{name} = {value!r} is not a valid value (expected {choices})") from None


_NAMES = {bool: "boolean (true or false)", int: "whole number", float: "number", str: "text"}


def _convert(value, kind):
    if get_origin(kind) is tuple:
        items = [v.strip() for v in value.split(",")] if isinstance(value, str) else list(value)
        args = get_args(kind)
        if args[-1] is not Ellipsis and len(items) != len(args):
            raise _Count(len(args))
        return tuple(_convert(v, args[0]) for v in items)
    if get_origin(kind) is Literal:
        if value not in get_args(kind):
            raise ValueError
        return value
    if kind is bool:
        if isinstance(value, str):
            return {"true": True, "1": True, "yes": True, "false": False, "0": False, "no": False}[value.lower()]
        if not isinstance(value, bool):
            raise TypeError
        return value
    if kind is str:
        return str(value).strip()
    if kind in (int, float):
        if isinstance(value, bool):  # TOML's true is no number (float(True) would make it 1)
            raise ValueError
        f = float(value)
        if not math.isfinite(f):
            raise _NotFinite
        if kind is int:
            if f != int(f):
                raise ValueError
            return int(f)
        return f
    return value


class _NotFinite(ValueError):
    """A number setting given NaN or ±inf: no setting of flexarm means anything by them."""


class _Count(ValueError):
    """A fixed-length tuple given another number of values."""


def apply(config, values: dict, section: str = "", strict: bool = True, path: str = "", written=None):
    """``dataclasses.replace(config, **values)`` with every value coerced to its field's type.

    A field that is itself an options dataclass (``newton``, ``mpc``, ``newton.armijo``) takes a mapping
    (a TOML sub-table), or dotted keys (``newton.tol``, as ``--set`` gives them). An ``arm`` key holding a
    mapping replaces the config's ``params``.

    Parameters
    ----------
    config : dataclass instance
        A frozen config (PlanConfig, TrackConfig, ...), left unchanged.
    values : dict
        Setting -> value: TOML values, or strings from a command line ('none' for None, comma-separated
        tuples, true/false/yes/no/1/0 for booleans).
    section : str
        Where the values come from (``plan``, ``plan.newton``), for the messages.
    strict : bool
        Refuse every setting the resulting config does not read (its ``unread()``). False (a
        file's table): say so on stderr for those whose value differs from the config's, and go on, so
        that a config.toml an older flexarm wrote with every field still reads back.
    path : str
        The dotted prefix of a nested options table (``newton.``), so that a bad value is named as given.
    written : dict, optional
        Setting -> how the user wrote it (``mpc.horizon`` -> ``--horizon``), for the messages.

    Returns
    -------
    dataclass instance
        A new config of the same type.

    Raises
    ------
    ConfigError
        For an unknown setting, a value that does not convert, a plain value given for an options
        table, or a value that the config's own validation refuses.
    ValueError
        For an arm parameter out of its range (ArmParams').
    """
    names = {f.name for f in dataclasses.fields(config)}
    hints = typing.get_type_hints(type(config))
    nested: dict[str, dict] = {}
    for key, value in values.items():  # dotted keys become sub-tables
        head, dot, rest = key.partition(".")
        if dot:
            nested.setdefault(head, {})[rest] = value
    changes = {}
    for key, value in list(values.items()) + list(nested.items()):
        if "." in key:
            continue
        if key in ("arm", "params") and isinstance(value, dict) and "params" in names:
            base = config.params if config.params is not None else ArmParams()
            changes["params"] = _arm(base, value)
            continue
        where = f" in [{section}]" if section else ""
        renamed = getattr(type(config), "renamed", {}).get(key)  # a config's own table of its old names
        if renamed and key not in names:
            raise ConfigError(f"{key!r}{where} is now called {renamed!r}; rename it")
        if key not in names or key == "params":
            raise ConfigError(f"unknown setting {key!r}{where}; expected one of {sorted(names - {'params'})}")
        current = getattr(config, key)
        if dataclasses.is_dataclass(current):
            if not isinstance(value, dict):
                raise ConfigError(f"{key}{where} is a table of settings, not a value; set e.g. {key}.NAME=VALUE")
            inner = changes.get(key, current)
            changes[key] = apply(inner, value, f"{section}.{key}" if section else key, strict, f"{path}{key}.", written)
            continue
        changes[key] = coerce((written or {}).get(path + key, path + key), value, hints[key])  # named as given
    try:
        new = dataclasses.replace(config, **changes)
    except ConfigError:
        raise
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    # a setting the run would not read is refused, not ignored (judged on the new config: the same
    # values may choose what it reads, as --set velocity_max=5 --set velocity_penalty=10 do)
    if path:  # nested options read all of theirs; their config says what it reads
        return new
    if strict:
        refuse_unread(unread(new), {key: (written or {}).get(key, key) for key in values})
    else:
        _note_unread([k for k in unread(new) if k in values and getattr(new, k) != getattr(config, k)], new, section)
    return new


def unread(config) -> dict[str, str]:
    """Setting -> why: the settings that ``config``'s run does not read (a config that reads them all
    declares none)."""
    return config.unread() if hasattr(type(config), "unread") else {}


def refuse_unread(reasons: dict[str, str], given: dict[str, str]) -> None:
    """The one rule for a setting a run would not read: refused, not ignored, whether a flag, ``--set`` or
    a config file gave it. ``reasons``: setting -> why it is not read; ``given``: the settings given ->
    as the user wrote them (dotted keys are judged by their table: ``mpc.horizon`` by ``mpc``).

    Raises
    ------
    ConfigError
        Naming the settings given that are not read (those of the first reason), and why.
    """
    named = {key: name for key, name in given.items() if key.partition(".")[0] in reasons}
    if named:
        reason = reasons[next(iter(named)).partition(".")[0]]
        names = sorted(n for k, n in named.items() if reasons[k.partition(".")[0]] == reason)
        raise ConfigError(f"{', '.join(names)} {'is' if len(names) == 1 else 'are'} {reason}")


def _note_unread(names, config, where: str) -> None:
    """Say on stderr that a file's settings ``names`` are not read by ``config``'s run."""
    if names:
        names = sorted(names)
        print(f"flexarm: note: {', '.join(names)} in [{where}] {'is' if len(names) == 1 else 'are'} "
              f"{unread(config)[names[0]]}; ignored", file=sys.stderr)


def _arm(base: ArmParams, values: dict) -> ArmParams:
    """``base`` with the arm parameters ``values`` (numbers, or strings from a command line)."""
    names = {f.name for f in dataclasses.fields(ArmParams)}
    unknown = sorted(set(values) - names)
    if unknown:
        raise ConfigError(f"unknown arm parameter(s) {unknown}; expected some of {sorted(names)}")
    coerced = {}
    for k, v in values.items():
        try:
            coerced[k] = float(v)
        except (TypeError, ValueError):
            raise ConfigError(f"arm parameter {k} = {v!r} is not a number") from None
    return ArmParams.from_dict({**base.to_dict(), **coerced})


def parse_assignments(items) -> dict[str, str]:
    """``["KEY=VALUE", ...]`` (as ``--set`` and ``--param`` give them) as {KEY: VALUE}, both stripped,
    values left as strings for :func:`apply` to coerce; None is no assignments.

    Raises
    ------
    ConfigError
        If an item has no ``=``, an empty key or value, or a key given twice (only one could be
        honoured).
    """
    out = {}
    for item in items or ():
        key, sep, value = (part.strip() for part in item.partition("="))
        if not sep or not key:
            raise ConfigError(f"expected KEY=VALUE, got {item!r}")
        if not value:
            raise ConfigError(f"{key} is empty in {item!r}; give it a value (none, where a setting may be none)")
        if key in out:
            raise ConfigError(f"{key} is given twice ({key}={out[key]}, {key}={value}); give it once")
        out[key] = value
    return out


def load(config, path: str | Path | None, section: str, sets=(), params=(), flags=None, written=None):
    """The config after, in order: the file's ``[arm]`` and ``[section]`` tables, ``--param``, and then
    ``--set`` with the command's own flags, applied together (so that no check sees some of them
    without the others: ``--set dt=2 --duration 1``).

    A file may also hold ``[versions]`` (provenance that flexarm writes beside every run; not applied);
    any other table is refused by name.

    Parameters
    ----------
    config : dataclass instance
        The defaults (a preset's config).
    path : str or Path, optional
        The TOML file.
    section : str
        The command's table name (``plan``, ``track``, ...).
    sets : sequence of str
        ``KEY=VALUE`` overrides of the command's settings (dotted keys reach nested options).
    params : sequence of str
        ``NAME=VALUE`` overrides of the arm parameters.
    flags : dict, optional
        Setting -> value that the command's flags gave (dotted keys reach nested options).
    written : dict, optional
        Setting -> the flag that gave it, to name it so in a message.

    Raises
    ------
    ConfigError
        For an unreadable file, an unknown table or setting, an ``[arm]`` table for a config without
        an arm, a bad value, or a setting given both by a flag and by ``--set`` (neither would be
        honoured).
    ValueError
        For an arm parameter out of its range.
    """
    base, from_file = config, {}
    if path is not None:
        data = read_toml(path)
        unknown = sorted(set(data) - {"arm", section, "versions"})
        if unknown:
            raise ConfigError(f"unknown table(s) {unknown} in {str(path)!r}; expected [arm] and [{section}]")
        if "arm" in data:
            if "params" not in {f.name for f in dataclasses.fields(config)}:
                raise ConfigError(f"{str(path)!r} has an [arm] table, which [{section}] does not take")
            config = apply(config, {"arm": data["arm"]}, "arm")
        from_file = data.get(section, {})
        config = apply(config, from_file, section, strict=False)
    before = config  # what the file left (its unread settings are noted already)
    if params:
        config = apply(config, {"arm": parse_assignments(params)}, "arm")
    values, flags = parse_assignments(sets), flags or {}
    both = sorted(set(values) & set(flags))
    if both:
        raise ConfigError(f"{', '.join(both)} given both by a flag and by --set; give it once")
    config = apply(config, {**values, **flags}, written=written)
    # a file's setting that a later one made unread (velocity_penalty, then --set velocity_max=none)
    _note_unread([k for k in set(from_file) & set(unread(config))
                  if getattr(config, k) != getattr(base, k) and k not in unread(before)], config, section)
    return config


def to_dict(config) -> dict:
    """Plain data for config.toml (ArmParams under ``arm``), without the fields the config says its run
    does not read (``unread``), which reading it back would refuse."""
    out, skip = {}, unread(config)
    for f in dataclasses.fields(config):
        if f.name in skip:
            continue
        v = getattr(config, f.name)
        if isinstance(v, ArmParams):
            out["arm"] = v.to_dict()
        elif dataclasses.is_dataclass(v):
            out[f.name] = to_dict(v)
        elif isinstance(v, tuple):
            out[f.name] = list(v)
        else:
            out[f.name] = v
    return out

