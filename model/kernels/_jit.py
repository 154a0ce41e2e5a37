"""The one way kernels are compiled: ``numba.njit`` with an on-disk cache where one can be
written, in-memory compilation otherwise (a read-only install), and the switch to the NumPy
reference (``SMG_KERNELS=numpy``).

numba's own cache checks only the source file of the function it compiled: a kernel that calls
one from another file would keep a stale copy of the callee after that file changed.  So the
cache lives in a folder named after a hash of *every* kernel file (``smg-kernels-<hash>``): any
change to any kernel starts a new cache.  The folder is the first writable of
``$NUMBA_CACHE_DIR``, this package's ``__pycache__`` and the user's cache directory
(``~/.cache/smg-design``); where none is writable the kernels compile in memory.  The folder is
given to numba through a cache locator of our own (numba's global configuration is not touched,
so other numba users in the process are unaffected); each process that uses a folder marks it
used, and folders of other versions unused for a week are removed.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import time
from functools import cache
from pathlib import Path

import numba
from numba.core import caching

__all__ = ["jit", "kernels_enabled", "cache_folder"]

_HERE = Path(__file__).resolve().parent
_PREFIX = "smg-kernels-"
_STALE_S = 7 * 24 * 3600.0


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
            try:
                os.utime(base / name)  # used now: what the pruning of other processes reads
            except OSError:
                pass
            _prune(base, name)
            return base / name
    return None


_Locator = getattr(caching, "UserProvidedCacheLocator", None) or caching._UserProvidedCacheLocator


class _KeyedLocator(_Locator):
    """numba's user-provided-folder locator pointed at :func:`cache_folder`."""

    def __init__(self, py_func, py_file):
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = os.path.join(str(cache_folder()), self.get_suitable_cache_subpath(py_file))

    @classmethod
    def from_function(cls, py_func, py_file):
        if cache_folder() is None or not os.path.exists(py_file):
            return None
        self = cls(py_func, py_file)
        try:
            self.ensure_cache_path()
        except OSError:
            return None
        return self


class _KeyedImpl(caching.CompileResultCacheImpl):
    _locator_classes = [_KeyedLocator]


class _KeyedCache(caching.FunctionCache):
    _impl_class = _KeyedImpl


def jit(fn=None, *, fastmath=False, error_model="python"):
    """``numba.njit`` cached on disk in :func:`cache_folder`, or without a cache where none can be
    written; ``@jit`` or ``@jit(fastmath={"contract"})`` (only fused multiply-adds allowed: a product and
    a sum rounded once instead of twice; no reordering); ``error_model="numpy"``: a division by zero
    gives ±inf or NaN (IEEE) instead of raising, so that a loop with divisions can be vectorised (the
    function then checks its results for NaN itself)."""
    if fn is None:
        return lambda f: jit(f, fastmath=fastmath, error_model=error_model)
    dispatcher = numba.njit(cache=False, fastmath=fastmath, error_model=error_model)(fn)
    if cache_folder() is not None:
        try:
            dispatcher._cache = _KeyedCache(fn)  # what numba's own enable_caching() does
        except (RuntimeError, OSError):  # no locator: the folder vanished; compile in memory
            pass
    return dispatcher
