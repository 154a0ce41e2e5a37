"""The batched elastostatic evaluator: the one public entry point.

``evaluate_stiffness(designs, poses)`` takes a batch of designs and a batch of poses
(shared, or different per design) and returns the 6×6 Cartesian stiffness at P with
shape (n_designs, n_poses, 6, 6), the indices of MODEL.md §5, the joint angles, the
Π-joints' shear angles, the parallel-singularity margin and a mask with a reason for
every pose that could not be evaluated.  No Python loop over designs or poses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cycle import cycle_poses, shared_poses
from ..kernels import kernels_enabled
from ..kernels.indices import indices_batch
from ..kernels.smg import smg_stiffness_batch
from ..members.pi_joint import FLATTENED_TOL
from ..stiffness_indices import CartesianStiffnessResult, stiffness_indices
from .batch import JOINTS, LIMBS, DesignBatch
from .design import SMGDesign
from .kinematics import inverse_kinematics, parallel_singularity_margin
from .stiffness import (
    cartesian_stiffness_from_springs,
    limb_fourier_coefficients,
    limb_pi_joint_stiffness,
    shear_angles,
)

__all__ = ["StiffnessResult", "evaluate_stiffness", "as_batch", "postures", "pi_joints_at", "Postures",
           "FOURIER_MIN_POSES"]

#: From this many poses per design on, the Π-joints are interpolated (exactly) from a few
#: engine evaluations per design (`limb_fourier_coefficients`) instead of being
#: assembled at every pose; below it, assembling them directly is cheaper.
FOURIER_MIN_POSES = 16


@dataclass(frozen=True)
class StiffnessResult(CartesianStiffnessResult):
    """Evaluator output; leading axes (n_designs, n_poses).

    poses (…, 4): x, y, z (m), φ (rad) of P.  K (…, 6, 6): SAD [θ; δ_P] → wrench
    [n_P; f] in F0 (N·m, N, N/m blocks).  kappa_t (N), kappa_r (N·m), lambda_min_k22
    (N/m), lambda_min_k11 (N·m/rad).  theta (…, 2, 4): per limb [θ1, θ2, θ3, θ4] (rad).
    shear_deg (…, 2 limbs, 2 joints): proximal, distal shear angles.
    singularity_margin_deg (…): angle from the parallel singularity (§7).
    ok (…) bool: K was computed; reason (…) str: why not ('' when ok).
    Entries that are not ok hold NaN, always with a reason.
    """

    theta: np.ndarray
    shear_deg: np.ndarray
    singularity_margin_deg: np.ndarray
    ok: np.ndarray
    reason: np.ndarray

    @property
    def reachable(self) -> np.ndarray:
        """Alias of `ok`: the pose is reachable and the stiffness was computed."""
        return self.ok


def as_batch(designs) -> DesignBatch:
    """A DesignBatch from a DesignBatch, an SMGDesign or a sequence of SMGDesign."""
    if isinstance(designs, DesignBatch):
        return designs
    if isinstance(designs, SMGDesign):
        designs = [designs]
    return DesignBatch.from_designs(designs)


def _poses(batch: DesignBatch, poses, cycle):
    nd = len(batch)
    if cycle is not None:
        if poses is not None:
            raise ValueError("give either poses or cycle, not both")
        return cycle_poses(batch.reference_pose, batch.rotation_ratio, cycle)
    if poses is None:
        return batch.reference_pose[:, None, :]
    p = np.asarray(poses, dtype=float)
    if p.ndim == 1:
        p = p[None, :]
    if p.shape[-1] != 4:
        raise ValueError(f"poses: expected (..., 4) arrays of (x, y, z, phi), got shape {p.shape}")
    if p.ndim == 2:
        p = shared_poses(p, nd)
    if p.ndim != 3 or p.shape[0] != nd:
        raise ValueError(f"poses: expected (n_poses, 4) or (n_designs={nd}, n_poses, 4), got {p.shape}")
    if not np.isfinite(p).all():
        raise ValueError("poses: non-finite coordinates")
    return p


@dataclass(frozen=True)
class Postures:
    """Kinematics of a batch at its poses, and what can be evaluated (shared by the
    evaluators).  The `sub*` fields cover the valid designs only (indices `vidx`), with
    poses that cannot be evaluated replaced by the design's reference pose (`subok` False)
    so that the arrays stay finite; their results are then masked."""

    batch: DesignBatch
    poses: np.ndarray
    theta: np.ndarray
    shear: np.ndarray
    ok: np.ndarray
    reason: np.ndarray
    vidx: np.ndarray
    sub: DesignBatch | None
    subok: np.ndarray | None
    sub_theta: np.ndarray | None
    sub_poses: np.ndarray | None


def postures(designs, poses=None, cycle: int | None = None) -> Postures:
    """Inverse kinematics, shear angles and the ok mask with reasons for every design-pose."""
    batch = as_batch(designs)
    p = _poses(batch, poses, cycle)
    nd, npose = p.shape[:2]
    g = batch.geometry.map(lambda a: np.asarray(a)[:, None])
    theta, reach = inverse_kinematics(g, p)
    shear = shear_angles(theta, batch.alpha[:, None])
    reason = np.broadcast_to(batch.reason[:, None], (nd, npose)).copy()
    for j, limb in enumerate(LIMBS):
        reason[~reach[..., j] & (reason == "")] = f"pose unreachable by limb {limb}"
    with np.errstate(invalid="ignore"):
        flat = np.abs(np.cos(shear)) < FLATTENED_TOL
    for j, limb in enumerate(LIMBS):
        for k, joint in enumerate(JOINTS):
            reason[flat[..., j, k] & (reason == "")] = f"{joint} Π-joint of limb {limb} flattened"
    ok = reason == ""
    vidx = np.nonzero(batch.valid)[0]
    if not vidx.size:
        return Postures(batch, p, theta, shear, ok, reason, vidx, None, None, None, None)
    sub = batch if vidx.size == nd else batch.take(vidx)
    oks = ok[vidx]
    theta_s = np.where(oks[..., None, None], theta[vidx], sub.theta_ref[:, None])
    pose_s = np.where(oks[..., None], p[vidx], sub.reference_pose[:, None])
    return Postures(batch, p, theta, shear, ok, reason, vidx, sub, oks, theta_s, pose_s)


def pi_joints_at(post: Postures):
    """The valid designs' Π-joints in their limb frames at the (safe) postures:
    ([K_prox, K_dist], flattened), interpolated exactly when there are many poses."""
    sub = post.sub
    fourier = limb_fourier_coefficients(sub.alpha, sub.k_art, sub.members) \
        if post.poses.shape[1] >= FOURIER_MIN_POSES else None
    return limb_pi_joint_stiffness(post.sub_theta, sub.alpha[:, None], sub.k_art, sub.members, fourier)


def evaluate_stiffness(designs, poses=None, *, cycle: int | None = None) -> StiffnessResult:
    """Cartesian stiffness and indices of every design at every pose.

    designs: DesignBatch, SMGDesign or a sequence of them (n_designs).
    poses: None (each design's reference pose), (n_poses, 4) shared by all designs, or
    (n_designs, n_poses, 4); or cycle=n for n samples of each design's test cycle.
    """
    if kernels_enabled():
        return _evaluate_compiled(designs, poses, cycle)
    post = postures(designs, poses, cycle)
    batch, p, ok, reason = post.batch, post.poses, post.ok.copy(), post.reason.copy()
    nd, npose = p.shape[:2]
    k_full = np.full((nd, npose, 6, 6), np.nan)
    if post.vidx.size:
        sub = post.sub
        springs, _ = pi_joints_at(post)
        k = cartesian_stiffness_from_springs(
            sub.geometry.map(lambda a: np.asarray(a)[:, None]), post.sub_theta, post.sub_poses, springs
        )
        k_full[post.vidx] = np.where(post.subok[..., None, None], k, np.nan)
    singular = ok & ~np.all(np.isfinite(k_full), axis=(-1, -2))
    reason[singular] = "singular stiffness (a mechanism not restrained by any member)"
    ok &= ~singular
    idx = stiffness_indices(k_full)
    return StiffnessResult(
        names=list(batch.names),
        poses=p,
        K=k_full,
        kappa_t=idx.kappa_t,
        kappa_r=idx.kappa_r,
        lambda_min_k22=idx.lambda_min_k22,
        lambda_min_k11=idx.lambda_min_k11,
        theta=post.theta,
        shear_deg=np.degrees(post.shear),
        singularity_margin_deg=parallel_singularity_margin(post.theta, p[..., 3]),
        ok=ok,
        reason=reason,
    )


_SINGULAR = "singular stiffness (a mechanism not restrained by any member)"
#: the reasons of the compiled path's status codes (`model.kernels.smg`); 1: the design's own
_STATUS_REASONS = np.array(
    ["", None] + [f"pose unreachable by limb {limb}" for limb in LIMBS]
    + [f"{joint} Π-joint of limb {limb} flattened" for limb in LIMBS for joint in JOINTS] + [_SINGULAR],
    dtype=object)


def status_reasons(code, batch: DesignBatch) -> np.ndarray:
    """The reasons (nd, npose) of the compiled kernels' status codes (`model.kernels.smg`): '' when
    ok, the design's own reason when it is invalid (code 1)."""
    if not code.any():
        return np.full(code.shape, "", dtype=object)
    reason = _STATUS_REASONS[code]
    own = code == 1
    if own.any():
        reason[own] = np.broadcast_to(batch.reason[:, None], code.shape)[own]
    return reason


def _evaluate_compiled(designs, poses, cycle) -> StiffnessResult:
    """`evaluate_stiffness` by the compiled kernel :func:`model.kernels.smg.smg_stiffness_batch`:
    one pass over the design-poses, the batch packed once (`DesignBatch.kernel_arrays`)."""
    batch = as_batch(designs)
    p = _poses(batch, poses, cycle)
    nd, npose = p.shape[:2]
    pk = p[:1] if nd > 1 and p.strides[0] == 0 else p  # poses shared by every design
    pk = np.ascontiguousarray(pk, dtype=float)
    k = np.empty((nd, npose, 6, 6))
    theta = np.empty((nd, npose, 2, 4))
    shear = np.empty((nd, npose, 2, 2))
    scal = np.empty((nd, npose, 4))
    margin = np.empty((nd, npose))
    code = np.empty((nd, npose), dtype=np.int64)
    smg_stiffness_batch(*batch.kernel_arrays, pk, k, theta, shear, margin, code)
    indices_batch(k.reshape((-1, 6, 6)), scal.reshape((-1, 4)))
    ok = code == 0
    reason = status_reasons(code, batch)
    return StiffnessResult(
        names=list(batch.names), poses=p, K=k, kappa_t=scal[..., 0], kappa_r=scal[..., 1],
        lambda_min_k22=scal[..., 2], lambda_min_k11=scal[..., 3], theta=theta, shear_deg=shear,
        singularity_margin_deg=margin, ok=ok, reason=reason,
    )
