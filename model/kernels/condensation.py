"""The condensation engine's hot loops, compiled (MODEL.md §2, thesis (3.17)–(3.26)), each the
same algorithm as its NumPy reference in :mod:`model.structure` and :mod:`model.assembly`:

* :func:`add_member`: a member's 12×12 articulated (its end joints' freedoms β condensed within
  it, idle ones left out: :func:`model.structure.articulate`), referred to the coordinates by the
  end plates' maps ``u_plate = T x`` (3.17) and added to the Hessian ``Σ Tᵀ K T`` (3.21–3.24);
  each map is ``T = W(r) M``: the body's map M at its reference point (the identity for a free
  body) and the SAD transfer W to the plate, applied by cross products;
* :func:`schur_spd`: the Schur complement ``K_kk − K_kc K_cc⁻¹ K_ck`` (3.26) by elimination
  without pivoting with the reference's singularity test (:func:`model.assembly._solve_spd`);
* :func:`least_eigenvalue_below`: :func:`model.structure.unheld`'s test by Cholesky.

Idle freedoms here are found by elimination with symmetric pivoting on the β block alone (the
largest remaining diagonal first, rows and columns swapped into place; the coupling (K S)ᵀ and the
12×12 updated by each pivot): a freedom is idle when no remaining pivot is above ``IDLE_TOL`` of
the block's largest diagonal, where the reference takes the eigenvalues of the block against its
largest; on a positive semidefinite block the two agree except for eigenvalues within a few
orders of magnitude of the threshold (1e-10 of the largest), which no member of a real robot has.

Every sum runs in the order of a dot product, its index outermost so that independent sums
proceed together (no reassociation: the results do not depend on the vector width).

Shapes: B items (designs × poses flattened), n coordinates.
"""

from __future__ import annotations

import numpy as np

from ._jit import jit

__all__ = ["add_member", "schur_spd"]


