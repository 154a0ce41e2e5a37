"""Self-checks of the independent OpenSees reference model of the Delta (tests/reference/delta_opensees.py).

These use no project code: every expected value is derived here by hand from DELTA.md and
MODEL.md (closed-form IK, the bar-only stiffness Σ (EA/L) g gᵀ, a hand-condensed model with
compliant actuators, the SAD transfer W of MODEL.md §1, rigid-body mass matrices).  Conventions:
SAD [θ; δ], wrench [n; f], SI units, F0 with Z down (MODEL.md §1, DELTA.md §1).
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from reference import delta_opensees as dm

# The reference design of DELTA.md §5 (a copy, used when the specification's folder is not beside
# the checkout; the test below checks the copy against the shared file when it is).
_REFERENCE = {
    "robot": "delta", "name": "delta-reference",
    "geometry": {"base_radius": 0.2, "upper_arm": 0.35, "forearm": 0.8, "bar_spacing": 0.1,
                 "platform_radius": 0.05, "tool_offset": 0.0},
    "materials": {"al6061": {"kind": "isotropic", "E": 69e9, "G": 26e9, "rho": 2700.0},
                  "ltm25": {"kind": "ply", "E1": 130e9, "E2": 10e9, "G12": 2.14e9, "nu12": 0.3,
                            "rho": 1547.0, "t": 0.00017}},
    "upper_arm": {"section": {"kind": "rect_tube", "width_n": 0.03, "depth_p": 0.05, "wall": 0.003,
                              "material": "al6061"}},
    "forearm": {"section": {"kind": "laminate_tube", "diameter": 0.02, "layup": [0, 45, -45, 0],
                            "material": "ltm25"}},
    "actuator": {"stiffness": None},
    "bodies": {"elbow": {"mass": 0.2, "com": [0.0, 0.0, 0.0], "inertia_diag": [0.0002, 0.00002, 0.0002]},
               "platform": {"mass": 1.0, "com": [0.0, 0.0, 0.0], "inertia_diag": [0.002, 0.002, 0.003]}},
    "reference_pose": {"x": 0.0, "y": 0.0, "z": 0.75},
}
_SHARED = Path(__file__).resolve().parents[2] / "shared" / "design" / "delta-reference.json"
if not _SHARED.exists():  # a checkout without the specification beside it: its snapshot in tests/reference/spec
    _SHARED = Path(__file__).resolve().parent / "reference" / "spec" / "delta-reference.json"
POSES = [(0.0, 0.0, 0.75), (0.1, 0.0, 0.8), (-0.05, 0.1, 0.8), (0.0, -0.15, 0.7), (0.12, 0.12, 0.85),
         (0.0, 0.0, 0.9)]


@pytest.fixture(scope="module")
def ref():
    d = dm.load_delta(_REFERENCE)
    shared = dm.load_delta(_SHARED)
    for key in ("geometry", "materials", "upper_arm", "forearm", "actuator", "reference_pose"):
        assert shared[key] == d[key], key
    for body in ("elbow", "platform"):
        for key in ("mass", "com", "inertia_diag"):
            assert shared["bodies"][body][key] == d["bodies"][body][key]
    return d


def _variant(d, *, k_act=None, h=None, arm_scale=None):
    d = copy.deepcopy(d)
    if k_act is not None:
        d["actuator"]["stiffness"] = k_act
    if h is not None:
        d["geometry"]["tool_offset"] = h
    if arm_scale is not None:  # "nearly rigid" upper arms: E and G of their material scaled
        mat = d["materials"][d["upper_arm"]["section"]["material"]]
        mat["E"] *= arm_scale
        mat["G"] *= arm_scale
    return d


def scaled_error(k, k_ref) -> float:
    """max |K − K_ref|_ij / sqrt(K_ref,ii K_ref,jj): a unit-free relative error of a stiffness."""
    dg = np.sqrt(np.abs(np.diag(k_ref)))
    return float(np.max(np.abs(k - k_ref) / np.outer(dg, dg)))


def rot_z(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def hand_clt_A(layup, ply):
    """Membrane matrix A (N/m) by classical lamination theory, written out here (not composipy)."""
    E1, E2, G12, nu12, tp = ply["E1"], ply["E2"], ply["G12"], ply["nu12"], ply["t"]
    nu21 = nu12 * E2 / E1
    den = 1 - nu12 * nu21
    Q11, Q22, Q12, Q66 = E1 / den, E2 / den, nu12 * E2 / den, G12
    A = np.zeros((3, 3))
    for ang in layup:
        c, s = math.cos(math.radians(ang)), math.sin(math.radians(ang))
        q11 = Q11 * c**4 + 2 * (Q12 + 2 * Q66) * s**2 * c**2 + Q22 * s**4
        q22 = Q11 * s**4 + 2 * (Q12 + 2 * Q66) * s**2 * c**2 + Q22 * c**4
        q12 = (Q11 + Q22 - 4 * Q66) * s**2 * c**2 + Q12 * (s**4 + c**4)
        q66 = (Q11 + Q22 - 2 * Q12 - 2 * Q66) * s**2 * c**2 + Q66 * (s**4 + c**4)
        q16 = (Q11 - Q12 - 2 * Q66) * s * c**3 + (Q12 - Q22 + 2 * Q66) * s**3 * c
        q26 = (Q11 - Q12 - 2 * Q66) * s**3 * c + (Q12 - Q22 + 2 * Q66) * s * c**3
        A += tp * np.array([[q11, q12, q16], [q12, q22, q26], [q16, q26, q66]])
    return A


def hand_bar_EA(d) -> float:
    """EA (N) of the reference laminate tube by MODEL.md §10: 2π r t E_x, E_x = 1/(t a11), a = A⁻¹."""
    sec = d["forearm"]["section"]
    ply = d["materials"][sec["material"]]
    t = len(sec["layup"]) * ply["t"]
    r = (sec["diameter"] - t) / 2
    a11 = np.linalg.inv(hand_clt_A(sec["layup"], ply))[0, 0]
    return 2 * math.pi * r / a11


def hand_ik(d, P):
    """Points of DELTA.md §2, recomputed here: (B, E, C, t) per limb."""
    g = d["geometry"]
    R, La, Lb, r, h = g["base_radius"], g["upper_arm"], g["forearm"], g["platform_radius"], g["tool_offset"]
    ez = np.array([0.0, 0.0, 1.0])
    out = []
    for k in range(3):
        gam = 2 * math.pi * k / 3
        u = np.array([math.cos(gam), math.sin(gam), 0.0])
        t = np.cross(ez, u)
        B = R * u
        C = np.asarray(P, float) - h * ez + r * u
        D = C - B
        a, c = D @ u, D @ ez
        K = (D @ D + La**2 - Lb**2) / (2 * La)
        th = math.atan2(c, a) - math.acos(K / math.hypot(a, c))
        out.append((B, B + La * (math.cos(th) * u + math.sin(th) * ez), C, t, th))
    return out


def bar_rows(d, P):
    """Per bar: (k, EA/L, unit direction b, platform ball a, elbow ball x, B_k, t_k)."""
    w, Lb = d["geometry"]["bar_spacing"], d["geometry"]["forearm"]
    ea = hand_bar_EA(d)
    rows = []
    for k, (B, E, C, t, _th) in enumerate(hand_ik(d, P)):
        for s in (1.0, -1.0):
            x, a = E + s * w / 2 * t, C + s * w / 2 * t
            b = (a - x) / np.linalg.norm(a - x)
            rows.append((k, ea / Lb, b, a, x, B, t))
    return rows


def hand_bar_stiffness(d, P):
    """Platform 6×6 at the TCP P with fixed elbows: Σ (EA/L) g gᵀ, g = [(a − P) × b; b]."""
    K = np.zeros((6, 6))
    for _k, kb, b, a, _x, _B, _t in bar_rows(d, P):
        g = np.concatenate([np.cross(a - np.asarray(P), b), b])
        K += kb * np.outer(g, g)
    return K


# ---------------------------------------------------------------------------------------------
# (1) inverse kinematics, and the test cycle
# ---------------------------------------------------------------------------------------------

def test_ik_closed_form_and_bar_lengths(ref):
    theta, ok = dm.inverse_kinematics(ref, (0.0, 0.0, 0.75))
    assert ok
    assert np.round(np.degrees(theta), 2).tolist() == [18.55, 18.55, 18.55]  # DELTA.md §2
    La, Lb = ref["geometry"]["upper_arm"], ref["geometry"]["forearm"]
    _t, cyc = dm.cycle_poses(ref, 9)
    for d in (ref, _variant(ref, h=0.05)):
        for P in [*POSES, *cyc]:
            g = dm.delta_geometry(d, P)
            for k, (_B, _E, C, _t, th) in enumerate(hand_ik(d, P)):
                assert g["theta"][k] == pytest.approx(th, abs=1e-14)
                assert np.linalg.norm(g["E"][k] - g["B"][k]) == pytest.approx(La, abs=1e-12)
                for i in range(2):
                    length = np.linalg.norm(g["platform_balls"][k, i] - g["elbow_balls"][k, i])
                    assert abs(length - Lb) < 1e-12
                assert np.linalg.norm(g["C"][k] - C) < 1e-15
    assert dm.inverse_kinematics(ref, (0.0, 0.0, 1.5))[1] is False  # beyond L_a + L_b
    assert np.isnan(dm.inverse_kinematics(ref, (0.0, 0.0, 1.5))[0]).all()


def test_cycle_poses(ref):
    """MODEL.md §7 without rotation: y from −0.15 to +0.15 m and back, 25 mm lift, 0.5 s."""
    t, P = dm.cycle_poses(ref, 101)
    assert t[0] == 0.0 and t[-1] == 0.5 and len(t) == 101
    zr = ref["reference_pose"]["z"]
    assert P[0].tolist() == pytest.approx([0.0, -0.15, zr], abs=1e-15)
    assert P[50].tolist() == pytest.approx([0.0, 0.15, zr], abs=1e-15)
    assert P[-1].tolist() == pytest.approx([0.0, -0.15, zr], abs=1e-15)
    assert np.allclose(P, P[::-1], atol=1e-15)  # second half = first half backwards
    i = 25  # t = 0.125 s: mid-traverse, lifted
    assert P[i].tolist() == pytest.approx([0.0, 0.0, zr - 0.025], abs=1e-14)
    # constant speed V = 1.5 m/s between 0.05 and 0.20 s; lift held
    tt = np.linspace(0.06, 0.19, 14)
    y, w = dm.cycle_offsets(tt)
    assert np.allclose(np.diff(y) / np.diff(tt), 1.5, rtol=1e-12) and np.all(w == 1.0)


# ---------------------------------------------------------------------------------------------
# (2) symmetry, symmetry of K, positive definiteness
# ---------------------------------------------------------------------------------------------

def _block(Rz):
    return sla.block_diag(Rz, Rz)


def test_threefold_symmetry_and_definiteness(ref):
    for d in (ref, _variant(ref, k_act=2.0e4, h=0.05)):
        K = dm.cartesian_stiffness(d, (0.0, 0.0, 0.8))
        T = _block(rot_z(120.0))
        assert scaled_error(T @ K @ T.T, K) < 1e-8
        assert scaled_error(K.T, K) < 1e-10
        ev = np.linalg.eigvalsh(0.5 * (K + K.T))
        print("eig K at (0, 0, 0.8):", ev)
        assert ev[0] > 1e-6 * ev[-1]  # full rank: the parallelograms hold the platform's rotations
        # an off-axis pose and its image under the 120° rotation
        P = np.array([0.08, -0.03, 0.78])
        K0 = dm.cartesian_stiffness(d, P)
        K1 = dm.cartesian_stiffness(d, rot_z(120.0) @ P)
        assert scaled_error(K1, T @ K0 @ T.T) < 1e-8
        assert scaled_error(K0.T, K0) < 1e-10 and np.linalg.eigvalsh(0.5 * (K0 + K0.T))[0] > 0


# ---------------------------------------------------------------------------------------------
# (3) nearly rigid upper arms and rigid actuators: only the six bars are compliant
# ---------------------------------------------------------------------------------------------

def test_nearly_rigid_arms_match_bar_formula(ref):
    """K = Σ (EA/L) g gᵀ, g = [(a_i − P) × b_i; b_i], so K22 = Σ (EA/L) b bᵀ.

    A bar i from elbow ball x_i (held) to platform ball a_i extends by b_i·δ(a_i) =
    b_i·(δ_P + θ × (a_i − P)) = g_i·[θ; δ_P]; its energy ½ (EA/L) (g_i·u)² summed over the bars
    is ½ uᵀ K u.  The arms' compliance (E×1e7: ~5e-7 of the bars') is the only difference.
    """
    d = _variant(ref, arm_scale=1e7)
    for P in [(0.0, 0.0, 0.75), (0.1, 0.0, 0.8), (0.12, 0.12, 0.85)]:
        K = dm.cartesian_stiffness(d, P)
        Kh = hand_bar_stiffness(d, P)
        assert np.linalg.norm(K[3:, 3:] - Kh[3:, 3:]) / np.linalg.norm(Kh[3:, 3:]) < 2e-6
        assert scaled_error(K, Kh) < 2e-6
    # the residual is the arms' compliance: it falls as 1/E (E×1e6 gives ~1e-5)
    P = (0.1, 0.0, 0.8)
    e6, e7 = (scaled_error(dm.cartesian_stiffness(_variant(ref, arm_scale=s), P), hand_bar_stiffness(ref, P))
              for s in (1e6, 1e7))
    assert 9.0 < e6 / e7 < 11.0
    # the laminate's EA as the model uses it (composipy's A) equals the hand CLT's
    sec = ref["forearm"]["section"]
    assert np.allclose(dm.laminate_A(sec["layup"], ref["materials"]["ltm25"]),
                       hand_clt_A(sec["layup"], ref["materials"]["ltm25"]), rtol=1e-12, atol=1e-6)
    props = dm.section_properties(sec, ref["materials"])
    assert props["EA"] == pytest.approx(hand_bar_EA(ref), rel=1e-12)
    # the aluminium arm's rect_tube of MODEL.md §10, by hand: 30 (n) × 50 (p) × 3 mm
    arm = dm.section_properties(ref["upper_arm"]["section"], ref["materials"])
    assert arm["EA"] == pytest.approx(69e9 * (0.03 * 0.05 - 0.024 * 0.044), rel=1e-12)
    assert arm["EI_n"] == pytest.approx(69e9 * (0.03 * 0.05**3 - 0.024 * 0.044**3) / 12, rel=1e-12)
    assert arm["EI_p"] == pytest.approx(69e9 * (0.05 * 0.03**3 - 0.044 * 0.024**3) / 12, rel=1e-12)
    assert arm["GJ"] == pytest.approx(26e9 * 4 * (0.027 * 0.047) ** 2 * 0.003 / 0.148, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# (4) compliant actuators
# ---------------------------------------------------------------------------------------------

def hand_actuated_stiffness(d, P, k_theta):
    """Rigid arms, springs k_θ about t_k: coordinates [θ; δ_P; β_1..3], then β condensed.

    Arm and elbow k turn rigidly by β_k about the motor axis (B_k, t_k): an elbow ball x moves by
    β_k t_k × (x − B_k).  Bar extension = g·u − β_k b·(t_k × (x − B_k)); energy
    ½ Σ (EA/L) e² + ½ k_θ Σ β²; K = K_uu − K_uβ K_ββ⁻¹ K_βu.
    """
    G, kk = [], []
    for k, kb, b, a, x, B, t in bar_rows(d, P):
        row = np.zeros(9)
        row[:3] = np.cross(a - np.asarray(P), b)
        row[3:6] = b
        row[6 + k] = -b @ np.cross(t, x - B)
        G.append(row)
        kk.append(kb)
    G = np.array(G)
    K9 = G.T @ np.diag(kk) @ G + np.diag([0.0] * 6 + [k_theta] * 3)
    return K9[:6, :6] - K9[:6, 6:] @ np.linalg.solve(K9[6:, 6:], K9[6:, :6])


def test_compliant_actuators_soften_and_match_hand_model(ref):
    for P in [(0.0, 0.0, 0.75), (0.1, 0.0, 0.8), (0.0, -0.15, 0.7)]:
        Kr = dm.cartesian_stiffness(ref, P)
        Kf = dm.cartesian_stiffness(_variant(ref, k_act=2.0e4), P)
        ev = np.linalg.eigvalsh(0.5 * ((Kr - Kf) + (Kr - Kf).T))
        assert ev[0] > -1e-9 * ev[-1] and ev[-1] > 1e-3 * np.abs(Kr).max()  # PSD and not zero
        # the penalty variant used by the eigen analysis agrees with the exact constraint
        Kp = dm.cartesian_stiffness(_variant(ref, k_act=2.0e4), P, actuator_model="penalty")
        assert scaled_error(Kp, Kf) < 1e-7
    # a very stiff spring recovers the rigid actuator
    Kstiff = dm.cartesian_stiffness(_variant(ref, k_act=1e15), (0.1, 0.0, 0.8))
    assert scaled_error(Kstiff, dm.cartesian_stiffness(ref, (0.1, 0.0, 0.8))) < 1e-8
    # nearly rigid arms, compliant actuators: the hand-condensed model
    for k_theta in (2.0e4, 2.0e5):
        d = _variant(ref, k_act=k_theta, arm_scale=1e7)
        for P in [(0.1, 0.0, 0.8), (-0.05, 0.1, 0.8)]:
            assert scaled_error(dm.cartesian_stiffness(d, P), hand_actuated_stiffness(d, P, k_theta)) < 2e-6


# ---------------------------------------------------------------------------------------------
# (4b) the whole structure assembled by hand from Euler–Bernoulli members (MODEL.md §2)
# ---------------------------------------------------------------------------------------------

def hand_beam_12(L, EA, GJ, EIy, EIz):
    """Euler–Bernoulli 12×12 in the member's local frame, per end [ux uy uz rx ry rz] (textbook)."""
    k = np.zeros((12, 12))
    ax, tor = EA / L, GJ / L
    for i, j, v in ((0, 0, ax), (6, 6, ax), (0, 6, -ax), (3, 3, tor), (9, 9, tor), (3, 9, -tor)):
        k[i, j] = k[j, i] = v
    bz = EIz / L**3 * np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L * L, -6 * L, 2 * L * L],
                                [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L * L, -6 * L, 4 * L * L]])
    by = EIy / L**3 * np.array([[12, -6 * L, -12, -6 * L], [-6 * L, 4 * L * L, 6 * L, 2 * L * L],
                                [-12, 6 * L, 12, 6 * L], [-6 * L, 2 * L * L, 6 * L, 4 * L * L]])
    iz, iy = [1, 5, 7, 11], [2, 4, 8, 10]
    k[np.ix_(iz, iz)] += bz
    k[np.ix_(iy, iy)] += by
    return k


