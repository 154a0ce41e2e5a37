"""Sensitivity of the stiffness indices to the Π-joints' stiffness (thesis Ch. 6).

The parameters are the six diagonal entries of each Π-joint's 6×6 with body 1 clamped,
at c2, in the joint's frame (d along the members, p = n × d (the short side q at the
rectangle), n the hinge axis): ``k_a`` for a ∈ `model.constructions.AXES` = rot_d,
rot_q, rot_n, tr_d, tr_q, tr_n.  Changing k_a by δ adds ``δ e_a e_aᵀ`` to that clamped 6×6, i.e. a 12×12 that stores
no energy in rigid motions (`free_free_from_clamped`).  With the condensation modes X of
the robot assembly and the joint's incidence T, the robot's 6×6 at P changes by
``δK = δ (T X)ᵀ ΔK_a (T X)``, and, for a simple least eigenvalue λ with unit eigenvector v
of G (``G_t = K12ᵀK12 + K22²``, ``G_r = K11² + K12K12ᵀ``), ``dλ = vᵀ dG v`` and
``dκ = dλ/(2κ)``: first-order eigenvalue perturbation, exact derivatives.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..members.pi_joint import joint_frame
from ..screws import block_rotation
from ..springs import free_free_from_clamped
from .evaluate import pi_joints_at, postures
from .kinematics import limb_points
from .stiffness import pi_joints_in_f0, robot_assembly

__all__ = ["SensitivityResult", "stiffness_sensitivity", "index_gradients", "parameter_perturbations"]


def index_gradients(k, dk) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """κ_t, dκ_t, κ_r, dκ_r of K (..., 6, 6) along dK (..., p, 6, 6): (...), (..., p), (...), (..., p)."""
    k11, k12, k22 = k[..., :3, :3], k[..., :3, 3:], k[..., 3:, 3:]
    gt = np.swapaxes(k12, -1, -2) @ k12 + k22 @ k22
    gr = k11 @ k11 + k12 @ np.swapaxes(k12, -1, -2)
    d11, d12, d22 = dk[..., :3, :3], dk[..., :3, 3:], dk[..., 3:, 3:]
    k12e, k22e, k11e = k12[..., None, :, :], k22[..., None, :, :], k11[..., None, :, :]
    dgt = np.swapaxes(d12, -1, -2) @ k12e + np.swapaxes(k12e, -1, -2) @ d12 + d22 @ k22e + k22e @ d22
    dgr = d11 @ k11e + k11e @ d11 + d12 @ np.swapaxes(k12e, -1, -2) + k12e @ np.swapaxes(d12, -1, -2)
    out = []
    for g, dg in ((gt, dgt), (gr, dgr)):
        lam, vec = np.linalg.eigh(g)
        v = vec[..., :, 0]
        kappa = np.sqrt(np.maximum(lam[..., 0], 0.0))
        dlam = np.einsum("...i,...pij,...j->...p", v, dg, v)
        out += [kappa, dlam / (2 * kappa[..., None])]
    return out[0], out[1], out[2], out[3]


def parameter_perturbations(pts, theta, limb: int, joint: int) -> np.ndarray:
    """ΔK_a in F0 for the six parameters of one Π-joint: (..., 6, 12, 12) (distal) or
    (..., 6, 6, 6) (proximal: its drive unit is held, only the EB block counts)."""
    d = (pts.d2 if joint == 0 else pts.d3)[..., limb, :]
    rot6 = block_rotation(joint_frame(d, pts.n[..., limb, :]), 2)  # (..., 6, 6)
    unit = np.eye(6)[:, :, None] * np.eye(6)[:, None, :]  # (6 params, 6, 6)
    clamped = rot6[..., None, :, :] @ unit @ np.swapaxes(rot6, -1, -2)[..., None, :, :]
    if joint == 0:
        return clamped
    c1, c2 = pts.o2[..., limb, None, :], pts.o3[..., limb, None, :]
    return free_free_from_clamped(clamped, c1, c2)


@dataclass(frozen=True)
class SensitivityResult:
    """kappa_t (N), kappa_r (N·m): (n_designs, n_poses); dkappa_t, dkappa_r:
    (n_designs, n_poses, 2 limbs, 2 joints (proximal, distal), 6 AXES), the derivatives
    with respect to the clamped diagonal entries (N/(N·m/rad), N/(N/m), …); ok, reason."""

    names: list[str]
    poses: np.ndarray
    kappa_t: np.ndarray
    kappa_r: np.ndarray
    dkappa_t: np.ndarray
    dkappa_r: np.ndarray
    ok: np.ndarray
    reason: np.ndarray


def stiffness_sensitivity(designs, poses=None, *, cycle: int | None = None) -> SensitivityResult:
    """dκ_t/dk_a and dκ_r/dk_a for every Π-joint parameter (see the module doc), batched."""
    post = postures(designs, poses, cycle)
    nd, npose = post.poses.shape[:2]
    kt = np.full((nd, npose), np.nan)
    kr = np.full((nd, npose), np.nan)
    dkt = np.full((nd, npose, 2, 2, 6), np.nan)
    dkr = np.full((nd, npose, 2, 2, 6), np.nan)
    if post.vidx.size:
        sub = post.sub
        g = sub.geometry.map(lambda a: np.asarray(a)[:, None])
        theta, pose = post.sub_theta, post.sub_poses
        pts = limb_points(g, theta)
        springs, _ = pi_joints_at(post)
        k_prox, k_dist = pi_joints_in_f0(theta, springs)
        asm = robot_assembly(pts, pose, k_prox, k_dist)
        x = asm.condensation_modes("MP")  # (..., 20, 6)
        k = np.swapaxes(x, -1, -2) @ asm.hessian() @ x
        dks = np.zeros(k.shape[:-2] + (2, 2, 6, 6, 6))
        for j in range(2):
            for jt in range(2):
                spring = 2 * j + jt  # robot_assembly adds, per limb, the proximal then the distal spring
                u = asm.spring_map(spring) @ x  # (..., rows, 6)
                delta = parameter_perturbations(pts, theta, j, jt)  # (..., 6, rows, rows)
                ue = u[..., None, :, :]
                dks[..., j, jt, :, :, :] = np.swapaxes(ue, -1, -2) @ delta @ ue
        a, da, b, db = index_gradients(k, dks.reshape(k.shape[:-2] + (24, 6, 6)))
        shape = k.shape[:-2] + (2, 2, 6)
        ok = post.subok
        kt[post.vidx] = np.where(ok, a, np.nan)
        kr[post.vidx] = np.where(ok, b, np.nan)
        dkt[post.vidx] = np.where(ok[..., None, None, None], da.reshape(shape), np.nan)
        dkr[post.vidx] = np.where(ok[..., None, None, None], db.reshape(shape), np.nan)
    return SensitivityResult(list(post.batch.names), post.poses, kt, kr, dkt, dkr, post.ok, post.reason)