@jit
def add_member(h, k, s_i, s_j, m_i, r_i, idx_i, m_j, r_j, idx_j, idle_tol, idle_out):
    """Add one articulated member to the Hessians h (B, n, n): Tᵀ K_art T (3.21–3.24).

    k (B, 12, 12) the member's stiffness in F0, each end's SAD referred to its plate point;
    s_i (B, 6, ni), s_j (B, 6, nj) the end joints' freedom screws at those points (ni, nj may
    be 0).  Each end plate's map is ``T_e = W(r_e) M_e`` (3.17): W the SAD transfer from its
    body's reference point to the plate (r_e (B, 3) = plate − reference, see
    :func:`model.screws.transfer`), M_e (B, 6, c_e) the body's map at its reference over the
    coordinates idx_e (c_e,); M_e with no rows (shape (·, 0, ·)) stands for the identity (a
    free body's own six coordinates); c_j = 0: end j grounded.  idle_out (B,) receives the idle
    freedoms' count.

    Per item: K S and Sᵀ K S with S = diag(S_i, S_j) (3.17); the β eliminated with symmetric
    pivoting (the largest remaining diagonal first; a freedom idle once no remaining diagonal is
    above idle_tol of the block's largest), the 12×12 updated in its upper triangle; then
    K̃ = Wᵀ K W by cross products (θ rows and columns += r × the δ ones), and Mᵀ K̃ M where M is
    not the identity."""
    nbat = h.shape[0]
    ni = s_i.shape[2]
    nj = s_j.shape[2]
    nb = ni + nj
    ci = idx_i.shape[0]
    cj = idx_j.shape[0]
    c = ci + cj
    eye_i = m_i.shape[1] == 0
    eye_j = m_j.shape[1] == 0
    gidx = np.empty(c, dtype=np.int64)
    for r in range(ci):
        gidx[r] = idx_i[r]
    for r in range(cj):
        gidx[ci + r] = idx_j[r]
    kk = np.empty((12, 12))
    ks = np.empty((max(nb, 1), 12))  # (K S)ᵀ
    bb = np.empty((max(nb, 1), max(nb, 1)))
    kt = np.empty((12, max(c, 1)))
    ot = np.empty((max(c, 1), max(c, 1)))
    for b in range(nbat):
        for r in range(12):
            for q in range(12):
                kk[r, q] = k[b, r, q]
        live = 0
        if nb:
            # (K S)ᵀ, S = diag(S_i, S_j); the sums' index outermost, so that the twelve
            # independent sums proceed together (the order of each sum as a dot product's)
            for q in range(ni):
                for r in range(12):
                    ks[q, r] = s_i[b, 0, q] * kk[0, r]
                for t in range(1, 6):
                    x = s_i[b, t, q]
                    for r in range(12):
                        ks[q, r] += x * kk[t, r]
            for q in range(nj):
                for r in range(12):
                    ks[ni + q, r] = s_j[b, 0, q] * kk[6, r]
                for t in range(1, 6):
                    x = s_j[b, t, q]
                    for r in range(12):
                        ks[ni + q, r] += x * kk[6 + t, r]
            for r in range(nb):  # Sᵀ K S
                for q in range(ni):
                    bb[r, q] = ks[r, 0] * s_i[b, 0, q]
                for t in range(1, 6):
                    x = ks[r, t]
                    for q in range(ni):
                        bb[r, q] += x * s_i[b, t, q]
                for q in range(nj):
                    bb[r, ni + q] = ks[r, 6] * s_j[b, 0, q]
                for t in range(1, 6):
                    x = ks[r, 6 + t]
                    for q in range(nj):
                        bb[r, ni + q] += x * s_j[b, t, q]
            for r in range(nb):
                for q in range(r):
                    x = 0.5 * (bb[r, q] + bb[q, r])
                    bb[r, q] = x
                    bb[q, r] = x
            top = 0.0
            for r in range(nb):
                top = max(top, abs(bb[r, r]))
            scale = top if top > 0 else 1.0
            for p in range(nb):  # symmetric pivoting: the largest remaining diagonal first
                pp = p
                best = bb[p, p]
                for r in range(p + 1, nb):
                    if bb[r, r] > best:
                        pp = r
                        best = bb[r, r]
                if not best > idle_tol * scale:
                    break
                if pp != p:  # swap β p and pp
                    for q in range(nb):
                        x = bb[p, q]
                        bb[p, q] = bb[pp, q]
                        bb[pp, q] = x
                    for q in range(nb):
                        x = bb[q, p]
                        bb[q, p] = bb[q, pp]
                        bb[q, pp] = x
                    for t in range(12):
                        x = ks[p, t]
                        ks[p, t] = ks[pp, t]
                        ks[pp, t] = x
                live += 1
                inv = 1.0 / best
                for r in range(p + 1, nb):
                    f = bb[r, p] * inv
                    for q in range(p + 1, nb):
                        bb[r, q] -= f * bb[p, q]
                    for t in range(12):
                        ks[r, t] -= f * ks[p, t]
                for t in range(12):  # K −= (K S)_p (K S)_pᵀ / pivot, upper triangle
                    g = ks[p, t] * inv
                    for u in range(t, 12):
                        kk[t, u] -= g * ks[p, u]
            for t in range(12):
                for u in range(t):
                    kk[t, u] = kk[u, t]
        idle_out[b] = nb - live
        # K̃ = Wᵀ K W, W = diag(W(r_i), W(r_j)): the θ columns, then the θ rows, += r × the δ ones
        for e in range(2):
            if e == 0:
                if ci == 0:
                    continue
                x0, x1, x2 = r_i[b, 0], r_i[b, 1], r_i[b, 2]
            else:
                if cj == 0:
                    continue
                x0, x1, x2 = r_j[b, 0], r_j[b, 1], r_j[b, 2]
            o = 6 * e
            for t in range(12):
                d0, d1, d2 = kk[t, o + 3], kk[t, o + 4], kk[t, o + 5]
                kk[t, o] += x1 * d2 - x2 * d1
                kk[t, o + 1] += x2 * d0 - x0 * d2
                kk[t, o + 2] += x0 * d1 - x1 * d0
            for u in range(12):
                d0, d1, d2 = kk[o + 3, u], kk[o + 4, u], kk[o + 5, u]
                kk[o, u] += x1 * d2 - x2 * d1
                kk[o + 1, u] += x2 * d0 - x0 * d2
                kk[o + 2, u] += x0 * d1 - x1 * d0
        # Mᵀ K̃ M, M = diag(M_i, M_j): kt = K̃ M, then ot = Mᵀ kt (its upper triangle is used)
        if eye_i:
            for r in range(12):
                for q in range(ci):
                    kt[r, q] = kk[r, q]
        else:
            for r in range(12):
                for q in range(ci):
                    kt[r, q] = kk[r, 0] * m_i[b, 0, q]
                for t in range(1, 6):
                    x = kk[r, t]
                    for q in range(ci):
                        kt[r, q] += x * m_i[b, t, q]
        if eye_j:
            for r in range(12):
                for q in range(cj):
                    kt[r, ci + q] = kk[r, 6 + q]
        else:
            for r in range(12):
                for q in range(cj):
                    kt[r, ci + q] = kk[r, 6] * m_j[b, 0, q]
                for t in range(1, 6):
                    x = kk[r, 6 + t]
                    for q in range(cj):
                        kt[r, ci + q] += x * m_j[b, t, q]
        if eye_i:
            for r in range(ci):
                for q in range(c):
                    ot[r, q] = kt[r, q]
        else:
            for r in range(ci):
                for q in range(c):
                    ot[r, q] = m_i[b, 0, r] * kt[0, q]
                for t in range(1, 6):
                    x = m_i[b, t, r]
                    for q in range(c):
                        ot[r, q] += x * kt[t, q]
        if eye_j:
            for r in range(cj):
                for q in range(c):
                    ot[ci + r, q] = kt[6 + r, q]
        else:
            for r in range(cj):
                for q in range(c):
                    ot[ci + r, q] = m_j[b, 0, r] * kt[6, q]
                for t in range(1, 6):
                    x = m_j[b, t, r]
                    for q in range(c):
                        ot[ci + r, q] += x * kt[6 + t, q]
        for r in range(c):
            gr = gidx[r]
            for q in range(r, c):
                v = ot[r, q]
                h[b, gr, gidx[q]] += v
                if q != r:
                    h[b, gidx[q], gr] += v


