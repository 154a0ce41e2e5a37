"""The condensation engine's hot loops, compiled (MODEL.md §2, thesis (3.17)–(3.26)), each the
same algorithm as its NumPy reference in :mod:`model.structure` and :mod:`model.assembly`:

* :func:`add_member`: a member's 12×12 articulated (its end joints' freedoms β condensed within
  it, idle ones left out: :func:`model.structure.articulate`), referred to the coordinates by the
  end plates' maps ``u_plate = T x`` (3.17) and added to the Hessian ``Σ Tᵀ K T`` (3.21–3.24);
  each map is ``T = W(r) M``: the body's map M at its reference point (the identity for a free
  body) and the SAD transfer W to the plate, applied by cross products;
* :func:`add_beam`: the same for an Euler–Bernoulli member given by its geometry (end points,
  section axis, EA, GJ, EI), its 12×12 in F0 (3.12)–(3.14) written by blocks into the kernel's
  work array (never stored per item); a member with balls at both ends (a two-force member: a
  Delta's bar) takes its articulated closed form, the axial spring EA/L, instead of the elimination;
* :func:`articulated`, :func:`articulated_beam`: the articulated 12×12s alone (what a member carries of
  its end plates' displacements: the stresses);
* :func:`lock_freedoms`: the locked freedoms decoupled with a unit diagonal
  (:meth:`model.assembly.Assembly.apply_locks`);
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

import numba
import numpy as np

from ._jit import jit

#: helpers compiled into their callers (NumPy arrays passed to a separate function cost their
#: reference counting per call, per item)
_inline = numba.njit(inline="always")

__all__ = ["add_member", "add_beam", "articulated", "articulated_beam", "lock_freedoms", "schur_spd"]


@_inline
def _articulate_add(h, hb, kk, ks, bb, kt, ot, gidx, s_i, s_j, m_i, r_i, m_j, r_j, ni, nj, ci, cj, eye_i, eye_j,
                    idle_tol, idle_out, b):
    """:func:`add_member`'s work on item b of the inputs (h's item hb), its member's 12×12 in
    kk (12, 12) (overwritten); ks, bb, kt, ot, gidx its scratch and the coordinates' indices."""
    _articulate(kk, ks, bb, s_i, s_j, ni, nj, idle_tol, idle_out, b)
    _refer_add(h, hb, kk, kt, ot, gidx, m_i, r_i, m_j, r_j, ci, cj, eye_i, eye_j, b)


@_inline
def _articulate(kk, ks, bb, s_i, s_j, ni, nj, idle_tol, idle_out, b):
    """kk (12, 12) ← the member's 12×12 with item b's end freedoms s_i, s_j condensed within it
    (idle ones left out; their count into idle_out[b]), symmetric; ks, bb scratch."""
    nb = ni + nj
    live = 0
    if nb:
        # (K S)ᵀ, S = diag(S_i, S_j); the sums' index outermost, so that the twelve
        # independent sums proceed together (the order of each sum as a dot product's)
        # (a term whose screw component is zero adds exactly zero and is skipped: a ball's or a
        # hinge's screws are mostly zeros; the first term is always taken, so a NaN still spreads)
        for q in range(ni):
            for r in range(12):
                ks[q, r] = s_i[b, 0, q] * kk[0, r]
            for t in range(1, 6):
                x = s_i[b, t, q]
                if x != 0.0:
                    for r in range(12):
                        ks[q, r] += x * kk[t, r]
        for q in range(nj):
            for r in range(12):
                ks[ni + q, r] = s_j[b, 0, q] * kk[6, r]
            for t in range(1, 6):
                x = s_j[b, t, q]
                if x != 0.0:
                    for r in range(12):
                        ks[ni + q, r] += x * kk[6 + t, r]
        for q in range(ni):  # Sᵀ K S
            for r in range(nb):
                bb[r, q] = ks[r, 0] * s_i[b, 0, q]
            for t in range(1, 6):
                x = s_i[b, t, q]
                if x != 0.0:
                    for r in range(nb):
                        bb[r, q] += ks[r, t] * x
        for q in range(nj):
            for r in range(nb):
                bb[r, ni + q] = ks[r, 6] * s_j[b, 0, q]
            for t in range(1, 6):
                x = s_j[b, t, q]
                if x != 0.0:
                    for r in range(nb):
                        bb[r, ni + q] += ks[r, 6 + t] * x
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