def hand_full_stiffness(d, P, keep_elbows=False):
    """Hand assembly of DELTA.md §3: coordinates u_P, then per limb u_E (6) and β (shaft, if any).

    Upper arm: the 12×12 above with local x = d_a, y = t × d_a = p, z = t = n (EI_z = E I_n with
    width_n along n), rotated to F0, between the shaft SAD [β t; 0] at B (or fixed) and u_E.
    Bars: extension b·(δ_P + θ_P × (a − P) − δ_E − θ_E × (x − E)).  Everything but u_P (or, with
    keep_elbows, but the 24 SADs of DELTA.md §4) is condensed.
    """
    g, mats = d["geometry"], d["materials"]
    sec, mat = d["upper_arm"]["section"], mats[d["upper_arm"]["section"]["material"]]
    b_, h_, w_ = sec["width_n"], sec["depth_p"], sec["wall"]
    A = b_ * h_ - (b_ - 2 * w_) * (h_ - 2 * w_)
    In = (b_ * h_**3 - (b_ - 2 * w_) * (h_ - 2 * w_) ** 3) / 12
    Ip = (h_ * b_**3 - (h_ - 2 * w_) * (b_ - 2 * w_) ** 3) / 12
    J = 4 * ((b_ - w_) * (h_ - w_)) ** 2 * w_ / (2 * (b_ - w_) + 2 * (h_ - w_))
    La, kth = g["upper_arm"], d["actuator"]["stiffness"]
    kloc = hand_beam_12(La, mat["E"] * A, mat["G"] * J, mat["E"] * Ip, mat["E"] * In)
    per = 6 + (kth is not None)
    n = 6 + 3 * per
    K = np.zeros((n, n))
    ours = np.r_[3:6, 0:3]  # [θ; δ] from [ux uy uz rx ry rz]
    rows = bar_rows(d, P)
    for k, (B, E, _C, t, _th) in enumerate(hand_ik(d, P)):
        x_ax = (E - B) / La
        Rm = np.array([x_ax, np.cross(t, x_ax), t])
        T12 = np.kron(np.eye(4), Rm)
        kg = T12.T @ kloc @ T12  # global, per end [δ; θ]
        kg = kg[np.ix_(np.r_[ours, 6 + ours], np.r_[ours, 6 + ours])]  # per end [θ; δ]
        e0 = 6 + per * k
        # map: root SAD = S β (or 0), tip SAD = u_E
        Mp = np.zeros((12, n))
        Mp[6:, e0:e0 + 6] = np.eye(6)
        if kth is not None:
            Mp[:3, e0 + 6] = t
            K[e0 + 6, e0 + 6] += kth
        K += Mp.T @ kg @ Mp
        for kk, kb, bb, a, x, _B, _t in rows:
            if kk != k:
                continue
            gr = np.zeros(n)
            gr[:3], gr[3:6] = np.cross(a - np.asarray(P), bb), bb
            gr[e0:e0 + 3], gr[e0 + 3:e0 + 6] = -np.cross(x - E, bb), -bb
            K += kb * np.outer(gr, gr)
    if keep_elbows:
        keep = [c for k in range(3) for c in range(6 + per * k, 12 + per * k)] + list(range(6))
    else:
        keep = list(range(6))
    drop = [i for i in range(n) if i not in keep]
    return K[np.ix_(keep, keep)] - K[np.ix_(keep, drop)] @ np.linalg.solve(K[np.ix_(drop, drop)], K[np.ix_(drop, keep)])


