"""Classical lamination theory (MODEL.md §4 composite data, thesis Ch. 6).

Plane-stress ply stiffness Q, rotated Q̄(θ), the ABD matrix of a stacking sequence, the
laminate's effective membrane moduli and mass per area.  Conventions (as composipy's):
angles in degrees from the laminate x axis (the member axis), the first ply is the
bottom one, z measured from the mid-plane upward, shear strain is engineering strain, so
``[N; M] = [[A, B], [B, D]] [ε⁰; κ]`` with N in N/m, M in N·m/m.

Batched: angles (..., P) with an `active` mask (..., P) for laminates of different ply
counts in one array (inactive plies are ignored wherever they sit).

The beam model of a laminate section uses only the membrane moduli (from A⁻¹):
bending–extension coupling (B ≠ 0, unsymmetric layups) and shear–extension coupling
(A16, A26 ≠ 0, unbalanced layups) are *not* captured; :func:`laminate_flags` reports them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "PlyArrays",
    "ply_q",
    "rotated_q",
    "abd",
    "Laminate",
    "laminate",
    "effective_moduli",
    "laminate_flags",
]


@dataclass(frozen=True)
class PlyArrays:
    """Ply material: E1, E2, G12 (Pa), ν12, ρ (kg/m³), ply thickness t (m); arrays (...)."""

    e1: np.ndarray
    e2: np.ndarray
    g12: np.ndarray
    nu12: np.ndarray
    rho: np.ndarray
    t: np.ndarray

    @classmethod
    def from_material(cls, mat) -> PlyArrays:
        """From a validated `PlyMaterial` (or any object with E1, E2, G12, nu12, rho, t)."""
        return cls(*(np.asarray(float(getattr(mat, f)))
                     for f in ("E1", "E2", "G12", "nu12", "rho", "t")))


def ply_q(ply: PlyArrays) -> np.ndarray:
    """Reduced (plane-stress) stiffness of a ply in its own axes: (..., 3, 3), Pa.

    ``Q11 = E1/(1 − ν12ν21)``, ``Q22 = E2/(1 − ν12ν21)``, ``Q12 = ν12 E2/(1 − ν12ν21)``,
    ``Q66 = G12``, with ``ν21 = ν12 E2/E1``.
    """
    e1, e2, g12, nu12 = (np.asarray(v, dtype=float) for v in (ply.e1, ply.e2, ply.g12, ply.nu12))
    nu21 = nu12 * e2 / e1
    den = 1 - nu12 * nu21
    q = np.zeros(np.broadcast_shapes(e1.shape, e2.shape, g12.shape, nu12.shape) + (3, 3))
    q[..., 0, 0] = e1 / den
    q[..., 1, 1] = e2 / den
    q[..., 0, 1] = q[..., 1, 0] = nu12 * e2 / den
    q[..., 2, 2] = g12
    return q


def rotated_q(q, angle_deg) -> np.ndarray:
    """Q̄(θ) of a ply turned by θ (degrees) about the laminate normal: (..., 3, 3).

    q: (..., 3, 3) from :func:`ply_q`; angle_deg (...) broadcast.  The standard
    transformation ``Q̄ = T⁻¹ Q T⁻ᵀ`` written out (engineering shear strain).
    """
    q = np.asarray(q, dtype=float)
    th = np.radians(np.asarray(angle_deg, dtype=float))
    c, s = np.cos(th), np.sin(th)
    q11, q22, q12, q66 = q[..., 0, 0], q[..., 1, 1], q[..., 0, 1], q[..., 2, 2]
    c2, s2, cs = c * c, s * s, c * s
    out = np.zeros(np.broadcast_shapes(q.shape[:-2], th.shape) + (3, 3))
    out[..., 0, 0] = q11 * c2 * c2 + 2 * (q12 + 2 * q66) * s2 * c2 + q22 * s2 * s2
    out[..., 1, 1] = q11 * s2 * s2 + 2 * (q12 + 2 * q66) * s2 * c2 + q22 * c2 * c2
    out[..., 0, 1] = out[..., 1, 0] = (q11 + q22 - 4 * q66) * s2 * c2 + q12 * (s2 * s2 + c2 * c2)
    out[..., 2, 2] = (q11 + q22 - 2 * q12 - 2 * q66) * s2 * c2 + q66 * (s2 * s2 + c2 * c2)
    out[..., 0, 2] = out[..., 2, 0] = (q11 - q12 - 2 * q66) * c2 * cs + (q12 - q22 + 2 * q66) * s2 * cs
    out[..., 1, 2] = out[..., 2, 1] = (q11 - q12 - 2 * q66) * s2 * cs + (q12 - q22 + 2 * q66) * c2 * cs
    return out


def abd(angles_deg, ply: PlyArrays, active=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A (N/m), B (N), D (N·m) of stacking sequences: each (..., 3, 3).

    angles_deg: (..., P), bottom ply first; ply: material arrays broadcasting with (...);
    active: (..., P) bool, default all plies.  With ply boundaries z_k measured from the
    mid-plane, ``A = Σ Q̄_k (z_k − z_{k−1})``, ``B = ½ Σ Q̄_k (z_k² − z_{k−1}²)``,
    ``D = ⅓ Σ Q̄_k (z_k³ − z_{k−1}³)``.
    """
    ang = np.asarray(angles_deg, dtype=float)
    act = np.ones(ang.shape, dtype=bool) if active is None else np.broadcast_to(np.asarray(active, bool), ang.shape)
    t = np.asarray(ply.t, dtype=float)[..., None] * act  # (..., P) thickness of each active ply
    top = np.cumsum(t, axis=-1)
    total = top[..., -1:]
    z1 = top - total / 2
    z0 = z1 - t
    qbar = rotated_q(ply_q(ply)[..., None, :, :], ang)  # (..., P, 3, 3)
    w = lambda p: (z1**p - z0**p)[..., None, None]  # noqa: E731
    a = np.sum(qbar * w(1), axis=-3)
    b = np.sum(qbar * w(2), axis=-3) / 2
    d = np.sum(qbar * w(3), axis=-3) / 3
    return a, b, d