@_inline
def _refer_add(h, hb, kk, kt, ot, gidx, m_i, r_i, m_j, r_j, ci, cj, eye_i, eye_j, b):
    """The articulated 12×12 kk (destroyed) referred to the coordinates (``Tᵀ K T``, T_e = W(r_e) M_e)
    and added to h's item hb; kt, ot scratch, gidx the coordinates' indices."""
    c = ci + cj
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
    if (eye_i or ci == 0) and (eye_j or cj == 0):  # both maps the identity: K̃ itself
        for r in range(c):
            gr = gidx[r]
            lr = r if r < ci else 6 + r - ci
            for q in range(r, c):
                v = kk[lr, q if q < ci else 6 + q - ci]
                h[hb, gr, gidx[q]] += v
                if q != r:
                    h[hb, gidx[q], gr] += v
        return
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
            h[hb, gr, gidx[q]] += v
            if q != r:
                h[hb, gidx[q], gr] += v


@jit
def add_member(h, lo, k, s_i, s_j, m_i, r_i, idx_i, m_j, r_j, idx_j, idle_tol, idle_out):
    """Add one articulated member to the Hessians h (B, n, n): Tᵀ K_art T (3.21–3.24), h's
    item b from the inputs' item lo + b (a chunk of the items: inputs (N, …) with N ≥ lo + B;
    idle_out (N,)).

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
    for hb in range(nbat):
        b = lo + hb
        for r in range(12):
            for q in range(12):
                kk[r, q] = k[b, r, q]
        _articulate_add(h, hb, kk, ks, bb, kt, ot, gidx, s_i, s_j, m_i, r_i, m_j, r_j, ni, nj, ci, cj, eye_i, eye_j,
                        idle_tol, idle_out, b)


@_inline
def _beam_into(kk, a0, a1, a2, b0, b1, b2, n0, n1, n2, ea, gj, ei_y, ei_z):
    """The Euler–Bernoulli member a → b (thesis (3.12)–(3.14)) in F0 into kk (12, 12), the matrix
    of :func:`model.springs.beam_stiffness`: x along the member, z the hint n made ⟂ to x (a
    fixed fallback where n ∥ x, as :func:`model.structure.beam_axes`), y = z × x.  Written by
    blocks of 3×3, ``K0 = D K Dᵀ`` (D = diag(R, R, R, R), R = [x y z]) with each local block
    a diagonal ``diag(a, b, c) → a xxᵀ + b yyᵀ + c zzᵀ`` or the bending coupling
    ``z6 e_z e_yᵀ − y6 e_y e_zᵀ → G = z6 z yᵀ − y6 y zᵀ``.  m, N, N·m²; [θi; δi; θj; δj]."""
    d0, d1, d2 = b0 - a0, b1 - a1, b2 - a2
    L = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    x0, x1, x2 = d0 / L, d1 / L, d2 / L
    h = n0 * x0 + n1 * x1 + n2 * x2
    z0, z1, z2 = n0 - h * x0, n1 - h * x1, n2 - h * x2
    zn = np.sqrt(z0 * z0 + z1 * z1 + z2 * z2)
    if not zn > 1e-9:
        z0, z1, z2 = x1 * 0.866 - x2 * -0.4, x2 * 0.3 - x0 * 0.866, x0 * -0.4 - x1 * 0.3
    zn = np.sqrt(z0 * z0 + z1 * z1 + z2 * z2)
    z0, z1, z2 = z0 / zn, z1 / zn, z2 / zn
    y0, y1, y2 = z1 * x2 - z2 * x1, z2 * x0 - z0 * x2, z0 * x1 - z1 * x0
    ax = ea / L
    to = gj / L
    zz12, zz6, zz4, zz2 = 12 * ei_z / L**3, 6 * ei_z / L**2, 4 * ei_z / L, 2 * ei_z / L
    y12, y6, y4, y2_ = 12 * ei_y / L**3, 6 * ei_y / L**2, 4 * ei_y / L, 2 * ei_y / L
    xv = (x0, x1, x2)
    yv = (y0, y1, y2)
    zv = (z0, z1, z2)
    for i in range(3):
        for j in range(i, 3):
            xx = xv[i] * xv[j]
            yy = yv[i] * yv[j]
            zz = zv[i] * zv[j]
            a = to * xx + y4 * yy + zz4 * zz  # θθ, one end
            c = -to * xx + y2_ * yy + zz2 * zz  # θi θj
            d = ax * xx + zz12 * yy + y12 * zz  # δδ, one end (−d between the ends)
            for (r, q, v) in ((i, j, a), (6 + i, 6 + j, a), (i, 6 + j, c), (6 + i, j, c), (3 + i, 3 + j, d),
                              (9 + i, 9 + j, d), (3 + i, 9 + j, -d), (9 + i, 3 + j, -d)):
                kk[r, q] = v
                kk[q, r] = v
        for j in range(3):
            g = zz6 * zv[i] * yv[j] - y6 * yv[i] * zv[j]  # G[i, j]: θ rows, δ columns
            for (r, q, v) in ((i, 3 + j, g), (i, 9 + j, -g), (6 + i, 3 + j, g), (6 + i, 9 + j, -g)):
                kk[r, q] = v
                kk[q, r] = v


@_inline
def _ball(s, b):
    """Whether item b's three freedom screws s (B, 6, 3) are a ball's: pure rotations about three
    orthonormal axes through the end point (δ rows exactly zero; θ columns orthonormal to 1e-12)."""
    for t in range(3, 6):
        for q in range(3):
            if s[b, t, q] != 0.0:
                return False
    for q in range(3):
        for r in range(q, 3):
            g = s[b, 0, q] * s[b, 0, r] + s[b, 1, q] * s[b, 1, r] + s[b, 2, q] * s[b, 2, r]
            if not abs(g - (1.0 if q == r else 0.0)) <= 1e-12:
                return False
    return True


@_inline
def _two_force(s_i, s_j, gj, ei_y, ei_z, b):
    """Whether item b is a two-force member for :func:`_two_force_into`: balls at both ends and the
    section's GJ, EI finite (a NaN there spreads through the elimination, as in the reference)."""
    return (np.isfinite(gj[b]) and np.isfinite(ei_y[b]) and np.isfinite(ei_z[b]) and _ball(s_i, b)
            and _ball(s_j, b))