def test_whole_model_matches_hand_assembly(ref):
    """The FE model equals the structure of DELTA.md §3 assembled by hand (exact to round-off)."""
    variant = copy.deepcopy(_variant(ref, k_act=2.0e4, h=0.05))
    variant["upper_arm"]["section"]["depth_p"] = 0.06
    for d in (ref, variant):
        for P in [(0.1, 0.0, 0.8), (-0.05, 0.1, 0.8), (0.12, 0.12, 0.85)]:
            assert scaled_error(dm.cartesian_stiffness(d, P), hand_full_stiffness(d, P)) < 1e-9
        K24, _M = dm.elastodynamic_matrices(d, (0.1, 0.0, 0.8))
        assert scaled_error(K24, hand_full_stiffness(d, (0.1, 0.0, 0.8), keep_elbows=True)) < 1e-7


# ---------------------------------------------------------------------------------------------
# (5) the tool offset
# ---------------------------------------------------------------------------------------------

def test_tool_offset_is_a_transfer(ref):
    """A TCP h below the platform centre: K_P = Wᵀ K_Pc W, W = [[1, 0], [−CPM(P_c − P), 1]].

    With u_Pc = W u_P (δ_Pc = δ_P + θ × (P_c − P), MODEL.md §1), the energy ½ u_Pcᵀ K_Pc u_Pc =
    ½ u_Pᵀ (Wᵀ K_Pc W) u_P.  The design with offset h at TCP P is the design without offset at
    TCP P_c = P − h e_z (same structure), so K_Pc comes from the h = 0 model.
    """
    h = 0.05
    for k_act in (None, 2.0e4):
        d0 = _variant(ref, k_act=k_act)
        dh = _variant(ref, h=h, k_act=k_act)
        for P in [(0.0, 0.0, 0.8), (0.1, 0.0, 0.8), (0.12, 0.12, 0.85)]:
            P = np.asarray(P)
            Pc = P - h * np.array([0.0, 0.0, 1.0])
            Kpc = dm.cartesian_stiffness(d0, Pc)
            W = dm.transfer(P, Pc)
            assert np.allclose(W[3:, :3] @ np.array([1.0, 0, 0]), np.cross([1.0, 0, 0], Pc - P))
            Kp = dm.cartesian_stiffness(dh, P)
            assert scaled_error(Kp, W.T @ Kpc @ W) < 1e-9
            assert scaled_error(dm.cartesian_stiffness(dh, P, at=Pc), Kpc) < 1e-9
            # K22 does not depend on the reference point; K11, K12 do
            assert np.allclose(Kp[3:, 3:], Kpc[3:, 3:], rtol=1e-9, atol=1e-9 * np.abs(Kpc).max())
            assert not np.allclose(Kp[:3, 3:], Kpc[:3, 3:], rtol=1e-3)


