"""SMG geometry, inverse and forward kinematics (MODEL.md §4).

Limb J ∈ {I, II} (index 0, 1): base axis point O_J0 (O_I0 = 0, O_II0 = (l0, 0, 0)),
actuated revolute about Z with angle θJ1, ``u_J = (cos θJ1, sin θJ1, 0)``,
``n_J = e_z × u_J``, link directions ``d_Jk = cos θJk u_J + sin θJk e_z`` (θ positive
downward, Z down).  Points: ``O_J1 = O_J0 + l1 u_J + a1 e_z``, ``O_J2 = O_J1 + l2 d_J2``,
``O_J3 = O_J2 + l3 d_J3``; ``A_I = O_I3``, ``A_II = O_II3 + w_II u_II``;
``P = A_I + a_I m(φ) + h e_z = A_II − a_II m(φ) + h e_z``.

All functions are batched: geometry arrays and poses broadcast over leading axes.
Joint angles are returned as (..., 2, 4): per limb [θ1, θ2, θ3, θ4] with θ4 the
WB–MP revolute angle, the platform's rotation relative to the wrist bracket, zero
when the platform arm is parallel to the limb direction (as at home):
``θI4 = φ − θI1``, ``θII4 = φ − θII1 + π``, wrapped to (−π, π].
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

__all__ = [
    "GeometryArrays",
    "LimbPoints",
    "inverse_kinematics",
    "forward_kinematics",
    "limb_points",
    "base_points",
    "wrist_points",
    "JointMotion",
    "inverse_kinematics_rates",
    "parallel_singularity_margin",
]

E_Z = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class GeometryArrays:
    """The §4 lengths (m) as arrays of one broadcastable shape (one entry per design)."""

    l0: np.ndarray
    l1: np.ndarray
    a1: np.ndarray
    l2: np.ndarray
    l3: np.ndarray
    w_II: np.ndarray
    a_II: np.ndarray
    a_I: np.ndarray
    h: np.ndarray

    @classmethod
    def from_mapping(cls, m) -> GeometryArrays:
        return cls(**{f.name: np.asarray(m[f.name], dtype=float) for f in fields(cls)})

    def map(self, fn) -> GeometryArrays:
        """Apply `fn` to every field (e.g. indexing or adding a pose axis)."""
        return GeometryArrays(**{f.name: fn(getattr(self, f.name)) for f in fields(self)})


def _m(phi):
    phi = np.asarray(phi, dtype=float)
    return np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=-1)


def _wrap(a):
    return np.pi - np.mod(np.pi - a, 2 * np.pi)


def wrist_points(g: GeometryArrays, pose) -> np.ndarray:
    """The wrist points A_I = P − h e_z − a_I m(φ), A_II = P − h e_z + a_II m(φ): (..., 2, 3)."""
    pose = np.asarray(pose, dtype=float)
    m = _m(pose[..., 3])
    top = pose[..., :3] - np.asarray(g.h)[..., None] * E_Z
    return np.stack([top - np.asarray(g.a_I)[..., None] * m, top + np.asarray(g.a_II)[..., None] * m], axis=-2)


def inverse_kinematics(g: GeometryArrays, pose) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles for platform poses (MODEL.md §4).

    g: geometry arrays broadcastable with pose[..., 0]; pose: (..., 4) = (x, y, z, φ).
    Returns theta (..., 2, 4) in rad (see module doc) and reachable (..., 2) per limb.
    Branch θJ2 > θJ3 (elbow outward).  Unreachable limbs get NaN angles.
    """
    pose = np.asarray(pose, dtype=float)
    phi = pose[..., 3]
    a_pts = wrist_points(g, pose)  # (..., 2, 3)
    dx = a_pts[..., 0] - np.asarray(g.l0, dtype=float)[..., None] * np.array([0.0, 1.0])
    dy = a_pts[..., 1]
    rho = np.hypot(dx, dy)
    theta1 = np.arctan2(dy, dx)
    w = np.stack(np.broadcast_arrays(np.zeros_like(np.asarray(g.w_II, dtype=float)), g.w_II), axis=-1)
    l1 = np.asarray(g.l1)[..., None]
    l2 = np.asarray(g.l2)[..., None]
    l3 = np.asarray(g.l3)[..., None]
    r = rho - l1 - w
    v = a_pts[..., 2] - np.asarray(g.a1)[..., None]
    with np.errstate(over="ignore", invalid="ignore"):  # absurdly far poses: c = inf, unreachable
        c = (r**2 + v**2 - l2**2 - l3**2) / (2 * l2 * l3)
    reachable = np.isfinite(c) & (np.abs(c) < 1.0 - 1e-12) & (rho > 1e-12)
    with np.errstate(invalid="ignore"):
        big_d = np.arccos(np.where(reachable, c, np.nan))
    theta2 = np.arctan2(v, r) + np.arctan2(l3 * np.sin(big_d), l2 + l3 * np.cos(big_d))
    theta3 = theta2 - big_d
    theta4 = _wrap(phi[..., None] - theta1 + np.array([0.0, np.pi]))
    theta = np.stack([theta1, theta2, theta3, theta4], axis=-1)
    theta = np.where(reachable[..., None], theta, np.nan)
    return theta, reachable


