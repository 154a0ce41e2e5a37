"""The SMG's 6×6 Cartesian stiffness at P (MODEL.md §4, thesis (3.33)–(3.40)).

Per limb: the proximal Π-joint couples the drive unit (held by its locked motor: the
ground) and the elbow bracket EB; the distal Π-joint couples EB and the wrist bracket
WB; WB is joined to the moving platform MP by a passive revolute about e_z through A_J
(3.34).  Coordinates: the SADs of EB_I (at O_I2), EB_II (at O_II2), MP (at P) and the two
revolute angles γ_I, γ_II; everything but the MP is condensed (3.40), with the one engine.
"""

from __future__ import annotations

import numpy as np

from .assembly import Assembly
from .kinematics import E_Z, GeometryArrays, LimbPoints, limb_points
from .pi_joint import FLATTENED_TOL, PiJointMembers, joint_frame, pi_joint_local
from .screws import joint_screws, rotate_stiffness, transfer

__all__ = ["limb_pi_joint_stiffness", "robot_assembly", "cartesian_stiffness", "shear_angles"]


def shear_angles(theta, alpha) -> np.ndarray:
    """Shear angles θ − α − 90° of the proximal and distal Π-joints: (..., 2 limbs, 2), rad.

    theta: (..., 2, ≥3) joint angles; alpha: (..., 2, 2) short-side angles α_k.
    """
    link = np.asarray(theta)[..., 1:3]
    return link - np.asarray(alpha) - np.pi / 2


def _with_limb_axis(members: PiJointMembers, extra: int) -> PiJointMembers:
    """Insert `extra` axes after the design axis (pose, limb) so members broadcast."""

    def ins(a):
        a = np.asarray(a)
        return a.reshape(a.shape[:1] + (1,) * extra + a.shape[1:])

    return PiJointMembers(*(ins(getattr(members, f)) for f in members.__dataclass_fields__))


def limb_pi_joint_stiffness(pts: LimbPoints, theta, alpha, k_art, members):
    """Both limbs' Π-joints in F0 at a posture.

    pts: limb points (..., 2, 3); theta (..., 2, 4); alpha (..., 2, 2);
    k_art, members: per Π-joint kind (proximal, distal), with the design axis first and
    broadcastable against (...) after inserting the limb axis.
    Returns [K_prox, K_dist], each (..., 2, 12, 12), referred to (O_J1, O_J2) and
    (O_J2, O_J3), and flattened (..., 2, 2) bool.
    """
    out = []
    flat = []
    for k, d in ((0, pts.d2), (1, pts.d3)):
        rel = theta[..., 1 + k] - alpha[..., k]  # θ − α: q·d = cos, q·p = sin
        q_local = np.stack([np.cos(rel), np.sin(rel), np.zeros_like(rel)], axis=-1)
        flat.append(np.abs(q_local[..., 1]) < FLATTENED_TOL)
        extra = theta.ndim - 2  # pose axes beyond the design axis, plus the limb axis
        mem = _with_limb_axis(members[k], extra)
        kart = np.asarray(k_art[k]).reshape(np.shape(k_art[k])[:1] + (1,) * extra + np.shape(k_art[k])[1:])
        k_loc = pi_joint_local(kart, mem, q_local)
        out.append(rotate_stiffness(joint_frame(d, pts.n), k_loc))
    return out, np.stack(flat, axis=-1)


def robot_assembly(pts: LimbPoints, pose, k_prox, k_dist, ref_point=None) -> Assembly:
    """The engine assembly of the whole robot (coordinates EB_I, EB_II, MP, γ_I, γ_II).

    pts: (..., 2, 3) limb points; pose (..., 4); k_prox, k_dist (..., 2, 12, 12) in F0;
    ref_point (..., 3): the MP's reference point (default P).
    """
    p = np.asarray(pose, dtype=float)[..., :3] if ref_point is None else np.asarray(ref_point, dtype=float)
    asm = Assembly()
    ground = asm.ground()
    mp = asm.free_body("MP", p)
    revolute = joint_screws("R", E_Z)  # about e_z, referred to a point on its axis
    for j, name in enumerate(("I", "II")):
        o1, o2, o3, a = (x[..., j, :] for x in (pts.o1, pts.o2, pts.o3, pts.a))
        eb = asm.free_body(f"EB_{name}", o2)
        wb = asm.jointed_body(f"WB_{name}", mp, o3, transfer(a, o3) @ revolute)
        asm.add_spring(k_prox[..., j, :, :], asm.attach(ground, o1), asm.attach(eb))
        asm.add_spring(k_dist[..., j, :, :], asm.attach(eb), asm.attach(wb))
    return asm


def cartesian_stiffness(g: GeometryArrays, theta, pose, alpha, k_art, members, ref_point=None):
    """The 6×6 Cartesian stiffness at P (3.40), its SAD ``[θ; δ_P]`` in F0: (..., 6, 6).

    g: geometry broadcastable with pose[..., 0]; theta (..., 2, 4) from inverse
    kinematics; alpha (..., 2, 2); k_art = (proximal, distal) articulated members and
    members = (proximal, distal) PiJointMembers, design axis first.
    ref_point (..., 3): refer the MP's SAD to this point instead of P.
    Returns (K, flattened (..., 2, 2)); items with a flattened Π-joint are NaN.
    """
    pts = limb_points(g, theta)
    (k_prox, k_dist), flattened = limb_pi_joint_stiffness(pts, theta, alpha, k_art, members)
    k = robot_assembly(pts, pose, k_prox, k_dist, ref_point).condensed("MP")
    bad = np.any(flattened, axis=(-1, -2))
    return np.where(bad[..., None, None], np.nan, k), flattened