# ---------------------------------------------------------------------------------------------
# (6) natural frequencies and the mass model
# ---------------------------------------------------------------------------------------------

def _global_inertia(axes, diag):
    A = np.asarray(axes).T  # columns: principal axes
    return A @ np.diag(diag) @ A.T


def hand_mass_matrix(d, P, lumped):
    """24×24 M of DELTA.md §4 by hand: elbows at E_k in axes (u_k, t_k, e_z), platform at P."""
    g = d["geometry"]
    w, h = g["bar_spacing"], g["tool_offset"]
    ez = np.array([0.0, 0.0, 1.0])
    sec_a, sec_b = d["upper_arm"]["section"], d["forearm"]["section"]
    mats = d["materials"]
    mu_arm = mats[sec_a["material"]]["rho"] * (sec_a["width_n"] * sec_a["depth_p"]
                                               - (sec_a["width_n"] - 2 * sec_a["wall"])
                                               * (sec_a["depth_p"] - 2 * sec_a["wall"]))
    tb = len(sec_b["layup"]) * mats[sec_b["material"]]["t"]
    mu_bar = mats[sec_b["material"]]["rho"] * math.pi * (sec_b["diameter"] ** 2 - (sec_b["diameter"] - 2 * tb) ** 2) / 4
    M = np.zeros((24, 24))
    el, pl = d["bodies"]["elbow"], d["bodies"]["platform"]
    Pc = np.asarray(P, float) - h * ez
    for k, (_B, _E, C, t, _th) in enumerate(hand_ik(d, P)):
        u = np.cross(t, ez)
        axes = [u, t, ez]
        c = el["com"][0] * u + el["com"][1] * t + el["com"][2] * ez
        Mk = dm.body_mass_matrix(el["mass"], c, _global_inertia(axes, el["inertia_diag"]))
        Mp = np.zeros((6, 6))
        if lumped:
            Mk += dm.body_mass_matrix(0.5 * mu_arm * g["upper_arm"], np.zeros(3), np.zeros((3, 3)))
            for s in (1.0, -1.0):
                mb = 0.5 * mu_bar * g["forearm"]
                Mk += dm.body_mass_matrix(mb, s * w / 2 * t, np.zeros((3, 3)))
                Mp += dm.body_mass_matrix(mb, C + s * w / 2 * t - np.asarray(P), np.zeros((3, 3)))
        M[6 * k:6 * k + 6, 6 * k:6 * k + 6] = Mk
        M[18:, 18:] += Mp
    M[18:, 18:] += dm.body_mass_matrix(pl["mass"], Pc + np.asarray(pl["com"]) - np.asarray(P),
                                       np.diag(pl["inertia_diag"]))
    return M


