"""Compiled natural frequencies: the lowest eigenvalues of the elastodynamic pencil ``K v = ω² M v``
(thesis (4.12), (4.49)–(4.52)), design-pose by design-pose, the same algorithms as the NumPy
references (:func:`model.inertia.squared_frequencies`, :func:`model.inertia.generalized_eigh`),
which the tests compare them with (1e-9 relative):

* the pencil reduced to a standard symmetric problem by a Cholesky factor: ``M = L Lᵀ``,
  ``A = L⁻¹ K L⁻ᵀ`` (M positive definite: the SMG), or the reciprocal pencil ``K = L Lᵀ``,
  ``A = L⁻¹ M L⁻ᵀ``, ``μ = 1/ω²`` (M positive semidefinite: a point mass's massless rotations at
  +inf where ``μ ≤ 1e-12 max|μ|``); the Delta takes the first where M is positive definite and the
  reduced spectrum's Gershgorin bound is within `DIRECT_SPREAD` × the least ω² (so that the least is
  known to ~1e-11: M is block-diagonal, its factor and the reduction cheap), else the second;
* A tridiagonalised by Householder reflections, four design-poses' at once (:func:`_lowest_four`:
  :mod:`model.kernels.lanes`, one matrix per lane of a ``<4 x double>``, each lane's arithmetic that
  of the one-matrix :func:`_householder`, bit for bit); fewer than half its eigenvalues wanted: the lowest
  (direct pencil) by Sturm counts and Laguerre's iteration at many shifts per pass
  (:func:`model.kernels.sturm.sturm_lowest`, each value certified within 1e-10 by counts on both
  sides of it); else, or should that not certify them, by dqds (:func:`_dqds_lowest`), accepted
  when Sturm counts show them to be the lowest and, in a cluster (neighbours within `CLUSTER`), each
  within `VERIFY_TOL` of an eigenvalue of its index; else (or should that fail) all by the implicit
  QL iteration with Wilkinson shifts, sorted: ω² ascending, the lowest `nlow` kept;
* the Delta's K and M assembled here too (:func:`delta_modal_batch`): closed-form inverse
  kinematics (DELTA.md §2), per limb the upper arm's Euler–Bernoulli elbow block (3.12)–(3.14) in
  F0, each bar an axial spring EA/L_b between the elbow and the platform, a compliant actuator's
  shaft angle condensed statically (it carries no inertia); the elbows' and the platform's rigid
  inertias ``Wᵀ diag(I_c, m 1) W`` and with `lumped` half of each member's mass as a point mass at
  each moving end.  Coordinates: the SADs [θ; δ] of elbow 1..3 (at E_k) and the platform (at P).

The inverse kinematics, the beams and the Π-joints are :mod:`model.kernels.delta`'s and
:mod:`model.kernels.smg`'s (the kernels' cache is keyed on every kernel file, so no copy goes stale).
Status codes: 0 ok, 1 out of reach, 2 singular
stiffness (K not finite or not positive definite; M not positive definite in the SMG's pencil).
Units SI, rotations first.
"""

from __future__ import annotations

import numpy as np

from ._jit import jit
from .delta import _beam_local, _rot_block, arm_frame, bar_screws, shaft_coupling
from .delta import _ik as _delta_ik
from .lanes import LANES4, householder4
from .smg import _pi_joint_limb, members_identical, posture_item
from .sturm import sort_ascending, sturm_lowest

__all__ = ["pencil_lowest_batch", "delta_modal_batch", "smg_modal_batch", "DMASS_FIELDS", "MASSLESS_TOL"]

#: per-design inertia row of :func:`delta_modal_batch`: kg, m (elbow frame (u_k, t_k, e_z) from E_k;
#: the platform's in F0 from its centre), kg·m² (principal, in those axes), the members' masses (kg)
DMASS_FIELDS = ("elbow_mass", "elbow_com_x", "elbow_com_y", "elbow_com_z", "elbow_ixx", "elbow_iyy", "elbow_izz",
                "platform_mass", "platform_com_x", "platform_com_y", "platform_com_z", "platform_ixx",
                "platform_iyy", "platform_izz", "arm_mass", "bar_mass")
MASSLESS_TOL = 1e-12  # = the threshold of model.inertia.squared_frequencies
#: the Delta's direct pencil is used while the reduced spectrum's bound is within this × the least ω²
DIRECT_SPREAD = 1e5
#: eigenvalues found by dqds within this relative distance of a neighbour are checked by Sturm counts
#: to lie within VERIFY_TOL (relative) of an eigenvalue of their index, else the QL iteration is used
CLUSTER = 1e-5
VERIFY_TOL = 1e-10
#: up to this many lowest eigenvalues (of a tridiagonal of 12 or more) by :func:`model.kernels.sturm.sturm_lowest`
STURM_MAX = 8
_TWO_PI = 2.0 * np.pi
_EPS = 2.220446049250313e-16
_U = np.uint64  # an index that numba knows to be non-negative (no wraparound branch)


@jit
def _cholesky(a, n, low, nz):
    """low (n, n) with ``a = L Lᵀ`` (its strict upper triangle zero) and nz (n + 1, n) int64 L's
    sparsity: row i's nonzero columns j < i ascending in ``nz[i, :nz[n, i]]``; False unless a is
    positive definite (and finite).  Row by row (``l_ij = (a_ij − Σ_k l_ik l_jk) / l_jj``, k over row
    j's nonzeros), from row i's first nonzero column of a (L has no entry before it): the robots' M
    are nearly diagonal (95 % zeros for the Delta's, 87 % the SMG's), so their factors cost little more
    than their diagonals.  Only a's lower triangle is read; indices unsigned (as in :func:`_householder`)."""
    for i in range(n):
        ui = _U(i)
        f = i
        for j in range(i):
            if a[ui, _U(j)] != 0.0:
                f = j
                break
        for j in range(n):
            low[ui, _U(j)] = 0.0
        c = 0
        for j in range(f, i):
            uj = _U(j)
            s = a[ui, uj]
            for t in range(nz[n, uj]):
                kk = _U(nz[uj, _U(t)])
                s -= low[ui, kk] * low[uj, kk]
            if s != 0.0:  # (NaN too: it reaches the diagonal)
                low[ui, uj] = s / low[uj, uj]
                nz[ui, _U(c)] = j
                c += 1
        s = a[ui, ui]
        for t in range(c):
            kk = _U(nz[ui, _U(t)])
            s -= low[ui, kk] * low[ui, kk]
        if not (s > 0.0 and s < np.inf):  # NaN, not positive, or an infinite entry
            return False
        low[ui, ui] = np.sqrt(s)
        nz[n, ui] = c
    return True


