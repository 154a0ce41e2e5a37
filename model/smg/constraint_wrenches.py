"""Constraint wrenches and actuator torques along the test cycle (MODEL.md §8, thesis Ch. 2).

Rigid links; the isoconstrained RΠΠSRΠΠR version of the SMG (limb I's WB–MP revolute
replaced by a spherical joint, Fig. 2.11(a)); seven moving bodies in loop order

    1 DU_I, 2 EB_I, 3 WB_I, 4 MP, 5 WB_II, 6 EB_II, 7 DU_II        (0 = 8 = the base)

and eight joints, joint i joining body i−1 to body i:

    1 R (base–DU_I, actuated θI1)   2 Π (DU_I–EB_I, proximal, actuated θI2)
    3 Π (EB_I–WB_I, distal)          4 S (WB_I–MP, at A_I)
    5 R (MP–WB_II, about e_z at A_II) 6 Π (WB_II–EB_II, distal)
    7 Π (EB_II–DU_II, proximal, actuated θII2)   8 R (DU_II–base, actuated θII1)

The constraint matrix K (48 × 42) of (2.2) from `model.kinematic_pairs`, the joint-screw
matrix S (48 × 10) of (2.9), the actuator wrench-shaping matrix W_A (42 × 4) of (2.55),
and the Newton–Euler terms η of (2.57) give the square system (2.58)

    [[Kᵀ, W_A], [Sᵀ, O]] [λ; τ] = [η; 0],   η = M ṫ + W M t − w_S,

solved at every instant, gravity (+Z) included.  The platform's own rotation is φ = ψ/ρ
(MODEL.md §7); the amplifying gear stage between platform and tool is counted as ideal and
massless, so it adds neither inertia nor losses.  A Π-joint's members are massless links
of the joint; its actuator torque (θJ2, through the bevel gears at the drive unit) acts
on the members at the drive-unit hinge.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cycle import LIFT_Z, cycle_profile, cycle_times
from ..kinematic_pairs import constraint_matrices, freedom_screws, null_screws
from .batch import DesignBatch
from .design import SMGDesign
from .kinematics import E_Z, JointMotion, inverse_kinematics_rates, limb_points
from .stiffness import limb_rotation

__all__ = [
    "BODY_NAMES",
    "JOINT_NAMES",
    "JOINT_KINDS",
    "ACTUATOR_NAMES",
    "BodyMotion",
    "body_motion",
    "SMGConstraintSystem",
    "constraint_system",
    "ConstraintWrenchResult",
    "constraint_wrench_analysis",
    "cycle_motion",
]

BODY_NAMES = ("DU_I", "EB_I", "WB_I", "MP", "WB_II", "EB_II", "DU_II")
JOINT_NAMES = ("R_I", "PiP_I", "PiD_I", "S_I", "R_II_MP", "PiD_II", "PiP_II", "R_II")
JOINT_KINDS = ("R", "PI", "PI", "S", "R", "PI", "PI", "R")
ACTUATOR_NAMES = ("tau_I1", "tau_I2", "tau_II1", "tau_II2")
G = 9.81


@dataclass(frozen=True)
class BodyMotion:
    """Per body (axis −2 of (..., 7, k), in BODY_NAMES order): COM c, ċ, c̈ (m, m/s,
    m/s²), ω, ω̇ (rad/s, rad/s²), mass (kg) and inertia at the COM in F0 (..., 7, 3, 3)."""

    c: np.ndarray
    dc: np.ndarray
    ddc: np.ndarray
    w: np.ndarray
    dw: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray


def _rot_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    z, o = np.zeros_like(angle), np.ones_like(angle)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def _limb_point_motion(g, motion: JointMotion, which: int):
    """Position, velocity, acceleration of O_J2 (which=2) or O_J3 (which=3): (..., 2, 3).

    In cylindrical coordinates about the limb's base axis: radius R, angle θJ1, height z.
    """
    th, dth, ddth = motion.theta, motion.dtheta, motion.ddtheta
    col = lambda v: np.asarray(v, dtype=float)[..., None]  # noqa: E731
    rad, drad, ddrad = col(g.l1) + 0 * th[..., 0], 0 * th[..., 0], 0 * th[..., 0]
    hgt, dhgt, ddhgt = col(g.a1) + 0 * th[..., 0], 0 * th[..., 0], 0 * th[..., 0]
    for k, length in ((1, g.l2), (2, g.l3))[: which - 1]:
        ln = col(length)
        c, s, d, dd = np.cos(th[..., k]), np.sin(th[..., k]), dth[..., k], ddth[..., k]
        rad, drad, ddrad = rad + ln * c, drad - ln * s * d, ddrad - ln * (c * d**2 + s * dd)
        hgt, dhgt, ddhgt = hgt + ln * s, dhgt + ln * c * d, ddhgt + ln * (-s * d**2 + c * dd)
    t1, d1, dd1 = th[..., 0], dth[..., 0], ddth[..., 0]
    u = np.stack([np.cos(t1), np.sin(t1), 0 * t1], -1)
    n = np.stack([-np.sin(t1), np.cos(t1), 0 * t1], -1)
    v = drad[..., None] * u + (rad * d1)[..., None] * n + dhgt[..., None] * E_Z
    a = ((ddrad - rad * d1**2)[..., None] * u + (rad * dd1 + 2 * drad * d1)[..., None] * n
         + ddhgt[..., None] * E_Z)
    return v, a


def body_motion(g, bodies, motion: JointMotion, pose, dpose, ddpose) -> BodyMotion:
    """COM kinematics and inertias of the seven moving bodies.

    g: geometry broadcastable with pose[..., 0]; bodies: BodyArrays rows broadcastable
    likewise ((..., 4) masses etc.); motion from `inverse_kinematics_rates`.
    Drive units and brackets keep the drive unit's orientation (θJ1 about Z: the
    parallelograms translate); the platform turns by φ.
    """
    pts = limb_points(g, motion.theta)
    rot = limb_rotation(motion.theta)  # (..., 2, 3, 3)
    mass, com, inertia = np.asarray(bodies.mass), np.asarray(bodies.com), np.asarray(bodies.inertia)
    p, dp, ddp = (np.asarray(x, dtype=float)[..., :3] for x in (pose, dpose, ddpose))
    phi, dphi, ddphi = (np.asarray(x, dtype=float)[..., 3] for x in (pose, dpose, ddpose))
    v2, a2 = _limb_point_motion(g, motion, 2)
    v3, a3 = _limb_point_motion(g, motion, 3)
    zero = np.zeros_like(pts.o0)
    out = {k: [] for k in ("c", "dc", "ddc", "w", "dw", "mass", "inertia")}

    def add(origin, v0, a0, r, wz, dwz, k):
        r_c = np.einsum("...ij,...j->...i", r, com[..., k, :])
        w = wz[..., None] * E_Z
        dw = dwz[..., None] * E_Z
        out["c"].append(origin + r_c)
        out["dc"].append(v0 + np.cross(w, r_c))
        out["ddc"].append(a0 + np.cross(dw, r_c) + np.cross(w, np.cross(w, r_c)))
        out["w"].append(w)
        out["dw"].append(dw)
        out["mass"].append(np.broadcast_to(mass[..., k], wz.shape))
        out["inertia"].append((r * inertia[..., k, None, :]) @ np.swapaxes(r, -1, -2))

    d1, dd1 = motion.dtheta[..., 0], motion.ddtheta[..., 0]
    limb_bodies = {}
    for j in range(2):
        r = rot[..., j, :, :]
        limb_bodies[j] = [
            (pts.o0[..., j, :], zero[..., j, :], zero[..., j, :], r, d1[..., j], dd1[..., j], 0),
            (pts.o2[..., j, :], v2[..., j, :], a2[..., j, :], r, d1[..., j], dd1[..., j], 1),
            (pts.o3[..., j, :], v3[..., j, :], a3[..., j, :], r, d1[..., j], dd1[..., j], 2),
        ]
    platform = (p, dp, ddp, _rot_z(phi), dphi, ddphi, 3)
    for args in limb_bodies[0] + [platform] + limb_bodies[1][::-1]:
        add(*args)
    return BodyMotion(*(np.stack(out[k], axis=-3 if k == "inertia" else (-2 if k != "mass" else -1))
                        for k in ("c", "dc", "ddc", "w", "dw", "mass", "inertia")))


@dataclass(frozen=True)
class SMGConstraintSystem:
    """The matrices of (2.58) at every instant: K (..., 48, 42), S (..., 48, 10),
    W_A (..., 42, 4), eta (..., 42); and per joint, the point on link i (..., 8, 3),
    its freedom screws there (list of (..., 6, f)) and the rows' K_{i,i} blocks."""

    K: np.ndarray
    S: np.ndarray
    WA: np.ndarray
    eta: np.ndarray
    points: np.ndarray
    freedoms: list
    k_this: list
    k_prev: list
    bodies: BodyMotion


