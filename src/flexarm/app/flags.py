"""The command line, generated from the commands' settings (:mod:`flexarm.app.settings`): one argument
per dataclass field, its choices from the field's annotation (a ``Literal``), its flag, help and valid
range from the field's metadata (:func:`arg`). argparse hands every value over as text, and
:func:`flexarm.app.config.coerce` turns it into the annotation's type: the rule of a config file's values
and of ``--set``, so that a flag, a file and ``--set`` refuse a bad value alike.

(A library that builds the parser from type hints was tried first: tyro 1.0 takes 0.14 s to import and
prints its refusals as multi-line panels; flexarm's are one line, and ``flexarm --help`` loads nothing
heavy. The generation here is the few lines argparse needs.)
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import typing
from pathlib import Path
from types import UnionType

from flexarm.app.config import coerce, parse_assignments
from flexarm.errors import ConfigError

MISSING = dataclasses.MISSING


def arg(help: str, default=None, *, flag: str | None = None, sets: str | None = None, low: float | None = None,
        above: float | None = None, high: float | None = None, metavar: str | None = None, group: str | None = None,
        positional: bool = False, required: bool = False, path: str | None = None):
    """A command's setting, for :func:`add_command`: a dataclass field with its help, its flag (default
    ``--name-with-dashes``), the config setting it sets (``sets``, dotted for nested options, read by
    :func:`flag_settings`), its valid range (``>= low``, ``> above``, ``<= high``), a mutually exclusive ``group``,
    and for a path whether it is read (``path="in"``: it must exist) or written (``"out"``: it must be
    possible to make). A ``default`` of MISSING makes a required positional."""
    meta = dict(help=help, flag=flag, sets=sets, low=low, above=above, high=high, metavar=metavar, group=group,
                positional=positional or default is MISSING, required=required, path=path)
    return dataclasses.field(default=default, metadata=meta)


def flag_of(f: dataclasses.Field) -> str:
    """The field as the user writes it: its flag, or a positional's name in capitals."""
    if f.metadata.get("positional"):
        return f.name.upper()
    return f.metadata.get("flag") or "--" + f.name.replace("_", "-")


def _kind(annotation):
    """(the annotation without ``| None``, whether None is allowed)."""
    kinds = typing.get_args(annotation) if typing.get_origin(annotation) in (typing.Union, UnionType) else (annotation,)
    return next(k for k in kinds if k is not type(None)), type(None) in kinds


def repeated(annotation) -> bool:
    """Whether a setting is given once per value (``--param m1=2 --param m2=1``): a tuple of text."""
    return typing.get_args(_kind(annotation)[0]) == (str, Ellipsis)


def add_command(sub, name: str, settings: type, func) -> argparse.ArgumentParser:
    """Add subcommand ``name`` to ``sub``, one argument per field of the dataclass ``settings`` (its
    docstring's first line is the command's help), calling ``func`` with the settings."""
    doc = (settings.__doc__ or "").strip()
    p = sub.add_parser(name, help=doc.splitlines()[0], description=doc)
    hints, groups = typing.get_type_hints(settings), {}
    for f in dataclasses.fields(settings):
        m, (kind, _) = f.metadata, _kind(hints[f.name])
        if m.get("group") and m["group"] not in groups:
            groups[m["group"]] = p.add_mutually_exclusive_group()
        target = groups[m["group"]] if m.get("group") else p
        shown = not (f.default is None or f.default is MISSING or isinstance(f.default, bool) or f.default in ((), ""))
        kw = {"help": m["help"] + (f" (default {f.default})" if shown else "")}
        if typing.get_origin(kind) is typing.Literal:
            kw["choices"] = typing.get_args(kind)
        if m.get("metavar"):
            kw["metavar"] = m["metavar"]
        if m["positional"]:
            target.add_argument(f.name, nargs=None if f.default is MISSING else "?", **kw)
            continue
        if kind is bool:
            kw.update(action="store_false" if f.default is True else "store_true", default=None)
        elif repeated(hints[f.name]):
            kw.update(action="append", default=None)
        else:
            kw.update(action=_Once, required=bool(m.get("required")))
        target.add_argument(flag_of(f), dest=f.name, **kw)
    p.set_defaults(func=func, settings=settings)
    return p


