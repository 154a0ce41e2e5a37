"""What the kernels' tests share: a computation with the compiled kernels and with the NumPy
reference, and the scaled difference of two results."""

import numpy as np


def both_paths(monkeypatch, fn):
    """fn() with the kernels, then with the NumPy reference (SMG_KERNELS=numpy)."""
    monkeypatch.setenv("SMG_KERNELS", "numba")
    fast = fn()
    monkeypatch.setenv("SMG_KERNELS", "numpy")
    ref = fn()
    monkeypatch.setenv("SMG_KERNELS", "numba")
    return fast, ref


def scaled_error(a, b) -> float:
    """max |a − b| / max |b| over b's non-NaN entries; the NaN entries must coincide."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert np.array_equal(np.isnan(a), np.isnan(b))
    ok = ~np.isnan(b)
    top = np.max(np.abs(b[ok]), initial=0.0)
    return float(np.max(np.abs(a[ok] - b[ok]), initial=0.0) / (top if top > 0 else 1.0))