@jit
def schur_spd(h, keep, cond, out, bad):
    """out (B, k, k) = the Schur complement of h (B, n, n) on the kept coordinates `keep`,
    `cond` condensed (3.26); bad (B,) where a pivot of K_cc was not above 1e-13 of its largest
    diagonal (a mechanism: out is NaN there).  An item with a value that is not finite comes
    out NaN (not flagged bad).  Elimination without pivoting as the reference
    (:func:`model.assembly._solve_spd`), row operations skipped where the multiplier is zero (the
    Hessian's blocks of bodies that share no spring), the sums' index outermost."""
    nbat = h.shape[0]
    nc = cond.shape[0]
    nk = keep.shape[0]
    a = np.empty((nc, nc))
    x = np.empty((nc, nk))
    piv_inv = np.empty(nc)
    acc = np.empty(nk)
    for b in range(nbat):
        finite = True
        for r in range(nc):
            for c in range(nc):
                a[r, c] = h[b, cond[r], cond[c]]
            for c in range(nk):
                x[r, c] = h[b, cond[r], keep[c]]
                finite &= np.isfinite(x[r, c])
            for c in range(nc):
                finite &= np.isfinite(a[r, c])
        for r in range(nk):
            for c in range(nk):
                out[b, r, c] = h[b, keep[r], keep[c]]
                finite &= np.isfinite(out[b, r, c])
        if not finite:
            bad[b] = False
            out[b] = np.nan
            continue
        scale = 0.0
        for r in range(nc):
            scale = max(scale, abs(a[r, r]))
        singular = nc > 0 and not scale > 0
        for p in range(nc):
            piv = a[p, p]
            if not piv > 1e-13 * scale:
                singular = True
                piv = 1.0
            a[p, p] = piv
            piv_inv[p] = piv
            for r in range(p + 1, nc):
                f = a[r, p] / piv
                if f != 0.0:
                    for c in range(p + 1, nc):
                        a[r, c] -= f * a[p, c]
                    for c in range(nk):
                        x[r, c] -= f * x[p, c]
        if singular:
            bad[b] = True
            out[b] = np.nan
            continue
        for p in range(nc - 1, -1, -1):
            for c in range(nk):
                acc[c] = x[p, c]
            for j in range(p + 1, nc):
                v = a[p, j]
                if v != 0.0:
                    for c in range(nk):
                        acc[c] -= v * x[j, c]
            for c in range(nk):
                x[p, c] = acc[c] / piv_inv[p]
        for j in range(nc):
            for r in range(nk):
                v = h[b, cond[j], keep[r]]
                if v != 0.0:
                    for c in range(nk):
                        out[b, r, c] -= v * x[j, c]
        for r in range(nk):
            for c in range(r + 1, nk):
                v = 0.5 * (out[b, r, c] + out[b, c, r])
                out[b, r, c] = v
                out[b, c, r] = v
        bad[b] = False


