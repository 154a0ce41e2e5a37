"""The SMG's fast path, compiled: inverse kinematics, the Π-joints at the posture, each limb's
condensation to the platform and the 6×6 at P (thesis (3.32)–(3.40)) with its indices
((3.42)–(3.49)), design-pose by design-pose.  The same algorithm as the NumPy reference
(:func:`model.smg.evaluate.evaluate_stiffness` with ``SMG_KERNELS=numpy``), which the tests
compare it with (1e-12 scaled):

* inverse kinematics of MODEL.md §4 (:func:`model.smg.kinematics.inverse_kinematics`), the shear
  angles, the flattened test ``|cos(θ − α − 90°)| < FLATTENED_TOL`` and the parallel-singularity
  margin (§7);
* each Π-joint in its joint frame (x = d, y = n × d, z = n) as Σ_m Tᵀ K_m T over its articulated
  members (3.29), T the transfer (3.10) to the member's hinge points ``ℓ (s/2) q + b n`` with
  ``q = (cos ψ, sin ψ, 0)``, ψ = θ − α; the proximal joint as the grounded 6×6 on the elbow
  bracket; both turned to the limb frame (u_J, n_J, e_z);
* per limb, the elbow bracket condensed (a 6×6 elimination without pivoting, the reference's
  pivot test ``pivot > 1e-13 max diag K_cc``), then the wrist bracket's revolute γ about e_z
  through A_J, the result referred to P and turned to F0; the two limbs summed (3.40).

The indices are :func:`model.kernels.indices.indices_batch`'s, called after this kernel: a compiled
function that calls one in another file would keep a stale copy of it in numba's cache, which
tracks only its own file.

Status codes per item (`STATUS_*`): 0 ok, 1 the design is invalid, 2/3 unreachable by limb I/II,
4..7 the proximal/distal Π-joint of limb I, then of limb II, flattened, 8 singular stiffness.
Lengths m, angles rad (shear in degrees on output), K in SI with rotations first.
"""

from __future__ import annotations

import numpy as np

from ._jit import jit

__all__ = ["smg_stiffness_batch", "posture_item", "posture_ok", "members_identical", "GEO_FIELDS", "STATUS_OK",
           "STATUS_DESIGN", "STATUS_UNREACHABLE", "STATUS_FLAT", "STATUS_SINGULAR"]

#: the per-design row of `geo`: the §4 lengths, α (limb I prox, dist, limb II prox, dist), valid
GEO_FIELDS = ("l0", "l1", "a1", "l2", "l3", "w_II", "a_II", "a_I", "h", "alpha_I_p", "alpha_I_d", "alpha_II_p",
              "alpha_II_d", "valid")
STATUS_OK, STATUS_DESIGN, STATUS_UNREACHABLE, STATUS_FLAT, STATUS_SINGULAR = 0, 1, 2, 4, 8
FLATTENED_TOL = 1e-3  # = model.members.pi_joint.FLATTENED_TOL (checked by the tests)
_TWO_PI = 2.0 * np.pi
_DEG = 180.0 / np.pi


@jit
def _wrap(a):
    """π − mod(π − a, 2π) with NumPy's (floored) modulo."""
    t = np.pi - a
    m = np.fmod(t, _TWO_PI)
    if m != 0.0 and m < 0.0:
        m += _TWO_PI
    return np.pi - m


@jit
def _ik(geo, pose, theta):
    """theta (2, 4) for one pose (4,); returns (limb I reachable, limb II reachable)."""
    l0, l1, a1, l2, l3, w_ii, a_ii, a_i, h = geo[0], geo[1], geo[2], geo[3], geo[4], geo[5], geo[6], geo[7], geo[8]
    phi = pose[3]
    mx, my = np.cos(phi), np.sin(phi)
    tx, ty, tz = pose[0], pose[1], pose[2] - h
    r0 = False
    r1 = False
    for j in range(2):
        arm = -a_i if j == 0 else a_ii
        ax, ay, az = tx + arm * mx, ty + arm * my, tz
        dx = ax - (0.0 if j == 0 else l0)
        dy = ay
        rho = np.hypot(dx, dy)
        t1 = np.arctan2(dy, dx)
        w = 0.0 if j == 0 else w_ii
        r = rho - l1 - w
        v = az - a1
        c = (r * r + v * v - l2 * l2 - l3 * l3) / (2 * l2 * l3)
        ok = np.isfinite(c) and abs(c) < 1.0 - 1e-12 and rho > 1e-12
        if j == 0:
            r0 = ok
        else:
            r1 = ok
        if ok:
            big_d = np.arccos(c)
            t2 = np.arctan2(v, r) + np.arctan2(l3 * np.sin(big_d), l2 + l3 * np.cos(big_d))
            theta[j, 0] = t1
            theta[j, 1] = t2
            theta[j, 2] = t2 - big_d
            theta[j, 3] = _wrap(phi - t1 + (0.0 if j == 0 else np.pi))
        else:
            for i in range(4):
                theta[j, i] = np.nan
    return r0, r1


