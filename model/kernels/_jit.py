"""The one way kernels are compiled: ``numba.njit`` with an on-disk cache where one can be
written, in-memory compilation otherwise (a read-only install), and the switch to the NumPy
reference (``SMG_KERNELS=numpy``).

numba's own cache checks only the source file of the function it compiled: a kernel that calls
one from another file would keep a stale copy of the callee after that file changed.  So the
cache lives in a folder named after a hash of *every* kernel file (``smg-kernels-<hash>``): any
change to any kernel starts a new cache.  The folder is the first writable of
``$NUMBA_CACHE_DIR``, this package's ``__pycache__`` and the user's cache directory
(``~/.cache/smg-design``); where none is writable the kernels compile in memory.  Folders of
other versions untouched for a week are removed.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import threading
import time
import warnings
from functools import cache
from pathlib import Path

import numba
from numba.core import config

__all__ = ["jit", "kernels_enabled", "cache_folder"]

_HERE = Path(__file__).resolve().parent
_PREFIX = "smg-kernels-"
_STALE_S = 7 * 24 * 3600.0
_LOCK = threading.Lock()


def kernels_enabled() -> bool:
    """Whether the compiled kernels are used (``SMG_KERNELS`` is not ``numpy``); read per call."""
    return os.environ.get("SMG_KERNELS", "numba").strip().lower() != "numpy"


def _sources_key() -> str:
    """A hash of every kernel source file (names and bytes) and numba's version."""
    h = hashlib.sha256(numba.__version__.encode())
    for f in sorted(_HERE.glob("*.py")):
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
        return True
    except OSError:
        return False


def _prune(base: Path, keep: str) -> None:
    """Remove other versions' cache folders untouched for a week (best effort)."""
    try:
        for d in base.glob(_PREFIX + "*"):
            if d.name != keep and d.is_dir() and time.time() - d.stat().st_mtime > _STALE_S:
                shutil.rmtree(d, ignore_errors=True)
    except OSError:
        pass


@cache
def cache_folder() -> Path | None:
    """The folder of this version's compiled kernels, or None where no folder can be written."""
    name = _PREFIX + _sources_key()
    bases = []
    if os.environ.get("NUMBA_CACHE_DIR"):
        bases.append(Path(os.environ["NUMBA_CACHE_DIR"]))
    bases.append(_HERE / "__pycache__")
    xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    bases.append(Path(xdg) / "smg-design")
    for base in bases:
        if _writable(base / name):
            _prune(base, name)
            return base / name
    return None


def jit(fn):
    """``numba.njit(cache=True)`` into :func:`cache_folder`, else ``njit`` without a cache."""
    folder = cache_folder()
    if folder is not None:
        with _LOCK:
            saved = config.CACHE_DIR, config.CACHE_LOCATOR_CLASSES
            config.CACHE_DIR, config.CACHE_LOCATOR_CLASSES = str(folder), "UserProvidedCacheLocator"
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("error", numba.NumbaWarning)
                    return numba.njit(cache=True, fastmath=False)(fn)
            except (RuntimeError, numba.NumbaWarning, OSError):  # the folder vanished: compile in memory
                pass
            finally:
                config.CACHE_DIR, config.CACHE_LOCATOR_CLASSES = saved
    return numba.njit(cache=False, fastmath=False)(fn)