@jit
def _reduce(low, nz, b, n, y, inv, out):
    """The lower triangle of ``out = L⁻¹ B L⁻ᵀ`` (n, n) (what :func:`_householder` reads; the strict
    upper one is left as it was) for symmetric b, L and its sparsity nz from :func:`_cholesky`:
    ``Y = L⁻¹ B`` by rows (row i of B less l_ij × row j of Y over row i's nonzeros, over l_ii), then
    ``A Lᵀ = Y`` row by row, each row's entries left to right (``a_ic = (y_ic − Σ_j a_ij l_cj) / l_cc``,
    j over row c's nonzeros, all < c ≤ i: the lower triangle needs no entry above it).  y (n, n),
    inv (n,) scratch."""
    for i in range(n):
        ui = _U(i)
        r = 1.0 / low[ui, ui]
        inv[ui] = r
        if nz[n, ui] == 0:  # most rows of the robots' factors
            for c in range(n):
                y[ui, _U(c)] = b[ui, _U(c)] * r
            continue
        for c in range(n):
            y[ui, _U(c)] = b[ui, _U(c)]
        for t in range(nz[n, ui]):
            uj = _U(nz[ui, _U(t)])
            lij = low[ui, uj]
            for c in range(n):
                uc = _U(c)
                y[ui, uc] -= lij * y[uj, uc]
        for c in range(n):
            y[ui, _U(c)] *= r
    for i in range(n):
        ui = _U(i)
        for c in range(i + 1):
            uc = _U(c)
            s = y[ui, uc]
            for t in range(nz[n, uc]):
                uj = _U(nz[uc, _U(t)])
                s -= out[ui, uj] * low[uc, uj]
            out[ui, uc] = s * inv[uc]


@jit
def _householder(a, n, d, e, v, w):
    """The tridiagonal of symmetric a (n, n) (its lower triangle; destroyed) by Householder reflections
    (``A ← H A H``, H = 1 − τ v vᵀ, column by column, as LAPACK's dsytd2): diagonal d (n,),
    subdiagonal e[1:] (e[i] couples i − 1 and i); v, w (n,) scratch.  The indices are unsigned
    (`_U`): numba then emits no negative-index wraparound, whose branches in every access of loops
    that do not start at 0 cost a third of the time.  The product A22 v takes four rows at a time
    (four independent sums instead of one chain of dependent additions; each sum, and each entry of
    w, adds its terms in the same order as row by row), and the next column's norm is summed while
    the update writes it: the arithmetic is that of the plain loops, term for term."""
    xnext = -1.0
    for k in range(n - 2):
        uk = _U(k)
        k1 = uk + _U(1)
        alpha = a[k1, uk]
        if xnext >= 0.0:  # summed by the previous step's update, in the same order
            xn = xnext
        else:
            xn = 0.0
            for i in range(k + 2, n):
                ui = _U(i)
                xn += a[ui, uk] * a[ui, uk]
        xnext = -1.0
        d[uk] = a[uk, uk]
        if xn == 0.0:
            e[k1] = alpha
            continue
        beta = np.sqrt(alpha * alpha + xn)
        if alpha >= 0.0:
            beta = -beta
        tau = (beta - alpha) / beta
        scal = 1.0 / (alpha - beta)
        e[k1] = beta
        v[k1] = 1.0
        for i in range(k + 2, n):
            ui = _U(i)
            v[ui] = a[ui, uk] * scal
        for i in range(k + 1, n):
            w[_U(i)] = 0.0
        # p = A22 v from the lower triangle: row i's part and its transpose, four rows at a time
        # (four independent sums; w's terms in the same order as row by row)
        i = k + 1
        while i + 3 < n:
            u0 = _U(i)
            u1, u2, u3 = u0 + _U(1), u0 + _U(2), u0 + _U(3)
            v0, v1, v2, v3 = v[u0], v[u1], v[u2], v[u3]
            c0 = a[u0, u0] * v0
            c1 = a[u1, u1] * v1
            c2 = a[u2, u2] * v2
            c3 = a[u3, u3] * v3
            for j in range(k + 1, i):
                uj = _U(j)
                vj = v[uj]
                x0, x1, x2, x3 = a[u0, uj], a[u1, uj], a[u2, uj], a[u3, uj]
                c0 += x0 * vj
                c1 += x1 * vj
                c2 += x2 * vj
                c3 += x3 * vj
                w[uj] = (((w[uj] + x0 * v0) + x1 * v1) + x2 * v2) + x3 * v3
            w[u0] += c0
            x = a[u1, u0]
            c1 += x * v0
            w[u0] += x * v1
            w[u1] += c1
            x, y = a[u2, u0], a[u2, u1]
            c2 += x * v0
            w[u0] += x * v2
            c2 += y * v1
            w[u1] += y * v2
            w[u2] += c2
            x, y, z = a[u3, u0], a[u3, u1], a[u3, u2]
            c3 += x * v0
            w[u0] += x * v3
            c3 += y * v1
            w[u1] += y * v3
            c3 += z * v2
            w[u2] += z * v3
            w[u3] += c3
            i += 4
        while i < n:
            ui = _U(i)
            vi = v[ui]
            acc = a[ui, ui] * vi
            for j in range(k + 1, i):
                uj = _U(j)
                aij = a[ui, uj]
                acc += aij * v[uj]
                w[uj] += aij * vi
            w[ui] += acc
            i += 1
        pv = 0.0
        for i in range(k + 1, n):
            ui = _U(i)
            w[ui] *= tau
            pv += w[ui] * v[ui]
        half = 0.5 * tau * pv
        for i in range(k + 1, n):  # w = p − (τ/2)(pᵀv) v
            ui = _U(i)
            w[ui] -= half * v[ui]
        xs = 0.0  # the next column's norm below its subdiagonal, summed as the update writes it
        v1, w1 = v[k1], w[k1]
        for i in range(k + 1, n):  # A22 −= v wᵀ + w vᵀ (its lower triangle)
            ui = _U(i)
            vi, wi = v[ui], w[ui]
            x = a[ui, k1] - (vi * w1 + wi * v1)
            a[ui, k1] = x
            if i >= k + 3:
                xs += x * x
            for j in range(k + 2, i + 1):
                uj = _U(j)
                a[ui, uj] -= vi * w[uj] + wi * v[uj]
        xnext = xs
    if n >= 2:
        d[n - 2] = a[n - 2, n - 2]
        e[n - 1] = a[n - 1, n - 2]
    d[n - 1] = a[n - 1, n - 1]
    e[0] = 0.0