@_inline
def _two_force_into(kk, a0, a1, a2, b0, b1, b2, ea, gj, ei_y, ei_z, idle_tol):
    """The Euler–Bernoulli member a → b with balls at both ends, articulated in closed form into kk
    (12, 12): its end rotations free, it stores energy by its elongation alone, the rank-one axial
    spring ``(EA/L) g gᵀ``, g = [0; −x; 0; x] (x = (b − a)/L; [θi; δi; θj; δj]).  Returns the idle
    count by the reference's rule (:func:`model.structure.articulate`) on the β block's eigenvalues,
    known in closed form for orthonormal ball axes: 0 (the common spin), 2GJ/L (the twist), 6EI/L
    and 2EI/L per bending plane; idle those not above idle_tol × the largest.  Where a bending
    mode is itself idle (EI below ~1e-10 GJ: no section of a validated material) the reference
    leaves that mode's coupling in the 12×12, of order 12EI/L³, which the closed form drops."""
    d0, d1, d2 = b0 - a0, b1 - a1, b2 - a2
    L = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    x0, x1, x2 = d0 / L, d1 / L, d2 / L
    kax = ea / L
    for r in range(12):
        for q in range(12):
            kk[r, q] = 0.0
    xv = (x0, x1, x2)
    for i in range(3):
        for j in range(3):
            v = kax * xv[i] * xv[j]
            kk[3 + i, 3 + j] = v
            kk[9 + i, 9 + j] = v
            kk[3 + i, 9 + j] = -v
            kk[9 + i, 3 + j] = -v
    lam = (2.0 * gj / L, 6.0 * ei_y / L, 2.0 * ei_y / L, 6.0 * ei_z / L, 2.0 * ei_z / L)
    top = 0.0
    for v in lam:
        top = max(top, abs(v))
    scale = top if top > 0 else 1.0
    live = 0
    for v in lam:
        if v > idle_tol * scale:
            live += 1
    return 6 - live


