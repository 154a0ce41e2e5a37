"""The Delta's fast path, compiled: closed-form inverse kinematics (DELTA.md §2), each limb's
closed-form condensation to the TCP (DELTA.md §3, :mod:`model.delta.fast`) and the 6×6 with its
indices (thesis (3.40), (3.42)–(3.49)), design-pose by design-pose.  The same algorithm as the
NumPy reference (:func:`model.delta.analysis.delta_stiffness` with ``SMG_KERNELS=numpy``), which
the tests compare it with (1e-12 scaled):

* per limb k: the upper arm's Euler–Bernoulli 12×12 (3.12)–(3.14) between B_k and E_k turned to
  F0 (axes x = d_a, z = t_k); each bar as its axial spring EA/L_b along its unit direction b,
  ``g_E = [(a − E) × b; b]``, ``g_P = [(c − P) × b; b]``; with a finite actuator stiffness k_θ the
  shaft's angle γ (twist s = [t_k; 0] at B_k) as a seventh condensed coordinate;
* the elbow (and γ) condensed by elimination without pivoting with the reference's pivot test
  (``pivot > 1e-13 max diag``), ``K_limb = K_PP − K_PE A⁻¹ K_EP``, the coupling of rank two
  (``K_PE = −k_b G_P G_Eᵀ``, the bars' screws as columns): ``K_PP − k_b² G_P (G_Eᵀ A⁻¹ G_E) G_Pᵀ``,
  two right-hand sides; the 6×6 the limbs' sum;
* the platform "unheld" test of :func:`model.structure.unheld` (the least eigenvalue of
  ``D^-½ K D^-½`` below UNHELD_TOL) as Sylvester's inertia: ``D^-½ K D^-½ − UNHELD_TOL·1`` is not
  positive definite, i.e. a pivot of its elimination is not positive.

Per-design row of `dgeo` (`DGEO_FIELDS`): R, L_a, L_b, w, r, h (m), the arm's EA (N), GJ, EI_n,
EI_p (N·m²), the bars' EA (N), the actuator stiffness (N·m/rad, NaN: rigid).  Status codes: 0 ok,
1 out of reach, 2 singular (a mechanism), 3 the platform unheld.
"""

from __future__ import annotations

import numpy as np

from ._jit import jit

__all__ = ["delta_stiffness_batch", "DGEO_FIELDS", "UNHELD_TOL", "REACH_TOL"]

DGEO_FIELDS = ("base_radius", "upper_arm", "forearm", "bar_spacing", "platform_radius", "tool_offset",
               "arm_ea", "arm_gj", "arm_ei_n", "arm_ei_p", "bar_ea", "actuator")
UNHELD_TOL = 1e-9  # = model.structure.UNHELD_TOL (checked by the tests)
REACH_TOL = 1e-9  # = model.delta.kinematics.REACH_TOL
_TWO_PI = 2.0 * np.pi


@jit
def _ik(g, p, u, theta):
    """θ (3,) for TCP position p (3,) (NaN if out of reach); returns whether reachable."""
    big_r, la, lb, r, h = g[0], g[1], g[2], g[4], g[5]
    pcx, pcy, pcz = p[0], p[1], p[2] - h
    ok = True
    for k in range(3):
        dx = (pcx + r * u[k, 0]) - big_r * u[k, 0]
        dy = (pcy + r * u[k, 1]) - big_r * u[k, 1]
        dz = (pcz + r * u[k, 2]) - big_r * u[k, 2]
        a = dx * u[k, 0] + dy * u[k, 1] + dz * u[k, 2]
        c = dz
        rho = np.hypot(a, c)
        kk = (dx * dx + dy * dy + dz * dz + la * la - lb * lb) / (2 * la)
        ratio = kk / rho if rho != 0.0 else (np.nan if kk == 0.0 else np.inf * kk)
        if not abs(ratio) < 1 - REACH_TOL:
            ok = False
        rc = min(max(ratio, -1.0), 1.0) if ratio == ratio else ratio
        t = np.arctan2(c, a) - np.arccos(rc) + np.pi
        m = np.fmod(t, _TWO_PI)
        if m < 0.0:
            m += _TWO_PI
        theta[k] = m - np.pi
    if not ok:
        for k in range(3):
            theta[k] = np.nan
    return ok