@jit
def _ql(d, e, n):
    """Eigenvalues of the tridiagonal (d (n,) diagonal, e[1:] subdiagonal) into d, by the implicit QL
    iteration with Wilkinson shifts; False if it does not converge."""
    for i in range(1, n):
        e[i - 1] = e[i]
    e[n - 1] = 0.0
    for ll in range(n):
        it = 0
        while True:
            m = ll
            while m < n - 1:
                dd = abs(d[m]) + abs(d[m + 1])
                if abs(e[m]) <= _EPS * dd:
                    break
                m += 1
            if m == ll:
                break
            it += 1
            if it > 60:
                return False
            g = (d[ll + 1] - d[ll]) / (2.0 * e[ll])
            r = np.sqrt(g * g + 1.0)
            g = d[m] - d[ll] + e[ll] / (g + (r if g >= 0.0 else -r))
            s = 1.0
            c = 1.0
            p = 0.0
            early = False
            for i in range(m - 1, ll - 1, -1):
                f = s * e[i]
                b = c * e[i]
                r = np.sqrt(f * f + g * g)
                e[i + 1] = r
                if r == 0.0:
                    d[i + 1] -= p
                    e[m] = 0.0
                    early = True
                    break
                s = f / r
                c = g / r
                g = d[i + 1] - p
                r = (d[i] - g) * s + 2.0 * c * b
                p = s * r
                d[i + 1] = g + p
                g = c * r - b
            if early:
                continue
            d[ll] -= p
            e[ll] = g
            e[m] = 0.0
    return True


@jit
def _sturm_below2(d, e, n, x, y):
    """How many eigenvalues of the tridiagonal (d, e[1:]) are below x and below y (Sylvester's inertia
    of the LDLᵀ pivots of T − x and of T − y): the two recurrences in one pass (independent chains)."""
    cx = 0
    cy = 0
    qx = d[0] - x
    qy = d[0] - y
    if qx < 0.0:
        cx += 1
    if qy < 0.0:
        cy += 1
    for i in range(1, n):
        if qx == 0.0:
            qx = _EPS * (abs(d[i - 1]) + abs(e[i]) + abs(x)) + 1e-300
        if qy == 0.0:
            qy = _EPS * (abs(d[i - 1]) + abs(e[i]) + abs(y)) + 1e-300
        e2 = e[i] * e[i]
        qx = d[i] - x - e2 / qx
        qy = d[i] - y - e2 / qy
        if qx < 0.0:
            cx += 1
        if qy < 0.0:
            cy += 1
    return cx, cy


@jit(fastmath={"contract"})
def _dqds_lowest(d, e, n, k, out, q, ee, qh, eh, got):
    """The k lowest eigenvalues, ascending, into out (k,) of the tridiagonal (d (n,), e[1:]) by the
    differential qd algorithm with shifts (dqds) on the LDLᵀ of T − σ: each transform must keep its
    pivots positive (Sylvester: the shift is below the spectrum, else it is retried smaller), the
    shifts are Laguerre's lower bounds of the least eigenvalue, the bottom deflates when its coupling
    falls below rounding.  A nearly split tridiagonal may deflate other eigenvalues first: they are
    collected (got (n,)) until a Sturm count shows that the k lowest of them are the k lowest of T.
    False (the caller falls back to QL) when anything fails.  q, ee, qh, eh (n,) scratch."""
    if n == 1:
        out[0] = d[0]
        return True
    sigma = 0.0
    for attempt in range(2):
        ok = True
        qv = d[0] - sigma
        for i in range(n - 1):
            if not qv > 0.0:
                ok = False
                break
            q[i] = qv
            ee[i] = e[i + 1] * e[i + 1] / qv
            qv = d[i + 1] - sigma - ee[i]
        if ok and qv > 0.0:
            q[n - 1] = qv
            break
        gl = d[0]
        gu = d[0]
        for i in range(n):  # Gershgorin bounds
            r = (abs(e[i]) if i > 0 else 0.0) + (abs(e[i + 1]) if i < n - 1 else 0.0)
            gl = min(gl, d[i] - r)
            gu = max(gu, d[i] + r)
        sigma = gl - 1e-8 * (abs(gl) + abs(gu)) - 1e-300
        if attempt == 1:
            return False
    m = n
    found = 0
    # Laguerre's sums G, H of the current m pivots (`have`) and of their leading m − 1 (`have_prev`,
    # what remains when the bottom deflates), accumulated inside each transform
    have = False
    have_prev = False
    gsum = hsum = gprev = hprev = 0.0
    for _it in range(40 * n):
        if found >= k and _lowest_verified(d, e, n, k, got, found, out):
            return True
        if m == 0:
            return False
        if m == 1:
            got[found] = sigma + q[0]
            found += 1
            m = 0
            continue
        if ee[m - 2] <= _EPS * (abs(sigma) + q[m - 1]) * 0.5:
            got[found] = sigma + q[m - 1]
            found += 1
            m -= 1
            have, gsum, hsum = have_prev, gprev, hprev
            have_prev = False
            continue
        if not have:
            gsum, hsum = _laguerre_sums(q, ee, m)
        # Laguerre's step from 0 for det(T − x), a lower bound of the least eigenvalue (cubic)
        disc = (m - 1) * (m * hsum - gsum * gsum)
        tau = m / (gsum + np.sqrt(disc if disc > 0.0 else 0.0))
        if not tau > 0.0:
            tau = 0.0
        if tau < 1e-8 * sigma:  # converged: the bound is then within rounding of the eigenvalue, and
            tau *= 0.999  # would fail about half the time (a wasted transform) at full length
        done = False
        for retry in range(4):
            # the dqds transform to the pivots of T − τ, and the new pivots' Laguerre sums on the way
            # (the recursion of :func:`_laguerre_sums`, one reciprocal per pivot serving both)
            dd = q[0] - tau
            good = True
            inv = 0.0
            d1 = -1.0
            d2 = 0.0
            g = 0.0
            h = 0.0
            for i in range(m - 1):
                qq = dd + ee[i]
                if not qq > 0.0:
                    good = False
                    break
                rq = 1.0 / qq
                qh[i] = qq
                qn = q[i + 1]
                eh[i] = ee[i] * (qn * rq)
                dd = (dd * qn) * rq - tau  # dd · qn off the chain: add, divide, fused multiply-add
                if i > 0:
                    r = eh[i - 1] * inv
                    d2 = r * (d2 - 2.0 * d1 * d1 * inv)
                    d1 = -1.0 + r * d1
                inv = rq
                g -= d1 * inv
                h += d1 * d1 * inv * inv - d2 * inv
            if good and dd > 0.0:
                qh[m - 1] = dd
                gprev, hprev = g, h
                r = eh[m - 2] * inv
                d2 = r * (d2 - 2.0 * d1 * d1 * inv)
                d1 = -1.0 + r * d1
                inv = 1.0 / dd
                gsum = g - d1 * inv
                hsum = h + d1 * d1 * inv * inv - d2 * inv
                done = True
                break
            tau = (0.999 if retry == 0 else 0.25) * tau if retry < 2 else 0.0
        if not done:
            return False
        have = have_prev = True
        sigma += tau
        for i in range(m):
            q[i] = qh[i]
        for i in range(m - 1):
            ee[i] = eh[i]
    return False


