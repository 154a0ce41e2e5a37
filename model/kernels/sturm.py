"""The k lowest eigenvalues of a symmetric tridiagonal matrix by Sturm counts and Laguerre's iteration,
many shifts at a time (the frequencies' last stage, :mod:`model.kernels.modal`).

One *pass* evaluates, at up to `LANES` shifts σ together, the LDLᵀ pivots of ``T − σ 1``: their number
of negative ones is the number of eigenvalues below σ (Sylvester's law of inertia), and the
recursions of their derivatives give ``G = Σ 1/(σ − λ_i)`` and ``H = Σ 1/(σ − λ_i)²``.  The shifts are
independent, so a pass costs about what one shift costs (the divisions' latency) and vectorises.

From a shift σ with no eigenvalue between it and λ_j, Laguerre's step
``x = σ − n / (G ∓ √((n − 1)(n H − G²)))`` converges to λ_j cubically and never passes it (for a
matrix of real eigenvalues: x lies between σ and λ_j); the other targets' current estimates are
deflated from G and H where they are known well enough, which keeps the step aimed at λ_j when a
neighbour is closer to σ; a cluster of g eigenvalues within `CLUSTER_WIDTH` (no count between them
yet), or one where G²/H from the shift shows a multiple root, takes the step for a root of that
multiplicity.  A target is *certified* when

* two shifts just below and just above it have counts j and j + 1 and Laguerre's bounds from them
  (below: ≤ λ_j, above: ≥ λ_j) agree within `TOLERANCE` (relative): the value is their mean; or
* counts ≤ j and ≥ j + 1 hold at two shifts within `TOLERANCE` of each other (a cluster that
  counts do not resolve at that width: its members get the same value, each within it).

Anything else (no certificate within `MAX_PASSES`, counts that contradict each other, a non-finite
entry, a norm outside [`SAFE_MIN`, `SAFE_MAX`] where b² or H would under- or overflow, an
eigenvalue below `SPREAD_MAX` ‖T‖, where 1e-10 of it is below the counts' rounding) returns False
and the caller uses its other solver.  Pass 0 is 0 and a geometric grid up from the least diagonal
entry (an upper bound of λ_0), which places most targets next to a shift at once.

The counts are backward stable (exact for a T within a few ε‖T‖); G and H are not at a shift
within ~1e-11 of an eigenvalue of a leading submatrix, where a computed Laguerre bound can fall
~1e-9 on the wrong side of λ_j (a review constructed one).  So the bounds certify only a pair of
shifts with λ_j alone between them (counts exactly j and j + 1): the other bound is then exact, and
a perturbed one disagrees with it; eigenvalues that the counts do not separate are certified by the
counts alone (two shifts within `TOLERANCE`).
"""

from __future__ import annotations

import numpy as np

from ._jit import jit

__all__ = ["LANES", "TOLERANCE", "SAFE_MIN", "SAFE_MAX", "sturm_lowest", "scratch_sizes", "sort_ascending"]

#: shifts per pass (the field-major scratch's row length)
LANES = 16
#: relative width within which a value is certified
TOLERANCE = 1e-10
#: eigenvalues with no count between them within this relative width: a cluster (multiple-root step)
CLUSTER_WIDTH = 1e-2
#: a Laguerre step below this (relative) predicts an error ≲ its cube: place the certifying pair
CLOSE_STEP = 1e-2
#: half-width (relative) of the certifying pair of shifts around a single eigenvalue
CLOSE_WIDTH = 1e-6
#: pass 0: the grid's first shift (the least diagonal entry / this), its ratio and its length
GRID_BELOW = 4.0
GRID_RATIO = 1.4
GRID = 15
MAX_PASSES = 40
#: T's norm (its Gershgorin bound) within this range, else False (b² and H would under- or overflow)
SAFE_MIN = 1e-140
SAFE_MAX = 1e140
#: an eigenvalue below this × the Gershgorin bound is not certified at `TOLERANCE` (the counts are
#: exact only to ~ε‖T‖): False at once rather than after `MAX_PASSES` (dqds has the relative accuracy)
SPREAD_MAX = 1e-9
_TINY = 1e-300
# the per-target fields of the scratch tw (each k long)
_LO, _HI, _LOC, _HIC, _OS, _OC, _OG, _OH, _EST, _UNC, _STATE, _LANE, _MULT, _RECLOSE = range(14)
_NF = 14
# target states
_WAIT, _SAMPLED, _CLOSING, _DONE = 0.0, 1.0, 2.0, 3.0