@jit
def _beam_local(L, ea, gj, ei_y, ei_z, kl):
    """The Euler–Bernoulli 12×12 (3.12)–(3.14) in the member frame, [θi; δi; θj; δj] (as
    :func:`model.springs.beam_stiffness_local`)."""
    for i in range(12):
        for j in range(12):
            kl[i, j] = 0.0
    ax = ea / L
    to = gj / L
    z12, z6, z4, z2 = 12 * ei_z / L**3, 6 * ei_z / L**2, 4 * ei_z / L, 2 * ei_z / L
    y12, y6, y4, y2 = 12 * ei_y / L**3, 6 * ei_y / L**2, 4 * ei_y / L, 2 * ei_y / L
    kl[3, 3], kl[3, 9], kl[9, 9] = ax, -ax, ax
    kl[0, 0], kl[0, 6], kl[6, 6] = to, -to, to
    kl[4, 4], kl[4, 2], kl[4, 10], kl[4, 8] = z12, z6, -z12, z6
    kl[2, 2], kl[2, 10], kl[2, 8] = z4, -z6, z2
    kl[10, 10], kl[10, 8], kl[8, 8] = z12, -z6, z4
    kl[5, 5], kl[5, 1], kl[5, 11], kl[5, 7] = y12, -y6, -y12, -y6
    kl[1, 1], kl[1, 11], kl[1, 7] = y4, y6, y2
    kl[11, 11], kl[11, 7], kl[7, 7] = y12, y6, y4
    for i in range(12):
        for j in range(i + 1, 12):
            v = kl[i, j] if kl[i, j] != 0.0 else kl[j, i]
            kl[i, j] = v
            kl[j, i] = v


@jit
def arm_frame(theta, u, t, rot):
    """The upper arm's member frame at shoulder angle θ (rad): rot (3, 3) its axes in F0 as columns
    (x along the arm cos θ u + sin θ e_z, z the motor axis t, y = z × x); u, t (3,) the limb's
    radial and motor axes.  Returns the arm's direction and t."""
    ct, st = np.cos(theta), np.sin(theta)
    xa0, xa1, xa2 = ct * u[0], ct * u[1], ct * u[2] + st
    z0, z1, z2 = t[0], t[1], t[2]
    rot[0, 0], rot[1, 0], rot[2, 0] = xa0, xa1, xa2
    rot[0, 1], rot[1, 1], rot[2, 1] = z1 * xa2 - z2 * xa1, z2 * xa0 - z0 * xa2, z0 * xa1 - z1 * xa0
    rot[0, 2], rot[1, 2], rot[2, 2] = z0, z1, z2
    return xa0, xa1, xa2, z0, z1, z2


@jit
def bar_screws(e0, e1, e2, c0, c1, c2, p, off, z0, z1, z2, ge, gp):
    """One bar of a limb's parallelogram, from the elbow point E + o to the platform point C + o
    (o = off · t, t = (z0, z1, z2) the motor axis; E, C, p in F0): its unit line as the screws
    ge (6,) at E ([o × b; b]) and gp (6,) at the platform centre p ([(C + o − p) × b; b]).  Returns
    C + o − p (m)."""
    o0, o1, o2 = off * z0, off * z1, off * z2
    d0, d1, d2 = c0 - e0, c1 - e1, c2 - e2
    nrm = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    b0, b1, b2 = d0 / nrm, d1 / nrm, d2 / nrm
    ge[0], ge[1], ge[2] = o1 * b2 - o2 * b1, o2 * b0 - o0 * b2, o0 * b1 - o1 * b0
    ge[3], ge[4], ge[5] = b0, b1, b2
    r0, r1, r2 = c0 + o0 - p[0], c1 + o1 - p[1], c2 + o2 - p[2]
    gp[0], gp[1], gp[2] = r1 * b2 - r2 * b1, r2 * b0 - r0 * b2, r0 * b1 - r1 * b0
    gp[3], gp[4], gp[5] = b0, b1, b2
    return r0, r1, r2