@jit
def add_beam(h, lo, pa, pb, hint, ea, gj, ei_y, ei_z, s_i, s_j, m_i, r_i, idx_i, m_j, r_j, idx_j, idle_tol,
             idle_out):
    """:func:`add_member` of an Euler–Bernoulli member built in the kernel (:func:`_beam_into`)
    from its end points pa, pb (B, 3) (m), its section's n hint (B, 3) and ea, gj, ei_y, ei_z
    (B,) (N, N·m²): the 12×12 never stored.  An item whose ends are both balls (:func:`_two_force`)
    takes the articulated closed form :func:`_two_force_into`.  The other arguments as
    :func:`add_member`'s."""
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
    ks = np.empty((max(nb, 1), 12))
    bb = np.empty((max(nb, 1), max(nb, 1)))
    kt = np.empty((12, max(c, 1)))
    ot = np.empty((max(c, 1), max(c, 1)))
    balls = ni == 3 and nj == 3
    for hb in range(nbat):
        b = lo + hb
        if balls and _two_force(s_i, s_j, gj, ei_y, ei_z, b):  # a two-force member: its closed form
            idle_out[b] = _two_force_into(kk, pa[b, 0], pa[b, 1], pa[b, 2], pb[b, 0], pb[b, 1], pb[b, 2],
                                          ea[b], gj[b], ei_y[b], ei_z[b], idle_tol)
            _refer_add(h, hb, kk, kt, ot, gidx, m_i, r_i, m_j, r_j, ci, cj, eye_i, eye_j, b)
            continue
        _beam_into(kk, pa[b, 0], pa[b, 1], pa[b, 2], pb[b, 0], pb[b, 1], pb[b, 2],
                   hint[b, 0], hint[b, 1], hint[b, 2], ea[b], gj[b], ei_y[b], ei_z[b])
        _articulate_add(h, hb, kk, ks, bb, kt, ot, gidx, s_i, s_j, m_i, r_i, m_j, r_j, ni, nj, ci, cj, eye_i, eye_j,
                        idle_tol, idle_out, b)


@jit
def articulated(k, s_i, s_j, idle_tol, out, idle_out):
    """Members' 12×12s articulated as :func:`model.structure.articulate` (the end joints' freedoms
    condensed within each, idle ones left out), by :func:`add_member`'s elimination: k (B, 12, 12)
    in F0, s_i (B, 6, ni), s_j (B, 6, nj) the freedoms' screws at the end points; out (B, 12, 12)
    (N/m, N, N·m), idle_out (B,) the idle freedoms' count."""
    ni = s_i.shape[2]
    nj = s_j.shape[2]
    kk = np.empty((12, 12))
    ks = np.empty((max(ni + nj, 1), 12))
    bb = np.empty((max(ni + nj, 1), max(ni + nj, 1)))
    for b in range(k.shape[0]):
        for r in range(12):
            for q in range(12):
                kk[r, q] = k[b, r, q]
        _articulate(kk, ks, bb, s_i, s_j, ni, nj, idle_tol, idle_out, b)
        for r in range(12):
            for q in range(12):
                out[b, r, q] = kk[r, q]