def scratch_sizes(k: int, n: int) -> tuple[int, int]:
    """The lengths of the scratch arrays st and tw of :func:`sturm_lowest` for k eigenvalues of n."""
    return 7 * LANES, _NF * k + n


@jit(fastmath={"contract"}, error_model="numpy")
def _sturm_pass(d, b2, n, st, m, pivmin):
    """At the shifts st[:m] (m ≤ LANES): st[LANES + l] the count of eigenvalues below shift l (the
    negative pivots of T − σ, a pivot smaller than pivmin taken as −pivmin), st[2 LANES + l] = G,
    st[3 LANES + l] = H (their pivots' first and second derivatives' recursions); d (n,) the
    diagonal, b2 (n,) the squared couplings (b2[i] couples i − 1 and i).  st (7 LANES,) field-major
    (shift, count, G, H, and the recursions' state 1/p, p'/p, p''/p): the lanes vectorise."""
    lanes = LANES
    for lane in range(m):
        p = d[0] - st[lane]
        p = p if abs(p) >= pivmin else -pivmin
        r = 1.0 / p
        st[4 * lanes + lane] = r
        st[5 * lanes + lane] = -r
        st[6 * lanes + lane] = 0.0
        st[2 * lanes + lane] = -r
        st[3 * lanes + lane] = r * r
        st[lanes + lane] = 1.0 if p < 0.0 else 0.0
    for i in range(1, n):
        di = d[i]
        bi = b2[i]
        for lane in range(m):
            br = bi * st[4 * lanes + lane]
            p = (di - st[lane]) - br
            p = p if abs(p) >= pivmin else -pivmin
            u = st[5 * lanes + lane]
            p1 = -1.0 + br * u  # p_i' = −1 + b² p_{i−1}'/p_{i−1}²
            p2 = br * (st[6 * lanes + lane] - 2.0 * u * u)  # p_i'' = b² (p''/p² − 2 p'²/p³)_{i−1}
            r = 1.0 / p
            u = p1 * r
            v = p2 * r
            st[4 * lanes + lane] = r
            st[5 * lanes + lane] = u
            st[6 * lanes + lane] = v
            st[2 * lanes + lane] += u  # G = (log det)' = Σ p_i'/p_i
            st[3 * lanes + lane] += u * u - v  # H = −G' = Σ (p_i'/p_i)² − p_i''/p_i
            st[lanes + lane] += 1.0 if p < 0.0 else 0.0


@jit(error_model="numpy")
def _laguerre(x, g, h, n, mult, right):
    """Laguerre's estimate of the nearest eigenvalue right (`right`) or left of x from the sums G, H of
    n eigenvalues, taken as one of multiplicity `mult` (NaN where the step is undefined)."""
    disc = (n - mult) / mult * (n * h - g * g)
    sq = np.sqrt(disc) if disc > 0.0 else 0.0
    return x - n / (g - sq if right else g + sq)


@jit(error_model="numpy")
def _laguerre_deflated(x, g, h, n, right, tw, j, k, near):
    """:func:`_laguerre` (simple root) with the other targets' estimates z_i removed from G and H where
    known well enough: their uncertainty u_i below |x − z_i| and u_i × `near` (the distance to target
    j) ≤ 1e-3 (x − z_i)² (an estimate within its uncertainty of x would stall the step there)."""
    nn = n
    for i in range(k):
        if i == j:
            continue
        t = x - tw[_EST * k + i]
        u = tw[_UNC * k + i]
        if abs(t) > u and u * near <= 1e-3 * t * t:
            r = 1.0 / t
            g -= r
            h -= r * r
            nn -= 1
    return _laguerre(x, g, h, nn, 1.0, right)


