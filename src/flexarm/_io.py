"""Atomic file output and the reading back of flexarm's .npz files.

Every result is written to a temporary file beside its target and renamed into place, so a reader
never sees a half-written file and an interrupted run leaves none. This module also owns the
conversion of results to plain JSON/TOML data (non-finite floats, numpy values, paths, enums).
"""
from __future__ import annotations

import json
import os
import tempfile
import zipfile
from contextlib import contextmanager
from enum import Enum
from pathlib import Path

import numpy as np
import tomli_w


_UMASK = os.umask(0)
os.umask(_UMASK)


@contextmanager
def atomic_path(path: str | Path, suffix: str = ""):
    """Yield a temporary path beside ``path``; on success it replaces ``path`` in one rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; results are ordinary files
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text(path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (parent directories are created)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_json(path, data) -> None:
    """Strict JSON: an infinite or NaN number is written as null (the writer says what null means)."""
    write_text(path, json.dumps(_finite(data), indent=2, default=jsonable, allow_nan=False) + "\n")


def _finite(obj):
    """``obj`` with every non-finite float replaced by None, arrays and numpy scalars made plain."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, (np.ndarray, np.generic)):
        return _finite(obj.tolist())
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def write_toml(path, data: dict) -> None:
    """Write the mapping ``data`` as TOML atomically; keys whose value is None are left out (TOML has
    no null), arrays, numpy scalars and paths are written as plain values."""
    write_text(path, tomli_w.dumps(_tomlable(data)))


def write_npz(path, **arrays) -> None:
    """Write ``arrays`` (name -> array) to an .npz atomically. Uncompressed: deflating a plan's 6 MB of
    float64 took 0.2 s (a sixth of `flexarm plan p1 --no-figures`) and saved a third of its size."""
    with atomic_path(path, suffix=".npz") as tmp:
        np.savez(tmp, **arrays)


def write_csv(path, header: list[str], columns: np.ndarray) -> None:
    """Write a numeric table atomically: one header line, then ``columns`` (rows, len(header)) with
    10 significant digits, comma-separated."""
    with atomic_path(path) as tmp:
        np.savetxt(tmp, columns, delimiter=",", header=",".join(header), comments="", fmt="%.10g")


def save_figure(fig, path) -> None:
    """Save a matplotlib Figure at 110 dpi atomically, in the format of ``path``'s suffix."""
    path = Path(path)
    with atomic_path(path, suffix=path.suffix) as tmp:
        fig.savefig(tmp, dpi=110)


def read_npz(path, required: set[str], kind: str) -> dict:
    """All arrays of an .npz written by this package, refusing a missing, unreadable or truncated file,
    or one without ``required``, with a message naming it.

    Parameters
    ----------
    path : str or Path
        The file.
    required : set of str
        The array names it must hold.
    kind : str
        What it should be ('solution', 'trace'), for the messages.

    Returns
    -------
    dict
        Name -> ndarray, loaded into memory (the file is closed).

    Raises
    ------
    FileNotFoundError
        If there is no file at ``path``.
    ValueError
        If it is not a readable .npz, or lacks a required array; when it is the other kind of flexarm
        file (a trace given for a solution, or the reverse) the message says so.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no {kind} file at {str(path)!r}")
    with open(path, "rb") as f:
        magic = f.read(6)
    if not (magic.startswith(b"PK\x03\x04") or magic.startswith(b"\x93NUMPY")):  # neither zip nor .npy: numpy
        raise ValueError(f"{str(path)!r} is not a flexarm {kind}: not an .npz archive")  # would call it a pickle
    try:
        z = np.load(path, allow_pickle=False)
        if not isinstance(z, np.lib.npyio.NpzFile):
            raise ValueError("a single array, not an .npz archive")
        with z:
            missing = set(required) - set(z.files)
            if missing:
                other = ("a trace (from 'flexarm track')" if "solve_time" in z.files else
                         "a solution (from 'flexarm plan')" if "du_squared" in z.files else None)
                raise ValueError(f"it is {other}" if other else f"missing {sorted(missing)}")
            return {k: z[k] for k in z.files}
    except ValueError as exc:
        if "pickle" in str(exc):  # numpy's advice to load it unsafely is not one to pass on
            raise ValueError(f"{str(path)!r} is not a flexarm {kind}: it holds pickled Python objects") from None
        raise ValueError(f"{str(path)!r} is not a readable flexarm {kind} ({exc})") from None
    except (OSError, EOFError, zipfile.BadZipFile) as exc:
        raise ValueError(f"{str(path)!r} is not a readable flexarm {kind} ({exc})") from None


def jsonable(obj):
    """``default`` for json.dumps: arrays, numpy scalars, paths and enums as plain values."""
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, Enum):
        return obj.value
    raise TypeError(f"cannot write {type(obj).__name__} to JSON")


def plain(v):
    """Plain data for JSON, leaving what already is (``jsonable`` raises on the unknown)."""
    return v if isinstance(v, (str, int, float, bool, type(None), list, dict)) else jsonable(v)


def _tomlable(obj):
    if isinstance(obj, dict):
        return {str(k): _tomlable(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, (list, tuple)):
        return [_tomlable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _tomlable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    return obj
