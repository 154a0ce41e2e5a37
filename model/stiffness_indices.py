"""Stiffness indices of a 6×6 Cartesian stiffness (MODEL.md §5, thesis (3.42)–(3.49)).

With ``K = [[K11, K12], [K12ᵀ, K22]]`` (rotation first: K11 in N·m, K12 in N, K22 in N/m),
the thesis's dimensionless construction with orthogonal eigenvector matrices reduces to

    κ_t = sqrt(λ_min(K12ᵀ K12 + K22 K22))   translational index, reported in N
    κ_r = sqrt(λ_min(K11 K11 + K12 K12ᵀ))   rotational index, reported in N·m

(the orthogonal factors cancel in G Gᵀ).  The plainer ``λ_min(K22)`` (N/m, the least
translational stiffness when the platform is kept from rotating) and ``λ_min(K11)``
(N·m/rad, the least rotational stiffness when P is kept from translating) are offered too.
SII (5.11) = (κ_t/κ_t0 + κ_r/κ_r0)/2 against a reference design.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["StiffnessIndices", "stiffness_indices", "stiffness_improvement_index"]


@dataclass(frozen=True)
class StiffnessIndices:
    """κ_t (N), κ_r (N·m), λ_min(K22) (N/m), λ_min(K11) (N·m/rad); arrays (...,)."""

    kappa_t: np.ndarray
    kappa_r: np.ndarray
    lambda_min_k22: np.ndarray
    lambda_min_k11: np.ndarray


def stiffness_indices(k) -> StiffnessIndices:
    """The indices of (3.49) and the plain λ_min of the diagonal blocks; k: (..., 6, 6)."""
    k = np.asarray(k, dtype=float)
    k11, k12, k22 = k[..., :3, :3], k[..., :3, 3:], k[..., 3:, 3:]
    k12t = np.swapaxes(k12, -1, -2)
    gf = k12t @ k12 + k22 @ k22
    gn = k11 @ k11 + k12 @ k12t
    four = np.stack([gf, gn, k22, k11], axis=-3)
    ok = np.all(np.isfinite(four), axis=(-1, -2))
    lam = np.linalg.eigvalsh(np.where(ok[..., None, None], four, 0.0))[..., 0]
    lam = np.where(ok, lam, np.nan)
    return StiffnessIndices(
        np.sqrt(np.maximum(lam[..., 0], 0.0)),
        np.sqrt(np.maximum(lam[..., 1], 0.0)),
        lam[..., 2],
        lam[..., 3],
    )


def stiffness_improvement_index(kappa_t, kappa_r, kappa_t0, kappa_r0):
    """SII of (5.11): ``(κ_t/κ_t0 + κ_r/κ_r0)/2`` (dimensionless; 1 for the reference)."""
    return 0.5 * (np.asarray(kappa_t) / kappa_t0 + np.asarray(kappa_r) / kappa_r0)