@jit
def articulated_beam(pa, pb, hint, ea, gj, ei_y, ei_z, s_i, s_j, idle_tol, out, idle_out):
    """:func:`articulated` for Euler–Bernoulli members built in the kernel (:func:`_beam_into`) from
    their geometry, as :func:`add_beam`'s (B items): out (B, 12, 12), idle_out (B,)."""
    ni = s_i.shape[2]
    nj = s_j.shape[2]
    kk = np.empty((12, 12))
    ks = np.empty((max(ni + nj, 1), 12))
    bb = np.empty((max(ni + nj, 1), max(ni + nj, 1)))
    balls = ni == 3 and nj == 3
    for b in range(pa.shape[0]):
        if balls and _two_force(s_i, s_j, gj, ei_y, ei_z, b):  # a two-force member: its closed form
            idle_out[b] = _two_force_into(kk, pa[b, 0], pa[b, 1], pa[b, 2], pb[b, 0], pb[b, 1], pb[b, 2],
                                          ea[b], gj[b], ei_y[b], ei_z[b], idle_tol)
        else:
            _beam_into(kk, pa[b, 0], pa[b, 1], pa[b, 2], pb[b, 0], pb[b, 1], pb[b, 2],
                       hint[b, 0], hint[b, 1], hint[b, 2], ea[b], gj[b], ei_y[b], ei_z[b])
            _articulate(kk, ks, bb, s_i, s_j, ni, nj, idle_tol, idle_out, b)
        for r in range(12):
            for q in range(12):
                out[b, r, q] = kk[r, q]


@jit
def lock_freedoms(h, d, keep):
    """Locked freedoms decoupled with a unit diagonal in h (B, n, n), in place, as
    :meth:`model.assembly.Assembly.apply_locks`: coordinate d[j] (nl,) scaled by keep (B, nl)
    (1 passive, 0 locked) in its row and column, 1 − keep added to its diagonal."""
    n = h.shape[1]
    for b in range(h.shape[0]):
        for j in range(d.shape[0]):
            x = keep[b, j]
            if x == 1.0:
                continue
            c = d[j]
            for q in range(n):
                h[b, c, q] *= x
            for q in range(n):
                h[b, q, c] *= x
            h[b, c, c] += 1.0 - x


@jit
def schur_spd(h, keep, cond, out, bad):
    """out (B, k, k) = the Schur complement of h (B, n, n) on the kept coordinates `keep`,
    `cond` condensed (3.26); bad (B,) where a pivot of K_cc was not above 1e-13 of its largest
    diagonal (a mechanism: out is NaN there).  An item with a value that is not finite comes
    out NaN (not flagged bad).  Elimination without pivoting as the reference
    (:func:`model.assembly._solve_spd`), row operations skipped where the multiplier is zero (the
    Hessian's blocks of bodies that share no spring) and kept within each row's envelope (its
    last nonzero column, grown by the rows it is updated with: the terms left out are exact
    zeros), the sums' index outermost."""
    nbat = h.shape[0]
    nc = cond.shape[0]
    nk = keep.shape[0]
    a = np.empty((nc, nc))
    x = np.empty((nc, nk))
    piv_inv = np.empty(nc)
    hi = np.empty(nc, dtype=np.int64)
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
            hi[r] = r  # the row's last nonzero: its envelope, within which all fill-in stays
            for c in range(nc - 1, r, -1):
                if a[r, c] != 0.0:
                    hi[r] = c
                    break
        singular = nc > 0 and not scale > 0
        for p in range(nc):
            piv = a[p, p]
            if not piv > 1e-13 * scale:
                singular = True
                piv = 1.0
            a[p, p] = piv
            piv_inv[p] = piv
            end = hi[p] + 1  # the terms beyond row p's envelope are exact zeros
            for r in range(p + 1, nc):
                v = a[r, p]
                if v == 0.0:
                    continue
                f = v / piv
                if f != 0.0:
                    for c in range(p + 1, end):
                        a[r, c] -= f * a[p, c]
                    for c in range(nk):
                        x[r, c] -= f * x[p, c]
                    hi[r] = max(hi[r], hi[p])
        if singular:
            bad[b] = True
            out[b] = np.nan
            continue
        for p in range(nc - 1, -1, -1):
            for c in range(nk):
                acc[c] = x[p, c]
            for j in range(p + 1, hi[p] + 1):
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
