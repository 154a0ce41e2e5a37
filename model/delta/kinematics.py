"""The Delta's frames and closed-form inverse kinematics (DELTA.md §1–2), batched.

Limb k = 0, 1, 2 at γ_k = 0°, 120°, 240° about +Z: radial u_k = (cos γ_k, sin γ_k, 0), motor
axis t_k = e_z × u_k through B_k = R u_k.  For a TCP position P (the platform never
rotates), P_c = P − h e_z, C_k = P_c + r u_k, D = C_k − B_k, a = D·u_k, c = D·e_z,
ρ = √(a² + c²), K = (|D|² + L_a² − L_b²)/(2 L_a), and the elbow-out branch

    θ_k = atan2(c, a) − arccos(K/ρ),    E_k = B_k + L_a (cos θ_k u_k + sin θ_k e_z);

a pose is unreachable when |K| ≥ ρ for any limb.  All arrays (..., 3) with leading
designs × poses axes; lengths in m, angles in rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LIMB_ANGLES", "limb_axes", "DeltaGeometryArrays", "DeltaPoints", "inverse_kinematics", "delta_points",
           "REACH_TOL"]

LIMB_ANGLES = np.radians([0.0, 120.0, 240.0])
E_Z = np.array([0.0, 0.0, 1.0])
#: |K|/ρ above 1 − REACH_TOL is out of reach (the arm and bar aligned: a serial singularity)
REACH_TOL = 1e-9


def limb_axes() -> tuple[np.ndarray, np.ndarray]:
    """u_k and t_k of the three limbs: (3, 3) each (rows k)."""
    c, s = np.cos(LIMB_ANGLES), np.sin(LIMB_ANGLES)
    u = np.stack([c, s, np.zeros(3)], axis=-1)
    t = np.cross(E_Z, u)
    return u, t


@dataclass(frozen=True)
class DeltaGeometryArrays:
    """R, L_a, L_b, w, r, h (m), arrays of one broadcastable shape (one entry per design)."""

    base_radius: np.ndarray
    upper_arm: np.ndarray
    forearm: np.ndarray
    bar_spacing: np.ndarray
    platform_radius: np.ndarray
    tool_offset: np.ndarray


@dataclass(frozen=True)
class DeltaPoints:
    """A posture's points (..., 3 limbs, 3) and directions: B, E, C (pair centres), u, t,
    arm direction d_a, P_c (..., 3)."""

    b: np.ndarray
    e: np.ndarray
    c: np.ndarray
    u: np.ndarray
    t: np.ndarray
    arm: np.ndarray
    pc: np.ndarray


def inverse_kinematics(g: DeltaGeometryArrays, p) -> tuple[np.ndarray, np.ndarray]:
    """θ (..., 3) and reachable (...,) for TCP positions p (..., 3) (NaN where unreachable)."""
    p = np.asarray(p, dtype=float)
    u, _ = limb_axes()
    col = lambda x: np.asarray(x, dtype=float)[..., None]  # noqa: E731 - per-limb broadcast
    pc = p - col(g.tool_offset) * E_Z
    d = pc[..., None, :] + col(g.platform_radius)[..., None] * u - col(g.base_radius)[..., None] * u
    a = np.sum(d * u, axis=-1)
    c = d[..., 2]
    rho = np.hypot(a, c)
    la, lb = col(g.upper_arm), col(g.forearm)
    k = (np.sum(d * d, axis=-1) + la**2 - lb**2) / (2 * la)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = k / rho
    ok = np.all(np.abs(ratio) < 1 - REACH_TOL, axis=-1)
    theta = np.arctan2(c, a) - np.arccos(np.clip(ratio, -1.0, 1.0))
    theta = (theta + np.pi) % (2 * np.pi) - np.pi
    return np.where(ok[..., None], theta, np.nan), ok


def delta_points(g: DeltaGeometryArrays, p, theta) -> DeltaPoints:
    """Points and directions at TCP positions p (..., 3) with joint angles theta (..., 3)."""
    p = np.asarray(p, dtype=float)
    u, t = limb_axes()
    col = lambda x: np.asarray(x, dtype=float)[..., None, None]  # noqa: E731
    ct, st = np.cos(theta)[..., None], np.sin(theta)[..., None]
    arm = ct * u + st * E_Z
    b = col(g.base_radius) * u
    e = b + col(g.upper_arm) * arm
    pc = p - np.asarray(g.tool_offset, dtype=float)[..., None] * E_Z
    c = pc[..., None, :] + col(g.platform_radius) * u
    shape = arm.shape
    return DeltaPoints(np.broadcast_to(b, shape), e, np.broadcast_to(c, shape), np.broadcast_to(u, shape),
                       np.broadcast_to(t, shape), arm, pc)