def constraint_system(g, bodies, motion: JointMotion, pose, dpose, ddpose, gravity: float = G,
                      static: bool = False) -> SMGConstraintSystem:
    """Assemble (2.58) for the isoconstrained SMG (see the module doc)."""
    bm = body_motion(g, bodies, motion, pose, dpose, ddpose)
    pts = limb_points(g, motion.theta)
    c = bm.c
    shape = c.shape[:-2]
    I, II = 0, 1  # noqa: E741
    o0, o1, o2, o3, a, n = pts.o0, pts.o1, pts.o2, pts.o3, pts.a, pts.n
    zero = np.zeros(shape + (3,))
    ez = np.broadcast_to(E_Z, shape + (3,))
    # (kind, point on link i−1 (γ end), point on link i (ρ end), e, u), bodies i−1 → i
    spec = [
        ("R", o0[..., I, :], o0[..., I, :], ez, None),
        ("PI", o1[..., I, :], o2[..., I, :], n[..., I, :], o2[..., I, :] - o1[..., I, :]),
        ("PI", o2[..., I, :], o3[..., I, :], n[..., I, :], o3[..., I, :] - o2[..., I, :]),
        ("S", a[..., I, :], a[..., I, :], None, None),
        ("R", a[..., II, :], a[..., II, :], ez, None),
        ("PI", o3[..., II, :], o2[..., II, :], n[..., II, :], o2[..., II, :] - o3[..., II, :]),
        ("PI", o2[..., II, :], o1[..., II, :], n[..., II, :], o1[..., II, :] - o2[..., II, :]),
        ("R", o0[..., II, :], o0[..., II, :], ez, None),
    ]
    K = np.zeros(shape + (48, 42))
    S = np.zeros(shape + (48, 10))
    points, freedoms, k_this, k_prev = [], [], [], []
    col = 0
    for i, (kind, p_prev, p_this, e, u) in enumerate(spec):
        gamma = p_prev - c[..., i - 1, :] if i >= 1 else zero
        rho = p_this - c[..., i, :] if i <= 6 else zero
        kp, kt = constraint_matrices(kind, rho, gamma, e=e, u=u)
        rows = slice(6 * i, 6 * i + 6)
        if i >= 1:
            K[..., rows, 6 * (i - 1): 6 * i] = kp
        if i <= 6:
            K[..., rows, 6 * i: 6 * i + 6] = kt
        sn = null_screws(kind, e=e, u=u)
        sn = np.broadcast_to(sn, shape + sn.shape[-2:])
        S[..., rows, col: col + sn.shape[-1]] = sn
        col += sn.shape[-1]
        points.append(p_this)
        freedoms.append(np.broadcast_to(freedom_screws(kind, e=e, u=u), shape + (6, sn.shape[-1])))
        k_this.append(kt)
        k_prev.append(kp)
    WA = np.zeros(shape + (42, 4))
    for j, (du, eb) in enumerate(((0, 1), (6, 5))):
        WA[..., 6 * du + 2, 2 * j] = 1.0  # τ_J1: a moment about e_z on the drive unit
        t2 = motion.theta[..., j, 1]
        w = np.stack([-np.sin(t2), np.zeros_like(t2), np.cos(t2)], -1)  # ∂d2/∂θ2 in (u, n, e_z)
        w = np.einsum("...ij,...j->...i", limb_rotation(motion.theta)[..., j, :, :], w)
        length = np.asarray(g.l2, dtype=float)[..., None]
        f = w / length  # per unit τ_J2: force on EB at O_J2, reaction on DU at O_J1 with moment n_J
        on_du = np.concatenate([n[..., j, :] + np.cross(o1[..., j, :] - c[..., du, :], -f), -f], -1)
        on_eb = np.concatenate([np.cross(o2[..., j, :] - c[..., eb, :], f), f], -1)
        WA[..., 6 * du: 6 * du + 6, 2 * j + 1] = on_du
        WA[..., 6 * eb: 6 * eb + 6, 2 * j + 1] = on_eb
    iw = np.einsum("...ij,...j->...i", bm.inertia, bm.w)
    moment = np.einsum("...ij,...j->...i", bm.inertia, bm.dw) + np.cross(bm.w, iw)
    force = bm.mass[..., None] * bm.ddc
    if static:
        moment, force = 0 * moment, 0 * force
    force = force - bm.mass[..., None] * gravity * E_Z  # minus the static load w_S
    eta = np.concatenate([moment, force], -1).reshape(shape + (42,))
    return SMGConstraintSystem(K, S, WA, eta, np.stack(points, -2), freedoms, k_this, k_prev, bm)