@jit
def _laguerre_sums(q, ee, m):
    """G = tr T⁻¹ and H = tr T⁻² of the tridiagonal whose LDLᵀ pivots are q[:m] with ee[:m − 1]
    (the couplings e_i² / q_i): −Σ q_j'/q_j and Σ (q_j'/q_j)² − q_j''/q_j of the pivots q_j(x) of
    T − x at x = 0, by their recursions."""
    inv = 1.0 / q[0]
    d1 = -1.0
    d2 = 0.0
    gsum = -d1 * inv
    hsum = d1 * d1 * inv * inv
    for j in range(1, m):
        r = ee[j - 1] * inv
        d2 = r * (d2 - 2.0 * d1 * d1 * inv)
        d1 = -1.0 + r * d1
        inv = 1.0 / q[j]
        gsum -= d1 * inv
        hsum += d1 * d1 * inv * inv - d2 * inv
    return gsum, hsum


@jit
def _lowest_verified(d, e, n, k, got, found, out):
    """out (k,) = the k lowest of the `found` eigenvalues in got, ascending; whether T has exactly k
    eigenvalues up to the k-th of them (a Sturm count; a tie there: False) and, for each one within
    `CLUSTER` of a neighbour (where dqds's deflation can leave an error of the cluster's width), an
    eigenvalue of T of its index within `VERIFY_TOL` of it (two Sturm counts per group of values
    within `VERIFY_TOL` of each other, which then hold the group's indices) — the k-th's neighbour
    may be the (k+1)-th eigenvalue, not reported: a count at the k-th + `CLUSTER` shows it."""
    for i in range(k):
        out[i] = np.inf
    for j in range(found):  # insertion into the k lowest
        x = got[j]
        if x < out[k - 1]:
            i = k - 1
            while i > 0 and out[i - 1] > x:
                out[i] = out[i - 1]
                i -= 1
            out[i] = x
    top = out[k - 1]
    tol = 1e-10 * (abs(top) + abs(out[0])) + 1e-300
    upto, wide = _sturm_below2(d, e, n, top + tol, top + CLUSTER * abs(top) + 1e-300)
    if upto != k:
        return False
    i = 0
    while i < k:  # groups of values within VERIFY_TOL of each other, checked together
        j = i
        while j + 1 < k and out[j + 1] - out[j] <= VERIFY_TOL * abs(out[j + 1]):
            j += 1
        lo, hi = out[i], out[j]
        near = j > i or (i > 0 and lo - out[i - 1] <= CLUSTER * abs(lo)) or (
            j < k - 1 and out[j + 1] - hi <= CLUSTER * abs(hi)) or (j == k - 1 and wide > k)
        if near:
            below, upto = _sturm_below2(d, e, n, lo - VERIFY_TOL * abs(lo) - 1e-300, hi + VERIFY_TOL * abs(hi) + 1e-300)
            if below > i or upto < j + 1:
                return False
        i = j + 1
    return True


@jit
def _factored(k, m, n, reciprocal, low, y, inv, a, nz):
    """The reduced matrix of ``K v = ω² M v`` (k, m (n, n)) into a's lower triangle: ``L⁻¹ K L⁻ᵀ``
    with ``M = L Lᵀ``, or with `reciprocal` ``L⁻¹ M L⁻ᵀ`` with ``K = L Lᵀ``; False when the factored
    matrix is not positive definite.  low, y (n, n), inv (n,), nz (n + 1, n) int64 scratch."""
    if not _cholesky(k if reciprocal else m, n, low, nz):
        return False
    _reduce(low, nz, m if reciprocal else k, n, y, inv, a)
    return True


@jit
def _lowest(k, m, n, reciprocal, spread, nlow, low, y, a, d, e, v, w, lam, nz):
    """The lowest `nlow` ω² of ``K v = ω² M v`` (k, m (n, n)) into lam, ascending; False when the
    factored matrix (K with `reciprocal`, else M) is not positive definite, or as
    :func:`_tridiagonal_lowest`.  low, y, a (n, n), d, e, v, w (n,), nz (n + 1, n) int64 scratch:
    :func:`_factored`, :func:`_householder`, :func:`_tridiagonal_lowest`."""
    if not _factored(k, m, n, reciprocal, low, y, v, a, nz):
        return False
    _householder(a, n, d, e, v, w)
    return _tridiagonal_lowest(n, reciprocal, spread, nlow, low, y, a, d, e, v, w, lam)


