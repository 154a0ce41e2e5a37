"""The Delta's 6×6 at the TCP in closed form per limb: the family's fast path (DELTA.md §3),
checked against the generic structure (`model.delta.structure`, 1e-12) and so against the
independent OpenSees model.

Per limb k, with the elbow's SAD u_E at E_k and the platform's u_P at P:

* each bar is exactly its axial spring: with b its unit direction from the elbow ball a to the
  platform ball c, its elongation is ``g_Pᵀ u_P − g_Eᵀ u_E`` with ``g_E = [(a − E) × b; b]``,
  ``g_P = [(c − P) × b; b]`` and its stiffness EA/L_b (what the generic articulation gives, a
  ball-jointed bar's spin being idle);
* the upper arm is its Euler–Bernoulli 12×12 between B_k (on the ground, or on a shaft turning
  by γ about t_k held by k_θ) and E_k;
* the elbow (and γ) are condensed: ``K_limb = K_PP − K_PE A⁻¹ K_EP`` with A the elbow's (7×7
  with γ) block; the platform's 6×6 is the sum over the limbs (3.40).

Shapes: designs × poses leading axes; lengths in m, K in SI (rotations first).
"""

from __future__ import annotations

import numpy as np

from ..assembly import _solve_spd
from ..springs import beam_stiffness
from .kinematics import delta_points
from .structure import DeltaBatch

__all__ = ["delta_cartesian_stiffness"]


def _outer(g, h, k):
    """k g hᵀ over leading axes: (…, 6) × (…, 6) × (…) → (…, 6, 6)."""
    return k[..., None, None] * g[..., :, None] * h[..., None, :]


def _screw(arm, b):
    return np.concatenate([np.cross(arm, b), b], axis=-1)


def delta_cartesian_stiffness(b: DeltaBatch, p, theta) -> tuple[np.ndarray, np.ndarray]:
    """The 6×6 at the TCP (…, 6, 6) at TCP positions p (…, 3) and joint angles theta (…, 3),
    `b` with its arrays broadcastable with p[..., 0]; and a mask (…) of the items whose elbow
    block was singular (a mechanism: NaN there)."""
    g = b.geometry
    p = np.asarray(p, dtype=float)
    pts = delta_points(g, p, theta)
    col = lambda x: np.asarray(x, dtype=float)[..., None]  # noqa: E731 - per limb
    k_arm = beam_stiffness(col(g.upper_arm), col(b.arm.ea), col(b.arm.gj), col(b.arm.ei_p), col(b.arm.ei_n),
                           pts.arm, pts.t)  # (…, 3, 12, 12): ends B_k, E_k
    k_bar = col(b.bar.ea) / col(g.forearm)  # (…, 1)
    half_w = 0.5 * np.asarray(g.bar_spacing, dtype=float)[..., None, None]
    shape = pts.e.shape[:-1]  # (…, 3 limbs)
    a_ee = np.array(k_arm[..., 6:, 6:])
    k_pe = np.zeros(shape + (6, 6))
    k_pp = np.zeros(shape + (6, 6))
    for sigma in (1.0, -1.0):
        off = sigma * half_w * pts.t
        ball_e, ball_p = pts.e + off, pts.c + off
        d = ball_p - ball_e
        unit = d / np.linalg.norm(d, axis=-1, keepdims=True)
        g_e = _screw(ball_e - pts.e, unit)
        g_p = _screw(ball_p - p[..., None, :], unit)
        kb = np.broadcast_to(k_bar, shape)
        a_ee += _outer(g_e, g_e, kb)
        k_pe -= _outer(g_p, g_e, kb)
        k_pp += _outer(g_p, g_p, kb)
    finite = np.isfinite(b.actuator)
    if np.any(finite):  # the shaft's angle γ, a seventh condensed coordinate per limb
        s = np.concatenate([pts.t, np.zeros_like(pts.t)], axis=-1)  # the shaft's twist at B_k
        k_theta = np.where(finite, b.actuator, 0.0)[..., None]
        a = np.zeros(shape + (7, 7))
        a[..., :6, :6] = a_ee
        coupling = np.einsum("...ij,...j->...i", k_arm[..., 6:, :6], s)
        live = np.broadcast_to(finite[..., None], shape)
        a[..., :6, 6] = np.where(live[..., None], coupling, 0.0)
        a[..., 6, :6] = a[..., :6, 6]
        a[..., 6, 6] = np.where(live, np.einsum("...i,...ij,...j->...", s, k_arm[..., :6, :6], s) + k_theta, 1.0)
        c = np.zeros(shape + (6, 7))
        c[..., :6] = k_pe
    else:
        a, c = a_ee, k_pe
    x, bad = _solve_spd(a, np.swapaxes(c, -1, -2))
    k_limb = k_pp - c @ x
    k = np.sum(k_limb, axis=-3)
    k = 0.5 * (k + np.swapaxes(k, -1, -2))
    singular = np.any(bad, axis=-1)
    return np.where(singular[..., None, None], np.nan, k), singular