def test_frequencies_and_mass_model(ref):
    odd = copy.deepcopy(_variant(ref, k_act=2.0e4, h=0.05))
    odd["bodies"]["elbow"]["com"] = [0.01, -0.02, 0.015]
    odd["bodies"]["platform"]["com"] = [0.005, 0.01, -0.02]
    for d in (ref, odd):
        for P in [(0.1, 0.0, 0.8), (0.12, 0.12, 0.85)]:
            for lumped in (False, True):
                f = dm.natural_frequencies(d, P, 8, lumped=lumped)
                assert np.all(f > 0) and np.all(np.diff(f) >= 0)
                K24, M24 = dm.elastodynamic_matrices(d, P, lumped=lumped)
                Mh = hand_mass_matrix(d, P, lumped)
                assert np.allclose(M24, Mh, rtol=1e-12, atol=1e-12 * np.abs(Mh).max())
                lam = sla.eigh(0.5 * (K24 + K24.T), Mh, eigvals_only=True)[:8]
                assert np.allclose(f, np.sqrt(lam) / (2 * math.pi), rtol=1e-7)
            assert np.all(dm.natural_frequencies(d, P, 6, lumped=True) < dm.natural_frequencies(d, P, 6))
    # nearly rigid arms and rigid actuators: the six lowest modes are the platform's on the bars
    d = _variant(ref, arm_scale=1e7)
    for P in [(0.0, 0.0, 0.75), (0.1, 0.0, 0.8)]:
        f = dm.natural_frequencies(d, P, 6)
        Kb = hand_bar_stiffness(d, P)
        Mp = np.diag([*d["bodies"]["platform"]["inertia_diag"], *[d["bodies"]["platform"]["mass"]] * 3])
        fh = np.sqrt(sla.eigh(Kb, Mp, eigvals_only=True)) / (2 * math.pi)
        assert np.allclose(f, fh, rtol=2e-6)
        # translations alone, √(eig(K22, m 1))/2π: by Rayleigh's principle the lowest frequency is
        # no higher than the lowest of these; the horizontal translations couple with tilts through
        # K12 (the bars' lines of action miss P), so only the vertical one is a mode by itself,
        # and only on the axis, where K12 e_z = 0 and K22 e_z ∥ e_z by symmetry.
        m = d["bodies"]["platform"]["mass"]
        ft = np.sqrt(np.linalg.eigvalsh(Kb[3:, 3:] / m)) / (2 * math.pi)
        print(f"P = {P}: FE {np.round(f, 3)}, 6-dof hand {np.round(fh, 3)}, K22-only {np.round(ft, 3)}")
        assert f[0] <= ft[0] * (1 + 1e-6)
        if P[:2] == (0.0, 0.0):
            fz = math.sqrt(Kb[5, 5] / m) / (2 * math.pi)
            assert np.min(np.abs(f - fz)) < 2e-6 * fz


