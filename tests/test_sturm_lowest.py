"""The frequencies' tridiagonal solver (model.kernels.sturm.sturm_lowest: Sturm counts and Laguerre's
iteration, many shifts per pass) against NumPy's ``eigvalsh`` of the same tridiagonal: separated and
graded spectra (to 1e5) are certified and exact to rounding; in clusters 1e-6…1e-13 wide and at
exactly repeated eigenvalues every value it certifies is within its tolerance of the eigenvalue of its
index (what it cannot certify it refuses, and the caller falls back to dqds); bad input is refused."""

import numpy as np
import pytest

from model.kernels import modal, sturm

EPS = np.finfo(float).eps


def _tridiagonal(lam, rng):
    """(d, e) of Q diag(lam) Qᵀ (Q random orthogonal) by the kernels' Householder reduction."""
    n = lam.size
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    a = (q * lam) @ q.T
    a = 0.5 * (a + a.T)
    d, e, v, w = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    modal._householder(a, n, d, e, v, w)
    return d, e


def _reference(d, e):
    return np.linalg.eigvalsh(np.diag(d) + np.diag(e[1:], 1) + np.diag(e[1:], -1))


def _solve(d, e, k):
    st_len, tw_len = sturm.scratch_sizes(k, d.size)
    out = np.full(k, np.nan)
    ok = sturm.sturm_lowest(d, e, d.size, k, out, np.empty(st_len), np.empty(tw_len))
    return ok, out


def _errors(d, e, k, out):
    """|out − λ| per index over the allowed error: TOLERANCE relative + rounding (ε ‖T‖ × 16)."""
    want = _reference(d, e)[:k]
    norm = np.max(np.abs(d)) + 2.0 * np.max(np.abs(e))
    return np.abs(out - want) / (sturm.TOLERANCE * np.abs(want) + 16 * EPS * norm), np.abs(out - want) / np.abs(want)


@pytest.mark.parametrize("n", [12, 20, 24, 30])
def test_separated_and_graded_spectra_are_certified_and_exact(n):
    rng = np.random.default_rng(n)
    worst = 0.0
    for trial in range(60):
        if trial % 2:
            lam = np.exp(rng.uniform(0.0, np.log(1e5), n))  # graded: the stiffness pencils' spread
        else:
            lam = np.sort(rng.uniform(1.0, 10.0, n)) + np.arange(n) * 0.05
        d, e = _tridiagonal(lam, rng)
        norm = np.max(np.abs(d)) + 2.0 * np.max(np.abs(e))
        for k in (1, 3, 6, 8):
            ok, out = _solve(d, e, k)
            assert ok, (n, trial, k)
            assert np.all(np.diff(out) >= 0.0)
            want = _reference(d, e)[:k]
            worst = max(worst, float(np.max(np.abs(out - want) / (1e-12 * np.abs(want) + 16 * EPS * norm))))
    # not merely within the 1e-10 it certifies: Laguerre's two bounds, from shifts 1e-6 away, agree
    # to ~1e-12 (their error is cubic in the distance) or to rounding
    assert worst <= 1.0, worst


@pytest.mark.parametrize("width", [1e-6, 1e-8, 1e-10, 1e-12, 1e-13, 0.0])
def test_clusters_and_repeated_eigenvalues(width):
    """Two to six of the lowest eigenvalues within `width` (relative) of each other, anywhere among the
    lowest eight; 0: exactly repeated (as at the Delta's symmetric poses, up to the reduction's
    rounding).  Every certified value is within tolerance of its index's eigenvalue; most are certified."""
    rng = np.random.default_rng(int(1e3 * -np.log10(width)) if width else 7)
    n, certified, total = 20, 0, 0
    for _ in range(80):
        lam = np.sort(rng.uniform(1.0, 50.0, n))
        start, size = rng.integers(0, 6), rng.integers(2, 7)
        lam[start:start + size] = lam[start] * (1.0 + width * np.sort(rng.uniform(0.0, 1.0, size)))
        lam = np.sort(lam)
        d, e = _tridiagonal(lam, rng)
        for k in (start + 1, min(8, start + size), 8):
            ok, out = _solve(d, e, k)
            total += 1
            if ok:
                certified += 1
                allowed, _ = _errors(d, e, k, out)
                assert np.all(allowed <= 1.0), (width, start, size, k)
    assert certified >= 0.9 * total, (certified, total)


def test_what_cannot_be_certified_is_refused():
    """Non-finite entries anywhere (a NaN coupling once slipped past a min/max guard and was
    certified by chance), a norm outside the range where b² and H = Σ 1/(σ − λ)² stay finite (at
    1e154 the squares overflowed and every count became n; at 1e-300 the absolute floor of the
    tolerance covered the spectrum), eigenvalues below 1e-9 ‖T‖ (1e-10 of them is below the counts'
    rounding) and bad k: False, for dqds or QL to take over."""
    rng = np.random.default_rng(1)
    for n in (12, 20, 40):
        for shift in (0.0, 100.0, 1e4):
            d, e = _tridiagonal(np.sort(rng.uniform(1.0, 10.0, n)) + shift, rng)
            assert _solve(d, e, 6)[0]
            for bad in (np.nan, np.inf, -np.inf):
                for i in range(n):
                    for k in (1, 3, 8):
                        dd = d.copy()
                        dd[i] = bad
                        assert not _solve(dd, e, k)[0], (n, bad, "d", i, k)
                        if i > 0:
                            ee = e.copy()
                            ee[i] = bad
                            assert not _solve(d, ee, k)[0], (n, bad, "e", i, k)
    d, e = _tridiagonal(np.sort(rng.uniform(1.0, 9.0, 16)), rng)
    for scale in (1e-300, 1e-200, 1e-145, 1e145, 1e154, 1e300):
        assert not _solve(d * scale, e * scale, 6)[0], scale
    for scale in (1e-120, 1e120):  # inside the range: certified and right
        ok, out = _solve(d * scale, e * scale, 6)
        assert ok and np.all(_errors(d * scale, e * scale, 6, out)[0] <= 1.0), scale
    lam = np.exp(np.linspace(0.0, np.log(1e11), 16))  # λ_0 = 1e-11 ‖T‖
    dg, eg = _tridiagonal(lam, rng)
    assert not _solve(dg, eg, 3)[0]
    out = np.empty(17)
    for k in (17, 0):  # more than n, none
        st_len, tw_len = sturm.scratch_sizes(max(k, 1), 16)
        assert not sturm.sturm_lowest(d, e, 16, k, out, np.empty(st_len), np.empty(tw_len))