@jit
def shaft_coupling(kl, rot, z0, z1, z2, w, cpl):
    """The arm's coupling to a compliant actuator's shaft angle γ: with s = [t; 0] the shaft's twist
    at B (t = (z0, z1, z2) the motor axis in F0), cpl (6,) = K_EB s in F0 (the elbow's rows) and the
    returned sᵀ K_BB s, from the member-frame 12×12 kl and rot (3, 3) its axes in F0 (columns);
    w (≥ 3,) scratch (Rᵀ t, the twist in the member frame)."""
    for i in range(3):
        w[i] = rot[0, i] * z0 + rot[1, i] * z1 + rot[2, i] * z2
    # D_E kl[E, B] D_Bᵀ s = D_E (kl[E, B] w), and sᵀ K_BB s = wᵀ kl[B, B] w
    for bi in range(2):
        v0 = 0.0
        v1 = 0.0
        v2 = 0.0
        for q in range(3):
            v0 += kl[6 + 3 * bi, q] * w[q]
            v1 += kl[7 + 3 * bi, q] * w[q]
            v2 += kl[8 + 3 * bi, q] * w[q]
        for i in range(3):
            cpl[3 * bi + i] = rot[i, 0] * v0 + rot[i, 1] * v1 + rot[i, 2] * v2
    sbs = 0.0
    for i in range(3):
        for j in range(3):
            sbs += w[i] * kl[i, j] * w[j]
    return sbs


@jit
def _rot_block(rot, kl, r0, c0, out, o_r, o_c):
    """out[o_r:o_r+3, o_c:o_c+3] = R kl[r0:r0+3, c0:c0+3] Rᵀ."""
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for a in range(3):
                ra = rot[i, a]
                if ra == 0.0:
                    continue
                s = 0.0
                for b in range(3):
                    s += kl[r0 + a, c0 + b] * rot[j, b]
                acc += ra * s
            out[o_r + i, o_c + j] = acc


@jit
def _solve_spd(a, n, rhs, m):
    """a (≥n, ≥n) x = rhs (≥n, m) in place (rhs becomes x) by elimination without pivoting;
    False when a pivot is not above 1e-13 of the largest |diagonal| (a mechanism)."""
    scale = 0.0
    for i in range(n):
        scale = max(scale, abs(a[i, i]))
    if not scale > 0:
        return False
    for p in range(n):
        piv = a[p, p]
        if not piv > 1e-13 * scale:
            return False
        for r in range(p + 1, n):
            f = a[r, p] / piv
            for c in range(p + 1, n):
                a[r, c] -= f * a[p, c]
            for c in range(m):
                rhs[r, c] -= f * rhs[p, c]
    for p in range(n - 1, -1, -1):
        for c in range(m):
            acc = rhs[p, c]
            for j in range(p + 1, n):
                acc -= a[p, j] * rhs[j, c]
            rhs[p, c] = acc / a[p, p]
    return True


@jit
def _unheld(k, s):
    """Whether D^-½ K D^-½ (D = diag K, zeros as 1) has an eigenvalue below UNHELD_TOL: some
    pivot of the elimination of D^-½ K D^-½ − UNHELD_TOL·1 is not positive.  s (6, 6) scratch."""
    d = np.empty(6)
    for i in range(6):
        v = np.sqrt(abs(k[i, i]))
        d[i] = v if v > 0 else 1.0
    for i in range(6):
        for j in range(6):
            s[i, j] = k[i, j] / (d[i] * d[j])
        s[i, i] -= UNHELD_TOL
    for p in range(6):
        piv = s[p, p]
        if not piv > 0.0:
            return True
        for r in range(p + 1, 6):
            f = s[r, p] / piv
            for c in range(p + 1, 6):
                s[r, c] -= f * s[p, c]
    return False


