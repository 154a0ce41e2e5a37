"""FE frame models of a Π-joint and of the whole SMG, built from plain geometry.

Section properties are recomputed here from MODEL.md §10's formulas and the member
positions from MODEL.md §3–4 directly, so that the reference shares no code with
`model/` beyond the joint angles of the posture (whose closure is checked here).
"""

from __future__ import annotations

import numpy as np
from fe_frame import Frame


def section_props(section: dict, materials: dict) -> tuple[float, float, float, float]:
    """(EA, GJ, EI_n, EI_p) of a round or rect_tube section (MODEL.md §10)."""
    mat = materials[section["material"]]
    e, g = mat["E"], mat["G"]
    if section["kind"] == "round":
        dia = section["diameter"]
        a, i, j = np.pi * dia**2 / 4, np.pi * dia**4 / 64, np.pi * dia**4 / 32
        return e * a, g * j, e * i, e * i
    b, h, t = section["width_n"], section["depth_p"], section["wall"]
    a = b * h - (b - 2 * t) * (h - 2 * t)
    i_n = (b * h**3 - (b - 2 * t) * (h - 2 * t) ** 3) / 12
    i_p = (h * b**3 - (h - 2 * t) * (b - 2 * t) ** 3) / 12
    j = 4 * ((b - t) * (h - t)) ** 2 * t / (2 * (b - t) + 2 * (h - t))
    return e * a, g * j, e * i_n, e * i_p


def add_pi_joint(fr: Frame, joint: dict, materials: dict, c1, c2, n, q, body1, body2, props=None) -> None:
    """Members of a Π-joint between two rigid bodies.

    body1/body2: a master node tag (rigid body) or None for a clamped body (the member
    end nodes are then fixed).  Hinges about n, released where passive.  props: optional
    (EA, GJ, EI_n, EI_p) per member, for sections whose properties come from elsewhere.
    """
    c1, c2, n, q = (np.asarray(v, dtype=float) for v in (c1, c2, n, q))
    locked = joint["locked_hinges"]
    passive1 = locked in ("body2", "none")
    passive2 = locked in ("body1", "none")
    rel = (1 if passive1 else 0) + (2 if passive2 else 0)
    s = joint["spacing"]
    for k, mem in enumerate(joint["members"]):
        off = mem["line"] * s / 2 * q + mem["offset"] * n
        i = fr.node(c1 + off)
        j = fr.node(c2 + off)
        ea, gj, ei_n, ei_p = props[k] if props is not None else section_props(mem["section"], materials)
        # vecxz = n: local z = n (EI_z = EI_n), local y = n × d (EI_y = EI_p)
        fr.beam(i, j, ea, gj, ei_p, ei_n, n, release_z=rel)
        for tag, body in ((i, body1), (j, body2)):
            if body is None:
                fr.fix(tag)
            else:
                fr.rigid_link(body, tag)


def smg_points(design: dict, theta: np.ndarray, alpha: np.ndarray) -> dict:
    """Per-limb points and directions from joint angles (MODEL.md §4), written out afresh."""
    g = design["geometry"]
    out = []
    for j in range(2):
        t1, t2, t3 = theta[j, :3]
        u = np.array([np.cos(t1), np.sin(t1), 0.0])
        ez = np.array([0.0, 0.0, 1.0])
        n = np.cross(ez, u)
        o0 = np.array([0.0 if j == 0 else g["l0"], 0.0, 0.0])
        o1 = o0 + g["l1"] * u + g["a1"] * ez
        o2 = o1 + g["l2"] * (np.cos(t2) * u + np.sin(t2) * ez)
        o3 = o2 + g["l3"] * (np.cos(t3) * u + np.sin(t3) * ez)
        a = o3 + (g["w_II"] * u if j == 1 else 0.0)
        qs = [np.cos(alpha[j, k]) * u + np.sin(alpha[j, k]) * ez for k in range(2)]
        out.append(dict(u=u, n=n, o1=o1, o2=o2, o3=o3, a=a, q=qs))
    return out


def smg_frame(design: dict, pose, theta, alpha, kt: float = 1e13, kr: float = 1e11) -> tuple[Frame, int]:
    """The SMG at a posture: locked motors, rigid brackets and platform, released hinges
    and WB–MP revolutes.  Returns the frame and the platform's master node (at P)."""
    pose = np.asarray(pose, dtype=float)
    p = pose[:3]
    phi = pose[3]
    m = np.array([np.cos(phi), np.sin(phi), 0.0])
    g = design["geometry"]
    limbs = smg_points(design, theta, alpha)
    # closure: both limbs reach the platform where the pose puts their revolute axes
    a_i = p - g["h"] * np.array([0, 0, 1.0]) - g["a_I"] * m
    a_ii = p - g["h"] * np.array([0, 0, 1.0]) + g["a_II"] * m
    assert np.allclose(limbs[0]["a"], a_i, atol=1e-9) and np.allclose(limbs[1]["a"], a_ii, atol=1e-9)
    fr = Frame()
    mp = fr.node(p)
    fr.masters = {"MP": mp}
    mats = design["materials"]
    for j, lp in enumerate(limbs):
        eb = fr.node(lp["o2"])
        wb = fr.node(lp["o3"])
        fr.masters[f"EB_{('I', 'II')[j]}"] = eb
        fr.masters[f"WB_{('I', 'II')[j]}"] = wb
        add_pi_joint(fr, design["proximal"], mats, lp["o1"], lp["o2"], lp["n"], lp["q"][0], None, eb)
        add_pi_joint(fr, design["distal"], mats, lp["o2"], lp["o3"], lp["n"], lp["q"][1], eb, wb)
        wa = fr.node(lp["a"])
        ma = fr.node(lp["a"])
        fr.rigid_link(wb, wa)
        fr.rigid_link(mp, ma)
        fr.revolute_z(wa, ma, kt, kr)
    return fr, mp


def add_body_masses(fr: Frame, design: dict, phi: float) -> None:
    """The brackets' and the platform's masses at their master nodes (their COMs in the
    data), with principal inertias that are diagonal in F0 for these bodies (checked)."""
    bodies = design["bodies"]
    for key, names in (("elbow_bracket", ("EB_I", "EB_II")), ("wrist_bracket", ("WB_I", "WB_II")),
                       ("platform", ("MP",))):
        b = bodies[key]
        assert np.allclose(b["com"], 0.0), "the FE reference puts each body's mass at its master node"
        inertia = np.asarray(b["inertia_diag"])
        if key != "platform":  # limb-frame inertia turned by θ1 about Z: diagonal if Ixx = Iyy
            assert np.isclose(inertia[0], inertia[1])
        else:
            assert np.isclose(inertia[0], inertia[1])  # platform frame turned by φ
        for name in names:
            fr.mass(fr.masters[name], b["mass"], inertia)
