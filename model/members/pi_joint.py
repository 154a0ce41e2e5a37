"""Stiffness of a Π-joint (parallelogram linkage) with flexible members (MODEL.md §3, (3.27)–(3.32)).

Geometry: pivot centres c1 on body 1 and c2 = c1 + L d on body 2, hinge axis n, the
short-side direction q (normal to n, fixed in both bodies), spacing s along q, and M
members, member m on line ℓ_m = ±1 with offset b_m along n.  Hinge points:
``c1 + ℓ_m (s/2) q + b_m n`` on body 1 and the same plus L d on body 2; every member
has direction d and length L.  The parallelogram is a rectangle when q ⟂ d and shears
otherwise; when q ∥ d it has flattened (the joint is singular: reported, never computed).

The joint frame has axes x = d, y = p = n × d, z = n (right-handed); a member's
12×12 in that frame does not depend on the posture, and neither does the condensation of
its hinge freedoms (all hinges turn about z).  Both steps use the one engine of
`model.assembly`:

1. :func:`articulated_members` — each member with a revolute about n at each end
   (passive or locked), β condensed (3.16–3.26): a 12×12 between the SADs of the two
   bodies at its hinge points.  Per design.
2. :func:`pi_joint_local` — the articulated members assembled between body 1 at c1 and
   body 2 at c2 (3.29); nothing left to condense.  Per posture.

:func:`pi_joint_direct` builds the same matrix in one engine call (members, hinges and
bodies together, every β condensed at once, exactly (3.32)); the tests check the two agree.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import trig_interp
from ..assembly import Assembly
from ..screws import rotate_stiffness, transfer
from ..springs import beam_stiffness_local

__all__ = [
    "PiJointMembers",
    "member_stiffness_local",
    "articulated_members",
    "pi_joint_local",
    "pi_joint_direct",
    "pi_joint_fourier",
    "pi_joint_from_fourier",
    "joint_frame",
    "pi_joint_stiffness",
    "FLATTENED_TOL",
]

#: A Π-joint is reported flattened when |q · p| (the normalised distance between the
#: member lines) is below this: a shear beyond ~89.94°, where the joint is singular.
FLATTENED_TOL = 1e-3

#: The hinge freedom of every member end: a revolute about n = the joint frame's z.
_HINGE = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])[:, None]


@dataclass(frozen=True)
class PiJointMembers:
    """One Π-joint's construction per design, members padded to M slots.

    k_local: (..., M, 12, 12) each member's 12×12 in the joint frame, ends at its hinge
    points; line, offset (m), active: (..., M); spacing s (m), length L (m): (...,);
    passive: (..., 2) bool, the hinges on body 1 and on body 2 passive.
    """

    k_local: np.ndarray
    line: np.ndarray
    offset: np.ndarray
    active: np.ndarray
    spacing: np.ndarray
    length: np.ndarray
    passive: np.ndarray

    def take(self, idx) -> PiJointMembers:
        """The designs at `idx` (an index into the leading axis)."""
        return PiJointMembers(*(np.asarray(getattr(self, f))[idx] for f in self.__dataclass_fields__))

    def with_axes(self, count: int) -> PiJointMembers:
        """The same construction with `count` new batch axes after the existing ones
        (before the member axis), so that it broadcasts against poses, limbs, samples."""

        def ins(a, tail):
            a = np.asarray(a)
            cut = a.ndim - tail
            return a.reshape(a.shape[:cut] + (1,) * count + a.shape[cut:])

        return PiJointMembers(
            ins(self.k_local, 3), ins(self.line, 1), ins(self.offset, 1), ins(self.active, 1),
            ins(self.spacing, 0), ins(self.length, 0), ins(self.passive, 1),
        )


def member_stiffness_local(length, ea, gj, ei_n, ei_p) -> np.ndarray:
    """A prismatic member's 12×12 in the joint frame (x = d, y = p, z = n), (3.12–3.14).

    EI_n bends about n (= local z), EI_p about p (= local y).  Arrays broadcast.
    """
    return beam_stiffness_local(length, ea, gj, ei_y=ei_p, ei_z=ei_n)


def articulated_members(members: PiJointMembers) -> np.ndarray:
    """Each member with its hinge freedoms condensed: (..., M, 12, 12) (3.16–3.26).

    The result is referred to the member's two hinge points, in the joint frame.
    Inactive (padding) members give zero.
    """
    k = np.asarray(members.k_local, dtype=float)
    active = np.asarray(members.active, dtype=bool)
    passive = np.asarray(members.passive, dtype=bool)[..., None, :] & active[..., None]
    asm = Assembly()
    end_i = asm.free_body("end_i", np.zeros(3))
    end_j = asm.free_body("end_j", np.zeros(3))
    asm.add_spring(
        k,
        asm.attach(end_i, screws=_HINGE, passive=passive[..., 0:1], name="beta_i"),
        asm.attach(end_j, screws=_HINGE, passive=passive[..., 1:2], name="beta_j"),
    )
    return asm.condensed(end_i, end_j)


def _hinge_offsets(members: PiJointMembers, q_local) -> np.ndarray:
    """Hinge points relative to c1 (and to c2), in the joint frame: (..., M, 3)."""
    q = np.asarray(q_local, dtype=float)
    half = 0.5 * np.asarray(members.spacing, dtype=float)[..., None, None]
    line = np.asarray(members.line, dtype=float)[..., None]
    b = np.asarray(members.offset, dtype=float)[..., None]
    return line * half * q[..., None, :] + b * np.array([0.0, 0.0, 1.0])


def _c2_local(members: PiJointMembers) -> np.ndarray:
    length = np.asarray(members.length, dtype=float)
    return np.stack([length, np.zeros_like(length), np.zeros_like(length)], axis=-1)


def pi_joint_local(k_art, members: PiJointMembers, q_local, body1_grounded: bool = False) -> np.ndarray:
    """The Π-joint 12×12 in its frame, referred to c1 (body 1) and c2 (body 2), (3.29).

    k_art: (..., M, 12, 12) from :func:`articulated_members`; q_local: (..., 3) the
    short-side direction in the joint frame, (q·d, q·p, 0).  Returns (..., 12, 12), or
    with body1_grounded=True only body 2's (..., 6, 6): the joint as a grounded spring
    (body 1 held, e.g. a drive unit whose motor is locked).
    """
    r = _hinge_offsets(members, q_local)
    c2 = _c2_local(members)
    shape = np.broadcast_shapes(r.shape[:-2], c2.shape[:-1])
    c2 = np.broadcast_to(c2, shape + (3,))
    asm = Assembly()
    body1 = asm.ground() if body1_grounded else asm.free_body("body1", np.zeros(3))
    body2 = asm.free_body("body2", c2[..., None, :])
    asm.add_spring(
        k_art, asm.attach(body1, r), asm.attach(body2, c2[..., None, :] + r), stacked=True
    )
    return asm.hessian()


def pi_joint_fourier(k_art, members: PiJointMembers, body1_grounded: bool = False) -> np.ndarray:
    """Coefficients of the Π-joint 12×12 as a function of the short side's angle.

    With ``q_local = (cos ψ, sin ψ, 0)`` (ψ = θ − α, the angle from d to q), every entry
    of :func:`pi_joint_local` is a trigonometric polynomial of degree 2 in ψ: the transfer
    W is linear in the hinge offset ``ℓ (s/2) q + b n``, so Wᵀ K W is quadratic in
    (cos ψ, sin ψ).  Five engine evaluations determine it exactly (`model.trig_interp`).
    Returns (..., 5, 12, 12) (or (..., 5, 6, 6) with body1_grounded, as in
    :func:`pi_joint_local`); see :func:`pi_joint_from_fourier`.
    """
    psi = trig_interp.sample_angles(2)
    q = np.stack([np.cos(psi), np.sin(psi), np.zeros_like(psi)], axis=-1)
    k_art = np.asarray(k_art)
    samples = pi_joint_local(k_art[..., None, :, :, :], members.with_axes(1), q, body1_grounded)  # (..., 5, n, n)
    return trig_interp.fit(samples, 2)


def pi_joint_from_fourier(coef, angle) -> np.ndarray:
    """The Π-joint matrix in its frame at short-side angle ψ (...,) from its coefficients
    (..., 5, n, n) of :func:`pi_joint_fourier`: (..., n, n)."""
    return trig_interp.evaluate(coef, angle, 2)


def pi_joint_direct(members: PiJointMembers, q_local) -> np.ndarray:
    """The same 12×12 as :func:`pi_joint_local` in one engine call: every β at once (3.32)."""
    r = _hinge_offsets(members, q_local)
    c2 = np.broadcast_to(_c2_local(members), np.broadcast_shapes(r.shape[:-2], np.shape(members.length)) + (3,))
    active = np.asarray(members.active, dtype=bool)
    passive = np.asarray(members.passive, dtype=bool)
    asm = Assembly()
    body1 = asm.free_body("body1", np.zeros(3))
    body2 = asm.free_body("body2", c2)
    for m in range(active.shape[-1]):
        e1 = asm.attach(body1, r[..., m, :], _HINGE, passive[..., 0:1] & active[..., m : m + 1], f"b{m}_1")
        e2 = asm.attach(body2, c2 + r[..., m, :], _HINGE, passive[..., 1:2] & active[..., m : m + 1], f"b{m}_2")
        asm.add_spring(members.k_local[..., m, :, :], e1, e2)
    return asm.condensed(body1, body2)


def joint_frame(d, n) -> np.ndarray:
    """Rotation with the joint frame's axes as columns: (d, p = n × d, n): (..., 3, 3)."""
    d = np.asarray(d, dtype=float)
    n = np.asarray(n, dtype=float)
    return np.stack([d, np.cross(n, d), n], axis=-1)