@jit
def delta_stiffness_batch(dgeo, u, t, poses, k_out, theta_out, code_out):
    """The Delta's 6×6 at the TCP and indices for nd designs × npose poses.

    dgeo (nd, 12) rows of `DGEO_FIELDS`; u, t (3, 3) the limbs' radial and motor axes (rows);
    poses (1 or nd, npose, 3) TCP positions (m).  Writes k_out (nd, npose, 6, 6) (NaN unless
    ok), theta_out (nd, npose, 3) (rad, NaN unless ok), code_out (nd, npose) the status (module
    doc).  The indices are :func:`model.kernels.indices.indices_batch`'s, called after it (see
    :mod:`model.kernels.smg` on why not from here)."""
    nd = dgeo.shape[0]
    npose = poses.shape[1]
    shared = poses.shape[0] == 1
    kl = np.empty((12, 12))
    rot = np.empty((3, 3))
    a = np.empty((7, 7))
    x = np.empty((7, 6))
    ges = np.empty((6, 2))
    gps = np.empty((6, 2))
    kt = np.empty((6, 6))
    sc = np.empty((6, 6))
    ge = np.empty(6)
    gp = np.empty(6)
    w7 = np.empty(6)
    cpl = np.empty(6)
    for d in range(nd):
        g = dgeo[d]
        big_r, la, lb, half_w, r, h = g[0], g[1], g[2], 0.5 * g[3], g[4], g[5]
        k_theta = g[11]
        shaft = np.isfinite(k_theta)
        n = 7 if shaft else 6
        kb = g[10] / lb
        _beam_local(la, g[6], g[7], g[9], g[8], kl)  # the upper arm in its frame: one per design
        for ip in range(npose):
            p = poses[0 if shared else d, ip]
            th = theta_out[d, ip]
            code = 0 if _ik(g, p, u, th) else 1
            if code == 0:
                for i in range(6):
                    for j in range(6):
                        kt[i, j] = 0.0
                pcz = p[2] - h
                for k in range(3):
                    xa0, xa1, xa2, z0, z1, z2 = arm_frame(th[k], u[k], t[k], rot)
                    for bi in range(2):  # the elbow's block of the arm, in F0
                        for bj in range(2):
                            _rot_block(rot, kl, 6 + 3 * bi, 6 + 3 * bj, a, 3 * bi, 3 * bj)
                    e0 = big_r * u[k, 0] + la * xa0
                    e1 = big_r * u[k, 1] + la * xa1
                    e2 = big_r * u[k, 2] + la * xa2
                    c0, c1, c2 = p[0] + r * u[k, 0], p[1] + r * u[k, 1], pcz + r * u[k, 2]
                    for sg in range(2):  # the bars' screws: G_E, G_P (6, 2) as x's and gps's columns
                        bar_screws(e0, e1, e2, c0, c1, c2, p, (1.0 if sg == 0 else -1.0) * half_w, z0, z1, z2,
                                   ge, gp)
                        for i in range(6):
                            x[i, sg] = ge[i]
                            ges[i, sg] = ge[i]
                            gps[i, sg] = gp[i]
                            for j in range(6):
                                a[i, j] += kb * ge[i] * ge[j]
                                kt[i, j] += kb * gp[i] * gp[j]  # K_PP
                    x[6, 0] = 0.0  # γ's row of G_E
                    x[6, 1] = 0.0
                    if shaft:  # γ: coupling K_EB s and sᵀ K_BB s + k_θ, s = [t; 0] at B
                        sbs = shaft_coupling(kl, rot, z0, z1, z2, w7, cpl)
                        for i in range(6):
                            a[i, 6] = cpl[i]
                            a[6, i] = cpl[i]
                        a[6, 6] = sbs + k_theta
                    # K_PE = −k_b G_P G_Eᵀ has rank two: K_PE A⁻¹ K_EP = k_b² G_P (G_Eᵀ A⁻¹ G_E) G_Pᵀ
                    if not _solve_spd(a, n, x, 2):
                        code = 2
                        break
                    s00 = s01 = s10 = s11 = 0.0
                    for i in range(6):  # S = G_Eᵀ A⁻¹ G_E (γ's row of G_E is 0)
                        s00 += ges[i, 0] * x[i, 0]
                        s01 += ges[i, 0] * x[i, 1]
                        s10 += ges[i, 1] * x[i, 0]
                        s11 += ges[i, 1] * x[i, 1]
                    kb2 = kb * kb
                    for i in range(6):
                        p0, p1 = gps[i, 0], gps[i, 1]
                        r0 = kb2 * (p0 * s00 + p1 * s10)
                        r1 = kb2 * (p0 * s01 + p1 * s11)
                        for j in range(6):
                            kt[i, j] -= r0 * gps[j, 0] + r1 * gps[j, 1]
            ko = k_out[d, ip]
            if code == 0:
                for i in range(6):
                    for j in range(6):
                        v = 0.5 * (kt[i, j] + kt[j, i])
                        if not np.isfinite(v):
                            code = 2
                        ko[i, j] = v
            if code == 0 and _unheld(ko, sc):
                code = 3
            if code != 0:
                for i in range(6):
                    for j in range(6):
                        ko[i, j] = np.nan
                for i in range(3):
                    th[i] = np.nan
            code_out[d, ip] = code