@jit(error_model="numpy")
def sturm_lowest(d, e, n, k, out, st, tw):
    """The k lowest eigenvalues (ascending) of the symmetric tridiagonal T (diagonal d (n,), couplings
    e[1:], e[i] between i − 1 and i) into out (k,), each certified within `TOLERANCE` (module doc);
    False when that fails (out then undefined).  st, tw scratch of :func:`scratch_sizes` (flat)."""
    if k < 1 or k > n:
        return False
    for i in range(n):  # every entry finite (numba's min and max would pass a NaN over)
        if not (abs(d[i]) < np.inf and (i == 0 or abs(e[i]) < np.inf)):
            return False
    gl = d[0]
    gu = d[0]
    dmin = d[0]
    bmax = 0.0
    for i in range(n):
        r = (abs(e[i]) if i > 0 else 0.0) + (abs(e[i + 1]) if i < n - 1 else 0.0)
        gl = min(gl, d[i] - r)
        gu = max(gu, d[i] + r)
        dmin = min(dmin, d[i])
        if i > 0:
            bmax = max(bmax, e[i] * e[i])
    norm = max(abs(gl), abs(gu))
    if not (norm >= SAFE_MIN and norm <= SAFE_MAX):  # the squares and H = Σ 1/(σ − λ)² in range
        return False
    b2 = tw[_NF * k:_NF * k + n]
    b2[0] = 0.0
    for i in range(1, n):
        b2[i] = e[i] * e[i]
    pivmin = 1e-290 * max(1.0, bmax)
    marg = 8.9e-16 * (abs(gl) + abs(gu)) + _TINY
    for j in range(k):
        tw[_LO * k + j] = gl - marg
        tw[_LOC * k + j] = 0.0
        tw[_HI * k + j] = gu + marg
        tw[_HIC * k + j] = n
        tw[_OS * k + j] = np.nan
        tw[_EST * k + j] = np.nan
        tw[_UNC * k + j] = np.inf
        tw[_STATE * k + j] = _WAIT
        tw[_MULT * k + j] = 1.0
        tw[_RECLOSE * k + j] = 0.0
    # pass 0: 0 and the grid up from below the least diagonal entry (λ_0 ≤ min d)
    st[0] = 0.0
    m = GRID + 1
    base = dmin / GRID_BELOW if dmin > 0.0 else (gu / 1e4 if gu > 0.0 else 1.0)
    for lane in range(1, m):
        st[lane] = base
        base *= GRID_RATIO
    for it in range(MAX_PASSES):
        _sturm_pass(d, b2, n, st, m, pivmin)
        for lane in range(m):  # the brackets: lo the highest shift with count ≤ j, hi the lowest above
            x = st[lane]
            c = int(st[LANES + lane])
            for j in range(c, k):
                if x > tw[_LO * k + j]:
                    tw[_LO * k + j] = x
                    tw[_LOC * k + j] = c
                else:
                    break
            for j in range(min(c, k) - 1, -1, -1):
                if x < tw[_HI * k + j]:
                    tw[_HI * k + j] = x
                    tw[_HIC * k + j] = c
                else:
                    break
        if it == 0:
            _origins_from_grid(st, m, n, k, tw)
        else:
            _take_results(st, n, k, out, tw)
        m = _plan(st, gu, norm, n, k, out, tw)
        if m < 0:
            return False
        if m == 0:
            sort_ascending(out, k)
            return True
    return False


@jit(error_model="numpy")
def _set_origin(tw, k, j, st, lane):
    tw[_OS * k + j] = st[lane]
    tw[_OC * k + j] = st[LANES + lane]
    tw[_OG * k + j] = st[2 * LANES + lane]
    tw[_OH * k + j] = st[3 * LANES + lane]