@jit
def _tridiagonal_lowest(n, reciprocal, spread, nlow, low, y, a, d, e, v, w, lam):
    """The lowest `nlow` ω² into lam (ascending) from the tridiagonal (d (n,), e[1:]) of the reduced
    pencil (:func:`_factored`: of the direct pencil, eigenvalues ω²; with `reciprocal`, μ = 1/ω²);
    False when it is not finite (a non-finite entry of the reduced matrix's lower triangle, which is
    all that Householder reads, spreads to it), or (direct pencil,
    spread > 0) when its Gershgorin bound exceeds `spread` × the least ω²: the least is then
    determined only to rounding × that ratio (the reciprocal pencil is not).  low, y, a (n, n),
    v, w (n,) scratch (a's rows hold the dqds arrays).

    Fewer than half the eigenvalues and no coupling negligible: the lowest by
    :func:`model.kernels.sturm.sturm_lowest` (direct pencil, up to `STURM_MAX` of them, n ≥ 12; its
    scratch in low and y), else or should it not certify them by :func:`_dqds_lowest` (the
    reciprocal pencil's largest μ as the lowest of ``c 1 − T``, c the Gershgorin bound: μ near 0
    needs dqds's relative accuracy in c − μ), else (or should dqds fail) all by :func:`_ql` (a split
    tridiagonal: dqds deflates only at its bottom block)."""
    for i in range(n):
        if not (abs(d[i]) < np.inf and abs(e[i]) < np.inf):
            return False
    c = 0.0
    for i in range(n):
        r = (abs(e[i]) if i > 0 else 0.0) + (abs(e[i + 1]) if i < n - 1 else 0.0)
        c = max(c, d[i] + r)
    split = False  # a negligible coupling (QL's test): dqds's shifts would aim at a block it cannot deflate
    for i in range(1, n):
        if abs(e[i]) <= _EPS * (abs(d[i - 1]) + abs(d[i])):
            split = True
            break
    if 2 * nlow <= n and n >= 8 and not split:
        if reciprocal:
            for i in range(n):
                v[i] = c - d[i]
        else:
            for i in range(n):
                v[i] = d[i]
        found = False
        if n >= 12 and nlow <= STURM_MAX and not reciprocal:  # Sturm counts and Laguerre's steps
            found = sturm_lowest(v, e, n, nlow, w, y.reshape(n * n), low.reshape(n * n))
        if not found:
            er = a[5]
            for i in range(n):
                er[i] = e[i]
            if v[0] < v[n - 1]:  # the least at the bottom, where dqds deflates (as LAPACK's dlasq flips)
                for i in range(n // 2):
                    v[i], v[n - 1 - i] = v[n - 1 - i], v[i]
                for i in range(1, n):
                    er[i] = e[n - i]
            found = _dqds_lowest(v, er, n, nlow, w, a[0], a[1], a[2], a[3], a[4])
        if found:
            if reciprocal:
                top = c - w[0]
                for i in range(nlow):
                    mu = c - w[i]
                    lam[i] = 1.0 / mu if mu > MASSLESS_TOL * top else np.inf
            else:
                for i in range(nlow):
                    lam[i] = w[i]
                if spread > 0.0 and not c <= spread * lam[0]:
                    return False
            return True
    if not _ql(d, e, n):
        return False
    sort_ascending(d, n)
    if not reciprocal and spread > 0.0 and not c <= spread * d[0]:
        return False
    if reciprocal:  # μ descending: the lowest ω first; massless directions (μ ≈ 0) at +inf
        top = max(abs(d[0]), abs(d[n - 1]))
        for i in range(nlow):
            mu = d[n - 1 - i]
            lam[i] = 1.0 / mu if mu > MASSLESS_TOL * top else np.inf
    else:
        for i in range(nlow):
            lam[i] = d[i]
    return True


@jit
def _scratch(n, nlow):
    """The scratch of :func:`_lowest_four` for pencils of size n: the one-item arrays (low, y, a (n, n),
    d, e, v, w (n,), nz (n + 1, n) int64), the lanes' (a4 (n n 4,), d4, e4, v4, w4 (n 4,), t4, s4
    (4,), :mod:`model.kernels.lanes`), ready (4,) bool and lam4 (4, nlow)."""
    q = LANES4
    return (np.empty((n, n)), np.empty((n, n)), np.empty((n, n)), np.empty(n), np.empty(n), np.empty(n),
            np.empty(n), np.empty((n + 1, n), dtype=np.int64), np.zeros(n * n * q), np.empty(n * q),
            np.empty(n * q), np.empty(n * q), np.empty(n * q), np.empty(q), np.empty(q),
            np.zeros(q, dtype=np.bool_), np.empty((q, nlow)))


@jit
def _lowest_four(k, m, first, count, live, n, reciprocal, spread, fallback, ok, s):
    """:func:`_lowest` for the `count` ≤ 4 pencils k[first + i], m[first + i] (i < count) with live[i]
    (the others' ok False), their reductions tridiagonalised together
    (:func:`model.kernels.lanes.householder4`); the lowest ω² of item i into s's lam4[i], ok[i]
    whether found.  With `fallback`, an item whose pencil fails (its factor, or the spread test) is
    tried again alone with the reciprocal pencil (:func:`_lowest`, spread 0).  s: :func:`_scratch`."""
    low, y, a, d, e, v, w, nz, a4, d4, e4, v4, w4, t4, s4, ready, lam4 = s
    q = LANES4
    nlow = lam4.shape[1]
    some = False
    for i in range(q):
        ready[i] = False
        if i < count and live[i] and _factored(k[first + i], m[first + i], n, reciprocal, low, y, v, a, nz):
            ready[i] = True
            some = True
            for r in range(n):
                for c in range(r + 1):
                    a4[(r * n + c) * q + i] = a[r, c]
        else:  # an idle lane: the identity's reflectors (zero columns) keep it finite
            for r in range(n):
                for c in range(r + 1):
                    a4[(r * n + c) * q + i] = 0.0
    if some:
        householder4(a4, n, d4, e4, v4, w4, t4, s4)
    for i in range(count):
        ok[i] = False
        if not live[i]:
            continue
        if ready[i]:
            for r in range(n):
                d[r] = d4[r * q + i]
                e[r] = e4[r * q + i]
            ok[i] = _tridiagonal_lowest(n, reciprocal, spread, nlow, low, y, a, d, e, v, w, lam4[i])
        if not ok[i] and fallback:
            ok[i] = _lowest(k[first + i], m[first + i], n, True, 0.0, nlow, low, y, a, d, e, v, w, lam4[i], nz)


@jit
def pencil_lowest_batch(k, m, reciprocal, lam_out, code_out):
    """The lowest nlow ω² (rad²/s²) of ``K v = ω² M v`` per item: k, m (N, n, n) (K positive definite
    with `reciprocal`, else M); lam_out (N, nlow) ascending; code_out (N,) 0 ok, 2 not positive
    definite (lam NaN)."""
    n = k.shape[1]
    nlow = lam_out.shape[1]
    s = _scratch(n, nlow)
    lam4 = s[-1]
    live = np.ones(LANES4, dtype=np.bool_)
    ok = np.zeros(LANES4, dtype=np.bool_)
    for first in range(0, k.shape[0], LANES4):
        count = min(LANES4, k.shape[0] - first)
        _lowest_four(k, m, first, count, live, n, reciprocal, 0.0, False, ok, s)
        for i in range(count):
            code_out[first + i] = 0 if ok[i] else 2
            for j in range(nlow):
                lam_out[first + i, j] = lam4[i, j] if ok[i] else np.nan


@jit
def _add_inertia(mm, o, mass, c0, c1, c2, rot, i0, i1, i2):
    """mm[o:o+6, o:o+6] += ``Wᵀ diag(I_c, m 1) W`` (W the transfer to the COM at offset c from the
    reference point), I_c = R diag(i) Rᵀ with rot (3, 3) the principal axes as columns."""
    r = (c0, c1, c2)
    for i in range(3):
        for j in range(3):
            ic = rot[i, 0] * i0 * rot[j, 0] + rot[i, 1] * i1 * rot[j, 1] + rot[i, 2] * i2 * rot[j, 2]
            # I_c − m [r]² = I_c + m (|r|² 1 − r rᵀ)
            rr = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) if i == j else 0.0
            mm[o + i, o + j] += ic + mass * (rr - r[i] * r[j])
    # the coupling m [r] (rotation rows, translation columns) and its transpose
    cx = ((0.0, -c2, c1), (c2, 0.0, -c0), (-c1, c0, 0.0))
    for i in range(3):
        for j in range(3):
            v = mass * cx[i][j]
            mm[o + i, o + 3 + j] += v
            mm[o + 3 + j, o + i] += v
        mm[o + 3 + i, o + 3 + i] += mass


@jit
def _group_out(first, count, npose, codes, ok, failed, lam4, lam_out, code_out):
    """The results of the group of design-poses first … first + count − 1 (flat over nd × npose):
    lam4 (4, nlow) into lam_out (nd, npose, nlow) where the item's code (codes (4,)) is 0 and the
    pencil was solved (ok (4,)), else NaN; code_out (nd, npose) the code, `failed` where the pencil
    was not solved."""
    for i in range(count):
        d, ip = (first + i) // npose, (first + i) % npose
        code = codes[i]
        if code == 0 and not ok[i]:
            code = failed
        for j in range(lam4.shape[1]):
            lam_out[d, ip, j] = lam4[i, j] if code == 0 else np.nan
        code_out[d, ip] = code


