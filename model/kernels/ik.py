"""Newton's method on a limb's loop closure, compiled: the same iteration as
:func:`model.robot.kinematics.inverse_kinematics` (its NumPy reference), item by item.

A limb's motion is the product of exponentials ``g(q) = Π_f exp(ξ_f c_f q_{v(f)})``; the pose
error at the TCP is ``[θ; δ]`` (θ the rotation vector of ``R_target R(q)ᵀ``, δ the TCP's
position error), the step the damped Gauss–Newton step ``(JᵀJ + μ1) Δq = Jᵀ e`` with
μ = 1e-12 tr(JᵀJ), at most 0.5 in norm; an item stops after the step taken once its error is
below 1e-3 of the tolerance.  Lengths m, angles rad.

:func:`limb_newton_segments` runs the iteration on the limb's *segments*: consecutive factors
with the same twist in every design turn as one (``exp(ξ a) exp(ξ b) = exp(ξ (a + b))``, their
Jacobian columns the same current twist), a segment whose angle is another's negative reuses its
sine and cosine (a spatial parallelogram's opposite turns), the motion kept in scalars.
"""

from __future__ import annotations

import numba
import numpy as np

from ._jit import jit

#: helpers compiled into their callers (arrays passed to a separate function cost their
#: reference counting on every call)
_inline = numba.njit(inline="always")

__all__ = ["limb_newton_segments", "limb_motions"]


@jit
def _exp_twist(w0, w1, w2, v0, v1, v2, q, rot, p):
    """exp(ξ q) of a unit twist (Rodrigues; a translation when ω = 0) into rot (3, 3), p (3,);
    at q = 0 the identity without the trigonometry (Newton's first evaluation, from home)."""
    if q == 0.0:
        for i in range(3):
            p[i] = 0.0
            for j in range(3):
                rot[i, j] = 1.0 if i == j else 0.0
        return
    s = np.sin(q)
    c1 = 1.0 - np.cos(q)
    k = ((0.0, -w2, w1), (w2, 0.0, -w0), (-w1, w0, 0.0))
    for i in range(3):
        for j in range(3):
            kk = k[i][0] * k[0][j] + k[i][1] * k[1][j] + k[i][2] * k[2][j]
            rot[i, j] = (1.0 if i == j else 0.0) + s * k[i][j] + c1 * kk
    if w0 * w0 + w1 * w1 + w2 * w2 > 0.5:
        c0 = w1 * v2 - w2 * v1
        c1_ = w2 * v0 - w0 * v2
        c2 = w0 * v1 - w1 * v0
        wv = w0 * v0 + w1 * v1 + w2 * v2
        cx = (c0, c1_, c2)
        wq = (w0, w1, w2)
        for i in range(3):
            acc = 0.0
            for j in range(3):
                acc += ((1.0 if i == j else 0.0) - rot[i, j]) * cx[j]
            p[i] = acc + wq[i] * wv * q
    else:
        p[0] = v0 * q
        p[1] = v1 * q
        p[2] = v2 * q


@_inline
def _solve(a, b, x):
    """a x = b for a small square a (n, n), b (n,) into x (n,): Gaussian elimination with
    partial pivoting (as LAPACK's gesv); a and b are overwritten."""
    n = a.shape[0]
    for k in range(n):
        piv = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > big:
                big = abs(a[i, k])
                piv = i
        if piv != k:
            for j in range(n):
                t = a[k, j]
                a[k, j] = a[piv, j]
                a[piv, j] = t
            t = b[k]
            b[k] = b[piv]
            b[piv] = t
        for i in range(k + 1, n):
            f = a[i, k] / a[k, k]
            for j in range(k + 1, n):
                a[i, j] -= f * a[k, j]
            b[i] -= f * b[k]
    for k in range(n - 1, -1, -1):
        acc = b[k]
        for j in range(k + 1, n):
            acc -= a[k, j] * x[j]
        x[k] = acc / a[k, k]


