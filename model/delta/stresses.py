"""The Delta's member stresses along its cycle in closed form: the family plug-in of
`model.robot.stresses` (the same mechanics: the rigid motion's d'Alembert loads, the structure
isostatic), batched over designs × instants.

Kinematics (DELTA.md §2): θ_k from the closed form; with the bar direction's loop closure
``|C_k − E_k| = L_b`` differentiated, ``θ̇ = (E − C)·ẋ / (L_a (E − C)·d⊥)`` and
``θ̈ = (|ẋ − Ė|² ... )`` below, d⊥ = dArm/dθ, ``Ė = L_a θ̇ d⊥``, ``Ë = L_a (θ̈ d⊥ − θ̇² arm)``;
each elbow turns with its arm, ω = −θ̇ t_k.

Statics of the platform (no rotation): its six bars' tensions T solve
``Σ −T b = m_p (a_p − g)`` and ``Σ (P − c_p) × (−T b) = 0`` (b the unit bar direction from the
elbow ball to the platform ball); each elbow: the arm's force on it ``F = m_e (a_e − g) − Σ T b``
and moment ``n = I ω̇ + ω × I ω + (c_e − E) × m_e (a_e − g) − Σ (ball − E) × T b`` (about E); the
arm carries the opposite at E: at B the axial force and the moment ``−n + (E − B) × (−F)``.
Stresses by `model.members.stress` (bars: |T|/A; arms: von Mises of axial, bending, torsion).
"""

from __future__ import annotations

import numpy as np

from ..cycle import cycle_profile, cycle_times
from ..inertia import frame_inertia
from ..members.stress import stress_factors
from ..robot.dynamics import GRAVITY
from .analysis import as_delta_batch
from .kinematics import E_Z, delta_points, inverse_kinematics

__all__ = ["delta_cycle_stresses"]


def _factors(designs):
    arm = [stress_factors(d.upper_arm.section, d.materials, "upper_arm.section") for d in designs]
    bar = [stress_factors(d.forearm.section, d.materials, "forearm.section") for d in designs]
    return arm, bar