def pi_joint_stiffness(members: PiJointMembers, c1, c2, n, q, k_art=None, ref1=None, ref2=None):
    """The Π-joint 12×12 in F0, body 1 referred to c1 (or ref1) and body 2 to c2 (or ref2).

    members: the construction (its `length` must equal |c2 − c1|); c1, c2, n, q: (..., 3)
    in F0, n and q unit and normal to each other; ref1, ref2 (..., 3): other reference
    points of the two bodies (transfer (3.10)).  Returns (K (..., 12, 12), flattened
    (...,) bool).  Flattened joints (|q·p| < FLATTENED_TOL) get NaN entries: reported,
    not computed through.
    """
    c1 = np.asarray(c1, dtype=float)
    c2 = np.asarray(c2, dtype=float)
    n = np.asarray(n, dtype=float)
    q = np.asarray(q, dtype=float)
    span = c2 - c1
    length = np.linalg.norm(span, axis=-1)
    if not np.allclose(length, members.length, rtol=1e-9, atol=0):
        raise ValueError("pi_joint_stiffness: |c2 - c1| differs from the members' length")
    d = span / length[..., None]
    if np.max(np.abs(np.sum(n * d, axis=-1)), initial=0) > 1e-9:
        raise ValueError("pi_joint_stiffness: hinge axis n must be normal to the members (c2 - c1)")
    rot = joint_frame(d, n)
    q_local = np.einsum("...ji,...j->...i", rot, q)
    flattened = np.abs(q_local[..., 1]) < FLATTENED_TOL
    if k_art is None:
        k_art = articulated_members(members)
    k = rotate_stiffness(rot, pi_joint_local(k_art, members, q_local))
    if ref1 is not None or ref2 is not None:
        w = np.zeros(k.shape)
        w[..., :6, :6] = transfer(ref1 if ref1 is not None else c1, c1)
        w[..., 6:, 6:] = transfer(ref2 if ref2 is not None else c2, c2)
        k = np.swapaxes(w, -1, -2) @ k @ w
    return np.where(flattened[..., None, None], np.nan, k), flattened