@jit
def limb_motions(twists, coef, var, rows, q, rot_out, pos_out, tw_out):
    """Forward kinematics of one limb (the product of exponentials) for every item: the motion
    after each factor into rot_out (m, nf, 3, 3), pos_out (m, nf, 3), and each factor's current
    twist at the origin into tw_out (m, nf, 6).  twists (nd, nf, 6), coef (nf,), var (nf,),
    rows (m,) each item's design, q (m, nv)."""
    m = rows.shape[0]
    nf = coef.shape[0]
    er = np.empty((3, 3))
    ep = np.empty(3)
    for it in range(m):
        tw = twists[rows[it]]
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
        p0, p1, p2 = 0.0, 0.0, 0.0
        for f in range(nf):
            w0 = r00 * tw[f, 0] + r01 * tw[f, 1] + r02 * tw[f, 2]
            w1 = r10 * tw[f, 0] + r11 * tw[f, 1] + r12 * tw[f, 2]
            w2 = r20 * tw[f, 0] + r21 * tw[f, 1] + r22 * tw[f, 2]
            tw_out[it, f, 0], tw_out[it, f, 1], tw_out[it, f, 2] = w0, w1, w2
            tw_out[it, f, 3] = r00 * tw[f, 3] + r01 * tw[f, 4] + r02 * tw[f, 5] + (p1 * w2 - p2 * w1)
            tw_out[it, f, 4] = r10 * tw[f, 3] + r11 * tw[f, 4] + r12 * tw[f, 5] + (p2 * w0 - p0 * w2)
            tw_out[it, f, 5] = r20 * tw[f, 3] + r21 * tw[f, 4] + r22 * tw[f, 5] + (p0 * w1 - p1 * w0)
            _exp_twist(tw[f, 0], tw[f, 1], tw[f, 2], tw[f, 3], tw[f, 4], tw[f, 5], coef[f] * q[it, var[f]], er, ep)
            n0 = r00 * ep[0] + r01 * ep[1] + r02 * ep[2] + p0
            n1 = r10 * ep[0] + r11 * ep[1] + r12 * ep[2] + p1
            n2 = r20 * ep[0] + r21 * ep[1] + r22 * ep[2] + p2
            p0, p1, p2 = n0, n1, n2
            a00 = r00 * er[0, 0] + r01 * er[1, 0] + r02 * er[2, 0]
            a01 = r00 * er[0, 1] + r01 * er[1, 1] + r02 * er[2, 1]
            a02 = r00 * er[0, 2] + r01 * er[1, 2] + r02 * er[2, 2]
            a10 = r10 * er[0, 0] + r11 * er[1, 0] + r12 * er[2, 0]
            a11 = r10 * er[0, 1] + r11 * er[1, 1] + r12 * er[2, 1]
            a12 = r10 * er[0, 2] + r11 * er[1, 2] + r12 * er[2, 2]
            a20 = r20 * er[0, 0] + r21 * er[1, 0] + r22 * er[2, 0]
            a21 = r20 * er[0, 1] + r21 * er[1, 1] + r22 * er[2, 1]
            a22 = r20 * er[0, 2] + r21 * er[1, 2] + r22 * er[2, 2]
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = a00, a01, a02, a10, a11, a12, a20, a21, a22
            rot_out[it, f, 0, 0], rot_out[it, f, 0, 1], rot_out[it, f, 0, 2] = r00, r01, r02
            rot_out[it, f, 1, 0], rot_out[it, f, 1, 1], rot_out[it, f, 1, 2] = r10, r11, r12
            rot_out[it, f, 2, 0], rot_out[it, f, 2, 1], rot_out[it, f, 2, 2] = r20, r21, r22
            pos_out[it, f, 0], pos_out[it, f, 1], pos_out[it, f, 2] = p0, p1, p2


@jit
def _rotvec(r00, r01, r02, r10, r11, r12, r20, r21, r22):
    """log of a rotation given by its nine entries as a rotation vector (3 scalars, rad), as
    :func:`model.robot.kinematics.rotation_vector` (angles below π; near π the axis from
    (R + Rᵀ)/2 + 1)."""
    a0 = 0.5 * (r21 - r12)
    a1 = 0.5 * (r02 - r20)
    a2 = 0.5 * (r10 - r01)
    s = np.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    c = 0.5 * (r00 + r11 + r22 - 1.0)
    ang = np.arctan2(s, c)
    if c < -0.99:  # near π: the axis from (R + Rᵀ)/2 + 1, the largest diagonal's column
        d0, d1, d2 = r00 + 1.0, r11 + 1.0, r22 + 1.0
        if d1 > d0 and d1 >= d2:
            e0, e1, e2 = 0.5 * (r01 + r10), d1, 0.5 * (r21 + r12)
        elif d2 > d0 and d2 > d1:
            e0, e1, e2 = 0.5 * (r02 + r20), 0.5 * (r12 + r21), d2
        else:
            e0, e1, e2 = d0, 0.5 * (r10 + r01), 0.5 * (r20 + r02)
        n = max(np.sqrt(e0 * e0 + e1 * e1 + e2 * e2), 1e-300)
        e0, e1, e2 = e0 / n, e1 / n, e2 / n
        if e0 * a0 + e1 * a1 + e2 * a2 < 0:
            e0, e1, e2 = -e0, -e1, -e2
        return e0 * ang, e1 * ang, e2 * ang
    scale = ang / s if s > 1e-15 else 1.0
    return a0 * scale, a1 * scale, a2 * scale


