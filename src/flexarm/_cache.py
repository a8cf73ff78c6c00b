"""Where the compiled kernels are cached.

numba's cache checks each function against its own source file only: a kernel whose callee, in another
file, changed (an upgrade of flexarm, a local edit) is loaded stale, and can crash. So the kernels are
cached in a directory named by a hash of the sources they can reach: every file that defines a kernel
and every flexarm module those import, directly or not (a kernel's callees and frozen globals live
there). A change there gives a fresh cache; one to the command line or the figures does not.
A NUMBA_CACHE_DIR set by the user is left alone. (numba has one cache setting per process: other
packages' kernels compiled after importing flexarm are cached there too, which is harmless.)
"""
import hashlib
import os
import re
import sys
from pathlib import Path


def use_versioned_cache() -> None:
    """Point numba's cache at ``$XDG_CACHE_HOME/flexarm/numba/<hash>`` (default ``~/.cache``).

    ``<hash>`` is the first 16 hex digits of a SHA-256 over the relative path and bytes of each file
    of :func:`kernel_sources`, so an edited or upgraded flexarm never loads kernels compiled from other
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
    for path, text in sorted(kernel_sources(here).items()):
        digest.update(path.relative_to(here).as_posix().encode())
        digest.update(text)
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


_IMPORT = re.compile(rb"^[ \t]*(?:from[ \t]+(flexarm[\w.]*)[ \t]+import[ \t]+(\([^)]*\)|[\w, \t]+)"
                     rb"|import[ \t]+(flexarm[\w.]*(?:[ \t]*,[ \t]*flexarm[\w.]*)*))", re.M)
_NUMBA = re.compile(rb"^[ \t]*(?:from[ \t]+numba\b|import[ \t]+numba\b)", re.M)


def kernel_sources(package: Path) -> dict[Path, bytes]:
    """The files of ``package`` (flexarm's directory) whose change can change a compiled kernel: those
    that define one (they import numba) and, transitively, every flexarm module they import (``from X
    import (a, b)`` across lines and ``import X, Y`` included). Path -> bytes."""
    files = {}
    for path in package.rglob("*.py"):
        parts = path.relative_to(package.parent).with_suffix("").parts
        files[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    texts = {module: path.read_bytes() for module, path in files.items()}
    todo = [module for module, text in texts.items() if _NUMBA.search(text)]
    reached = set()
    while todo:
        module = todo.pop()
        if module in reached:
            continue
        reached.add(module)
        for frm, names, plain in _IMPORT.findall(texts[module]):
            named = re.findall(rb"[\w.]+", plain) if plain else [frm] + [
                frm + b"." + n for n in re.findall(rb"\w+", names)]  # a name may be a module
            for name in named:  # and the packages above it, whose __init__ runs too
                dots = name.decode().split(".")
                todo += [m for m in (".".join(dots[:k]) for k in range(1, len(dots) + 1)) if m in texts]
    return {files[module]: texts[module] for module in reached}


def _prune(base: Path, keep: Path, n: int = 3) -> None:
    """Remove all but the n most recently used cache directories (always keeping ``keep``)."""
    import shutil

    dirs = sorted((d for d in base.iterdir() if d.is_dir() and d != keep), key=lambda d: d.stat().st_mtime)
    for d in dirs[: max(0, len(dirs) - (n - 1))]:
        shutil.rmtree(d, ignore_errors=True)