@dataclass(frozen=True)
class ConstraintWrenchResult:
    """Along the cycle (leading axes (..., n_samples)): t (s); poses; JointMotion;
    tau (..., 4) N·m (ACTUATOR_NAMES); joint_wrench (..., 8, 6): the wrench [n; f] that
    link i−1 applies on link i through joint i (JOINT_NAMES, loop order), moment referred
    to the joint's point on link i, F0; peak_force, peak_moment (..., 8) over the samples;
    actuator_power (..., n) = Σ τ θ̇ and energy_rate (..., n) = d(T + V_g)/dt of the rigid
    model; system (the matrices)."""

    t: np.ndarray
    poses: np.ndarray
    motion: JointMotion
    tau: np.ndarray
    joint_wrench: np.ndarray
    peak_force: np.ndarray
    peak_moment: np.ndarray
    actuator_power: np.ndarray
    energy_rate: np.ndarray
    system: SMGConstraintSystem


def cycle_motion(reference_pose, rotation_ratio, samples: int):
    """Poses and their first and second derivatives along the cycle: 3 × (..., n, 4), and t."""
    t = cycle_times(samples)
    prof = cycle_profile(t)
    ref = np.asarray(reference_pose, dtype=float)[..., None, :]
    rho = np.asarray(rotation_ratio, dtype=float)[..., None]
    zeros = np.zeros_like(t)
    pose = np.stack(np.broadcast_arrays(ref[..., 0] + zeros, ref[..., 1] + prof.y, ref[..., 2] - LIFT_Z * prof.w,
                                        ref[..., 3] + prof.psi / rho), -1)
    dpose = np.stack(np.broadcast_arrays(zeros + 0 * rho, prof.dy + 0 * rho, -LIFT_Z * prof.dw + 0 * rho,
                                         prof.dpsi / rho), -1)
    ddpose = np.stack(np.broadcast_arrays(zeros + 0 * rho, prof.d2y + 0 * rho, -LIFT_Z * prof.d2w + 0 * rho,
                                          prof.d2psi / rho), -1)
    return t, pose, dpose, ddpose


