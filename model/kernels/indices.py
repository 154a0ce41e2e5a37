"""The stiffness indices of a 6×6 Cartesian stiffness, compiled (thesis (3.42)–(3.49), MODEL.md §5):
the same quantities as :func:`model.stiffness_indices.stiffness_indices` (its NumPy reference),
item by item.

With ``K = [[K11, K12], [K12ᵀ, K22]]`` (rotation first): κ_t = sqrt(λ_min(K12ᵀK12 + K22²)) (N),
κ_r = sqrt(λ_min(K11² + K12K12ᵀ)) (N·m), λ_min(K22) (N/m), λ_min(K11) (N·m/rad).  The least
eigenvalue of each symmetric 3×3 is Smith's closed form, as in the reference, and, where the two
smallest eigenvalues (nearly) coincide (``r > 1 − NEAR_DOUBLE``, where the reference calls LAPACK and
the closed form would lose half the digits), by deflation: the largest eigenvalue, isolated there and
accurate from the closed form, its eigenvector from a cross product of two rows of A − λ_max 1, and
the least eigenvalue of A on the plane normal to it (a symmetric 2×2, in the stable form
``(b00 + b11)/2 − hypot((b00 − b11)/2, b01)``); cyclic Jacobi rotations where that plane is not
defined.  Items with a non-finite entry give NaN.
"""

from __future__ import annotations

import numpy as np

from ._jit import jit

__all__ = ["indices_batch", "eig3_min", "indices_one"]

#: as ``model.stiffness_indices.NEAR_DOUBLE``
NEAR_DOUBLE = 1e-6


@jit
def _jacobi3_min(a00, a01, a02, a11, a12, a22):
    """Least eigenvalue of a symmetric 3×3 by cyclic Jacobi rotations (to rounding)."""
    a = np.empty((3, 3))
    a[0, 0], a[0, 1], a[0, 2] = a00, a01, a02
    a[1, 0], a[1, 1], a[1, 2] = a01, a11, a12
    a[2, 0], a[2, 1], a[2, 2] = a02, a12, a22
    for _ in range(50):
        off = a[0, 1] * a[0, 1] + a[0, 2] * a[0, 2] + a[1, 2] * a[1, 2]
        diag = a[0, 0] * a[0, 0] + a[1, 1] * a[1, 1] + a[2, 2] * a[2, 2]
        if not off > 1e-34 * diag:
            break
        for p in range(2):
            for q in range(p + 1, 3):
                apq = a[p, q]
                if apq == 0.0:
                    continue
                theta = (a[q, q] - a[p, p]) / (2.0 * apq)
                t = (1.0 if theta >= 0 else -1.0) / (abs(theta) + np.sqrt(theta * theta + 1.0))
                c = 1.0 / np.sqrt(t * t + 1.0)
                s = t * c
                for k in range(3):  # columns p, q
                    akp, akq = a[k, p], a[k, q]
                    a[k, p] = c * akp - s * akq
                    a[k, q] = s * akp + c * akq
                for k in range(3):  # rows p, q
                    apk, aqk = a[p, k], a[q, k]
                    a[p, k] = c * apk - s * aqk
                    a[q, k] = s * apk + c * aqk
    return min(a[0, 0], min(a[1, 1], a[2, 2]))