def effective_moduli(a, thickness) -> dict[str, np.ndarray]:
    """Membrane moduli from A⁻¹ (MODEL.md §10): ``E_x = 1/(t a11)``, ``E_y = 1/(t a22)``,
    ``G_xy = 1/(t a66)``, ``ν_xy = −a12/a11`` (a = A⁻¹; B ignored, see the module doc)."""
    inv = np.linalg.inv(np.asarray(a, dtype=float))
    t = np.asarray(thickness, dtype=float)
    return {
        "Ex": 1 / (t * inv[..., 0, 0]),
        "Ey": 1 / (t * inv[..., 1, 1]),
        "Gxy": 1 / (t * inv[..., 2, 2]),
        "nuxy": -inv[..., 0, 1] / inv[..., 0, 0],
    }


def laminate_flags(a, b, thickness, tol: float = 1e-9) -> dict[str, np.ndarray]:
    """{'symmetric': B = 0, 'balanced': A16 = A26 = 0}, to `tol` of the scales |A| t and |A|."""
    a = np.asarray(a)
    scale_a = np.max(np.abs(a), axis=(-1, -2))
    sym = np.max(np.abs(np.asarray(b)), axis=(-1, -2)) <= tol * scale_a * np.asarray(thickness)
    bal = np.maximum(np.abs(a[..., 0, 2]), np.abs(a[..., 1, 2])) <= tol * scale_a
    return {"symmetric": sym, "balanced": bal}


@dataclass(frozen=True)
class Laminate:
    """A laminate's CLT results; arrays (...)."""

    A: np.ndarray
    B: np.ndarray
    D: np.ndarray
    thickness: np.ndarray
    Ex: np.ndarray
    Ey: np.ndarray
    Gxy: np.ndarray
    nuxy: np.ndarray
    mass_per_area: np.ndarray
    symmetric: np.ndarray
    balanced: np.ndarray


def laminate(angles_deg, ply: PlyArrays, active=None) -> Laminate:
    """ABD, thickness (m), effective moduli, mass per area (kg/m²) and the symmetric /
    balanced flags of stacking sequences (see :func:`abd`)."""
    ang = np.asarray(angles_deg, dtype=float)
    act = np.ones(ang.shape, dtype=bool) if active is None else np.broadcast_to(np.asarray(active, bool), ang.shape)
    a, b, d = abd(ang, ply, act)
    t = np.asarray(ply.t, dtype=float) * np.sum(act, axis=-1)
    mod = effective_moduli(a, t)
    flags = laminate_flags(a, b, t)
    return Laminate(a, b, d, t, mod["Ex"], mod["Ey"], mod["Gxy"], mod["nuxy"], np.asarray(ply.rho) * t,
                    flags["symmetric"], flags["balanced"])