@dataclass(frozen=True)
class LimbPoints:
    """Per-limb geometry at a posture, arrays (..., 2, 3): limb index I = 0, II = 1."""

    u: np.ndarray
    n: np.ndarray
    d2: np.ndarray
    d3: np.ndarray
    o0: np.ndarray
    o1: np.ndarray
    o2: np.ndarray
    o3: np.ndarray
    a: np.ndarray


def base_points(g: GeometryArrays) -> np.ndarray:
    """The limbs' base-axis points O_I0 = 0, O_II0 = (l0, 0, 0): (..., 2, 3)."""
    l0 = np.asarray(g.l0, dtype=float)
    zero = np.zeros_like(l0)
    return np.stack(
        [np.stack([zero, zero, zero], -1), np.stack([l0, zero, zero], -1)], axis=-2
    )


def limb_points(g: GeometryArrays, theta, frame: str = "F0") -> LimbPoints:
    """Directions and points of both limbs from joint angles theta (..., 2, ≥3).

    frame="F0": components in the base frame; frame="limb": each limb's in its own frame
    (origin O_J0, axes u_J, n_J, e_z), where u = (1, 0, 0), n = (0, 1, 0).
    """
    theta = np.asarray(theta, dtype=float)
    t1, t2, t3 = theta[..., 0], theta[..., 1], theta[..., 2]
    if frame == "F0":
        u = np.stack([np.cos(t1), np.sin(t1), np.zeros_like(t1)], axis=-1)
        n = np.stack([-np.sin(t1), np.cos(t1), np.zeros_like(t1)], axis=-1)
        o0 = base_points(g)
    elif frame == "limb":
        u = np.broadcast_to(np.array([1.0, 0.0, 0.0]), t1.shape + (3,))
        n = np.broadcast_to(np.array([0.0, 1.0, 0.0]), t1.shape + (3,))
        o0 = np.zeros(3)
    else:
        raise ValueError(f"frame must be 'F0' or 'limb', got {frame!r}")
    d2 = np.cos(t2)[..., None] * u + np.sin(t2)[..., None] * E_Z
    d3 = np.cos(t3)[..., None] * u + np.sin(t3)[..., None] * E_Z
    col = lambda v: np.asarray(v, dtype=float)[..., None, None]  # noqa: E731
    o1 = o0 + col(g.l1) * u + col(g.a1) * E_Z
    o2 = o1 + col(g.l2) * d2
    o3 = o2 + col(g.l3) * d3
    w_ii = np.asarray(g.w_II, dtype=float)
    w = np.stack([np.zeros_like(w_ii), w_ii], axis=-1)[..., None]
    a = o3 + w * u
    return LimbPoints(u, n, d2, d3, np.broadcast_to(o0, o1.shape), o1, o2, o3, a)


def forward_kinematics(g: GeometryArrays, theta) -> tuple[np.ndarray, np.ndarray]:
    """Platform pose from both limbs' joint angles (θ1, θ2, θ3 of each).

    Returns pose (..., 4) from limb I's wrist and the platform direction
    m = (A_II − A_I)/|A_II − A_I|, and the closure residual (..., ) in m: the distance
    of A_II from where the platform puts it (0 for a consistent set of angles).
    """
    pts = limb_points(g, theta)
    a_i, a_ii = pts.a[..., 0, :], pts.a[..., 1, :]
    span = a_ii - a_i
    phi = np.arctan2(span[..., 1], span[..., 0])
    m = _m(phi)
    p = a_i + np.asarray(g.a_I)[..., None] * m + np.asarray(g.h)[..., None] * E_Z
    closure = np.linalg.norm(
        a_ii - (a_i + (np.asarray(g.a_I) + np.asarray(g.a_II))[..., None] * m), axis=-1
    )
    return np.concatenate([p, phi[..., None]], axis=-1), closure