@jit
def _deflated_min(a00, a01, a02, a11, a12, a22, lam_max):
    """The least eigenvalue from the eigenvector of an isolated λ_max (see the module doc)."""
    m00, m11, m22 = a00 - lam_max, a11 - lam_max, a22 - lam_max
    best = -1.0
    v0 = v1 = v2 = 0.0
    for pair in range(3):  # rows (0, 1), (0, 2), (1, 2) of A − λ_max 1
        if pair == 0:
            x0, x1, x2, y0, y1, y2 = m00, a01, a02, a01, m11, a12
        elif pair == 1:
            x0, x1, x2, y0, y1, y2 = m00, a01, a02, a02, a12, m22
        else:
            x0, x1, x2, y0, y1, y2 = a01, m11, a12, a02, a12, m22
        c0, c1, c2 = x1 * y2 - x2 * y1, x2 * y0 - x0 * y2, x0 * y1 - x1 * y0
        nn = c0 * c0 + c1 * c1 + c2 * c2
        if nn > best:
            best, v0, v1, v2 = nn, c0, c1, c2
    if not (best > 0 and np.isfinite(best)):
        return _jacobi3_min(a00, a01, a02, a11, a12, a22)
    nv = np.sqrt(best)
    v0, v1, v2 = v0 / nv, v1 / nv, v2 / nv
    # e1 = v × (the axis least aligned with v), normalised; e2 = v × e1
    if abs(v0) <= abs(v1) and abs(v0) <= abs(v2):
        e0, e1_, e2_ = 0.0, v2, -v1
    elif abs(v1) <= abs(v2):
        e0, e1_, e2_ = -v2, 0.0, v0
    else:
        e0, e1_, e2_ = v1, -v0, 0.0
    ne = np.sqrt(e0 * e0 + e1_ * e1_ + e2_ * e2_)
    e0, e1_, e2_ = e0 / ne, e1_ / ne, e2_ / ne
    f0, f1, f2 = v1 * e2_ - v2 * e1_, v2 * e0 - v0 * e2_, v0 * e1_ - v1 * e0
    ae0 = a00 * e0 + a01 * e1_ + a02 * e2_
    ae1 = a01 * e0 + a11 * e1_ + a12 * e2_
    ae2 = a02 * e0 + a12 * e1_ + a22 * e2_
    af0 = a00 * f0 + a01 * f1 + a02 * f2
    af1 = a01 * f0 + a11 * f1 + a12 * f2
    af2 = a02 * f0 + a12 * f1 + a22 * f2
    b00 = e0 * ae0 + e1_ * ae1 + e2_ * ae2
    b11 = f0 * af0 + f1 * af1 + f2 * af2
    b01 = e0 * af0 + e1_ * af1 + e2_ * af2
    return 0.5 * (b00 + b11) - np.hypot(0.5 * (b00 - b11), b01)


@jit
def eig3_min(a00, a01, a02, a11, a12, a22):
    """Least eigenvalue of the symmetric 3×3 [[a00, a01, a02], [., a11, a12], [., ., a22]] as
    :func:`model.stiffness_indices.eigvalsh3_min`; NaN when an entry is not finite."""
    q = (a00 + a11 + a22) / 3.0
    b00, b11, b22 = a00 - q, a11 - q, a22 - q
    p2 = (b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * (a01 * a01 + a02 * a02 + a12 * a12)) / 6.0
    p = np.sqrt(p2)
    det = b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02) + a02 * (a01 * a12 - b11 * a02)
    r = det / (2.0 * p * p * p) if p > 0 else 0.0
    rc = min(max(r, -1.0), 1.0) if r == r else r
    phi = np.arccos(rc) / 3.0
    if r > 1.0 - NEAR_DOUBLE and np.isfinite(a00 + a01 + a02 + a11 + a12 + a22):
        return _deflated_min(a00, a01, a02, a11, a12, a22, q + 2.0 * p * np.cos(phi))
    return q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0)


@jit
def indices_one(k, out):
    """κ_t, κ_r, λ_min(K22), λ_min(K11) of one 6×6 k into out (4,)."""
    finite = True
    for i in range(6):
        for j in range(6):
            if not np.isfinite(k[i, j]):
                finite = False
    if not finite:
        for i in range(4):
            out[i] = np.nan
        return
    gf = np.empty((3, 3))  # K12ᵀ K12 + K22 K22
    gn = np.empty((3, 3))  # K11 K11 + K12 K12ᵀ
    for i in range(3):
        for j in range(3):
            af = 0.0
            an = 0.0
            for t in range(3):
                af += k[t, 3 + i] * k[t, 3 + j]
                an += k[i, t] * k[t, j]
            for t in range(3):
                af += k[3 + i, 3 + t] * k[3 + t, 3 + j]
                an += k[i, 3 + t] * k[j, 3 + t]
            gf[i, j] = af
            gn[i, j] = an
    lf = eig3_min(gf[0, 0], gf[0, 1], gf[0, 2], gf[1, 1], gf[1, 2], gf[2, 2])
    ln = eig3_min(gn[0, 0], gn[0, 1], gn[0, 2], gn[1, 1], gn[1, 2], gn[2, 2])
    out[0] = np.sqrt(max(lf, 0.0)) if lf == lf else np.nan
    out[1] = np.sqrt(max(ln, 0.0)) if ln == ln else np.nan
    out[2] = eig3_min(k[3, 3], k[3, 4], k[3, 5], k[4, 4], k[4, 5], k[5, 5])
    out[3] = eig3_min(k[0, 0], k[0, 1], k[0, 2], k[1, 1], k[1, 2], k[2, 2])


@jit
def indices_batch(k, out):
    """k (B, 6, 6) → out (B, 4): κ_t (N), κ_r (N·m), λ_min(K22) (N/m), λ_min(K11) (N·m/rad)."""
    for b in range(k.shape[0]):
        indices_one(k[b], out[b])