def flat(a, shape: tuple, core: tuple) -> np.ndarray:
    """`a` broadcast to shape + core and its batch axes merged: (B,) + core, float64 (a view
    where NumPy can make one, a copy otherwise)."""
    a = np.broadcast_to(np.asarray(a, dtype=float), shape + core)
    return a.reshape((int(np.prod(shape, dtype=int)),) + core)


def plate_map(terms: dict, offsets: list[int], sizes: list[int], shape: tuple) -> tuple[np.ndarray, np.ndarray]:
    """An end plate's SAD map {group: (..., 6, size)} (see :class:`model.assembly.End`) as one
    matrix over its coordinates: T (B, 6, c) and the coordinates' indices (c,)."""
    groups = sorted(terms)
    if not groups:
        return np.zeros((int(np.prod(shape, dtype=int)), 6, 0)), np.zeros(0, dtype=np.int64)
    t = np.concatenate([np.broadcast_to(np.eye(6) if terms[g] is None else terms[g], shape + (6, sizes[g]))
                        for g in groups], axis=-1)
    idx = np.concatenate([np.arange(offsets[g], offsets[g] + sizes[g]) for g in groups]).astype(np.int64)
    return t.reshape((-1, 6, idx.size)), idx


def condense_compiled(h: np.ndarray, keep) -> np.ndarray:
    """:func:`model.assembly.condense` by :func:`schur_spd`: (..., n, n) -> (..., k, k), NaN
    where K_cc is singular."""
    keep = np.asarray(keep, dtype=np.int64)
    n = h.shape[-1]
    cond = np.setdiff1d(np.arange(n), keep).astype(np.int64)
    shape = h.shape[:-2]
    if cond.size == 0:
        return h[..., keep[:, None], keep[None, :]]
    hf = np.ascontiguousarray(h.reshape((-1, n, n)))
    out = np.empty((hf.shape[0], keep.size, keep.size))
    bad = np.empty(hf.shape[0], dtype=np.bool_)
    schur_spd(hf, keep, cond, out, bad)
    return out.reshape(shape + (keep.size, keep.size))


@jit
def least_eigenvalue_below(k, tol, out):
    """out (B,) = whether the least eigenvalue of ``D^-½ K D^-½`` (D = diag K, zeros taken as 1)
    is below tol, for k (B, m, m) symmetric; False where k has a value that is not finite.  By
    Cholesky's factorisation of ``D^-½ K D^-½ − tol·1`` (lower triangle), which exists exactly
    when every eigenvalue is above tol (as :func:`model.structure.unheld`'s eigenvalues, but
    for rounding within ~1e-16 of the threshold)."""
    nbat = k.shape[0]
    m = k.shape[1]
    a = np.empty((m, m))
    d = np.empty(m)
    for b in range(nbat):
        finite = True
        for r in range(m):
            for c in range(m):
                finite &= np.isfinite(k[b, r, c])
        if not finite:
            out[b] = False
            continue
        for r in range(m):
            v = np.sqrt(abs(k[b, r, r]))
            d[r] = v if v > 0 else 1.0
        for r in range(m):
            for c in range(r + 1):
                a[r, c] = k[b, r, c] / (d[r] * d[c])
            a[r, r] -= tol
        below = False
        for j in range(m):
            s = a[j, j]
            for t in range(j):
                s -= a[j, t] * a[j, t]
            if not s > 0:
                below = True
                break
            piv = np.sqrt(s)
            a[j, j] = piv
            for r in range(j + 1, m):
                s2 = a[r, j]
                for t in range(j):
                    s2 -= a[r, t] * a[j, t]
                a[r, j] = s2 / piv
        out[b] = below