@jit
def _margin_deg(theta, phi):
    """The parallel-singularity margin (deg) of :func:`model.smg.kinematics.parallel_singularity_margin`."""
    u0x, u0y = np.cos(theta[0, 0]), np.sin(theta[0, 0])
    u1x, u1y = np.cos(theta[1, 0]), np.sin(theta[1, 0])
    t0, t1 = np.tan(theta[0, 2]), np.tan(theta[1, 2])
    ax, ay = t0 * u0x - t1 * u1x, t0 * u0y - t1 * u1y
    c = abs(ax * -np.sin(phi) + ay * np.cos(phi)) / np.sqrt(ax * ax + ay * ay)
    if c == c:
        c = min(max(c, 0.0), 1.0)
    return np.arccos(c) * _DEG


@jit
def _transfer_congruence(k, n, r0, r1, r2):
    """k (n, n), n = 6 or 12, in place: Tᵀ k T with T = diag(W, W), ``W [θ; δ] = [θ; δ + θ × r]``
    (3.10) at every 6-block: each θ column (row) gains r × its δ column (row)."""
    for e in range(n // 6):
        b = 6 * e
        for i in range(n):
            y0, y1, y2 = k[i, b + 3], k[i, b + 4], k[i, b + 5]
            k[i, b] += r1 * y2 - r2 * y1
            k[i, b + 1] += r2 * y0 - r0 * y2
            k[i, b + 2] += r0 * y1 - r1 * y0
    for e in range(n // 6):
        b = 6 * e
        for j in range(n):
            z0, z1, z2 = k[b + 3, j], k[b + 4, j], k[b + 5, j]
            k[b, j] += r1 * z2 - r2 * z1
            k[b + 1, j] += r2 * z0 - r0 * z2
            k[b + 2, j] += r0 * z1 - r1 * z0


@jit
def members_identical(kart, mem, active_only):
    """Whether the Π-joint's members (the active ones, with `active_only`; mem (M, 3) rows
    [ℓ s/2, b, active]) share one articulated matrix: kart (M, 12, 12) entry for entry (a NaN is
    never equal; no member or one: True, the closed form then being the sum itself)."""
    first = -1
    for m in range(kart.shape[0]):
        if active_only and mem[m, 2] == 0.0:
            continue
        if first < 0:
            first = m
            continue
        for i in range(12):
            for j in range(12):
                if kart[m, i, j] != kart[first, i, j]:
                    return False
    return True


@jit
def _pi_joint_limb(kart, mem, psi, link, grounded, length, work, out, same):
    """One Π-joint in the limb frame at short-side angle ψ (rad) and link angle θ (rad).

    kart (M, 12, 12) articulated members in the joint frame; mem (M, 3) rows [ℓ s/2, b, active];
    grounded: only body 2's 6×6 (body 1 held), referred to c2; length: the member length L (m)
    by which to scale kart given at unit length (`model.members.properties.length_scaling`:
    K(L) = D K(1) D, d = L^-1/2 for rotations and the axial displacement, L^-3/2 for the two
    transverse ones), NaN when kart is at its length.  out (n, n), n = 6 or 12; work (12, 12)
    scratch.  Joint frame → limb frame: R = [d, n × d, n] = [[c, s, 0], [0, 0, 1], [s, −c, 0]].

    Σ_m T_mᵀ K'_m T_m (3.29), K' = D K D, T_m the transfer (3.10) to member m's hinge point r_m.
    With `same` (every active member has the same K: :func:`members_identical`) the sum is taken
    in closed form: T = 1 + N(r) with N linear in r (each δ row feeds its θ row r ×), so
    ``Σ_m T_mᵀ K' T_m = M T(r̄)ᵀ K' T(r̄) + Σ_m N(δr_m)ᵀ K' N(δr_m)`` about the members' centroid r̄
    (δr_m = r_m − r̄: the cross terms vanish), and the last sum, in the θθ blocks only, is
    ``[δr]× K'_δδ [δr]×ᵀ`` summed, i.e. the centred second moments S = Σ δr δrᵀ contracted with
    K'_δδ: one pass instead of M (the weight M folded into D as √M), the same matrix to rounding."""
    n = 6 if grounded else 12
    off = 6 if grounded else 0
    for i in range(n):
        for j in range(n):
            out[i, j] = 0.0
    cq, sq = np.cos(psi), np.sin(psi)
    ne = n // 6
    # K(L) = D K(1) D folded into the two passes below: fr the rotations' and the axial
    # displacement's factor, ft the two transverse displacements' (1 when kart is at its length)
    fr = 1.0
    ft = 1.0
    if length == length:
        fr = 1.0 / np.sqrt(length)
        ft = fr / length
    first = -1
    count = 0
    if same:  # the members' centroid and centred second moments (ℓ s/2 along q, b along n)
        sa = 0.0
        sb = 0.0
        for m in range(kart.shape[0]):
            if mem[m, 2] != 0.0:
                if first < 0:
                    first = m
                count += 1
                sa += mem[m, 0]
                sb += mem[m, 1]
        if count == 0:
            return
        abar, bbar = sa / count, sb / count
        saa = 0.0
        sab = 0.0
        sbb = 0.0
        for m in range(kart.shape[0]):
            if mem[m, 2] != 0.0:
                da, db = mem[m, 0] - abar, mem[m, 1] - bbar
                saa += da * da
                sab += da * db
                sbb += db * db
    for m in range(kart.shape[0]):
        if same:
            if m != first:
                continue
            r0, r1, r2 = abar * cq, abar * sq, bbar
            w = np.sqrt(float(count))
            gr, gt = fr * w, ft * w
        else:
            if mem[m, 2] == 0.0:
                continue
            r0, r1, r2 = mem[m, 0] * cq, mem[m, 0] * sq, mem[m, 1]
            gr, gt = fr, ft
        km = kart[m]
        # (K D) T into work, D applied to the columns here and to the rows in the next pass: each θ
        # column gains r × its δ column (3.10)
        for i in range(n):
            ki = km[off + i]
            for e in range(ne):
                b = 6 * e
                y0, y1, y2 = gr * ki[off + b + 3], gt * ki[off + b + 4], gt * ki[off + b + 5]
                work[i, b] = gr * ki[off + b] + r1 * y2 - r2 * y1
                work[i, b + 1] = gr * ki[off + b + 1] + r2 * y0 - r0 * y2
                work[i, b + 2] = gr * ki[off + b + 2] + r0 * y1 - r1 * y0
                work[i, b + 3] = y0
                work[i, b + 4] = y1
                work[i, b + 5] = y2
        # out += Tᵀ D (K D T): each θ row gains r × its δ row
        for e in range(ne):
            b = 6 * e
            for j in range(n):
                z0, z1, z2 = gr * work[b + 3, j], gt * work[b + 4, j], gt * work[b + 5, j]
                out[b, j] += gr * work[b, j] + r1 * z2 - r2 * z1
                out[b + 1, j] += gr * work[b + 1, j] + r2 * z0 - r0 * z2
                out[b + 2, j] += gr * work[b + 2, j] + r0 * z1 - r1 * z0
                out[b + 3, j] += z0
                out[b + 4, j] += z1
                out[b + 5, j] += z2
    if same and count > 1:  # θθ blocks += Σ [δr]× K'_δδ [δr]×ᵀ = Σ_{a,a'} S_aa' ε_cad ε_c'a'd' K'_dd'
        s00, s01, s11 = cq * cq * saa, cq * sq * saa, sq * sq * saa
        s02, s12, s22 = cq * sab, sq * sab, sbb
        ft2, frt = ft * ft, fr * ft
        for e in range(ne):
            i0 = off + 6 * e + 3
            for e2 in range(ne):
                j0 = off + 6 * e2 + 3
                a00 = fr * fr * kart[first, i0, j0]
                a01 = frt * kart[first, i0, j0 + 1]
                a02 = frt * kart[first, i0, j0 + 2]
                a10 = frt * kart[first, i0 + 1, j0]
                a11 = ft2 * kart[first, i0 + 1, j0 + 1]
                a12 = ft2 * kart[first, i0 + 1, j0 + 2]
                a20 = frt * kart[first, i0 + 2, j0]
                a21 = ft2 * kart[first, i0 + 2, j0 + 1]
                a22 = ft2 * kart[first, i0 + 2, j0 + 2]
                # Σ_{a,a',d,d'} ε_cad ε_c'a'd' S_aa' A_dd' written out (S symmetric, A general;
                # expanded symbolically and checked against [r]× A [r]×ᵀ for S = r rᵀ)
                u, v = 6 * e, 6 * e2
                out[u, v] += a11 * s22 - a12 * s12 - a21 * s12 + a22 * s11
                out[u, v + 1] += -a10 * s22 + a12 * s02 + a20 * s12 - a22 * s01
                out[u, v + 2] += a10 * s12 - a11 * s02 - a20 * s11 + a21 * s01
                out[u + 1, v] += -a01 * s22 + a02 * s12 + a21 * s02 - a22 * s01
                out[u + 1, v + 1] += a00 * s22 - a02 * s02 - a20 * s02 + a22 * s00
                out[u + 1, v + 2] += -a00 * s12 + a01 * s02 + a20 * s01 - a21 * s00
                out[u + 2, v] += a01 * s12 - a02 * s11 - a11 * s02 + a12 * s01
                out[u + 2, v + 1] += -a00 * s12 + a02 * s01 + a10 * s02 - a12 * s00
                out[u + 2, v + 2] += a00 * s11 - a01 * s01 - a10 * s01 + a11 * s00
    c, s = np.cos(link), np.sin(link)
    for b in range(n // 3):  # rows: D K
        i = 3 * b
        for j in range(n):
            v0, v1, v2 = out[i, j], out[i + 1, j], out[i + 2, j]
            out[i, j] = c * v0 + s * v1
            out[i + 1, j] = v2
            out[i + 2, j] = s * v0 - c * v1
    for b in range(n // 3):  # columns: (D K) Dᵀ
        j = 3 * b
        for i in range(n):
            v0, v1, v2 = out[i, j], out[i, j + 1], out[i, j + 2]
            out[i, j] = c * v0 + s * v1
            out[i, j + 1] = v2
            out[i, j + 2] = s * v0 - c * v1


@jit
def _limb_condense(kp, kd, ox, oz, w, lx, ly, lz, e, x, kw, v, out):
    """One limb's 6×6 at the platform point (lx, ly, lz), limb frame; False if K_cc is singular.

    kp (6, 6) the proximal spring on the EB at O_J2; kd (12, 12) the distal joint between the EB
    (O_J2) and the WB (O_J3 = (ox, 0, oz)); the WB turns about e_z through A_J = O_J3 + w u
    (its screw at O_J3 s = [e_z; (0, −w, 0)]).  e, x, kw (6, 6), v (6,) scratch; out (6, 6)."""
    for i in range(6):
        for j in range(6):
            e[i, j] = kp[i, j] + kd[i, j]
            x[i, j] = kd[i, 6 + j]
            kw[i, j] = kd[6 + i, 6 + j]
    # s = [0, 0, 1, 0, −w, 0]: sᵀ F s (γ's diagonal, part of K_cc's scale)
    sfs = kw[2, 2] - w * (kw[2, 4] + kw[4, 2]) + w * w * kw[4, 4]
    scale = abs(sfs)
    for i in range(6):
        scale = max(scale, abs(e[i, i]))
    if not scale > 0:
        return False
    tol = 1e-13 * scale
    for p in range(6):  # elimination without pivoting (SPD), X = E⁻¹ C
        piv = e[p, p]
        if not piv > tol:
            return False
        for r in range(p + 1, 6):
            f = e[r, p] / piv
            for c in range(p + 1, 6):
                e[r, c] -= f * e[p, c]
            for c in range(6):
                x[r, c] -= f * x[p, c]
    for p in range(5, -1, -1):
        for c in range(6):
            acc = x[p, c]
            for j in range(p + 1, 6):
                acc -= e[p, j] * x[j, c]
            x[p, c] = acc / e[p, p]
    for i in range(6):  # K_w = F − Cᵀ X (the WB's grounded 6×6 at O_J3)
        for j in range(6):
            acc = kw[i, j]
            for t in range(6):
                acc -= kd[t, 6 + i] * x[t, j]
            kw[i, j] = acc
    for i in range(6):
        v[i] = kw[i, 2] - w * kw[i, 4]
    sig = v[2] - w * v[4]
    if not sig > tol:
        return False
    for i in range(6):
        for j in range(6):
            out[i, j] = kw[i, j] - v[i] * v[j] / sig
    _transfer_congruence(out, 6, ox - lx, -ly, oz - lz)  # referred to the platform point
    return True


@jit
def posture_item(g, pose, th, shear):
    """The posture of one design-pose: th (2, 4) the joint angles (rad), shear (2, 2) the shear
    angles (deg); returns the status up to the stiffness (0 ok, 1 invalid design, 2/3 unreachable,
    4..7 a Π-joint flattened)."""
    reach0, reach1 = _ik(g, pose, th)
    code = 0 if g[13] != 0.0 else STATUS_DESIGN
    if code == 0 and not reach0:
        code = STATUS_UNREACHABLE
    if code == 0 and not reach1:
        code = STATUS_UNREACHABLE + 1
    for j in range(2):
        for k in range(2):
            sh = th[j, 1 + k] - g[9 + 2 * j + k] - np.pi / 2
            shear[j, k] = sh * _DEG
            if code == 0 and abs(np.cos(sh)) < FLATTENED_TOL:
                code = STATUS_FLAT + 2 * j + k
    return code


@jit
def posture_ok(g, pose, ca, sa):
    """Whether :func:`posture_item` would return 0 (the design valid, both limbs reaching the pose,
    no Π-joint flattened), without the angles: the elbow's cos D and sin D = √(1 − cos² D) give
    cos θ2, sin θ2 and cos θ3, sin θ3 by the sum formulas (θ2 = atan2(v, r) + atan2(l3 sin D,
    l2 + l3 cos D), whose second vector has the length of the first), and the flattened test
    |cos(θ − α − 90°)| = |sin θ cos α − cos θ sin α| < FLATTENED_TOL; ca, sa (4,) the cosines and
    sines of α (limb I proximal, distal, limb II proximal, distal).  One square root and one
    division per limb instead of six inverse and direct trigonometric functions; the same verdict
    as :func:`posture_item`'s but at the tolerance's edge, where the two forms of the flattened
    quantity differ by their rounding: ~1e-16 in general, up to ~1e-11 with the elbow nearly folded
    (cos D ≈ −1, l2 ≈ l3), where the inverse kinematics itself is that ill-conditioned."""
    if g[13] == 0.0:
        return False
    l0, l1, a1, l2, l3, w_ii, a_ii, a_i, h = g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7], g[8]
    mx, my = np.cos(pose[3]), np.sin(pose[3])
    tx, ty, tz = pose[0], pose[1], pose[2] - h
    for j in range(2):
        arm = -a_i if j == 0 else a_ii
        dx = tx + arm * mx - (0.0 if j == 0 else l0)
        dy = ty + arm * my
        rho = np.hypot(dx, dy)
        r = rho - l1 - (0.0 if j == 0 else w_ii)
        v = tz - a1
        c = (r * r + v * v - l2 * l2 - l3 * l3) / (2 * l2 * l3)
        if not (np.isfinite(c) and abs(c) < 1.0 - 1e-12 and rho > 1e-12):
            return False
        s = np.sqrt(1.0 - c * c)
        p, q = l2 + l3 * c, l3 * s
        inv = 1.0 / (r * r + v * v)
        c2, s2 = (r * p - v * q) * inv, (v * p + r * q) * inv
        c3, s3 = c2 * c + s2 * s, s2 * c - c2 * s
        if abs(s2 * ca[2 * j] - c2 * sa[2 * j]) < FLATTENED_TOL:
            return False
        if abs(s3 * ca[2 * j + 1] - c3 * sa[2 * j + 1]) < FLATTENED_TOL:
            return False
    return True


@jit
def smg_stiffness_batch(geo, kart_p, mem_p, kart_d, mem_d, lengths, poses, k_out, theta_out, shear_out, margin_out,
                        code_out):
    """The SMG's 6×6 at P and indices for nd designs × npose poses.

    geo (nd, 14) rows of `GEO_FIELDS`; kart_p (nd, Mp, 12, 12), kart_d (nd, Md, 12, 12) the
    articulated members of the proximal and distal Π-joints (joint frame), mem_p (nd, Mp, 3),
    mem_d (nd, Md, 3) rows [ℓ s/2, b, active]; or kart_p, kart_d (1, M, 12, 12) shared at unit
    length, scaled to lengths (nd, 2) = (l2, l3) (NaN: not shared); poses (1 or nd, npose, 4) (x, y, z, φ).
    Writes k_out (nd, npose, 6, 6) (NaN unless ok), theta_out (nd, npose, 2, 4) rad,
    shear_out (nd, npose, 2, 2) deg, margin_out (nd, npose) the singularity margin (deg), and
    code_out (nd, npose) the status (module doc)."""
    nd = geo.shape[0]
    npose = poses.shape[1]
    shared = poses.shape[0] == 1
    work = np.empty((12, 12))
    kp = np.empty((6, 6))
    kd = np.empty((12, 12))
    e = np.empty((6, 6))
    x = np.empty((6, 6))
    kw = np.empty((6, 6))
    kl = np.empty((6, 6))
    kt = np.zeros((6, 6))
    v6 = np.empty(6)
    all_p = kart_p.shape[0] == 1 and nd > 0 and members_identical(kart_p[0], mem_p[0], False)
    all_d = kart_d.shape[0] == 1 and nd > 0 and members_identical(kart_d[0], mem_d[0], False)
    for d in range(nd):
        g = geo[d]
        dk = 0 if kart_p.shape[0] == 1 else d
        same_p = all_p or members_identical(kart_p[dk], mem_p[d], True)
        same_d = all_d or members_identical(kart_d[dk], mem_d[d], True)
        for ip in range(npose):
            pose = poses[0 if shared else d, ip]
            th = theta_out[d, ip]
            code = posture_item(g, pose, th, shear_out[d, ip])
            margin_out[d, ip] = _margin_deg(th, pose[3])
            ko = k_out[d, ip]
            if code == 0:
                for i in range(6):
                    for jj in range(6):
                        kt[i, jj] = 0.0
                l0, l1, a1, l2, l3 = g[0], g[1], g[2], g[3], g[4]
                for j in range(2):
                    t1, t2, t3 = th[j, 0], th[j, 1], th[j, 2]
                    _pi_joint_limb(kart_p[dk], mem_p[d], t2 - g[9 + 2 * j], t2, True, lengths[d, 0], work, kp, same_p)
                    _pi_joint_limb(kart_d[dk], mem_d[d], t3 - g[10 + 2 * j], t3, False, lengths[d, 1], work, kd, same_d)
                    c1, s1 = np.cos(t1), np.sin(t1)
                    px = pose[0] - (0.0 if j == 0 else l0)
                    py, pz = pose[1], pose[2]
                    lx, ly = c1 * px + s1 * py, -s1 * px + c1 * py  # P in the limb frame
                    ox = l1 + l2 * np.cos(t2) + l3 * np.cos(t3)
                    oz = a1 + l2 * np.sin(t2) + l3 * np.sin(t3)
                    w = 0.0 if j == 0 else g[5]
                    if not _limb_condense(kp, kd, ox, oz, w, lx, ly, pz, e, x, kw, v6, kl):
                        code = STATUS_SINGULAR
                        break
                    for b in range(2):  # to F0: rows then columns, R_z(θ1)
                        i = 3 * b
                        for jj in range(6):
                            v0, v1 = kl[i, jj], kl[i + 1, jj]
                            kl[i, jj] = c1 * v0 - s1 * v1
                            kl[i + 1, jj] = s1 * v0 + c1 * v1
                    for b in range(2):
                        jj = 3 * b
                        for i in range(6):
                            v0, v1 = kl[i, jj], kl[i, jj + 1]
                            kl[i, jj] = c1 * v0 - s1 * v1
                            kl[i, jj + 1] = s1 * v0 + c1 * v1
                    for i in range(6):
                        for jj in range(6):
                            kt[i, jj] += kl[i, jj]
            if code == 0:
                for i in range(6):
                    for jj in range(6):
                        v = 0.5 * (kt[i, jj] + kt[jj, i])
                        if not np.isfinite(v):
                            code = STATUS_SINGULAR
                        ko[i, jj] = v
            if code != 0:
                for i in range(6):
                    for jj in range(6):
                        ko[i, jj] = np.nan
            code_out[d, ip] = code
