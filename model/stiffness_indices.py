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

from .kernels import kernels_enabled

__all__ = ["StiffnessIndices", "stiffness_indices", "stiffness_improvement_index", "eigvalsh3_min",
           "CartesianStiffnessResult"]


@dataclass(frozen=True)
class StiffnessIndices:
    """κ_t (N), κ_r (N·m), λ_min(K22) (N/m), λ_min(K11) (N·m/rad); arrays (...,)."""

    kappa_t: np.ndarray
    kappa_r: np.ndarray
    lambda_min_k22: np.ndarray
    lambda_min_k11: np.ndarray


#: Smith's formula loses accuracy as the two smallest eigenvalues meet (r → 1: the error in
#: φ grows like eps/sqrt(1 − r)); below this margin those items are solved by LAPACK instead
NEAR_DOUBLE = 1e-6


@dataclass(frozen=True)
class CartesianStiffnessResult:
    """What every robot family's stiffness evaluation returns first, leading axes (n_designs,
    n_poses): design names, poses, the 6×6 K at the TCP (SAD [θ; δ] → wrench [n; f] in F0) and
    its indices κ_t (N), κ_r (N·m), λ_min(K22) (N/m), λ_min(K11) (N·m/rad); each family adds its
    joint variables and then `ok` and `reason`."""

    names: list[str]
    poses: np.ndarray
    K: np.ndarray
    kappa_t: np.ndarray
    kappa_r: np.ndarray
    lambda_min_k22: np.ndarray
    lambda_min_k11: np.ndarray


def eigvalsh3_min(a) -> np.ndarray:
    """Least eigenvalue of symmetric 3×3 matrices (..., 3, 3) -> (...): closed form (Smith 1961)
    elementwise over the batch, and LAPACK for the items whose two smallest eigenvalues
    (nearly) coincide, where the closed form would lose half the digits (a symmetric robot at a
    symmetric pose); relative error ~1e-13 throughout."""
    a = np.asarray(a, dtype=float)
    a00, a11, a22 = a[..., 0, 0], a[..., 1, 1], a[..., 2, 2]
    a01, a02, a12 = a[..., 0, 1], a[..., 0, 2], a[..., 1, 2]
    q = (a00 + a11 + a22) / 3
    b00, b11, b22 = a00 - q, a11 - q, a22 - q
    p2 = (b00**2 + b11**2 + b22**2 + 2 * (a01**2 + a02**2 + a12**2)) / 6
    p = np.sqrt(p2)
    det = b00 * (b11 * b22 - a12**2) - a01 * (a01 * b22 - a12 * a02) + a02 * (a01 * a12 - b11 * a02)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where(p > 0, det / (2 * p**3), 0.0)
    phi = np.arccos(np.clip(r, -1.0, 1.0)) / 3
    out = q + 2 * p * np.cos(phi + 2 * np.pi / 3)
    near = r > 1 - NEAR_DOUBLE  # (NaN items compare False)
    if np.any(near):
        near &= np.all(np.isfinite(a), axis=(-1, -2))
        out = np.array(out)
        out[near] = np.linalg.eigvalsh(a[near])[..., 0]
    return out


def stiffness_indices(k) -> StiffnessIndices:
    """The indices of (3.42)–(3.49) and the plain λ_min of the diagonal blocks; k: (..., 6, 6)
    → each (...).  Compiled (:mod:`model.kernels.indices`) unless ``SMG_KERNELS=numpy``."""
    k = np.asarray(k, dtype=float)
    if kernels_enabled() and k.shape[-2:] == (6, 6):
        from .kernels.indices import indices_batch

        out = np.empty(k.shape[:-2] + (4,))
        indices_batch(np.ascontiguousarray(k.reshape((-1, 6, 6))), out.reshape((-1, 4)))
        return StiffnessIndices(out[..., 0], out[..., 1], out[..., 2], out[..., 3])
    k11, k12, k22 = k[..., :3, :3], k[..., :3, 3:], k[..., 3:, 3:]
    k12t = np.swapaxes(k12, -1, -2)
    gf = k12t @ k12 + k22 @ k22
    gn = k11 @ k11 + k12 @ k12t
    four = np.stack([gf, gn, k22, k11], axis=-3)
    ok = np.all(np.isfinite(four), axis=(-1, -2))
    lam = eigvalsh3_min(np.where(ok[..., None, None], four, 0.0))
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