def delta_cycle_stresses(designs, samples: int, gravity: bool = True, batch=None) -> tuple[np.ndarray, np.ndarray]:
    """The largest ratio σ_vm / allowable over the members at each of the cycle's instants:
    (ratio (nd, samples), ok (nd, samples)); designs: DeltaDesigns (their sections and materials),
    `batch` their `DeltaBatch` if already built."""
    designs = list(designs)
    b = as_delta_batch(designs) if batch is None else batch
    g = b.geometry
    nd = len(b)
    prof = cycle_profile(cycle_times(samples))
    ref = b.reference_pose[:, None, :]
    x = np.broadcast_to(ref, (nd, samples, 3)).copy()
    x[..., 1] += prof.y
    x[..., 2] -= 0.025 * prof.w
    xd = np.zeros_like(x)
    xdd = np.zeros_like(x)
    xd[..., 1], xdd[..., 1] = prof.dy, prof.d2y
    xd[..., 2], xdd[..., 2] = -0.025 * prof.dw, -0.025 * prof.d2w
    geo = type(g)(*(np.asarray(getattr(g, f))[:, None] for f in g.__dataclass_fields__))
    theta, ok = inverse_kinematics(geo, x)
    th = np.where(ok[..., None], theta, 0.0)
    pts = delta_points(geo, x, th)
    la = np.asarray(g.upper_arm, float)[:, None, None]  # (nd, 1, 1): per limb scalars (nd, n, 3)
    lv = la[..., None]  # per limb vectors (nd, n, 3, 3)
    perp = -np.sin(th)[..., None] * pts.u + np.cos(th)[..., None] * E_Z  # d arm / dθ
    ec = pts.e - pts.c
    den = la * np.sum(ec * perp, -1)
    thd = np.einsum("...kj,...j->...k", ec, xd) / den
    ed = lv * thd[..., None] * perp
    rel = ed - xd[..., None, :]
    thdd = (-np.sum(rel * rel, -1) - np.sum(ec * (-lv * thd[..., None] ** 2 * pts.arm - xdd[..., None, :]), -1)) / den
    a_e = lv * (thdd[..., None] * perp - thd[..., None] ** 2 * pts.arm)
    gvec = np.array([0.0, 0.0, GRAVITY if gravity else 0.0])
    # the platform: six bar tensions from its translation's Newton equation and zero moment
    w = np.asarray(g.bar_spacing, float)[:, None, None, None, None] / 2
    sides = np.array([1.0, -1.0])[:, None]  # (2, 1): the pair's two bars, offsets ±w/2 along t
    e_ball = pts.e[..., :, None, :] + sides * w * pts.t[..., :, None, :]  # (nd, n, 3, 2, 3)
    p_ball = pts.c[..., :, None, :] + sides * w * pts.t[..., :, None, :]
    bdir = p_ball - e_ball
    bdir = bdir / np.linalg.norm(bdir, axis=-1, keepdims=True)
    c_p = pts.pc + b.platform_com[:, None, :]
    m_p = b.platform_mass[:, None]
    f_p = m_p[..., None] * (xdd - gvec)
    arm_vec = (p_ball - c_p[..., None, None, :]).reshape(nd, samples, 6, 3)
    bb = bdir.reshape(nd, samples, 6, 3)
    a = np.concatenate([np.swapaxes(-np.cross(arm_vec, bb), -1, -2), np.swapaxes(-bb, -1, -2)], -2)  # (…, 6, 6)
    rhs = np.concatenate([np.zeros(f_p.shape), f_p], -1)
    regular = np.abs(np.linalg.det(np.where(ok[..., None, None], a, np.eye(6)))) > 1e-12
    good = ok & regular
    tension = np.linalg.solve(np.where(good[..., None, None], a, np.eye(6)), rhs[..., None])[..., 0]
    tension = tension.reshape(nd, samples, 3, 2)
    # the elbows and the arms
    rot = np.stack([pts.u, pts.t, np.broadcast_to(E_Z, pts.u.shape)], -1)  # (nd, n, 3, 3, 3) fixed limb axes
    c_e = pts.e + np.einsum("...ij,...j->...i", rot, b.elbow_com[:, None, None, :])
    r_e = c_e - pts.e
    omega = -thd[..., None] * pts.t
    domega = -thdd[..., None] * pts.t
    a_c = a_e + np.cross(domega, r_e) + np.cross(omega, np.cross(omega, r_e))
    inertia = frame_inertia(rot, b.elbow_inertia[:, None, None, :])
    m_e = b.elbow_mass[:, None, None]
    tb = tension[..., None] * bdir  # (nd, n, 3, 2, 3)
    f_arm = m_e[..., None] * (a_c - gvec) - tb.sum(-2)
    n_c = (np.einsum("...ij,...j->...i", inertia, domega)
           + np.cross(omega, np.einsum("...ij,...j->...i", inertia, omega)))
    n_arm = n_c + np.cross(r_e, m_e[..., None] * (a_c - gvec)) - np.cross(e_ball - pts.e[..., None, :], tb).sum(-2)
    f_on, n_on = -f_arm, -n_arm  # the elbow's load on the arm at E
    xa = pts.arm
    axial = np.sum(f_on * xa, -1)
    m_root = n_on + np.cross(pts.e - pts.b, f_on)
    arm_f, bar_f = _factors(designs)

    def per(factors, attr):
        return np.array([getattr(f, attr) for f in factors])[:, None, None]

    worst = np.zeros(ok.shape)
    for mom in (n_on, m_root):
        tors = np.sum(mom * xa, -1)
        bend = np.linalg.norm(mom - tors[..., None] * xa, axis=-1)
        s = per(arm_f, "axial") * np.abs(axial) + per(arm_f, "bending") * bend
        vm = np.sqrt(s * s + 3 * (per(arm_f, "torsion") * tors) ** 2) / per(arm_f, "allowable")
        worst = np.maximum(worst, vm.max(-1))
    bars = per(bar_f, "axial")[..., None] * np.abs(tension) / per(bar_f, "allowable")[..., None]
    worst = np.maximum(worst, bars.reshape(nd, samples, 6).max(-1))
    return np.where(good, worst, np.nan), good
