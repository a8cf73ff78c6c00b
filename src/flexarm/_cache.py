"""Where the compiled kernels are cached.

numba's cache checks each function against its own source file only: a kernel whose callee, in another
file, changed (an upgrade of flexarm, a local edit) is loaded stale, and can crash. So the kernels are
cached in a directory named by a hash of all of flexarm's sources: any change gives a fresh cache.
A NUMBA_CACHE_DIR set by the user is left alone. (numba has one cache setting per process: other
packages' kernels compiled after importing flexarm are cached there too, which is harmless.)
"""
import hashlib
import os
import sys
from pathlib import Path


def use_versioned_cache() -> None:
    """Point numba's cache at ``$XDG_CACHE_HOME/flexarm/numba/<hash>`` (default ``~/.cache``).

    ``<hash>`` is the first 16 hex digits of a SHA-256 over the relative path and bytes of every .py
    file of the package, so an edited or upgraded flexarm never loads kernels compiled from other
    sources. Only the three most recently modified such directories are kept. Does nothing when
    ``NUMBA_CACHE_DIR`` is set, and falls back to numba's default when the directory cannot be made.
    Sets ``NUMBA_CACHE_DIR`` (so worker processes use the same cache) and, if numba is imported already,
    its config.
    Must run before the first kernel is defined (``flexarm/__init__.py`` calls it first).
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    here = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(here.rglob("*.py")):
        digest.update(path.relative_to(here).as_posix().encode())
        digest.update(path.read_bytes())
    try:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "flexarm" / "numba"
        target = base / digest.hexdigest()[:16]
        target.mkdir(parents=True, exist_ok=True)
        _prune(base, keep=target)
    except (OSError, RuntimeError):  # no home or not writable: numba's default (beside the sources) still works
        return
    # numba reads the variable when it is first imported; importing it here only to set its config
    # cost a command that defines no kernel (--help, a refused flag) 0.3 s
    os.environ["NUMBA_CACHE_DIR"] = str(target)
    numba = sys.modules.get("numba")
    if numba is not None:
        numba.config.CACHE_DIR = str(target)


def _prune(base: Path, keep: Path, n: int = 3) -> None:
    """Remove all but the n most recently used cache directories (always keeping ``keep``)."""
    import shutil

    dirs = sorted((d for d in base.iterdir() if d.is_dir() and d != keep), key=lambda d: d.stat().st_mtime)
    for d in dirs[: max(0, len(dirs) - (n - 1))]:
        shutil.rmtree(d, ignore_errors=True)
