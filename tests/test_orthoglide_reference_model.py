"""Self-checks of the independent OpenSees reference model of the Orthoglide (tests/reference/orthoglide_opensees.py).

These use no project code: every expected value is derived here by hand from docs/robots/orthoglide.md
and MODEL.md (closed-form IK, the stiffness at home in closed form, the members' axial part of K,
a hand assembly of the whole structure from Euler–Bernoulli members with explicit hinge
coordinates, rigid-body mass matrices).  Conventions: SAD [θ; δ], wrench [n; f], SI units,
F0 with Z down; limbs 0, 1, 2 here are the spec's 1, 2, 3.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from reference import orthoglide_opensees as om

_JSON = Path(__file__).resolve().parent / "reference" / "orthoglide-reference.json"
# orthoglide.md §5, written out again here (the test checks the JSON against it)
L, C_OFF, S = 0.31, 0.05, 0.08
E_AL, G_AL, RHO_AL = 69e9, 26e9, 2700.0
B_N, H_P, T_W = 0.020, 0.030, 0.002
EX, EY, EZ = np.eye(3)
E_AXES, Q_AXES = (EX, EY, EZ), (EZ, EX, EY)
POSES = [(0.0, 0.0, 0.0), (0.02, -0.03, 0.04), (0.06, 0.0, -0.04), (-0.05, 0.07, 0.02)]
# the cyclic permutation x -> y -> z -> x of F0's axes
R_CYC = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
R6 = sla.block_diag(R_CYC, R_CYC)


@pytest.fixture(scope="module")
def ref():
    d = om.load_orthoglide(_JSON)
    g = d["geometry"]
    assert (g["leg_length"], g["platform_offset"], g["spacing"]) == (L, C_OFF, S)
    sec = d["member"]["section"]
    assert (sec["kind"], sec["width_n"], sec["depth_p"], sec["wall"]) == ("rect_tube", B_N, H_P, T_W)
    mat = d["materials"][sec["material"]]
    assert (mat["E"], mat["G"], mat["rho"]) == (E_AL, G_AL, RHO_AL)
    assert d["actuator"]["stiffness"] is None
    assert d["reference_pose"] == {"x": 0.02, "y": -0.03, "z": 0.04}
    return d


def variant(d, *, k_rho=None, bend_scale=None, masses=None):
    """A copy of design d with actuator stiffness k_rho, or the member's EI_n, EI_p, GJ scaled by
    bend_scale (EA and mu kept) as an ``explicit`` section, or body masses replaced."""
    d = copy.deepcopy(d)
    if k_rho is not None:
        d["actuator"]["stiffness"] = k_rho
    if bend_scale is not None:
        d["name"] += f"-bend{bend_scale:g}"
        p = hand_section()
        d["member"]["section"] = {"kind": "explicit", "EA": p["EA"], "mu": p["mu"],
                                  "EI_n": p["EI_n"] * bend_scale, "EI_p": p["EI_p"] * bend_scale,
                                  "GJ": p["GJ"] * bend_scale}
    if masses is not None:
        for name, (m, inertia) in masses.items():
            d["bodies"][name] = {"mass": m, "inertia_diag": list(inertia)}
    return d


def scaled_error(k, k_ref) -> float:
    """max |K − K_ref|_ij / sqrt(K_ref,ii K_ref,jj): a unit-free relative error of a stiffness."""
    dg = np.sqrt(np.abs(np.diag(k_ref)))
    return float(np.max(np.abs(k - k_ref) / np.outer(dg, dg)))


def cpm(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def hand_section(d=None):
    """rect_tube 20 (n) × 30 (p) × 2 mm, MODEL.md §10, by hand (or a design's explicit section)."""
    if d is not None and d["member"]["section"]["kind"] == "explicit":
        return dict(d["member"]["section"])
    b, h, t = B_N, H_P, T_W
    A = b * h - (b - 2 * t) * (h - 2 * t)
    In = (b * h**3 - (b - 2 * t) * (h - 2 * t) ** 3) / 12
    Ip = (h * b**3 - (h - 2 * t) * (b - 2 * t) ** 3) / 12
    J = 4 * ((b - t) * (h - t)) ** 2 * t / (2 * (b - t) + 2 * (h - t))
    return {"EA": E_AL * A, "EI_n": E_AL * In, "EI_p": E_AL * Ip, "GJ": G_AL * J, "mu": RHO_AL * A}


def hand_limbs(P):
    """Per limb (e, q, B, C, d, n, [hinge_B+, hinge_B−], [hinge_C+, hinge_C−], rho), orthoglide.md §2–3."""
    P = np.asarray(P, float)
    out = []
    for e, q in zip(E_AXES, Q_AXES):
        perp = P - (P @ e) * e
        rho = P @ e + L - math.sqrt(L * L - perp @ perp)
        B = (rho + C_OFF - L) * e
        C = P + C_OFF * e
        d = (C - B) / L
        n = np.cross(q, d) / np.linalg.norm(np.cross(q, d))
        out.append((e, q, B, C, d, n, [B + S / 2 * q, B - S / 2 * q], [C + S / 2 * q, C - S / 2 * q], rho))
    return out


# ---------------------------------------------------------------------------------------------
# (1) inverse kinematics and the cycle
# ---------------------------------------------------------------------------------------------

def test_ik_closed_form_and_lengths(ref):
    rho, ok = om.inverse_kinematics(ref, (0.0, 0.0, 0.0))
    assert ok and np.all(rho == 0.0)
    _t, cyc = om.cycle_poses(ref, 11)
    for P in [*POSES, *cyc, (0.1, -0.12, 0.15), (0.0, 0.25, -0.1)]:
        g = om.limb_geometry(ref, P)
        for i, (e, q, B, C, _dd, n, hb, hc, rho_h) in enumerate(hand_limbs(P)):
            assert g["rho"][i] == pytest.approx(rho_h, abs=1e-14)
            assert np.linalg.norm(g["C"][i] - g["B"][i]) == pytest.approx(L, abs=1e-12)
            assert np.allclose(g["B"][i], B, atol=1e-15) and np.allclose(g["C"][i], C, atol=1e-15)
            assert (g["C"][i] - g["B"][i]) @ e > 0  # the branch of orthoglide.md §3
            assert abs(g["n"][i] @ g["d"][i]) < 1e-14 and abs(g["n"][i] @ q) < 1e-14
            assert np.allclose(g["n"][i], n, atol=1e-14)
            for j in range(2):  # the members' length is L, their ends on the R axes
                assert np.linalg.norm(g["hinge_C"][i, j] - g["hinge_B"][i, j]) == pytest.approx(L, abs=1e-12)
                assert np.allclose(g["hinge_B"][i, j], hb[j], atol=1e-15)
                assert np.allclose(g["hinge_C"][i, j], hc[j], atol=1e-15)
                assert np.linalg.norm(np.cross(g["hinge_C"][i, j] - g["C"][i], q)) < 1e-15
    # unreachable once |P_⊥,i| >= L for some limb
    assert om.inverse_kinematics(ref, (0.0, 0.31, 0.0))[1] is False  # limb 1: |P_⊥| = L
    assert om.inverse_kinematics(ref, (0.3, 0.0, 0.1))[1] is False   # limb 2: sqrt(0.1) > L
    assert om.inverse_kinematics(ref, (0.0, 0.309, 0.0))[1] is True
    rho, ok = om.inverse_kinematics(ref, (0.22, 0.22, 0.0))  # limb 3 only: |P_⊥,3| = 0.311 > L
    assert not ok and np.isnan(rho[2]) and not np.isnan(rho[0]) and not np.isnan(rho[1])
    with pytest.raises(ValueError):
        om.limb_geometry(ref, (0.0, 0.31, 0.0))


def test_cycle_poses(ref):
    """MODEL.md §7 without rotation, relative to the reference pose."""
    t, P = om.cycle_poses(ref, 101)
    x0, y0, z0 = 0.02, -0.03, 0.04
    assert t[0] == 0.0 and t[-1] == 0.5
    assert P[0].tolist() == pytest.approx([x0, y0 - 0.15, z0], abs=1e-15)
    assert P[50].tolist() == pytest.approx([x0, y0 + 0.15, z0], abs=1e-15)
    assert P[25].tolist() == pytest.approx([x0, y0, z0 - 0.025], abs=1e-14)
    assert np.allclose(P, P[::-1], atol=1e-15)
    tt = np.linspace(0.06, 0.19, 14)
    y, w = om.cycle_offsets(tt)
    assert np.allclose(np.diff(y) / np.diff(tt), 1.5, rtol=1e-12) and np.all(w == 1.0)
    assert all(om.inverse_kinematics(ref, p)[1] for p in P)


# ---------------------------------------------------------------------------------------------
# (2) symmetry, symmetry of K, positive definiteness
# ---------------------------------------------------------------------------------------------

def test_cyclic_symmetry_and_definiteness(ref):
    for d in (ref, variant(ref, k_rho=2.0e6)):
        K0 = om.cartesian_stiffness(d, (0.0, 0.0, 0.0))
        assert scaled_error(R6 @ K0 @ R6.T, K0) < 1e-8
        Pr = (0.02, -0.03, 0.04)
        K = om.cartesian_stiffness(d, Pr)
        # the image pose: K(R P) = R K(P) Rᵀ
        assert scaled_error(om.cartesian_stiffness(d, R_CYC @ np.array(Pr)), R6 @ K @ R6.T) < 1e-8
        for Kx in (K0, K):
            ev = np.linalg.eigvalsh(0.5 * (Kx + Kx.T))
            assert scaled_error(Kx.T, Kx) < 1e-12
            assert ev[0] > 1e-6 * ev[-1]  # positive definite: the platform only translates
        # the plain OpenSees model (unit loads, penalty joints): symmetric to round-off, same K
        for P in ((0.0, 0.0, 0.0), Pr):
            Kp = om.cartesian_stiffness(d, P, method="penalty")
            assert scaled_error(Kp.T, Kp) < 1e-6
            assert scaled_error(Kp, om.cartesian_stiffness(d, P)) < 1e-6


# ---------------------------------------------------------------------------------------------
# (3) closed forms: the home pose, and the members' axial part at every pose
# ---------------------------------------------------------------------------------------------

def home_stiffness(p, k_rho=None):
    """K at home, by hand: blockdiag(k_r 1, k_t 1).

    At home limb i's members run along d = e_i at ±(s/2)q_i with n = q_i × e_i, p = n × d.  Their
    ends lie on the R axes, so the blocks' rotations about q_i move no hinge point, and a member's
    elongation is e_i·(δ + θ × (c e_i ± (s/2) q_i)) = δ_i ± (s/2) θ·(q_i × e_i) (minus the slider's
    travel).  Energies, condensing the blocks' angles and the hinges:
    - δ: limb i stretches its two members (2EA/L, in series with k_ρ); δ ⟂ e_i is a free motion of
      limb i (translation along n: R_i,1 turns; along p: the parallelogram shears), so k_t = 2EA/L.
    - θ about q_i: a free motion of limb i (R_i,1 and R_i,2);
      θ about n_i = q_i × e_i: the members' elongations ±(s/2)θ: EA s²/(2L);
      θ about d_i = e_i: each member twists by θ (GJ/L) and its ends move by ∓(s/2)θ along n
      (out-of-plane bending, 12 EI_p/L³ with end rotations condensed to zero by antisymmetry):
      2GJ/L + 24 EI_p (s/2)²/L³ (VALIDATION-NOTES.md).  {d_i, n_i} over the three limbs cover each
      axis once as d and once as n, so k_r = 2GJ/L + 6 EI_p s²/L³ + EA s²/(2L), isotropic.
    - no coupling: the axial terms separate (±), and the bending part is a PSD form vanishing for
      every pure translation, so its cross block is zero too.
    """
    kt = 2 * p["EA"] / L
    if k_rho is not None:
        kt = 1.0 / (1.0 / kt + 1.0 / k_rho)
    kr = 2 * p["GJ"] / L + 6 * p["EI_p"] * S**2 / L**3 + p["EA"] * S**2 / (2 * L)
    return np.diag([kr] * 3 + [kt] * 3)


def axial_stiffness(d, P, k_rho=None):
    """The members' axial part of K, which is all of K12 and K22 (rigid or compliant actuators).

    Member (i, ±) elongates by g·u − (d_i·e_i) ρ_i with g = [(h_C − P) × d_i; d_i] (its ends lie on
    the R axes, so no block angle moves them); energy Σ ½ (EA/L) e² + Σ ½ k_ρ ρ², ρ condensed.
    The bending/torsion energy vanishes for every pure translation of the platform (each limb
    lets it translate ⟂ d_i freely and stretches only axially along d_i), so, being PSD, it adds
    to K11 only.
    """
    p = hand_section(d)
    ka = p["EA"] / L
    nq = 6 + (3 if k_rho is not None else 0)
    K = np.zeros((nq, nq))
    for i, (e, _q, _B, _C, dd, _n, _hb, hc, _r) in enumerate(hand_limbs(P)):
        for h in hc:
            g = np.zeros(nq)
            g[:3], g[3:6] = np.cross(h - np.asarray(P, float), dd), dd
            if k_rho is not None:
                g[6 + i] = -(dd @ e)
            K += ka * np.outer(g, g)
        if k_rho is not None:
            K[6 + i, 6 + i] += k_rho
    if k_rho is None:
        return K
    return K[:6, :6] - K[:6, 6:] @ np.linalg.solve(K[6:, 6:], K[6:, :6])


def test_section_properties_by_hand(ref):
    p = om.section_properties(ref["member"]["section"], ref["materials"])
    h = hand_section()
    for key in ("EA", "EI_n", "EI_p", "GJ", "mu"):
        assert p[key] == pytest.approx(h[key], rel=1e-13), key
    # the numbers: A = 184 mm², I_n = 2.15653e-8 m⁴, I_p = 1.11253e-8 m⁴, J = 2.20876e-8 m⁴ (Bredt)
    assert p["EA"] / E_AL == pytest.approx(1.84e-4, rel=1e-12)
    assert p["EI_n"] / E_AL == pytest.approx((0.02 * 0.03**3 - 0.016 * 0.026**3) / 12, rel=1e-12)
    assert p["EI_p"] / E_AL == pytest.approx((0.03 * 0.02**3 - 0.026 * 0.016**3) / 12, rel=1e-12)
    assert p["GJ"] / G_AL == pytest.approx(4 * (0.018 * 0.028) ** 2 * 0.002 / 0.092, rel=1e-12)


def test_home_pose_closed_form(ref):
    """At home K = blockdiag(k_r 1, k_t 1) exactly (reference design, compliant actuators, and
    members made 1e6× stiffer in bending and torsion), so C22 = L/(2EA) 1 exactly."""
    cases = [(ref, None), (variant(ref, k_rho=2.0e6), 2.0e6), (variant(ref, bend_scale=1e6), None)]
    for d, k_rho in cases:
        K = om.cartesian_stiffness(d, (0.0, 0.0, 0.0))
        Kh = home_stiffness(hand_section(d), k_rho)
        assert scaled_error(K, Kh) < 1e-10
        if "bend" not in d["name"]:  # 1e6× stiffer members would need stiffer penalties
            Kp = om.cartesian_stiffness(d, (0.0, 0.0, 0.0), method="penalty")
            assert scaled_error(Kp, Kh) < 1e-6
    d = variant(ref, bend_scale=1e6)
    Cmp = np.linalg.inv(om.cartesian_stiffness(d, (0.0, 0.0, 0.0)))
    assert np.allclose(Cmp[3:, 3:], L / (2 * hand_section()["EA"]) * np.eye(3), rtol=1e-10, atol=1e-22)


def test_axial_part_and_nearly_rigid_members(ref):
    """K12 and K22 equal the members' axial part at every pose; with bending/torsion 1e6× stiffer
    the translational compliance tends to (K22_axial)⁻¹, the error falling as the scale."""
    for P in POSES[1:]:
        for k_rho in (None, 2.0e6):
            d = ref if k_rho is None else variant(ref, k_rho=k_rho)
            K = om.cartesian_stiffness(d, P)
            Ka = axial_stiffness(d, P, k_rho)
            assert np.linalg.norm(K[3:, 3:] - Ka[3:, 3:]) / np.linalg.norm(Ka[3:, 3:]) < 1e-10
            assert np.max(np.abs(K[:3, 3:] - Ka[:3, 3:])) < 1e-10 * math.sqrt(K[0, 0] * K[3, 3])
            assert np.all(np.linalg.eigvalsh(K[:3, :3] - Ka[:3, :3]) > 0)  # bending adds to K11
    P = (0.02, -0.03, 0.04)
    Ka = axial_stiffness(ref, P)
    C22_axial = np.linalg.inv(Ka[3:, 3:])
    errs = []
    for sc in (1e5, 1e6):
        C = np.linalg.inv(om.cartesian_stiffness(variant(ref, bend_scale=sc), P))
        errs.append(np.linalg.norm(C[3:, 3:] - C22_axial) / np.linalg.norm(C22_axial))
    assert errs[1] < 1e-5 and 8.0 < errs[0] / errs[1] < 12.0


# ---------------------------------------------------------------------------------------------
# (4) compliant actuators
# ---------------------------------------------------------------------------------------------

def test_compliant_actuators_soften(ref):
    for P in POSES:
        Kr = om.cartesian_stiffness(ref, P)
        Kc = om.cartesian_stiffness(variant(ref, k_rho=2.0e6), P)
        ev = np.linalg.eigvalsh(0.5 * ((Kr - Kc) + (Kr - Kc).T))
        assert ev[0] > -1e-9 * ev[-1] and ev[-1] > 1e-3 * np.abs(Kr).max()  # PSD and not zero
        assert np.linalg.eigvalsh(Kc)[0] > 0
    for P in POSES[:2]:
        Kstiff = om.cartesian_stiffness(variant(ref, k_rho=1e16), P)
        assert scaled_error(Kstiff, om.cartesian_stiffness(ref, P)) < 1e-8


# ---------------------------------------------------------------------------------------------
# (5) the whole structure by hand: members as Euler–Bernoulli 12×12 with explicit hinge
#     coordinates (MODEL.md §2), and the mass matrix
# ---------------------------------------------------------------------------------------------

def beam_12(Lm, EA, GJ, EIy, EIz):
    """Euler–Bernoulli 12×12, local [u v w θx θy θz] per end (Przemieniecki)."""
    k = np.zeros((12, 12))
    for a, b, v in ((0, 6, EA / Lm), (3, 9, GJ / Lm)):
        k[a, a] += v
        k[b, b] += v
        k[a, b] -= v
        k[b, a] -= v
    z = EIz / Lm**3 * np.array([[12, 6 * Lm, -12, 6 * Lm], [6 * Lm, 4 * Lm**2, -6 * Lm, 2 * Lm**2],
                                [-12, -6 * Lm, 12, -6 * Lm], [6 * Lm, 2 * Lm**2, -6 * Lm, 4 * Lm**2]])
    y = EIy / Lm**3 * np.array([[12, -6 * Lm, -12, -6 * Lm], [-6 * Lm, 4 * Lm**2, 6 * Lm, 2 * Lm**2],
                                [-12, 6 * Lm, 12, 6 * Lm], [-6 * Lm, 2 * Lm**2, 6 * Lm, 4 * Lm**2]])
    k[np.ix_([1, 5, 7, 11], [1, 5, 7, 11])] += z
    k[np.ix_([2, 4, 8, 10], [2, 4, 8, 10])] += y
    return k


def transfer(a, b):
    """W: SAD at point a → SAD at point b of the same body, [θ; δ_b = δ_a + θ × (b − a)]."""
    W = np.eye(6)
    W[3:, :3] = -cpm(np.asarray(b) - np.asarray(a))
    return W


def hand_structure(d, P):
    """Hessian of the energy in x = [u_P (6), α (3), γ (3), (ρ (3)), β (12)], condensed to the
    coordinates of orthoglide.md §4 (β, the hinges' rotations about n, eliminated).

    Proximal block i at B_i: [α_i q_i; ρ_i e_i]; distal block i at C_i: [θ + γ_i q_i; δ + θ × (C_i − P)];
    a member end at hinge h of a block with SAD u_A at A: W(A→h) u_A + β [n; 0]; member local
    axes x = d, y = p = n × d, z = n, EI_z = E I_n, EI_y = E I_p; its 12×12 rotated to F0.
    """
    p = hand_section(d)
    k_rho = d["actuator"]["stiffness"]
    nd = 12 + (3 if k_rho is not None else 0)
    nx = nd + 12
    K = np.zeros((nx, nx))
    P = np.asarray(P, float)
    kl = beam_12(L, p["EA"], p["GJ"], p["EI_p"], p["EI_n"])
    for i, (e, q, B, C, dd, n, hb, hc, _r) in enumerate(hand_limbs(P)):
        JB = np.zeros((6, nx))  # proximal block SAD at B
        JB[:3, 6 + i] = q
        if k_rho is not None:
            JB[3:, 12 + i] = e
            K[12 + i, 12 + i] += k_rho
        JC = transfer(P, C) @ np.eye(6, nx)  # platform SAD carried to C
        JC[:3, 9 + i] += q
        R = np.array([dd, np.cross(n, dd), n])  # rows: local x, y, z in F0
        T12 = np.kron(np.eye(4), R)
        order = np.r_[3:6, 0:3, 9:12, 6:9]  # local-frame [u θ u θ] -> [θ u θ u]
        kg = (T12.T @ kl @ T12)[np.ix_(order, order)]
        for j in range(2):
            b1, b2 = nd + 4 * i + 2 * j, nd + 4 * i + 2 * j + 1
            J1 = transfer(B, hb[j]) @ JB
            J1[:3, b1] += n
            J2 = transfer(C, hc[j]) @ JC
            J2[:3, b2] += n
            Jm = np.vstack([J1, J2])
            K += Jm.T @ kg @ Jm
    keep = np.arange(nd)
    drop = np.arange(nd, nx)
    return K[np.ix_(keep, keep)] - K[np.ix_(keep, drop)] @ np.linalg.solve(K[np.ix_(drop, drop)], K[np.ix_(drop, keep)])


def body_mass(m, c, I_G):
    """6×6 mass matrix at a reference point A, SAD [θ; δ_A], of mass m with its COM at A + c."""
    X = cpm(c)
    return np.block([[I_G - m * X @ X, m * X], [-m * X, m * np.eye(3)]])


def hand_mass(d, P, lumped):
    """M of orthoglide.md §4 by hand, in x = [u_P, α, γ, (ρ)]."""
    bd = d["bodies"]
    k_rho = d["actuator"]["stiffness"]
    nd = 12 + (3 if k_rho is not None else 0)
    P = np.asarray(P, float)
    half = 0.5 * hand_section(d)["mu"] * L if lumped else 0.0
    M = np.zeros((nd, nd))
    M[:6, :6] += body_mass(bd["platform"]["mass"], np.zeros(3), np.diag(bd["platform"]["inertia_diag"]))
    for i, (e, q, B, C, _dd, _n, hb, hc, _r) in enumerate(hand_limbs(P)):
        JB = np.zeros((6, nd))
        JB[:3, 6 + i] = q
        if k_rho is not None:
            JB[3:, 12 + i] = e
        MB = body_mass(bd["proximal_block"]["mass"], np.zeros(3), np.diag(bd["proximal_block"]["inertia_diag"]))
        for h in hb:
            MB += body_mass(half, h - B, np.zeros((3, 3)))
        M += JB.T @ MB @ JB
        Js = JB[3:]  # the slider: translation only
        M += bd["slider"]["mass"] * Js.T @ Js
        JC = transfer(P, C) @ np.eye(6, nd)
        JC[:3, 9 + i] += q
        MC = body_mass(bd["distal_block"]["mass"], np.zeros(3), np.diag(bd["distal_block"]["inertia_diag"]))
        for h in hc:
            MC += body_mass(half, h - C, np.zeros((3, 3)))
        M += JC.T @ MC @ JC
    return M


def test_whole_structure_matches_hand_assembly(ref):
    """The FE model equals the structure assembled by hand, at every pose, rigid and compliant."""
    for k_rho in (None, 2.0e6):
        d = ref if k_rho is None else variant(ref, k_rho=k_rho)
        for P in POSES:
            Kh = hand_structure(d, P)
            K, _M = om.elastodynamic_matrices(d, P)
            assert scaled_error(K, Kh) < 1e-12  # round-off: ~1e-15 here
            Kh6 = Kh[:6, :6] - Kh[:6, 6:] @ np.linalg.solve(Kh[6:, 6:], Kh[6:, :6])
            assert scaled_error(om.cartesian_stiffness(d, P), Kh6) < 1e-11
            assert scaled_error(om.cartesian_stiffness(d, P, method="penalty"), Kh6) < 1e-6


def test_frequencies_and_mass_model(ref):
    for k_rho in (None, 2.0e6):
        d = ref if k_rho is None else variant(ref, k_rho=k_rho)
        nd = 12 + (3 if k_rho is not None else 0)
        for P in POSES[:2]:
            for lumped in (False, True):
                K, M = om.elastodynamic_matrices(d, P, lumped=lumped)
                Mh = hand_mass(d, P, lumped)
                assert np.allclose(M, Mh, rtol=1e-12, atol=1e-14 * np.abs(Mh).max())
                fh = np.sqrt(sla.eigh(hand_structure(d, P), Mh, eigvals_only=True)) / (2 * math.pi)
                f = om.natural_frequencies(d, P, nd, lumped=lumped)
                assert np.all(f > 0) and np.all(np.diff(f) >= 0) and f.size == nd
                assert np.allclose(f, fh, rtol=1e-8)
                fp = om.natural_frequencies(d, P, 6, lumped=lumped, method="penalty")
                assert np.all(fp > 0) and np.all(np.diff(fp) >= 0)
                assert np.allclose(fp, f[:6], rtol=2e-6)
            # adding the members' mass lowers every frequency
            assert np.all(om.natural_frequencies(d, P, 6, lumped=True) < om.natural_frequencies(d, P, 6))
    # each body's mass matrix alone (all other bodies massless), compliant actuators, off home
    none = (0.0, (0.0, 0.0, 0.0))
    names = ("slider", "proximal_block", "distal_block", "platform")
    for name in names:
        d = variant(ref, k_rho=2.0e6,
                    masses={o: none for o in names if o != name})
        _K, M = om.elastodynamic_matrices(d, POSES[3])
        Mh = hand_mass(d, POSES[3], lumped=False)
        assert np.abs(Mh).max() > 0
        assert np.allclose(M, Mh, rtol=1e-12, atol=1e-14 * np.abs(Mh).max()), name


def test_platform_only_frequencies(ref):
    """All bodies but the platform massless, rigid actuators: f = sqrt(eig(K, M_P))/2π, K the 6×6
    at P, M_P the platform's 6×6 mass matrix at P (its COM), by the exact and the plain model."""
    none = (0.0, (0.0, 0.0, 0.0))
    d = variant(ref, masses={"slider": none, "proximal_block": none, "distal_block": none})
    pl = ref["bodies"]["platform"]
    MP = np.diag([*pl["inertia_diag"], pl["mass"], pl["mass"], pl["mass"]])
    for P in POSES:
        for method in ("exact", "penalty"):
            K = om.cartesian_stiffness(d, P, method=method)
            fh = np.sqrt(sla.eigh(0.5 * (K + K.T), MP, eigvals_only=True)) / (2 * math.pi)
            f = om.natural_frequencies(d, P, 6, method=method)
            assert np.allclose(f, fh, rtol=1e-9 if method == "exact" else 2e-6)
    with pytest.raises(ValueError):
        om.natural_frequencies(d, (0.0, 0.0, 0.0), 7)  # only six coordinates carry mass
    # at home K is isotropic and M_P diagonal: the frequencies in closed form
    kk = home_stiffness(hand_section())
    f0 = om.natural_frequencies(d, (0.0, 0.0, 0.0), 6)
    fh = np.sort(np.sqrt(np.diag(kk) / np.diag(MP))) / (2 * math.pi)
    assert np.allclose(f0, fh, rtol=1e-10)


def test_reference_results_is_json_ready(ref):
    res = json.loads(json.dumps(om.reference_results(ref, [(0.0, 0.0, 0.0), (0.0, 0.31, 0.0)])))
    first, second = res["poses"]
    assert first["reachable"] and np.array(first["K"]).shape == (6, 6) and len(first["frequencies_hz"]) == 6
    assert first["rho"] == [0.0, 0.0, 0.0] and first["penalty_model_scaled_difference"] < 1e-6
    assert second["reachable"] is False and "K" not in second


def test_load_validation(ref):
    bad = copy.deepcopy(ref)
    bad["actuator"]["stiffness"] = -1.0
    with pytest.raises(ValueError):
        om.load_orthoglide(bad)
    bad = copy.deepcopy(ref)
    bad["member"]["section"]["wall"] = 0.011
    with pytest.raises(ValueError):
        om.load_orthoglide(bad)
    bad = copy.deepcopy(ref)
    bad["bodies"]["platform"]["inertia_diag"] = [0.001, 0.001, 0.003]  # triangle inequality
    with pytest.raises(ValueError):
        om.load_orthoglide(bad)
