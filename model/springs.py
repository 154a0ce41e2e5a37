"""Generalized springs (thesis §3.2, MODEL.md §2).

A flexible member is a 12×12 stiffness between the SADs of its two end plates,
``w = K u`` with ``u = [u_i; u_j]`` and each SAD referred to its own end point.
The straight prismatic member is the 3-D Euler–Bernoulli frame element (3.12–3.14).
"""

from __future__ import annotations

import numpy as np

from .screws import rotate_stiffness, transfer

__all__ = ["beam_stiffness_local", "beam_stiffness", "member_frame", "check_spring", "free_free_from_clamped"]

# Permutation from the FE ordering [ux, uy, uz, θx, θy, θz] per node to ours [θ; δ].
_PERM = np.array([3, 4, 5, 0, 1, 2, 9, 10, 11, 6, 7, 8])
_INV = np.argsort(_PERM)


def beam_stiffness_local(length, ea, gj, ei_y, ei_z) -> np.ndarray:
    """Euler–Bernoulli 12×12 of (3.12–3.14) in the member frame (x along the member).

    length L (m), axial EA (N), torsional GJ (N·m²), bending EI_y about local y and
    EI_z about local z (N·m²); all (...,) broadcast.  Returns (..., 12, 12) acting on
    ``[θ_i; δ_i; θ_j; δ_j]`` in local components, each end referred to its own node:
    EA/L, GJ/L, 12EI/L³, 6EI/L², 4EI/L and 2EI/L in their standard places.
    """
    L, ea, gj, ei_y, ei_z = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (length, ea, gj, ei_y, ei_z)))
    k = np.zeros(L.shape + (12, 12))
    ax = ea / L
    to = gj / L
    z12, z6, z4, z2 = 12 * ei_z / L**3, 6 * ei_z / L**2, 4 * ei_z / L, 2 * ei_z / L
    y12, y6, y4, y2 = 12 * ei_y / L**3, 6 * ei_y / L**2, 4 * ei_y / L, 2 * ei_y / L
    # FE ordering: node i dofs 0..5 = ux uy uz rx ry rz; node j dofs 6..11.
    entries = {
        (0, 0): ax, (0, 6): -ax, (6, 6): ax,
        (3, 3): to, (3, 9): -to, (9, 9): to,
        # bending in the x–y plane (uy, θz): EI_z
        (1, 1): z12, (1, 5): z6, (1, 7): -z12, (1, 11): z6,
        (5, 5): z4, (5, 7): -z6, (5, 11): z2,
        (7, 7): z12, (7, 11): -z6, (11, 11): z4,
        # bending in the x–z plane (uz, θy): EI_y
        (2, 2): y12, (2, 4): -y6, (2, 8): -y12, (2, 10): -y6,
        (4, 4): y4, (4, 8): y6, (4, 10): y2,
        (8, 8): y12, (8, 10): y6, (10, 10): y4,
    }
    for (a, b), v in entries.items():  # written straight into our [θ; δ] order
        k[..., _INV[a], _INV[b]] = v
        k[..., _INV[b], _INV[a]] = v
    return k


def member_frame(x_axis, z_axis) -> np.ndarray:
    """Rotation whose columns are the member's local axes (x, y = z × x, z) in F0.

    x_axis (member direction) and z_axis (orthogonal to it): (..., 3) -> (..., 3, 3).
    """
    x = np.asarray(x_axis, dtype=float)
    z = np.asarray(z_axis, dtype=float)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=-1)


def beam_stiffness(length, ea, gj, ei_y, ei_z, x_axis, z_axis) -> np.ndarray:
    """The beam 12×12 of :func:`beam_stiffness_local` with its components in F0.

    x_axis: member direction, z_axis: the local z axis (the axis of EI_z), both (..., 3).
    """
    return rotate_stiffness(member_frame(x_axis, z_axis), beam_stiffness_local(length, ea, gj, ei_y, ei_z))


def check_spring(k, size: int = 12, name: str = "spring", rtol: float = 1e-9) -> np.ndarray:
    """Validate a user-supplied generalized spring: finite, (..., size, size), symmetric.

    Any symmetric 12×12 (or 6×6 for a member grounded at one end) is accepted (MODEL.md §2).
    Raises ValueError naming `name` and the problem.
    """
    k = np.asarray(k, dtype=float)
    if k.shape[-2:] != (size, size):
        raise ValueError(f"{name}: expected a {size}×{size} matrix, got shape {k.shape}")
    if not np.all(np.isfinite(k)):
        raise ValueError(f"{name}: matrix has non-finite entries")
    scale = np.max(np.abs(k)) if k.size else 0.0
    if np.max(np.abs(k - np.swapaxes(k, -1, -2)), initial=0.0) > rtol * max(scale, 1e-300):
        raise ValueError(f"{name}: matrix is not symmetric")
    return 0.5 * (k + np.swapaxes(k, -1, -2))


def free_free_from_clamped(k_jj, r_i, r_j) -> np.ndarray:
    """A member's 12×12 from its 6×6 at end j with end i clamped.

    A linear elastic member stores energy only through its deformation, the SAD of end j
    relative to where a rigid motion with end i would carry it: ``e = u_j − W u_i`` with
    W = transfer(r_i, r_j) (3.10), so ``V = ½ eᵀ K_jj e`` and
    ``K = [[Wᵀ K_jj W, −Wᵀ K_jj], [−K_jj W, K_jj]]``.  k_jj: (..., 6, 6); r_i, r_j: (..., 3).
    """
    k = np.asarray(k_jj, dtype=float)
    w = transfer(r_i, r_j)
    wt = np.swapaxes(w, -1, -2)
    top = np.concatenate([wt @ k @ w, -wt @ k], axis=-1)
    bot = np.concatenate([-k @ w, np.broadcast_to(k, (k @ w).shape)], axis=-1)
    return np.concatenate([top, bot], axis=-2)
