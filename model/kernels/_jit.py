"""The one way kernels are compiled: ``numba.njit`` with an on-disk cache where one can be
written, in-memory compilation otherwise (a read-only install), and the switch to the NumPy
reference (``SMG_KERNELS=numpy``)."""

from __future__ import annotations

import os
import warnings

import numba

__all__ = ["jit", "kernels_enabled"]


def kernels_enabled() -> bool:
    """Whether the compiled kernels are used (``SMG_KERNELS`` is not ``numpy``); read per call."""
    return os.environ.get("SMG_KERNELS", "numba").strip().lower() != "numpy"


def jit(fn):
    """``numba.njit(cache=True)`` where a cache can be written, else ``njit`` without one."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", numba.NumbaWarning)
            return numba.njit(cache=True, fastmath=False)(fn)
    except (RuntimeError, numba.NumbaWarning, OSError):  # no cache locator (read-only tree)
        return numba.njit(cache=False, fastmath=False)(fn)