def constraint_wrench_analysis(design, samples: int = 101, gravity: float = G, static: bool = False):
    """Solve (2.58) along the test cycle for every design (one SMGDesign or a DesignBatch).

    static=True drops the inertia terms (η = −w_S): the torques that hold each posture.
    Raises ValueError when a design cannot follow its cycle (an unreachable pose).
    """
    batch = DesignBatch.from_designs(design) if isinstance(design, SMGDesign) else design
    if not batch.valid.all():
        bad = int(np.nonzero(~batch.valid)[0][0])
        raise ValueError(f"design {batch.names[bad]!r}: {batch.reason[bad]}")
    t, pose, dpose, ddpose = cycle_motion(batch.reference_pose, batch.rotation_ratio, samples)
    g = batch.geometry.map(lambda x: np.asarray(x)[:, None])
    motion, reach = inverse_kinematics_rates(g, pose, dpose, ddpose)
    if not reach.all():
        d, k = np.argwhere(~reach.all(-1))[0]
        raise ValueError(f"design {batch.names[d]!r}: the cycle's pose at t = {t[k]:.4f} s is unreachable")
    bodies = type(batch.bodies)(*(np.asarray(x)[:, None] for x in (batch.bodies.mass, batch.bodies.com,
                                                                     batch.bodies.inertia)))
    sysm = constraint_system(g, bodies, motion, pose, dpose, ddpose, gravity, static)
    top = np.concatenate([np.swapaxes(sysm.K, -1, -2), sysm.WA], -1)  # (…, 42, 52)
    bot = np.concatenate([np.swapaxes(sysm.S, -1, -2), np.zeros(sysm.S.shape[:-2] + (10, 4))], -1)
    a = np.concatenate([top, bot], -2)
    rhs = np.concatenate([sysm.eta, np.zeros(sysm.eta.shape[:-1] + (10,))], -1)
    x = np.linalg.solve(a, rhs[..., None])[..., 0]
    lam, tau = x[..., :48], x[..., 48:]
    wrenches = []
    for i in range(8):
        li = lam[..., 6 * i: 6 * i + 6]
        if i <= 6:  # on link i at its COM, then referred to the joint point on link i
            w = np.einsum("...ji,...j->...i", sysm.k_this[i], li)
            centre = sysm.bodies.c[..., i, :]
        else:  # joint 8: link i is the base; report the wrench on DU_II from the base
            w = np.einsum("...ji,...j->...i", sysm.k_prev[i], li)
            centre = sysm.bodies.c[..., 6, :]
        f = w[..., 3:]
        m_p = w[..., :3] - np.cross(sysm.points[..., i, :] - centre, f)
        wrenches.append(np.concatenate([m_p, f], -1))
    wrench = np.stack(wrenches, -2)
    bm = sysm.bodies
    rates = motion.dtheta[..., :, :2].reshape(motion.dtheta.shape[:-2] + (4,))  # θI1, θI2, θII1, θII2
    power = np.sum(tau * rates, -1)
    kin = np.sum(bm.mass * np.sum(bm.dc * bm.ddc, -1), -1) + np.sum(
        bm.w * np.einsum("...ij,...j->...i", bm.inertia, bm.dw), (-1, -2))
    pot = -gravity * np.sum(bm.mass * bm.dc[..., 2], -1)
    return ConstraintWrenchResult(
        t, pose, motion, tau, wrench,
        np.max(np.linalg.norm(wrench[..., 3:], axis=-1), axis=-2),
        np.max(np.linalg.norm(wrench[..., :3], axis=-1), axis=-2),
        power, (0 if static else kin) + pot, sysm,
    )