@jit(error_model="numpy")
def _origins_from_grid(st, m, n, k, tw):
    """Each target's first origin: the grid's shift next to it (count j below, j + 1 above), the one
    whose Laguerre step is shorter where both exist."""
    for j in range(k):
        below = -1
        above = -1
        for lane in range(m):
            c = st[LANES + lane]
            if c == j:
                below = lane
            elif c == j + 1 and above < 0:
                above = lane
        pick = below
        if below >= 0 and above >= 0:
            xa = _laguerre(st[below], st[2 * LANES + below], st[3 * LANES + below], n, 1.0, True)
            xb = _laguerre(st[above], st[2 * LANES + above], st[3 * LANES + above], n, 1.0, False)
            pick = below if xa - st[below] <= st[above] - xb else above
        elif above >= 0:
            pick = above
        if pick >= 0:
            _set_origin(tw, k, j, st, pick)
            x = _laguerre(st[pick], st[2 * LANES + pick], st[3 * LANES + pick], n, 1.0, st[LANES + pick] <= j)
            tw[_EST * k + j] = x
            tw[_UNC * k + j] = abs(x - st[pick])


@jit(error_model="numpy")
def _take_results(st, n, k, out, tw):
    """After a pass: a target sampled at its estimate takes that shift as its origin; a target with its
    certifying pair is done if the pair certifies it (module doc), else takes the nearer shift."""
    for j in range(k):
        state = tw[_STATE * k + j]
        lane = int(tw[_LANE * k + j])
        if state == _SAMPLED:
            _set_origin(tw, k, j, st, lane)
        elif state == _CLOSING:
            sa, sb = st[lane], st[lane + 1]
            ca, cb = st[LANES + lane], st[LANES + lane + 1]
            est = tw[_EST * k + j]
            if ca <= j and cb >= j + 1:
                # λ_ca ≤ … ≤ λ_j ≤ … ≤ λ_(cb − 1) lie between Laguerre's bounds ba (≤ the first
                # eigenvalue right of sa) and bb (≥ the first left of sb); taken only with λ_j alone
                # between the shifts: the bounds' rounding (G and H near a leading submatrix's
                # eigenvalue) can then shift one of them, never both the same way
                ba = _laguerre(sa, st[2 * LANES + lane], st[3 * LANES + lane], n, 1.0, True)
                bb = _laguerre(sb, st[2 * LANES + lane + 1], st[3 * LANES + lane + 1], n, 1.0, False)
                inside = sa <= ba and ba <= sb and sa <= bb and bb <= sb
                alone = ca == j and cb == j + 1
                if alone and inside and abs(bb - ba) <= TOLERANCE * abs(ba) + _TINY:
                    out[j] = 0.5 * (ba + bb)  # the bounds agree to rounding (either may lead)
                    _done(tw, k, j, out[j], abs(bb - ba))
                    continue
                if sb - sa <= TOLERANCE * abs(sa) + _TINY:  # the counts alone (a cluster: loose bounds)
                    out[j] = est
                    _done(tw, k, j, est, sb - sa)
                    continue
                if inside:  # the bounds' gap is cubic in the pair's width: a narrower pair around them
                    tw[_EST * k + j] = 0.5 * (ba + bb)
                    shrink = (0.5 * TOLERANCE * abs(ba) / (bb - ba + _TINY)) ** (1.0 / 3.0)
                    tw[_RECLOSE * k + j] = 0.5 * (sb - sa) * min(0.5, shrink)
                    _set_origin(tw, k, j, st, lane)
                    continue
            if ca > j or cb <= j:  # both on one side: the estimate was off by more than the pair's width
                _set_origin(tw, k, j, st, lane if ca > j else lane + 1)
            else:
                _set_origin(tw, k, j, st, lane if est - sa <= sb - est else lane + 1)


@jit(error_model="numpy")
def _done(tw, k, j, value, width):
    tw[_STATE * k + j] = _DONE
    tw[_EST * k + j] = value
    tw[_UNC * k + j] = width


