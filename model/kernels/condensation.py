"""The condensation engine's hot loops, compiled (MODEL.md §2, thesis (3.17)–(3.26)), each the
same algorithm as its NumPy reference in :mod:`model.structure` and :mod:`model.assembly`:

* :func:`add_member`: a member's 12×12 articulated (its end joints' freedoms β condensed within
  it, idle ones left out: :func:`model.structure.articulate`), referred to the coordinates by the
  end plates' maps ``u_plate = T x`` (3.17) and added to the Hessian ``Σ Tᵀ K T`` (3.21–3.24);
* :func:`schur_spd`: the Schur complement ``K_kk − K_kc K_cc⁻¹ K_ck`` (3.26) by elimination
  without pivoting with the reference's singularity test (:func:`model.assembly._solve_spd`).

Idle freedoms here are found by elimination with symmetric pivoting on the β block (the largest
remaining diagonal first): a freedom is idle when its pivot falls below ``IDLE_TOL`` of the
block's largest diagonal, where the reference takes the eigenvalues of the block against its
largest; on a positive semidefinite block the two agree except for eigenvalues within a few
orders of magnitude of the threshold (1e-10 of the largest), which no member of a real robot has.

Shapes: B items (designs × poses flattened), n coordinates.
"""

from __future__ import annotations

import numpy as np

from ._jit import jit

__all__ = ["add_member", "schur_spd"]


@jit
def add_member(h, k, s_i, s_j, t_i, idx_i, t_j, idx_j, idle_tol, idle_out):
    """Add one articulated member to the Hessians h (B, n, n).

    k (B, 12, 12) the member's stiffness in F0, each end's SAD referred to its plate point;
    s_i (B, 6, ni), s_j (B, 6, nj) the end joints' freedom screws at those points (ni, nj may
    be 0); t_i (B, 6, ci), t_j (B, 6, cj) the plates' SAD maps over the coordinates idx_i (ci,),
    idx_j (cj,) (cj = 0: end j grounded).  idle_out (B,) receives the idle freedoms' count."""
    nbat = h.shape[0]
    ni = s_i.shape[2]
    nj = s_j.shape[2]
    nb = ni + nj
    ci = idx_i.shape[0]
    cj = idx_j.shape[0]
    c = ci + cj
    m = 12 + nb
    a = np.zeros((m, m))  # [[Sᵀ K S, (K S)ᵀ], [K S, K]]
    sm = np.zeros((12, nb))
    tm = np.zeros((12, c))
    kt = np.empty((12, c))
    rem = np.empty(m, dtype=np.int64)
    gidx = np.empty(c, dtype=np.int64)
    for r in range(ci):
        gidx[r] = idx_i[r]
    for r in range(cj):
        gidx[ci + r] = idx_j[r]
    for b in range(nbat):
        for r in range(12):
            for q in range(12):
                a[nb + r, nb + q] = k[b, r, q]
        for t in range(6):
            for q in range(ni):
                sm[t, q] = s_i[b, t, q]
            for q in range(nj):
                sm[6 + t, ni + q] = s_j[b, t, q]
            for q in range(ci):
                tm[t, q] = t_i[b, t, q]
            for q in range(cj):
                tm[6 + t, ci + q] = t_j[b, t, q]
        for r in range(12):  # K S, S = diag(S_i, S_j)
            for q in range(nb):
                acc = 0.0
                t0 = 0 if q < ni else 6
                for t in range(t0, t0 + 6):
                    acc += a[nb + r, nb + t] * sm[t, q]
                a[nb + r, q] = acc
                a[q, nb + r] = acc
        for r in range(nb):  # Sᵀ K S
            t0 = 0 if r < ni else 6
            for q in range(nb):
                acc = 0.0
                for t in range(t0, t0 + 6):
                    acc += sm[t, r] * a[nb + t, q]
                a[r, q] = acc
        top = 0.0
        for r in range(nb):
            top = max(top, abs(a[r, r]))
        scale = top if top > 0 else 1.0
        nrem = m
        for r in range(m):
            rem[r] = r
        live = 0
        nbrem = nb  # the remaining β are rem[:nbrem]
        while nbrem > 0:  # symmetric pivoting: the largest remaining diagonal first
            pp = 0
            best = a[rem[0], rem[0]]
            for r in range(1, nbrem):
                if a[rem[r], rem[r]] > best:
                    pp = r
                    best = a[rem[r], rem[r]]
            if not best > idle_tol * scale:
                break
            p = rem[pp]
            for r in range(pp, nrem - 1):
                rem[r] = rem[r + 1]
            nrem -= 1
            nbrem -= 1
            live += 1
            inv = 1.0 / best
            for ir in range(nrem):
                r = rem[ir]
                f = a[r, p] * inv
                if f != 0.0:
                    for iq in range(nrem):
                        q = rem[iq]
                        a[r, q] -= f * a[p, q]
        idle_out[b] = nb - live
        # the articulated 12×12 is a[nb:, nb:]; congruence with T = diag(T_i, T_j)
        for r in range(12):
            for q in range(c):
                acc = 0.0
                t0 = 0 if q < ci else 6
                for t in range(t0, t0 + 6):
                    acc += a[nb + r, nb + t] * tm[t, q]
                kt[r, q] = acc
        for r in range(c):
            t0 = 0 if r < ci else 6
            gr = gidx[r]
            for q in range(r, c):
                acc = 0.0
                for t in range(t0, t0 + 6):
                    acc += tm[t, r] * kt[t, q]
                h[b, gr, gidx[q]] += acc
                if q != r:
                    h[b, gidx[q], gr] += acc

@jit
def schur_spd(h, keep, cond, out, bad):
    """out (B, k, k) = the Schur complement of h (B, n, n) on the kept coordinates `keep`,
    `cond` condensed; bad (B,) where a pivot of K_cc was not above 1e-13 of its largest
    diagonal (a mechanism: out is NaN there)."""
    nbat = h.shape[0]
    nc = cond.shape[0]
    nk = keep.shape[0]
    a = np.empty((nc, nc))
    x = np.empty((nc, nk))
    for b in range(nbat):
        for r in range(nc):
            for c in range(nc):
                a[r, c] = h[b, cond[r], cond[c]]
            for c in range(nk):
                x[r, c] = h[b, cond[r], keep[c]]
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
            for r in range(p + 1, nc):
                f = a[r, p] / piv
                for c in range(p + 1, nc):
                    a[r, c] -= f * a[p, c]
                for c in range(nk):
                    x[r, c] -= f * x[p, c]
        for p in range(nc - 1, -1, -1):
            for c in range(nk):
                acc = x[p, c]
                for j in range(p + 1, nc):
                    acc -= a[p, j] * x[j, c]
                x[p, c] = acc / a[p, p]
        bad[b] = singular
        for r in range(nk):
            for c in range(nk):
                acc = h[b, keep[r], keep[c]]
                for j in range(nc):
                    acc -= h[b, cond[j], keep[r]] * x[j, c]
                out[b, r, c] = acc
        for r in range(nk):
            for c in range(r + 1, nk):
                v = 0.5 * (out[b, r, c] + out[b, c, r])
                out[b, r, c] = v
                out[b, c, r] = v
        if singular:
            out[b] = np.nan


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
