"""The SMG's 6×6 Cartesian stiffness at P (MODEL.md §4, thesis (3.33)–(3.40)).

Per limb: the proximal Π-joint couples the drive unit (held by its locked motor: the
ground) and the elbow bracket EB; the distal Π-joint couples EB and the wrist bracket
WB; WB is joined to the moving platform MP by a passive revolute about e_z through A_J
(3.34).  Coordinates: the SADs of EB_I (at O_I2), EB_II (at O_II2), MP (at P) and the two
revolute angles γ_I, γ_II; everything but the MP is condensed (3.40), with the one engine
(limb by limb: the limbs meet only at the MP).
"""

from __future__ import annotations

import numpy as np

from .. import trig_interp
from ..assembly import Assembly
from ..members.pi_joint import FLATTENED_TOL, joint_frame, pi_joint_fourier, pi_joint_from_fourier, pi_joint_local
from ..screws import joint_screws, rotate_stiffness, transfer
from .kinematics import E_Z, GeometryArrays, LimbPoints, base_points, limb_points

__all__ = [
    "limb_pi_joint_stiffness",
    "limb_fourier_coefficients",
    "limb_rotation",
    "pi_joints_in_f0",
    "robot_assembly",
    "limb_assembly",
    "cartesian_stiffness",
    "cartesian_stiffness_from_springs",
    "shear_angles",
]


def shear_angles(theta, alpha) -> np.ndarray:
    """Shear angles θ − α − 90° of the proximal and distal Π-joints: (..., 2 limbs, 2), rad.

    theta: (..., 2, ≥3) joint angles; alpha: (..., 2, 2) short-side angles α_k.
    """
    link = np.asarray(theta)[..., 1:3]
    return link - np.asarray(alpha) - np.pi / 2


def _joint_to_limb(k_loc, link_angle):
    """A Π-joint 12×12 from its joint frame to the limb frame (u_J, n_J, e_z).

    In limb coordinates d = (cos θ, 0, sin θ) and n = (0, 1, 0) (θ the link angle).
    """
    t = np.asarray(link_angle, dtype=float)
    d = np.stack([np.cos(t), np.zeros_like(t), np.sin(t)], axis=-1)
    n = np.broadcast_to(np.array([0.0, 1.0, 0.0]), d.shape)
    return rotate_stiffness(joint_frame(d, n), k_loc)


#: Degree of a Π-joint's limb-frame 12×12 as a trigonometric polynomial of its link
#: angle θ: 2 from the rotation D(θ) K Dᵀ, times 2 from the shear dependence (ψ = θ − α).
LIMB_DEGREE = 4


def limb_fourier_coefficients(alpha, k_art, members):
    """Per design and limb, each Π-joint's limb-frame matrix as a polynomial in θ.

    alpha (nd, 2 limbs, 2 joints); returns (proximal (nd, 2, 9, 6, 6), distal
    (nd, 2, 9, 12, 12)) (the proximal joint as a grounded spring, see
    :func:`limb_pi_joint_stiffness`):
    coefficients for `model.trig_interp` of degree LIMB_DEGREE, from 9 exact samples
    (themselves from the five engine evaluations of :func:`pi_joint_fourier`).
    """
    theta = trig_interp.sample_angles(LIMB_DEGREE)  # (9,)
    out = []
    for k in range(2):
        coef5 = pi_joint_fourier(k_art[k], members[k], body1_grounded=(k == 0))  # (nd, 5, n, n)
        psi = theta - np.asarray(alpha)[..., k, None]  # (nd, 2, 9)
        k_loc = pi_joint_from_fourier(coef5[:, None, None], psi)
        out.append(trig_interp.fit(_joint_to_limb(k_loc, theta), LIMB_DEGREE))
    return tuple(out)


def limb_pi_joint_stiffness(theta, alpha, k_art, members, limb_fourier=None):
    """Both limbs' Π-joints in their limb frames (u_J, n_J, e_z) at a posture.

    theta (..., 2, 4); alpha (..., 2, 2); k_art, members: per Π-joint kind (proximal,
    distal), design axis first, the other axes of (...) broadcast after it.
    limb_fourier: optional coefficients of :func:`limb_fourier_coefficients`, used
    instead of assembling the members at every posture (exact; cheaper for many poses).
    Returns [K_prox (..., 2, 6, 6), K_dist (..., 2, 12, 12)] and flattened (..., 2, 2)
    bool.  The distal joint is referred to (O_J2, O_J3); the proximal joint is the
    grounded spring on the elbow bracket at O_J2: with the motors locked its drive unit
    is held, and only the EB block of its 12×12 stores energy.
    """
    theta = np.asarray(theta)
    out = []
    flat = []
    extra = theta.ndim - 3  # pose axes between the design axis and the limb axis
    for k in range(2):
        link = theta[..., 1 + k]
        rel = link - alpha[..., k]  # ψ = θ − α: q·d = cos ψ, q·p = sin ψ
        flat.append(np.abs(np.sin(rel)) < FLATTENED_TOL)
        if limb_fourier is not None:
            coef = np.asarray(limb_fourier[k])  # (nd, 2, 9, 12, 12)
            poses = link.shape[1:-1]
            angles = np.moveaxis(link.reshape(link.shape[:1] + (-1, 2)), -1, 1)  # (nd, 2, n_poses)
            kk = trig_interp.evaluate_many(coef, angles, LIMB_DEGREE)  # (nd, 2, n_poses, 12, 12)
            out.append(np.moveaxis(kk, 1, 2).reshape(link.shape[:1] + poses + (2,) + kk.shape[-2:]))
        else:
            q_local = np.stack([np.cos(rel), np.sin(rel), np.zeros_like(rel)], axis=-1)
            kart = np.asarray(k_art[k])
            kart = kart.reshape(kart.shape[:1] + (1,) * (extra + 1) + kart.shape[1:])
            k_loc = pi_joint_local(kart, members[k].with_axes(extra + 1), q_local, body1_grounded=(k == 0))
            out.append(_joint_to_limb(k_loc, link))
    return out, np.stack(flat, axis=-1)


