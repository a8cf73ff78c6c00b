"""Atomic file output: every result is written to a temporary file and renamed into place."""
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
    write_text(path, tomli_w.dumps(_tomlable(data)))


def write_npz(path, **arrays) -> None:
    with atomic_path(path, suffix=".npz") as tmp:
        np.savez_compressed(tmp, **arrays)


def write_csv(path, header: list[str], columns: np.ndarray) -> None:
    with atomic_path(path) as tmp:
        np.savetxt(tmp, columns, delimiter=",", header=",".join(header), comments="", fmt="%.10g")


def save_figure(fig, path) -> None:
    path = Path(path)
    with atomic_path(path, suffix=path.suffix) as tmp:
        fig.savefig(tmp, dpi=110)


def read_npz(path, required: set[str], kind: str) -> dict:
    """All arrays of an .npz written by this package, refusing a missing, unreadable or truncated file,
    or one without ``required``, with a message naming it."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no {kind} file at {str(path)!r}")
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
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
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
