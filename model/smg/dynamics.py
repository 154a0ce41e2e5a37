"""Elastodynamics of the SMG: mass matrix and natural frequencies (MODEL.md §6, thesis Ch. 4).

Motors locked; rigid elbow brackets (EB), wrist brackets (WB) and platform (MP) with the
design's masses and inertias; massless flexible members (optionally half of each
member's mass lumped on each of its end bodies, at its hinge points).  Coordinates: the
SADs of EB_I (at O_I2), EB_II (at O_II2), MP (at P), and the WB–MP revolute angles γ_I,
γ_II: 20 in all, ordered as `robot_assembly` creates them (MP, EB_I, γ_I, EB_II, γ_II).

K is the condensed stiffness of the engine in these coordinates (4.12); M is the Hessian
of the kinetic energy ``T = ½ Σ_b u̇_bᵀ M_b u̇_b`` (4.49–4.52) linearised at the posture,
assembled with the same engine (each body's SAD is a linear map of the coordinates).
The natural frequencies solve ``K v = ω² M v``; reported in Hz, lowest first.
"""

from __future__ import annotations

import numpy as np

from ..assembly import Assembly
from ..inertia import FrequencyResult, generalized_eigh, point_mass_inertia, rigid_body_inertia
from ..kernels import kernels_enabled
from .evaluate import Postures, pi_joints_at, postures
from .kinematics import E_Z, limb_points
from .stiffness import limb_rotation, pi_joints_in_f0, robot_assembly

__all__ = [
    "rigid_body_inertia",
    "point_mass_inertia",
    "robot_dynamics",
    "dynamics_assembly",
    "generalized_eigh",
    "FrequencyResult",
    "natural_frequencies",
]


def _frame_inertia(rot, diag) -> np.ndarray:
    """R diag(I) Rᵀ: principal inertias (..., 3) in the frame with axes rot (..., 3, 3)."""
    return (rot * np.asarray(diag)[..., None, :]) @ np.swapaxes(rot, -1, -2)


def robot_dynamics(post: Postures, lumped: bool = False) -> tuple[np.ndarray, np.ndarray, Assembly]:
    """K and M (n_valid, n_poses, 20, 20) of the valid designs at their (safe) postures."""
    sub = post.sub
    g = sub.geometry.map(lambda a: np.asarray(a)[:, None])
    theta, pose = post.sub_theta, post.sub_poses
    springs, _ = pi_joints_at(post)
    k_prox, k_dist = pi_joints_in_f0(theta, springs)
    asm = dynamics_assembly(limb_points(g, theta), pose, theta, k_prox, k_dist, sub, lumped)
    return asm.hessian(), asm.mass_matrix(), asm


def dynamics_assembly(pts, pose, theta, k_prox, k_dist, sub, lumped: bool = False) -> Assembly:
    """The 20-coordinate assembly with its springs and inertias.

    pts (..., 2, 3) limb points, pose (..., 4), theta (..., 2, 4) (θ1 gives each limb's
    frame) and the F0 springs, all in one frame (so a test can turn the whole robot);
    sub: the designs (body data, members), design axis first.
    """
    asm = robot_assembly(pts, pose, k_prox, k_dist)
    rot = limb_rotation(theta)  # (..., 2, 3, 3): (u, n, e_z)
    b = sub.bodies
    mass, com, inertia = (np.asarray(x)[:, None] for x in (b.mass, b.com, b.inertia))  # (nd, 1, 4, ...)
    for j, name in enumerate(("I", "II")):
        r = rot[..., j, :, :]
        for k, (body, origin) in enumerate(((f"EB_{name}", pts.o2), (f"WB_{name}", pts.o3))):
            c = origin[..., j, :] + np.einsum("...ij,...j->...i", r, com[..., 1 + k, :])
            asm.add_inertia(asm.bodies[body], rigid_body_inertia(
                mass[..., 1 + k], c, _frame_inertia(r, inertia[..., 1 + k, :]), asm.bodies[body].ref))
    phi = pose[..., 3]
    c, s = np.cos(phi), np.sin(phi)
    zero, one = np.zeros_like(phi), np.ones_like(phi)
    r_mp = np.stack([np.stack([c, -s, zero], -1), np.stack([s, c, zero], -1), np.stack([zero, zero, one], -1)], -2)
    p = pose[..., :3]
    c_mp = p + np.einsum("...ij,...j->...i", r_mp, com[..., 3, :])
    asm.add_inertia(asm.bodies["MP"], rigid_body_inertia(mass[..., 3], c_mp, _frame_inertia(r_mp, inertia[..., 3, :]),
                                                         p))
    if lumped:
        _lump_members(asm, sub, pts)
    return asm