@jit
def limb_newton_segments(twists, seg_factor, seg_start, term_var, term_coef, seg_mirror, n_vars, rows, rot_t, tcp_t,
                         tcp_i, iterations, tol, q_out, res_out):
    """Newton's method for one limb, its factors in *segments*: consecutive factors with the same
    home twist in every design turn as one, ``exp(ξ a) exp(ξ b) = exp(ξ (a + b))``, and share their
    current twist (a spatial parallelogram's last factors); written with the motion in scalars.

    seg_factor (ns,) a factor of each segment (its twist); seg_start (ns + 1,) each segment's
    terms ``term_var[t]``, ``term_coef[t]`` (its angle ``Σ coef q_var``, rad); seg_mirror (ns,)
    an earlier segment whose angle is exactly this one's negative (its sine negated and cosine
    reused: a parallelogram's opposite turns), or −1.  twists (nd, nf, 6) at home; rows (m,) each
    item's design; rot_t (m, 3, 3), tcp_t (m, 3) the platform's target orientation and TCP position;
    tcp_i (m, 3) the TCP at home.  Writes q_out (m, n_vars) and res_out (m,): the largest error
    component after the iteration (m or rad).  The iteration, step and stopping rule of the NumPy
    reference; the sums in another order (results within rounding of it)."""
    m = rows.shape[0]
    ns = seg_factor.shape[0]
    cur = np.empty((ns, 6))
    jac = np.empty((6, n_vars))
    a = np.empty((n_vars, n_vars))
    g = np.empty(n_vars)
    step = np.empty(n_vars)
    q = np.empty(n_vars)
    err = np.empty(6)
    sines = np.empty(ns)
    versines = np.empty(ns)
    for it in range(m):
        tw = twists[rows[it]]
        t00, t01, t02 = rot_t[it, 0, 0], rot_t[it, 0, 1], rot_t[it, 0, 2]
        t10, t11, t12 = rot_t[it, 1, 0], rot_t[it, 1, 1], rot_t[it, 1, 2]
        t20, t21, t22 = rot_t[it, 2, 0], rot_t[it, 2, 1], rot_t[it, 2, 2]
        c0, c1, c2 = tcp_i[it, 0], tcp_i[it, 1], tcp_i[it, 2]
        q[:] = 0.0
        k = 0
        while True:
            # forward kinematics: the motion after each segment and its current twist (at the origin)
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
            p0, p1, p2 = 0.0, 0.0, 0.0
            for s in range(ns):
                f = seg_factor[s]
                w0, w1, w2 = tw[f, 0], tw[f, 1], tw[f, 2]
                v0, v1, v2 = tw[f, 3], tw[f, 4], tw[f, 5]
                x0 = r00 * w0 + r01 * w1 + r02 * w2
                x1 = r10 * w0 + r11 * w1 + r12 * w2
                x2 = r20 * w0 + r21 * w1 + r22 * w2
                cur[s, 0], cur[s, 1], cur[s, 2] = x0, x1, x2
                cur[s, 3] = r00 * v0 + r01 * v1 + r02 * v2 + (p1 * x2 - p2 * x1)
                cur[s, 4] = r10 * v0 + r11 * v1 + r12 * v2 + (p2 * x0 - p0 * x2)
                cur[s, 5] = r20 * v0 + r21 * v1 + r22 * v2 + (p0 * x1 - p1 * x0)
                ang = 0.0
                for t in range(seg_start[s], seg_start[s + 1]):
                    ang += term_coef[t] * q[term_var[t]]
                if ang == 0.0:
                    continue
                if w0 * w0 + w1 * w1 + w2 * w2 > 0.5:  # Rodrigues: 1 + sin K + (1 − cos) K²
                    mr = seg_mirror[s]
                    if mr >= 0:
                        sn = -sines[mr]
                        cc = versines[mr]
                    else:
                        sn = np.sin(ang)
                        cc = 1.0 - np.cos(ang)
                        sines[s] = sn
                        versines[s] = cc
                    e00 = 1.0 - cc * (w1 * w1 + w2 * w2)
                    e11 = 1.0 - cc * (w0 * w0 + w2 * w2)
                    e22 = 1.0 - cc * (w0 * w0 + w1 * w1)
                    e01 = cc * w0 * w1 - sn * w2
                    e10 = cc * w0 * w1 + sn * w2
                    e02 = cc * w0 * w2 + sn * w1
                    e20 = cc * w0 * w2 - sn * w1
                    e12 = cc * w1 * w2 - sn * w0
                    e21 = cc * w1 * w2 + sn * w0
                    u0 = w1 * v2 - w2 * v1
                    u1 = w2 * v0 - w0 * v2
                    u2 = w0 * v1 - w1 * v0
                    wv = (w0 * v0 + w1 * v1 + w2 * v2) * ang
                    d0 = (1.0 - e00) * u0 - e01 * u1 - e02 * u2 + w0 * wv
                    d1 = -e10 * u0 + (1.0 - e11) * u1 - e12 * u2 + w1 * wv
                    d2 = -e20 * u0 - e21 * u1 + (1.0 - e22) * u2 + w2 * wv
                    p0 += r00 * d0 + r01 * d1 + r02 * d2
                    p1 += r10 * d0 + r11 * d1 + r12 * d2
                    p2 += r20 * d0 + r21 * d1 + r22 * d2
                    n00 = r00 * e00 + r01 * e10 + r02 * e20
                    n01 = r00 * e01 + r01 * e11 + r02 * e21
                    n02 = r00 * e02 + r01 * e12 + r02 * e22
                    n10 = r10 * e00 + r11 * e10 + r12 * e20
                    n11 = r10 * e01 + r11 * e11 + r12 * e21
                    n12 = r10 * e02 + r11 * e12 + r12 * e22
                    n20 = r20 * e00 + r21 * e10 + r22 * e20
                    n21 = r20 * e01 + r21 * e11 + r22 * e21
                    n22 = r20 * e02 + r21 * e12 + r22 * e22
                    r00, r01, r02, r10, r11, r12, r20, r21, r22 = n00, n01, n02, n10, n11, n12, n20, n21, n22
                else:  # a translation along v
                    p0 += (r00 * v0 + r01 * v1 + r02 * v2) * ang
                    p1 += (r10 * v0 + r11 * v1 + r12 * v2) * ang
                    p2 += (r20 * v0 + r21 * v1 + r22 * v2) * ang
            # the pose error [θ; δ] at the TCP: θ the rotation vector of R_target Rᵀ
            now0 = r00 * c0 + r01 * c1 + r02 * c2 + p0
            now1 = r10 * c0 + r11 * c1 + r12 * c2 + p1
            now2 = r20 * c0 + r21 * c1 + r22 * c2 + p2
            err[0], err[1], err[2] = _rotvec(
                t00 * r00 + t01 * r01 + t02 * r02, t00 * r10 + t01 * r11 + t02 * r12, t00 * r20 + t01 * r21 + t02 * r22,
                t10 * r00 + t11 * r01 + t12 * r02, t10 * r10 + t11 * r11 + t12 * r12, t10 * r20 + t11 * r21 + t12 * r22,
                t20 * r00 + t21 * r01 + t22 * r02, t20 * r10 + t21 * r11 + t22 * r12, t20 * r20 + t21 * r21 + t22 * r22)
            err[3] = tcp_t[it, 0] - now0
            err[4] = tcp_t[it, 1] - now1
            err[5] = tcp_t[it, 2] - now2
            big = 0.0  # max |err_i|, NaN if any is NaN (as NumPy's max)
            for i in range(6):
                if np.isnan(err[i]):
                    big = np.nan
                    break
                big = max(big, abs(err[i]))
            if k == iterations:
                res_out[it] = big
                break
            k += 1
            # the Jacobian: each segment's current twist referred to the TCP, on its variables
            jac[:] = 0.0
            for s in range(ns):
                x0, x1, x2 = cur[s, 0], cur[s, 1], cur[s, 2]
                y0 = cur[s, 3] + (x1 * now2 - x2 * now1)
                y1 = cur[s, 4] + (x2 * now0 - x0 * now2)
                y2 = cur[s, 5] + (x0 * now1 - x1 * now0)
                for t in range(seg_start[s], seg_start[s + 1]):
                    v = term_var[t]
                    cf = term_coef[t]
                    jac[0, v] += cf * x0
                    jac[1, v] += cf * x1
                    jac[2, v] += cf * x2
                    jac[3, v] += cf * y0
                    jac[4, v] += cf * y1
                    jac[5, v] += cf * y2
            for i in range(n_vars):
                for j in range(i, n_vars):
                    acc = 0.0
                    for r_ in range(6):
                        acc += jac[r_, i] * jac[r_, j]
                    a[i, j] = acc
                    a[j, i] = acc
                acc = 0.0
                for r_ in range(6):
                    acc += jac[r_, i] * err[r_]
                g[i] = acc
            tr = 0.0
            for i in range(n_vars):
                tr += a[i, i]
            mu = 1e-12 * (tr + 1e-30)
            for i in range(n_vars):
                a[i, i] += mu
            _solve(a, g, step)
            norm = 0.0
            for i in range(n_vars):
                norm += step[i] * step[i]
            norm = np.sqrt(norm)
            scale = min(1.0, 0.5 / max(norm, 1e-300))
            for i in range(n_vars):
                new = q[i] + step[i] * scale
                q[i] = new if np.isfinite(new) else 0.0
            if not big >= 1e-3 * tol:
                k = iterations  # the polishing step taken: evaluate once more and stop
        for i in range(n_vars):
            q_out[it, i] = q[i]
