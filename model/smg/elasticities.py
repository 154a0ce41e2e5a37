"""Dimensionless elasticities of the stiffness indices (thesis Ch. 6, (6.1)).

The thesis's sensitivities (6.1) are ``(κ_j,ii)_P = ∂κ_j/∂k_P,ii`` and ``(κ_j,ii)_D =
∂κ_j/∂k_D,ii`` (j = t, r; i = 1…6), the derivatives of κ_t (N) and κ_r (N·m) of
(3.49) with respect to the six diagonal entries of each Π-joint's 6×6 with body 1 clamped,
in the joint's own frame.  Their units differ (N/(N·m/rad), N/(N/m), N·m/(N·m/rad),
N·m/(N/m)), so the thesis splits the 24 into four sets (Figs. 6.2–6.3) that cannot be
ranked against each other.  The elasticity

    ε_j,a = (k_a / κ_j) ∂κ_j/∂k_a                       (dimensionless)

is the relative change of κ_j per relative change of k_a: a 1 % stiffer entry k_a gives
κ_j about ε_j,a % higher.  All 24 entries of each index then compare on one scale.

The derivatives come from `model.smg.sensitivity.stiffness_sensitivity` (exact first-order
eigenvalue perturbation of ``G_t = K12ᵀK12 + K22²`` and ``G_r = K11² + K12K12ᵀ``, (3.42)–
(3.49)); the entries k_a are each Π-joint's clamped 6×6 at the posture (it shears along the
cycle), at c2, in the joint frame (d along the members, p = n × d, n the hinge axis) in
the order `model.smg.constructions.AXES` = rot_d, rot_q, rot_n (N·m/rad), tr_d, tr_q,
tr_n (N/m), the frame in which the sensitivity module perturbs them.  An entry that is
zero (the distal joints' tr_q: their circular translation is free) has elasticity 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..members.pi_joint import joint_frame
from ..screws import block_rotation
from .evaluate import pi_joints_at, postures
from .kinematics import limb_points
from .sensitivity import stiffness_sensitivity
from .stiffness import pi_joints_in_f0

__all__ = ["ElasticityResult", "clamped_diagonals", "elasticities", "stiffness_elasticities"]


def clamped_diagonals(pts, springs_f0) -> np.ndarray:
    """The diagonal entries k_a of each Π-joint's clamped 6×6 in its joint frame.

    pts: `LimbPoints` in F0 (..., 2, 3); springs_f0: [K_prox (..., 2, 6, 6) grounded on the
    EB at O_J2, K_dist (..., 2, 12, 12) referred to (O_J2, O_J3)] in F0 (as
    `model.smg.stiffness.pi_joints_in_f0` gives them).  Returns (..., 2 limbs, 2 joints
    (proximal, distal), 6 AXES): N·m/rad for rot_*, N/m for tr_*.
    """
    k_prox, k_dist = springs_f0
    clamped = (np.asarray(k_prox), np.asarray(k_dist)[..., 6:, 6:])  # body 2's block: body 1 clamped
    out = []
    for k, d in zip(clamped, (pts.d2, pts.d3)):
        rot6 = block_rotation(joint_frame(d, pts.n), 2)  # (..., 2, 6, 6)
        local = np.swapaxes(rot6, -1, -2) @ k @ rot6
        out.append(np.diagonal(local, axis1=-2, axis2=-1))
    diag = np.stack(out, axis=-2)
    scale = np.max(np.abs(diag), axis=-1, keepdims=True)
    return np.where(np.abs(diag) < 1e-12 * scale, 0.0, diag)  # a mechanism direction is exactly 0


def elasticities(k, kappa, dkappa) -> np.ndarray:
    """ε = (k / κ) dκ/dk elementwise (dimensionless).

    k (..., p) the parameters, kappa (...) the index, dkappa (..., p) its derivatives (any
    consistent units); broadcasting as NumPy does.  NaN where κ is NaN or not positive.
    """
    kappa = np.asarray(kappa, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = np.where(kappa > 0, 1.0 / kappa, np.nan)
    return np.asarray(k, dtype=float) * np.asarray(dkappa, dtype=float) * inv[..., None]


@dataclass(frozen=True)
class ElasticityResult:
    """Leading axes (n_designs, n_poses): poses (…, 4); kappa_t (N), kappa_r (N·m);
    k (…, 2 limbs, 2 joints (proximal, distal), 6 AXES) the clamped diagonal entries
    (N·m/rad, N/m); dkappa_t, dkappa_r (…, 2, 2, 6) the derivatives of (6.1);
    elasticity_t, elasticity_r (…, 2, 2, 6) dimensionless; ok, reason as the evaluator's."""

    names: list[str]
    poses: np.ndarray
    kappa_t: np.ndarray
    kappa_r: np.ndarray
    k: np.ndarray
    dkappa_t: np.ndarray
    dkappa_r: np.ndarray
    elasticity_t: np.ndarray
    elasticity_r: np.ndarray
    ok: np.ndarray
    reason: np.ndarray


def stiffness_elasticities(designs, poses=None, *, cycle: int | None = None) -> ElasticityResult:
    """ε_t,a = (k_a/κ_t) ∂κ_t/∂k_a and ε_r,a likewise for the 24 Π-joint entries (batched).

    designs: an SMGDesign, a sequence of them or a DesignBatch; poses as for
    `model.evaluate_stiffness` ((n_poses, 4) or (n_designs, n_poses, 4)), or cycle=n samples.
    """
    sens = stiffness_sensitivity(designs, poses, cycle=cycle)
    post = postures(designs, sens.poses if cycle is None else None, cycle)
    nd, npose = post.poses.shape[:2]
    k = np.full((nd, npose, 2, 2, 6), np.nan)
    if post.vidx.size:
        g = post.sub.geometry.map(lambda a: np.asarray(a)[:, None])
        pts = limb_points(g, post.sub_theta)
        springs, _ = pi_joints_at(post)
        diag = clamped_diagonals(pts, pi_joints_in_f0(post.sub_theta, springs))
        k[post.vidx] = np.where(post.subok[..., None, None, None], diag, np.nan)
    e_t = elasticities(k, sens.kappa_t[..., None, None], sens.dkappa_t)
    e_r = elasticities(k, sens.kappa_r[..., None, None], sens.dkappa_r)
    return ElasticityResult(sens.names, sens.poses, sens.kappa_t, sens.kappa_r, k, sens.dkappa_t, sens.dkappa_r,
                            e_t, e_r, sens.ok, sens.reason)
