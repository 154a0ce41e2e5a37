"""Screw algebra for small-amplitude displacements (MODEL.md §1, thesis §3.1).

Conventions: a SAD screw referred to point A is ``u_A = [θ; δ_A]`` (rotation first),
a wrench referred to A is ``w_A = [n_A; f]`` (moment first).  Every function is batched:
leading axes ``...`` broadcast, the trailing axes are the ones named in the docstring.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "cpm",
    "transfer",
    "transfer_stiffness",
    "block_rotation",
    "rotate_screw",
    "rotate_stiffness",
    "joint_screws",
    "JOINT_KINDS",
]


def cpm(r: np.ndarray) -> np.ndarray:
    """Cross-product matrix ``CPM(r)`` with ``CPM(r) @ v == r × v``.

    r: (..., 3) -> (..., 3, 3).
    """
    r = np.asarray(r, dtype=float)
    out = np.zeros(r.shape + (3,))
    out[..., 0, 1] = -r[..., 2]
    out[..., 0, 2] = r[..., 1]
    out[..., 1, 0] = r[..., 2]
    out[..., 1, 2] = -r[..., 0]
    out[..., 2, 0] = -r[..., 1]
    out[..., 2, 1] = r[..., 0]
    return out


def transfer(r_from: np.ndarray, r_to: np.ndarray) -> np.ndarray:
    """SAD transfer matrix W of (3.10): ``u_B = W u_A`` for points A (r_from), B (r_to).

    ``W = [[1, 0], [-CPM(r_B - r_A), 1]]``, i.e. ``δ_B = δ_A + θ × (r_B - r_A)``.
    r_from, r_to: (..., 3) -> (..., 6, 6).  A stiffness known at B is referred to A
    as ``Wᵀ K_B W`` (see :func:`transfer_stiffness`).
    """
    r = np.asarray(r_to, dtype=float) - np.asarray(r_from, dtype=float)
    w = np.zeros(r.shape[:-1] + (6, 6))
    w[..., 0, 0] = w[..., 1, 1] = w[..., 2, 2] = 1.0
    w[..., 3, 3] = w[..., 4, 4] = w[..., 5, 5] = 1.0
    w[..., 3:, :3] = -cpm(r)
    return w


def transfer_stiffness(k_b: np.ndarray, r_a: np.ndarray, r_b: np.ndarray) -> np.ndarray:
    """Refer a 6×6 stiffness known at B to A: ``K_A = Wᵀ K_B W`` with W = transfer(A, B).

    k_b: (..., 6, 6); r_a, r_b: (..., 3) -> (..., 6, 6).
    """
    w = transfer(r_a, r_b)
    return np.swapaxes(w, -1, -2) @ k_b @ w


def block_rotation(rot: np.ndarray, blocks: int) -> np.ndarray:
    """Block-diagonal ``diag(R, ..., R)`` with `blocks` copies of R: (..., 3, 3) -> (..., 3b, 3b)."""
    rot = np.asarray(rot, dtype=float)
    out = np.zeros(rot.shape[:-2] + (3 * blocks, 3 * blocks))
    for b in range(blocks):
        out[..., 3 * b : 3 * b + 3, 3 * b : 3 * b + 3] = rot
    return out


def rotate_screw(rot: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Components of a 6-vector (SAD or wrench) in frame F0 from those in frame F.

    rot: (..., 3, 3), the columns are F's axes in F0; s: (..., 6) -> (..., 6).
    """
    s = np.asarray(s, dtype=float)
    top = np.einsum("...ij,...j->...i", rot, s[..., :3])
    bot = np.einsum("...ij,...j->...i", rot, s[..., 3:])
    return np.concatenate([top, bot], axis=-1)


def rotate_stiffness(rot: np.ndarray, k: np.ndarray) -> np.ndarray:
    """A stiffness in F0 from its components in frame F: ``K0 = D K Dᵀ``, D = diag(R, ...).

    Works for 6×6 (one body) and 12×12 (a generalized spring) matrices.
    rot: (..., 3, 3) with F's axes as columns; k: (..., 6b, 6b) -> (..., 6b, 6b).
    """
    k = np.asarray(k, dtype=float)
    d = block_rotation(rot, k.shape[-1] // 3)
    return d @ k @ np.swapaxes(d, -1, -2)


#: Number of freedoms of each joint kind of Table 3.1 (plus the rigid attachment).
JOINT_KINDS = {"rigid": 0, "R": 1, "P": 1, "H": 1, "C": 2, "U": 2, "S": 3, "F": 3}


def joint_screws(kind: str, axis, axis2=None, pitch: float | np.ndarray = 0.0) -> np.ndarray:
    """Unit screws of a joint's freedoms (Table 3.1), referred to a point on its axis.

    kind: one of R, P, H, C, S, F, U (or ``rigid``, no freedom).
    axis: (..., 3) unit vector e (for S and F the third, rotational, axis; for U the first).
    axis2: (..., 3) second unit vector for U (the second revolute, orthogonal to the
    first), for S and F (one in-plane direction: the frame is completed with
    e3 = axis, e1 = axis2, e2 = e3 × e1).
    pitch: helical pitch p (m/rad) for H.
    Returns (..., 6, k): column j is ``s_j`` with k = JOINT_KINDS[kind].

    R ``[e; 0]``, P ``[0; e]``, H ``[e; p e]``, C = R + P on one axis,
    U = two R with intersecting orthogonal axes, S = three R through one point,
    F = two P in the plane + R about its normal.
    """
    if kind not in JOINT_KINDS:
        raise ValueError(f"unknown joint kind {kind!r}; expected one of {sorted(JOINT_KINDS)}")
    e = np.asarray(axis, dtype=float)
    zero = np.zeros_like(e)

    def col(rot, disp):
        return np.concatenate([rot, disp], axis=-1)

    if kind == "rigid":
        return np.zeros(e.shape[:-1] + (6, 0))
    if kind == "R":
        cols = [col(e, zero)]
    elif kind == "P":
        cols = [col(zero, e)]
    elif kind == "H":
        p = np.asarray(pitch, dtype=float)[..., None]
        cols = [col(e, p * e)]
    elif kind == "C":
        cols = [col(e, zero), col(zero, e)]
    else:
        if axis2 is None:
            raise ValueError(f"joint kind {kind} needs a second axis (axis2)")
        e2 = np.asarray(axis2, dtype=float)
        if kind == "U":
            cols = [col(e, zero), col(e2, zero)]
        else:
            e1, e3 = e2, e
            e2b = np.cross(e3, e1)
            if kind == "S":
                cols = [col(e1, zero), col(e2b, zero), col(e3, zero)]
            else:  # F
                cols = [col(zero, e1), col(zero, e2b), col(e3, zero)]
    return np.stack(cols, axis=-1)