@jit
def _delta_pencil(g, q, kl, p, u, t, lumped, kk, mm, rot, erot, eye, ge, gp, w7, cpl, th):
    """The Delta's K and M (kk, mm (24, 24)) at TCP position p (3,) for one design (g its
    `DGEO_FIELDS` row, q its `DMASS_FIELDS` row, kl (12, 12) its upper arm's local 12×12); returns
    0, 1 out of reach or 2 singular (a compliant shaft's pivot not positive).  rot, erot (3, 3),
    eye (3, 3) the identity, ge, gp, w7, cpl (6,), th (3,) scratch."""
    n = 24
    if not _delta_ik(g, p, u, th):
        return 1
    big_r, la, lb, half_w, r, h = g[0], g[1], g[2], 0.5 * g[3], g[4], g[5]
    k_theta = g[11]
    shaft = np.isfinite(k_theta)
    kb = g[10] / lb
    half_arm = 0.5 * q[14] if lumped else 0.0
    half_bar = 0.5 * q[15] if lumped else 0.0
    for i in range(n):
        for j in range(n):
            kk[i, j] = 0.0
            mm[i, j] = 0.0
    pcz = p[2] - h
    for k in range(3):
        o = 6 * k
        xa0, xa1, xa2, z0, z1, z2 = arm_frame(th[k], u[k], t[k], rot)
        for bi in range(2):  # the arm's elbow block in F0: R kl[E, E] Rᵀ
            for bj in range(2):
                _rot_block(rot, kl, 6 + 3 * bi, 6 + 3 * bj, kk, o + 3 * bi, o + 3 * bj)
        if shaft:  # the shaft's angle γ condensed: K_EE − c cᵀ / (sᵀ K_BB s + k_θ)
            piv = shaft_coupling(kl, rot, z0, z1, z2, w7, cpl) + k_theta
            if not piv > 0.0:
                return 2
            for i in range(6):
                for j in range(6):
                    kk[o + i, o + j] -= cpl[i] * cpl[j] / piv
        e0 = big_r * u[k, 0] + la * xa0
        e1 = big_r * u[k, 1] + la * xa1
        e2 = big_r * u[k, 2] + la * xa2
        c0, c1, c2 = p[0] + r * u[k, 0], p[1] + r * u[k, 1], pcz + r * u[k, 2]
        for sg in range(2):
            off = (1.0 if sg == 0 else -1.0) * half_w
            r0, r1, r2 = bar_screws(e0, e1, e2, c0, c1, c2, p, off, z0, z1, z2, ge, gp)
            o0, o1, o2 = off * z0, off * z1, off * z2
            for i in range(6):
                for j in range(6):
                    kk[o + i, o + j] += kb * ge[i] * ge[j]
                    kk[18 + i, o + j] -= kb * gp[i] * ge[j]
                    kk[o + j, 18 + i] -= kb * gp[i] * ge[j]
                    kk[18 + i, 18 + j] += kb * gp[i] * gp[j]
            if half_bar != 0.0:  # point masses at the bar's ends
                _add_inertia(mm, o, half_bar, o0, o1, o2, eye, 0.0, 0.0, 0.0)
                _add_inertia(mm, 18, half_bar, r0, r1, r2, eye, 0.0, 0.0, 0.0)
        for i in range(3):  # the elbow frame (u_k, t_k, e_z)
            erot[i, 0] = u[k, i]
            erot[i, 1] = z0 if i == 0 else (z1 if i == 1 else z2)
            erot[i, 2] = 1.0 if i == 2 else 0.0
        ec0 = erot[0, 0] * q[1] + erot[0, 1] * q[2] + erot[0, 2] * q[3]
        ec1 = erot[1, 0] * q[1] + erot[1, 1] * q[2] + erot[1, 2] * q[3]
        ec2 = erot[2, 0] * q[1] + erot[2, 1] * q[2] + erot[2, 2] * q[3]
        _add_inertia(mm, o, q[0], ec0, ec1, ec2, erot, q[4], q[5], q[6])
        if half_arm != 0.0:
            _add_inertia(mm, o, half_arm, 0.0, 0.0, 0.0, eye, 0.0, 0.0, 0.0)
    _add_inertia(mm, 18, q[7], q[8], q[9], q[10] - h, eye, q[11], q[12], q[13])
    return 0


@jit
def delta_modal_batch(dgeo, dmass, u, t, poses, lumped, lam_out, code_out, mdiag_out):
    """The lowest nlow ω² (rad²/s²) of the Delta's 24-coordinate pencil for nd designs × npose poses.

    dgeo (nd, 12) rows of :data:`model.kernels.delta.DGEO_FIELDS`; dmass (nd, 16) rows of
    `DMASS_FIELDS`; u, t (3, 3) the limbs' radial and motor axes (rows); poses (1 or nd, npose, 3)
    TCP positions (m); lumped: half of each member's mass at each moving end.  Writes lam_out
    (nd, npose, nlow) ascending (+inf: a massless direction; NaN unless ok), code_out (nd, npose)
    (module doc) and mdiag_out (nd, npose, 2) the largest |diagonal| of M's elbow blocks and of its
    platform block (the caller checks that both groups carry inertia).

    Four design-poses at a time (:func:`_lowest_four`): the direct pencil where M is positive
    definite and the spectrum's spread keeps the least ω² to ~1e-11 (`DIRECT_SPREAD`; M is
    block-diagonal: its factor and the reduction are cheap), else that item's reciprocal pencil.
    A non-finite entry of K or M where the solver reads them (the lower triangles; K and M are
    assembled symmetric, their pairs of entries by the same products) fails both (code 2)."""
    nd = dgeo.shape[0]
    npose = poses.shape[1]
    nlow = lam_out.shape[2]
    shared = poses.shape[0] == 1
    n = 24
    q4 = LANES4
    kl = np.empty((12, 12))
    rot = np.empty((3, 3))
    erot = np.empty((3, 3))
    eye = np.eye(3)
    kk = np.empty((q4, n, n))
    mm = np.empty((q4, n, n))
    ge = np.empty(6)
    gp = np.empty(6)
    w7 = np.empty(6)
    cpl = np.empty(6)
    th = np.empty(3)
    s = _scratch(n, nlow)
    lam4 = s[-1]
    live = np.zeros(q4, dtype=np.bool_)
    ok = np.zeros(q4, dtype=np.bool_)
    codes = np.zeros(q4, dtype=np.int64)
    kl_of = -1
    total = nd * npose
    for first in range(0, total, q4):
        count = min(q4, total - first)
        for i in range(count):
            d, ip = (first + i) // npose, (first + i) % npose
            g = dgeo[d]
            if kl_of != d:  # the upper arm in its frame: one per design
                _beam_local(g[1], g[6], g[7], g[9], g[8], kl)
                kl_of = d
            code = _delta_pencil(g, dmass[d], kl, poses[0 if shared else d, ip], u, t, lumped, kk[i], mm[i],
                                 rot, erot, eye, ge, gp, w7, cpl, th)
            top_e = 0.0
            top_p = 0.0
            if code == 0:
                for j in range(18):
                    top_e = max(top_e, abs(mm[i, j, j]))
                for j in range(18, 24):
                    top_p = max(top_p, abs(mm[i, j, j]))
            mdiag_out[d, ip, 0] = top_e
            mdiag_out[d, ip, 1] = top_p
            codes[i] = code
            live[i] = code == 0
        _lowest_four(kk, mm, 0, count, live, n, False, DIRECT_SPREAD, True, ok, s)
        _group_out(first, count, npose, codes, ok, 2, lam4, lam_out, code_out)