def _lump_members(asm: Assembly, sub, pts) -> None:
    """Half of each member's mass at its hinge point on each moving end body."""
    lengths = (sub.geometry.l2, sub.geometry.l3)
    for k, (members, mpl) in enumerate(zip(sub.members, sub.mass_per_length)):
        half = 0.5 * np.asarray(mpl) * np.asarray(lengths[k])[:, None]  # (nd, M)
        for j, name in enumerate(("I", "II")):
            a = sub.alpha[:, None, j, k]  # (nd, 1)
            u, n = pts.u[..., j, :], pts.n[..., j, :]
            q = np.cos(a)[..., None] * u + np.sin(a)[..., None] * E_Z  # (nd, np, 3)
            off = (np.asarray(members.line)[:, None, :, None] * np.asarray(members.spacing)[:, None, None, None] / 2
                   * q[..., None, :] + np.asarray(members.offset)[:, None, :, None] * n[..., None, :])  # (nd, np, M, 3)
            ends = [(f"EB_{name}", pts.o2)] if k == 0 else [(f"EB_{name}", pts.o2), (f"WB_{name}", pts.o3)]
            for body, centre in ends:
                ref = asm.bodies[body].ref
                m6 = point_mass_inertia(half[:, None, :], centre[..., j, None, :] + off, ref[..., None, :])
                asm.add_inertia(asm.bodies[body], m6.sum(axis=-3))


def natural_frequencies(designs, poses=None, *, cycle: int | None = None, lumped: bool = False,
                        modes: bool = False, n: int | None = None) -> FrequencyResult:
    """Natural frequencies of every design at every pose (batched; see module doc): ``K v = ω² M v``
    with K (4.12) and M (4.49)–(4.52) in the 20 coordinates, (n_designs, n_poses, 20) Hz, lowest first.

    lumped: half of each member's mass on each of its end bodies (the drive unit's share
    does not move).  modes: also return the mode shapes (…, 20, 20).  n: only the n lowest
    (…, n) (and modes' first n columns), the same values as the first n of the full spectrum; by the
    compiled kernel :func:`model.kernels.modal.smg_modal_batch` (K and M assembled per design-pose,
    Cholesky of M, Householder tridiagonalisation, implicit QL) unless ``SMG_KERNELS=numpy`` or `modes`.
    """
    if n is not None and not 1 <= int(n) <= 20:
        raise ValueError(f"n: between 1 and 20, got {n}")
    width = 20 if n is None else int(n)
    if n is not None and not modes and kernels_enabled():
        return _natural_frequencies_compiled(designs, poses, cycle, lumped, width)
    post = postures(designs, poses, cycle)
    nd, npose = post.poses.shape[:2]
    freq = np.full((nd, npose, width), np.nan)
    shapes = np.full((nd, npose, 20, width), np.nan) if modes else None
    ok, reason = post.ok.copy(), post.reason.copy()
    if post.vidx.size:
        k, m, _ = robot_dynamics(post, lumped)
        lam, vec = generalized_eigh(k, m, vectors=modes)
        lam, vec = lam[..., :width], None if vec is None else vec[..., :width]
        f = np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi)
        freq[post.vidx] = np.where(post.subok[..., None], f, np.nan)
        if modes:
            shapes[post.vidx] = np.where(post.subok[..., None, None], vec, np.nan)
    return FrequencyResult(list(post.batch.names), post.poses, freq, shapes, ok, reason)


def _natural_frequencies_compiled(designs, poses, cycle, lumped: bool, n: int) -> FrequencyResult:
    """The n lowest frequencies by :func:`model.kernels.modal.smg_modal_batch` (K and M assembled and
    the pencil solved per design-pose); ok and reasons as `postures`'."""
    from ..kernels.modal import smg_modal_batch
    from .evaluate import _poses, as_batch, status_reasons

    batch = as_batch(designs)
    p = _poses(batch, poses, cycle)
    nd, npose = p.shape[:2]
    pk = p[:1] if nd > 1 and p.strides[0] == 0 else p  # poses shared by every design
    pk = np.ascontiguousarray(pk, dtype=float)
    b = batch.bodies
    smass = np.empty((len(batch), 3, 7))  # per EB, WB, MP: mass, COM, principal inertias
    smass[:, :, 0] = b.mass[:, 1:]
    smass[:, :, 1:4] = b.com[:, 1:]
    smass[:, :, 4:] = b.inertia[:, 1:]
    arrays = batch.kernel_arrays
    if lumped:
        lengths = (batch.geometry.l2, batch.geometry.l3)
        halves = [np.ascontiguousarray(0.5 * np.asarray(mpl, dtype=float)
                                       * np.asarray(lengths[k], dtype=float)[:, None])
                  for k, mpl in enumerate(batch.mass_per_length)]
    else:  # massless members: nothing lumped
        halves = [np.zeros(mem.shape[:2]) for mem in (arrays[2], arrays[4])]  # mem_p, mem_d: (nd, M)
    lam = np.empty((nd, npose, n))
    code = np.empty((nd, npose), dtype=np.int64)
    smg_modal_batch(*arrays, smass.reshape(len(batch), 21), halves[0], halves[1], pk, lam, code)
    if np.any(code == 9):
        raise np.linalg.LinAlgError("Matrix is not positive definite")
    ok = code == 0
    reason = status_reasons(code, batch)
    return FrequencyResult(list(batch.names), p, np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi), None, ok, reason)