class _Once(argparse.Action):
    """A flag's value, refused when the flag is given twice (only one could be honoured)."""

    def __call__(self, parser, namespace, values, option_string=None):
        before = getattr(namespace, self.dest, None)
        if before is not None:
            parser.error(f"{option_string} is given twice ({before}, {values}); give it once")
        setattr(namespace, self.dest, values)


def settings_of(namespace: argparse.Namespace):
    """The settings dataclass instance a parsed command line gives: each value given coerced to its
    field's type and checked against its range, the others left at their defaults.

    Raises
    ------
    ConfigError
        For an empty value, one that does not convert, or one out of its field's range, named as given.
    """
    cls, hints, values = namespace.settings, typing.get_type_hints(namespace.settings), {}
    for f in dataclasses.fields(cls):
        raw, name = getattr(namespace, f.name), flag_of(f)
        if raw is None:
            continue
        if isinstance(raw, bool):  # a switch
            values[f.name] = raw
            continue
        if any(not v.strip() for v in (raw if isinstance(raw, list) else [raw])):
            raise ConfigError(f"{name} is empty; give it a value or leave it out")
        if isinstance(raw, str) and raw.strip().lower() == "none":
            if not f.metadata.get("sets"):
                raise ConfigError(f"{name} = {raw!r} is no value; leave {name} out for its default")
            values[f.name] = "none"  # the config's setting says whether none means anything (no bound)
            continue
        if isinstance(raw, list):
            try:
                parse_assignments(raw)  # each KEY=VALUE, no key twice
            except ConfigError as exc:
                raise ConfigError(f"{name}: {exc}") from None
            values[f.name] = tuple(v.strip() for v in raw)
        else:
            values[f.name] = coerce(name, raw, hints[f.name])
        check_range(f, values[f.name])
        check_path(f, values[f.name])
    return cls(**values)


def check_path(f: dataclasses.Field, value) -> None:
    """Refuse a path that field ``f`` reads and that does not exist, or one it writes where nothing can be
    made (below a file)."""
    kind = f.metadata.get("path")
    if kind == "in" and not Path(value).exists():
        raise ConfigError(f"{flag_of(f)} {value!r} does not exist")
    if kind == "out":
        existing = next(p for p in [Path(value), *Path(value).parents] if p.exists())
        if existing != Path(value) and not existing.is_dir():
            raise ConfigError(f"cannot write {flag_of(f)} {value!r}: {str(existing)!r} is not a directory")


def check_range(f: dataclasses.Field, value) -> None:
    """Refuse a number out of the range that field ``f``'s metadata declares."""
    low, above, high = f.metadata.get("low"), f.metadata.get("above"), f.metadata.get("high")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return
    if low is not None and not value >= low:
        raise ConfigError(f"{flag_of(f)} must be >= {low:g}, got {value!r}")
    if high is not None and not value <= high:
        raise ConfigError(f"{flag_of(f)} must be <= {high}, got {value!r}")
    if above is not None and not (value > above and math.isfinite(value)):
        raise ConfigError(f"{flag_of(f)} must be a finite number > {above:g}, got {value!r}")


def given(settings) -> dict[str, str]:
    """The fields of ``settings`` that differ from their defaults -> as the user wrote them."""
    return {f.name: flag_of(f) for f in dataclasses.fields(settings)
            if getattr(settings, f.name) != (f.default if f.default is not MISSING else object())}


def flag_settings(settings) -> tuple[dict, dict]:
    """(config setting -> value, config setting -> flag) of the flags given that set a config's
    settings (the fields whose metadata says which, ``sets``)."""
    values, names = {}, {}
    for f in dataclasses.fields(settings):
        key, value = f.metadata.get("sets"), getattr(settings, f.name)
        if key and value is not None and value != f.default:
            values[key], names[key] = value, flag_of(f)
    return values, names