@jit(error_model="numpy")
def _plan(st, gu, norm, n, k, out, tw):
    """The next pass's shifts into st[:m]; m, 0 when every target is done, −1 on contradicting counts
    (an empty bracket)."""
    m = 0
    pending = 0
    for j in range(k):
        if tw[_STATE * k + j] == _DONE:
            continue
        lo, hi = tw[_LO * k + j], tw[_HI * k + j]
        if not lo < hi:
            return -1
        if max(abs(lo), abs(hi)) < SPREAD_MAX * norm:  # 1e-10 relative beyond the counts' rounding
            return -1
        off = 0.25 * TOLERANCE * max(abs(lo), abs(hi)) + _TINY
        est = tw[_EST * k + j]
        if hi - lo <= 4.0 * off:  # the counts alone pin it
            v = est if lo <= est and est <= hi else 0.5 * (lo + hi)
            out[j] = v
            _done(tw, k, j, v, hi - lo)
            continue
        reclose = tw[_RECLOSE * k + j]
        if reclose > 0.0 and m + 2 <= LANES:  # a narrower certifying pair around the bounds' mean
            tw[_RECLOSE * k + j] = 0.0
            pending += 1
            tw[_LANE * k + j] = m
            st[m] = max(est - reclose, lo + 0.5 * off)
            st[m + 1] = min(est + reclose, hi - 0.5 * off)
            m += 2
            tw[_STATE * k + j] = _CLOSING
            continue
        origin = tw[_OS * k + j]
        oc = tw[_OC * k + j]
        g_in = tw[_HIC * k + j] - tw[_LOC * k + j]
        mult = 1.0
        if g_in >= 2.0:  # no count yet between λ_j and a neighbour: a cluster when narrow, or when
            # the origin sees a multiple root (G²/H ≈ the multiplicity of a root much nearer than the rest)
            if hi - lo <= CLUSTER_WIDTH * abs(hi):
                mult = g_in
            elif origin == origin:
                g, h = tw[_OG * k + j], tw[_OH * k + j]
                mult = min(g_in, max(1.0, np.floor(g * g / h + 0.5)))
        tw[_MULT * k + j] = mult
        x = np.nan
        if origin == origin and (oc <= j or oc <= k):  # no eigenvalue but targets between it and λ_j
            right = oc <= j
            if mult > 1.0:
                x = _laguerre(origin, tw[_OG * k + j], tw[_OH * k + j], n, mult, right)
            else:
                near = abs(est - origin) if est == est else abs(origin) + _TINY
                x = _laguerre_deflated(origin, tw[_OG * k + j], tw[_OH * k + j], n, right, tw, j, k, near)
        if not x == x:  # no usable origin: bisect the bracket (geometrically when it spans decades)
            if hi >= gu and lo > 0.0:
                x = min(4.0 * lo, 0.5 * (lo + hi))
            elif lo > 0.0 and hi > 2.0 * lo:
                x = np.sqrt(lo * hi)
            else:
                x = 0.5 * (lo + hi)
            origin = np.nan
            tw[_OS * k + j] = np.nan
        x = min(max(x, lo + off), hi - off)
        step = abs(x - origin) if origin == origin else np.inf
        closing = step <= CLOSE_STEP * abs(x)
        pending += 1
        if m + (2 if closing else 1) > LANES:
            tw[_STATE * k + j] = _WAIT  # the next pass: its origin is kept
            continue
        tw[_EST * k + j] = x
        tw[_UNC * k + j] = step
        tw[_LANE * k + j] = m
        if closing:
            r = off
            if mult == 1.0:
                r = CLOSE_WIDTH * abs(x)
                for i in range(k):  # inside the gap to the neighbours' estimates
                    if i != j:
                        z = tw[_EST * k + i]
                        if z == z:
                            r = min(r, 0.25 * abs(x - z))
                r = max(r, off)
            st[m] = max(x - r, lo + 0.5 * off)
            st[m + 1] = min(x + r, hi - 0.5 * off)
            m += 2
            tw[_STATE * k + j] = _CLOSING
        else:
            st[m] = x
            m += 1
            tw[_STATE * k + j] = _SAMPLED
    if pending > 0 and m == 0:
        return -1
    return m


@jit
def sort_ascending(x, k):
    """x[:k] sorted ascending in place (insertion: k is small)."""
    for i in range(1, k):
        v = x[i]
        j = i - 1
        while j >= 0 and x[j] > v:
            x[j + 1] = x[j]
            j -= 1
        x[j + 1] = v
