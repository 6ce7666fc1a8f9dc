"""Say so before numba compiles the kernels from scratch.

The first run after an install (or after a change to the kernels) compiles
them, which takes tens of seconds; later runs load them from numba's cache
(``__pycache__`` beside the sources, or ``NUMBA_CACHE_DIR``).  A user who sees
nothing happen for that long may think the program hangs, so the entry
points call :func:`announce_compile` first: one line on stderr, and only when
the cache is cold.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

_announced: set[str] = set()

#: the sub-packages whose functions numba compiles or inlines into the cached kernels
_NUMBA_SOURCES = ("core", "model", "envs")
_STAMP = "numba-sources.sha256"


def sources_digest(package: Path) -> str:
    """sha256 over the sources numba compiles (every ``.py`` of :data:`_NUMBA_SOURCES`)."""
    h = hashlib.sha256()
    for sub in _NUMBA_SOURCES:
        for f in sorted((package / sub).rglob("*.py")):
            h.update(f.relative_to(package).as_posix().encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def drop_stale_cache(package: Path | None = None) -> bool:
    """Delete numba's cached kernels of vf-gym when any of their sources changed since they were cached.

    numba checks only the source file of the function it caches, not the files of the functions it
    inlined into it (``core/rhs.py``, ``model/contact.py``, ``envs/rewards.py``, ...): after an edit
    there, it would load a kernel compiled from the old code.  A digest of all those sources, kept
    beside the cache, catches that.  Failures to read or write (a read-only install) are ignored.
    Returns whether cache files were deleted."""
    package = package or Path(__file__).resolve().parents[1]
    try:
        digest = sources_digest(package)
        roots = [package]
        if os.environ.get("NUMBA_CACHE_DIR"):
            roots.append(Path(os.environ["NUMBA_CACHE_DIR"]))
        stamp = package / "__pycache__" / _STAMP
        if stamp.is_file() and stamp.read_text().strip() == digest:
            return False
        dropped = False
        for root in roots:
            for pattern in ("*.nbi", "*.nbc"):
                for f in root.rglob(pattern):
                    if root == package or "vf_gym" in f.as_posix():
                        f.unlink(missing_ok=True)
                        dropped = True
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest + "\n")
        return dropped
    except OSError:
        return False


def is_cached(function) -> bool:
    """Whether a ``@njit(cache=True)`` function is compiled in this process or has a
    valid entry in numba's on-disk cache (its index exists and matches the source)."""
    if getattr(function, "overloads", None):
        return True
    cache = getattr(function, "_cache", None)
    index = getattr(getattr(cache, "_cache_file", None), "_index_path", None)
    if index is None or not os.path.exists(index):
        return False
    try:  # numba's index records the source's stamp; a stale index loads as empty
        return bool(cache._cache_file._load_index())
    except Exception:  # pragma: no cover - numba internals changed: trust the file
        return True


def announce_compile(what: str, seconds: float, *functions) -> bool:
    """Print "vf-gym: compiling <what> once (about <seconds> s; cached for later runs)"
    to stderr if any of ``functions`` (numba dispatchers) must be compiled, at most
    once per ``what`` and process.  Returns whether it printed."""
    if what in _announced or all(is_cached(f) for f in functions):
        return False
    _announced.add(what)
    print(f"vf-gym: compiling {what} once (about {seconds:.0f} s; cached for later runs)", file=sys.stderr)
    return True