# ---- the SMG ----


@jit
def _rotate_z(k, n, c, s):
    """k (n, n), n = 6 or 12, in place: ``R k Rᵀ`` per 3-block with R = R_z (cos c, sin s): limb → F0."""
    for b in range(n // 3):
        i = 3 * b
        for j in range(n):
            v0, v1 = k[i, j], k[i + 1, j]
            k[i, j] = c * v0 - s * v1
            k[i + 1, j] = s * v0 + c * v1
    for b in range(n // 3):
        j = 3 * b
        for i in range(n):
            v0, v1 = k[i, j], k[i, j + 1]
            k[i, j] = c * v0 - s * v1
            k[i, j + 1] = s * v0 + c * v1


@jit
def _wrist_right(x, rows, c0, r, h, out):
    """out[:rows] (rows, 7) = x[:rows, c0:c0 + 6] G, G (6, 7) the map from [u_P; γ] (the platform's SAD
    at P and the limb's passive γ) to the wrist bracket's SAD at O_J3: ``[[1, 0, e_z], [−[r]×, 1, h]]``
    with r = O_J3 − P and h the γ screw's moment part (its 6×6 part the transfer W of
    :func:`model.kernels.smg._transfer_congruence`, one-sided here); a row u = [u_θ, u_δ] maps to
    [u_θ + r × u_δ, u_δ, u_θz + u_δ · h]."""
    rx, ry, rz = r[0], r[1], r[2]
    for i in range(rows):
        a0, a1, a2 = x[i, c0], x[i, c0 + 1], x[i, c0 + 2]
        b0, b1, b2 = x[i, c0 + 3], x[i, c0 + 4], x[i, c0 + 5]
        out[i, 0] = a0 + ry * b2 - rz * b1
        out[i, 1] = a1 + rz * b0 - rx * b2
        out[i, 2] = a2 + rx * b1 - ry * b0
        out[i, 3] = b0
        out[i, 4] = b1
        out[i, 5] = b2
        out[i, 6] = a2 + h[0] * b0 + h[1] * b1 + h[2] * b2


@jit
def _add_wrist_block(dst, src, r, h, o, x):
    """dst += Gᵀ src G on the coordinates (the platform's six at 14..19, the limb's γ at o + 6): src
    (6, 6) a block of the wrist bracket (WB) at O_J3, G as :func:`_wrist_right`'s; x (6, 7) scratch.
    Gᵀ maps a column [y_θ; y_δ] to [y_θ + r × y_δ; y_δ; y_θz + h · y_δ]."""
    _wrist_right(src, 6, 0, r, h, x)
    rx, ry, rz = r[0], r[1], r[2]
    for jj in range(7):
        cj = 14 + jj if jj < 6 else o + 6
        a0, a1, a2 = x[0, jj], x[1, jj], x[2, jj]
        b0, b1, b2 = x[3, jj], x[4, jj], x[5, jj]
        dst[14, cj] += a0 + ry * b2 - rz * b1
        dst[15, cj] += a1 + rz * b0 - rx * b2
        dst[16, cj] += a2 + rx * b1 - ry * b0
        dst[17, cj] += b0
        dst[18, cj] += b1
        dst[19, cj] += b2
        dst[o + 6, cj] += a2 + h[0] * b0 + h[1] * b1 + h[2] * b2


@jit
def _smg_pencil(g, q, kart_p, mem_p, kart_d, mem_d, lengths, half_p, half_d, d, dk, same_p, same_d, pose, kk, mm,
                work, kp, kd, mw, kb, gx, rv, hv, rot, th, shear):
    """The SMG's K and M (kk, mm (20, 20)) of design d (its rows of the arrays of
    :func:`smg_modal_batch`; dk its row of kart_p, kart_d; same_p, same_d whether its members are
    identical) at pose (4,); returns 0 or the posture's code (1 design, 2/3 unreachable, 4..7
    flattened).  work (12, 12), kp (6, 6), kd (12, 12), mw, kb (6, 6), gx (6, 7), rv, hv (3,),
    rot (3, 3), th (2, 4), shear (2, 2) scratch."""
    n = 20
    code = posture_item(g, pose, th, shear)  # 0, or 1 invalid, 2/3 unreachable, 4..7 flattened
    if code != 0:
        return code
    for i in range(n):
        for jj in range(n):
            kk[i, jj] = 0.0
            mm[i, jj] = 0.0
    l0, l1, a1, l2, l3 = g[0], g[1], g[2], g[3], g[4]
    px, py, pz = pose[0], pose[1], pose[2]
    for j in range(2):
        o = 7 * j
        t1, t2, t3 = th[j, 0], th[j, 1], th[j, 2]
        _pi_joint_limb(kart_p[dk], mem_p[d], t2 - g[9 + 2 * j], t2, True, lengths[d, 0], work, kp, same_p)
        _pi_joint_limb(kart_d[dk], mem_d[d], t3 - g[10 + 2 * j], t3, False, lengths[d, 1], work, kd, same_d)
        c1, s1 = np.cos(t1), np.sin(t1)
        _rotate_z(kp, 6, c1, s1)
        _rotate_z(kd, 12, c1, s1)
        w = 0.0 if j == 0 else g[5]
        bx = 0.0 if j == 0 else l0
        rad3 = l1 + l2 * np.cos(t2) + l3 * np.cos(t3)  # O_J3 in F0
        o3x, o3y, o3z = bx + rad3 * c1, rad3 * s1, a1 + l2 * np.sin(t2) + l3 * np.sin(t3)
        # G (6, 7): [u_MP at P; γ] → the WB's SAD at O_J3: transfer(P, O_J3) (δ_O3 = δ_P + θ × r)
        # and the screw s = [e_z; e_z × (O_J3 − A_J)] = [e_z; −w n_J]
        rv[0], rv[1], rv[2] = o3x - px, o3y - py, o3z - pz
        hv[0], hv[1], hv[2] = w * s1, -w * c1, 0.0
        for i in range(6):  # EB: the proximal spring and the distal joint's EB block
            for jj in range(6):
                kk[o + i, o + jj] = kp[i, jj] + kd[i, jj]
        _wrist_right(kd, 6, 6, rv, hv, gx)  # EB–(MP, γ): kd[EB, WB] G
        for i in range(6):
            for jj in range(7):
                col = 14 + jj if jj < 6 else o + 6
                kk[o + i, col] += gx[i, jj]
                kk[col, o + i] += gx[i, jj]
        for i in range(6):
            for jj in range(6):
                kb[i, jj] = kd[6 + i, 6 + jj]
        _add_wrist_block(kk, kb, rv, hv, o, gx)  # (MP, γ) block: Gᵀ kd[WB, WB] G
        # inertias: the limb frame (u_J, n_J, e_z)
        rot[0, 0], rot[1, 0], rot[2, 0] = c1, s1, 0.0
        rot[0, 1], rot[1, 1], rot[2, 1] = -s1, c1, 0.0
        rot[0, 2], rot[1, 2], rot[2, 2] = 0.0, 0.0, 1.0
        for body in range(2):  # EB (at O_J2, coordinates o..o+6), WB (at O_J3, into mw)
            b7 = 7 * body
            cx = rot[0, 0] * q[b7 + 1] + rot[0, 1] * q[b7 + 2]
            cy = rot[1, 0] * q[b7 + 1] + rot[1, 1] * q[b7 + 2]
            cz = q[b7 + 3]
            if body == 0:
                _add_inertia(mm, o, q[b7], cx, cy, cz, rot, q[b7 + 4], q[b7 + 5], q[b7 + 6])
            else:
                for i in range(6):
                    for jj in range(6):
                        mw[i, jj] = 0.0
                _add_inertia(mw, 0, q[b7], cx, cy, cz, rot, q[b7 + 4], q[b7 + 5], q[b7 + 6])
        for kind in range(2):  # lumped members: half at each moving end's hinge point
            half = half_p[d] if kind == 0 else half_d[d]
            mem = mem_p[d] if kind == 0 else mem_d[d]
            al = g[9 + 2 * j + kind]
            ca, sa = np.cos(al), np.sin(al)
            for mi in range(half.shape[0]):
                hm = half[mi]
                if hm == 0.0:
                    continue
                ls, b = mem[mi, 0], mem[mi, 1]
                # ℓ s/2 (cos α u + sin α e_z) + b n
                fx = ls * ca * c1 - b * s1
                fy = ls * ca * s1 + b * c1
                fz = ls * sa
                _add_inertia(mm, o, hm, fx, fy, fz, rot, 0.0, 0.0, 0.0)
                if kind == 1:
                    _add_inertia(mw, 0, hm, fx, fy, fz, rot, 0.0, 0.0, 0.0)
        _add_wrist_block(mm, mw, rv, hv, o, gx)  # (MP, γ) block of M: Gᵀ M_WB G
    cphi, sphi = np.cos(pose[3]), np.sin(pose[3])
    rot[0, 0], rot[1, 0], rot[2, 0] = cphi, sphi, 0.0
    rot[0, 1], rot[1, 1], rot[2, 1] = -sphi, cphi, 0.0
    rot[0, 2], rot[1, 2], rot[2, 2] = 0.0, 0.0, 1.0
    cx = cphi * q[15] - sphi * q[16]
    cy = sphi * q[15] + cphi * q[16]
    _add_inertia(mm, 14, q[14], cx, cy, q[17], rot, q[18], q[19], q[20])
    return 0


@jit
def smg_modal_batch(geo, kart_p, mem_p, kart_d, mem_d, lengths, smass, half_p, half_d, poses, lam_out, code_out):
    """The lowest nlow ω² (rad²/s²) of the SMG's 20-coordinate pencil (4.12), (4.49)–(4.52) for nd
    designs × npose poses (:mod:`model.smg.dynamics`; here ordered EB_I, γ_I, EB_II, γ_II, MP).

    geo, kart_p, mem_p, kart_d, mem_d, lengths as :func:`model.kernels.smg.smg_stiffness_batch`;
    smass (nd, 21) per bracket EB, WB and the platform MP: mass (kg), COM (3,) (m) and principal
    inertias (3,) (kg·m²) in the body's frame (`model.smg.batch.BodyArrays`); half_p (nd, Mp),
    half_d (nd, Md) the mass lumped at each moving end of each proximal / distal member (kg, 0:
    massless members); poses (1 or nd, npose, 4).  Writes lam_out (nd, npose, nlow) ascending (NaN
    unless ok) and code_out (nd, npose): 0 ok, then the codes of `model.kernels.smg` (1 design,
    2/3 unreachable, 4..7 flattened), 9 M not positive definite.  Four design-poses at a time
    (:func:`_lowest_four`, the direct pencil)."""
    nd = geo.shape[0]
    npose = poses.shape[1]
    nlow = lam_out.shape[2]
    shared = poses.shape[0] == 1
    n = 20
    q4 = LANES4
    work = np.empty((12, 12))
    kp = np.empty((6, 6))
    kd = np.empty((12, 12))
    kk = np.empty((q4, n, n))
    mm = np.empty((q4, n, n))
    mw = np.empty((6, 6))
    kb = np.empty((6, 6))
    gx = np.empty((6, 7))
    rv = np.empty(3)
    hv = np.empty(3)
    rot = np.empty((3, 3))
    th = np.empty((2, 4))
    shear = np.empty((2, 2))
    s = _scratch(n, nlow)
    lam4 = s[-1]
    live = np.zeros(q4, dtype=np.bool_)
    ok = np.zeros(q4, dtype=np.bool_)
    codes = np.zeros(q4, dtype=np.int64)
    all_p = kart_p.shape[0] == 1 and nd > 0 and members_identical(kart_p[0], mem_p[0], False)
    all_d = kart_d.shape[0] == 1 and nd > 0 and members_identical(kart_d[0], mem_d[0], False)
    same_of = -1
    same_p = same_d = False
    total = nd * npose
    for first in range(0, total, q4):
        count = min(q4, total - first)
        for i in range(count):
            d, ip = (first + i) // npose, (first + i) % npose
            dk = 0 if kart_p.shape[0] == 1 else d
            if same_of != d:
                same_p = all_p or members_identical(kart_p[dk], mem_p[d], True)
                same_d = all_d or members_identical(kart_d[dk], mem_d[d], True)
                same_of = d
            code = _smg_pencil(geo[d], smass[d], kart_p, mem_p, kart_d, mem_d, lengths, half_p, half_d, d, dk,
                               same_p, same_d, poses[0 if shared else d, ip], kk[i], mm[i], work, kp, kd, mw, kb,
                               gx, rv, hv, rot, th, shear)
            codes[i] = code
            live[i] = code == 0
        _lowest_four(kk, mm, 0, count, live, n, False, 0.0, False, ok, s)
        _group_out(first, count, npose, codes, ok, 9, lam4, lam_out, code_out)