def test_reference_results_is_json_ready(ref):
    res = dm.reference_results(ref, [(0.0, 0.0, 0.75), (0.0, 0.0, 2.0)])
    text = json.dumps(res)
    back = json.loads(text)
    first, second = back["poses"]
    assert first["reachable"] and np.array(first["K"]).shape == (6, 6) and len(first["frequencies_hz"]) == 6
    assert first["theta_deg"] == pytest.approx([18.552753] * 3, abs=1e-6)
    assert second["reachable"] is False and "K" not in second


def test_the_fe_mass_model_has_the_bodys_mass_centre_and_inertia():
    """The reference model's point masses for a body with an offset centre of mass, unequal principal
    inertias and turned principal axes: their total mass, first moment and inertia tensor about the
    centre of mass are the body's, by the definitions Σm, Σm r, Σm (|ρ|² 1 − ρ ρᵀ)."""
    rng = np.random.default_rng(3)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    axes = q.T  # rows: principal axes
    com = np.array([0.01, -0.02, 0.015])
    mass, moments = 0.7, np.array([1.0e-3, 3.0e-3, 2.5e-3])
    pts = dm._rigid_body_point_masses(mass, com, axes, moments)
    m = np.array([w for _, w in pts])
    r = np.array([p for p, _ in pts])
    assert np.all(m >= 0) and m.sum() == pytest.approx(mass, rel=1e-14)
    assert np.allclose((m[:, None] * r).sum(0) / mass, com, rtol=0, atol=1e-15)
    rho = r - com
    inertia = sum(w * (p @ p * np.eye(3) - np.outer(p, p)) for w, p in zip(m, rho))
    assert np.allclose(inertia, axes.T @ np.diag(moments) @ axes, rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="triangle"):
        dm._rigid_body_point_masses(mass, com, axes, [1e-3, 1e-3, 5e-3])