def limb_rotation(theta) -> np.ndarray:
    """Rotation with the limb frame's axes (u_J, n_J, e_z) as columns: (..., 2, 3, 3)."""
    t1 = np.asarray(theta)[..., 0]
    c, s, z, o = np.cos(t1), np.sin(t1), np.zeros_like(t1), np.ones_like(t1)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], axis=-2)


def pi_joints_in_f0(theta, springs):
    """Limb-frame Π-joint 12×12s (..., 2, 12, 12) with their components in F0."""
    rot = limb_rotation(theta)
    return [rotate_stiffness(rot, k) for k in springs]


def _add_limb(asm: Assembly, ground, mp, pts: LimbPoints, k_prox, k_dist, limb: int) -> None:
    """Limb J's bodies and springs: EB_J free at O_J2, WB_J revolute-jointed to the MP."""
    name = ("I", "II")[limb]
    o1, o2, o3, a = (x[..., limb, :] for x in (pts.o1, pts.o2, pts.o3, pts.a))
    eb = asm.free_body(f"EB_{name}", o2)
    wb = asm.jointed_body(f"WB_{name}", mp, o3, transfer(a, o3) @ joint_screws("R", E_Z))
    if k_prox.shape[-1] == 6:  # the grounded proximal spring on the EB (drive unit held)
        asm.add_spring(k_prox[..., limb, :, :], asm.attach(eb))
    else:
        asm.add_spring(k_prox[..., limb, :, :], asm.attach(ground, o1), asm.attach(eb))
    asm.add_spring(k_dist[..., limb, :, :], asm.attach(eb), asm.attach(wb))


def robot_assembly(pts: LimbPoints, pose, k_prox, k_dist, ref_point=None) -> Assembly:
    """The engine assembly of the whole robot (coordinates EB_I, EB_II, MP, γ_I, γ_II).

    pts: (..., 2, 3) limb points in F0; pose (..., 4); k_prox: (..., 2, 6, 6) grounded
    springs on the EBs at O_J2 (or the full (..., 2, 12, 12) referred to O_J1, O_J2);
    k_dist (..., 2, 12, 12); all in F0; ref_point (..., 3): the MP's reference point.
    """
    p = np.asarray(pose, dtype=float)[..., :3] if ref_point is None else np.asarray(ref_point, dtype=float)
    asm = Assembly()
    ground = asm.ground()
    mp = asm.free_body("MP", p)
    for j in range(2):
        _add_limb(asm, ground, mp, pts, k_prox, k_dist, j)
    return asm


def limb_assembly(pts: LimbPoints, mp_point, k_prox, k_dist, limb: int) -> Assembly:
    """One limb between the ground and the MP: coordinates EB_J, MP, γ_J.

    Any frame in which e_z is the third axis (F0 or the limb's own); pts, mp_point (the
    MP's reference point, (..., 3)) and the springs in that frame.  The limbs share only
    the MP, so condensing each limb to the MP and adding the two 6×6s is the same Schur
    complement as condensing :func:`robot_assembly` at once.
    """
    asm = Assembly()
    ground = asm.ground()
    mp = asm.free_body("MP", mp_point)
    _add_limb(asm, ground, mp, pts, k_prox, k_dist, limb)
    return asm


def cartesian_stiffness(g: GeometryArrays, theta, pose, alpha, k_art, members, ref_point=None, limb_fourier=None):
    """The 6×6 Cartesian stiffness at P (3.40), its SAD ``[θ; δ_P]`` in F0: (..., 6, 6).

    g: geometry broadcastable with pose[..., 0]; theta (..., 2, 4) from inverse
    kinematics; alpha (..., 2, 2); k_art = (proximal, distal) articulated members and
    members = (proximal, distal) PiJointMembers, design axis first.
    ref_point (..., 3): refer the MP's SAD to this point instead of P; limb_fourier:
    see :func:`limb_pi_joint_stiffness`.
    Returns (K, flattened (..., 2, 2)); items with a flattened Π-joint are NaN.
    """
    theta = np.asarray(theta, dtype=float)
    springs, flattened = limb_pi_joint_stiffness(theta, alpha, k_art, members, limb_fourier)
    k = cartesian_stiffness_from_springs(g, theta, pose, springs, ref_point)
    bad = np.any(flattened, axis=(-1, -2))
    return np.where(bad[..., None, None], np.nan, k), flattened


def cartesian_stiffness_from_springs(g: GeometryArrays, theta, pose, springs, ref_point=None) -> np.ndarray:
    """(3.40) from the limb-frame Π-joints of :func:`limb_pi_joint_stiffness`.

    Each limb is assembled and condensed in its own frame; only its 6×6 at the MP is
    rotated to F0.
    """
    k_prox, k_dist = springs
    pts = limb_points(g, theta, frame="limb")
    rot = limb_rotation(theta)
    point = np.asarray(pose, dtype=float)[..., :3] if ref_point is None else np.asarray(ref_point, dtype=float)
    origin = base_points(g)  # (..., 2, 3): O_J0
    k = 0.0
    for j in range(2):
        local = np.einsum("...ji,...j->...i", rot[..., j, :, :], point - origin[..., j, :])
        k_limb = limb_assembly(pts, local, k_prox, k_dist, j).condensed("MP")
        k = k + rotate_stiffness(rot[..., j, :, :], k_limb)
    return k
