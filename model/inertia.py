"""Rigid-body inertia for SAD rates and the generalized eigenproblem (thesis Ch. 4, (4.49)–(4.52)).

Generic: any body, any robot.  A body's kinetic energy ``T = ½ u̇ᵀ M u̇`` with its SAD rate
``u̇ = [ω; v_ref]`` referred to a reference point; natural frequencies from ``K v = ω² M v``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .screws import transfer

__all__ = ["rigid_body_inertia", "point_mass_inertia", "generalized_eigh", "frame_inertia", "squared_frequencies",
           "FrequencyResult"]

#: a direction whose μ = 1/ω² is below this fraction of the largest is massless (ω = +inf)
MASSLESS_TOL = 1e-12


@dataclass(frozen=True)
class FrequencyResult:
    """Natural frequencies of designs at poses, leading axes (n_designs, n_poses):
    frequencies_hz (…, n) lowest first, in the family's elastodynamic coordinates; modes
    (…, n, n) M-normalised columns, or None; ok, reason as in the stiffness evaluators (NaN
    where not ok)."""

    names: list[str]
    poses: np.ndarray
    frequencies_hz: np.ndarray
    modes: np.ndarray | None
    ok: np.ndarray
    reason: np.ndarray


def rigid_body_inertia(mass, com, inertia, ref) -> np.ndarray:
    """A rigid body's 6×6 inertia for SAD rates ``[ω; v_ref]`` referred to `ref`.

    ``T = ½ (m |v_c|² + ωᵀ I_c ω)`` with ``[ω; v_c] = W [ω; v_ref]``, W = transfer(ref, c):
    ``M_ref = Wᵀ diag(I_c, m 1) W``.  mass (...); com, ref (..., 3); inertia (..., 3, 3) at
    the COM in F0.  Returns (..., 6, 6).
    """
    m = np.asarray(mass, dtype=float)
    d = np.zeros(np.broadcast_shapes(m.shape, np.shape(inertia)[:-2]) + (6, 6))
    d[..., :3, :3] = inertia
    d[..., 3, 3] = d[..., 4, 4] = d[..., 5, 5] = m
    w = transfer(ref, com)
    return np.swapaxes(w, -1, -2) @ d @ w


def point_mass_inertia(mass, point, ref) -> np.ndarray:
    """A point mass at `point` as a 6×6 inertia referred to `ref`: (..., 6, 6)."""
    return rigid_body_inertia(mass, point, np.zeros(np.shape(point)[:-1] + (3, 3)), ref)


def frame_inertia(rot, diag) -> np.ndarray:
    """R diag(I) Rᵀ: principal inertias (..., 3) in the frame with axes rot (..., 3, 3) as columns."""
    return (rot * np.asarray(diag)[..., None, :]) @ np.swapaxes(rot, -1, -2)


def generalized_eigh(k, m, vectors: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Eigenpairs of ``K v = λ M v`` (M positive definite), batched: λ ascending (..., n)
    and M-orthonormal modes (..., n, n) (columns; None unless `vectors`), via M = L Lᵀ,
    L⁻¹ K L⁻ᵀ y = λ y."""
    inv = np.linalg.inv(np.linalg.cholesky(m))
    half = np.ascontiguousarray(np.swapaxes(inv @ k, -1, -2))  # (L⁻¹K)ᵀ = K L⁻ᵀ, K symmetric
    a = inv @ half
    a = 0.5 * (a + np.swapaxes(a, -1, -2))
    if not vectors:
        return np.linalg.eigvalsh(a), None
    lam, y = np.linalg.eigh(a)
    return lam, np.swapaxes(inv, -1, -2) @ y


def squared_frequencies(k, m) -> np.ndarray:
    """ω² of ``K v = ω² M v`` ascending (..., n) for positive definite K and positive
    semidefinite M: the massless directions (a point mass's rotations) at +inf.  Through the
    reciprocal pencil ``M v = μ K v`` (μ = 1/ω², K = L Lᵀ), which needs no inverse of M."""
    inv = np.linalg.inv(np.linalg.cholesky(k))
    a = inv @ m @ np.swapaxes(inv, -1, -2)
    mu = np.linalg.eigvalsh(0.5 * (a + np.swapaxes(a, -1, -2)))[..., ::-1]  # largest μ: lowest ω
    top = np.max(np.abs(mu), axis=-1, keepdims=True)
    with np.errstate(divide="ignore"):
        return np.where(mu > MASSLESS_TOL * top, 1.0 / np.where(mu > 0, mu, 1.0), np.inf)