def parallel_singularity_margin(theta, phi) -> np.ndarray:
    """Angle (deg, 0…90) from the parallel singularity of MODEL.md §7.

    Singular when ``tan θI3 u_I − tan θII3 u_II`` is parallel to ``e_z × m(φ)`` (the locked
    limbs then allow a platform motion); the margin is the angle between the two lines.
    theta: (..., 2, ≥3); phi: (...,).  NaN where theta is NaN.
    """
    theta = np.asarray(theta, dtype=float)
    t1, t3 = theta[..., 0], theta[..., 2]
    u = np.stack([np.cos(t1), np.sin(t1)], axis=-1)  # (..., 2 limbs, 2)
    a = np.tan(t3[..., 0])[..., None] * u[..., 0, :] - np.tan(t3[..., 1])[..., None] * u[..., 1, :]
    phi = np.asarray(phi, dtype=float)
    b = np.stack([-np.sin(phi), np.cos(phi)], axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.abs(np.sum(a * b, axis=-1)) / np.linalg.norm(a, axis=-1)
    return np.degrees(np.arccos(np.clip(c, 0.0, 1.0)))


@dataclass(frozen=True)
class JointMotion:
    """Joint angles with first and second time derivatives, each (..., 2 limbs, 4) (rad, /s, /s²)."""

    theta: np.ndarray
    dtheta: np.ndarray
    ddtheta: np.ndarray


def inverse_kinematics_rates(g: GeometryArrays, pose, dpose, ddpose) -> tuple[JointMotion, np.ndarray]:
    """Joint angles, rates and accelerations from the platform's pose and its derivatives.

    pose, dpose, ddpose: (..., 4) = (x, y, z, φ) and their first and second time
    derivatives.  Differentiates MODEL.md §4's inverse kinematics analytically: the wrist
    point ``A_J = P − h e_z ∓ a_J m(φ)``, its cylindrical coordinates (ρ, θJ1) about the
    base axis, then the planar 2R problem with Jacobian ``J = [[−l2 s2, −l3 s3], [l2 c2, l3 c3]]``.
    Returns (JointMotion, reachable (..., 2)).
    """
    pose, dpose, ddpose = (np.asarray(a, dtype=float) for a in (pose, dpose, ddpose))
    theta, reach = inverse_kinematics(g, pose)
    phi, dphi, ddphi = pose[..., 3], dpose[..., 3], ddpose[..., 3]
    m = _m(phi)
    mp = np.stack([-np.sin(phi), np.cos(phi), np.zeros_like(phi)], axis=-1)  # dm/dφ
    arm = np.stack(np.broadcast_arrays(-np.asarray(g.a_I, dtype=float), np.asarray(g.a_II, dtype=float)), -1)
    arm = arm[..., None]  # (..., 2, 1): A_J = P − h e_z + arm_J m(φ)
    da = dpose[..., None, :3] + arm * (dphi[..., None, None] * mp[..., None, :])
    dda = ddpose[..., None, :3] + arm * (ddphi[..., None, None] * mp[..., None, :]
                                         - dphi[..., None, None] ** 2 * m[..., None, :])
    t1, t2, t3 = theta[..., 0], theta[..., 1], theta[..., 2]
    u = np.stack([np.cos(t1), np.sin(t1)], axis=-1)
    n = np.stack([-np.sin(t1), np.cos(t1)], axis=-1)
    horizontal = (wrist_points(g, pose) - base_points(g))[..., :2]
    pts_rho = np.hypot(horizontal[..., 0], horizontal[..., 1])
    drho = np.sum(da[..., :2] * u, axis=-1)
    dt1 = np.sum(da[..., :2] * n, axis=-1) / pts_rho
    ddrho = np.sum(dda[..., :2] * u, axis=-1) + pts_rho * dt1**2
    ddt1 = (np.sum(dda[..., :2] * n, axis=-1) - 2 * drho * dt1) / pts_rho
    l2 = np.asarray(g.l2, dtype=float)[..., None]
    l3 = np.asarray(g.l3, dtype=float)[..., None]
    c2, s2, c3, s3 = np.cos(t2), np.sin(t2), np.cos(t3), np.sin(t3)
    det = l2 * l3 * (c2 * s3 - s2 * c3)  # det J = l2 l3 sin(θ3 − θ2)
    dr, dv = drho, da[..., 2]

    def solve(br, bv):  # J [x2, x3] = [br, bv]
        return (l3 * c3 * br + l3 * s3 * bv) / det, (-l2 * c2 * br - l2 * s2 * bv) / det

    dt2, dt3 = solve(dr, dv)
    ddr = ddrho + l2 * c2 * dt2**2 + l3 * c3 * dt3**2
    ddv = dda[..., 2] + l2 * s2 * dt2**2 + l3 * s3 * dt3**2
    ddt2, ddt3 = solve(ddr, ddv)
    dt4 = dphi[..., None] - dt1
    ddt4 = ddphi[..., None] - ddt1
    motion = JointMotion(
        theta,
        np.stack([dt1, dt2, dt3, dt4], axis=-1),
        np.stack([ddt1, ddt2, ddt3, ddt4], axis=-1),
    )
    return motion, reach
