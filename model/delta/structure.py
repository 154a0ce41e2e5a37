"""The Delta as data for the engine: designs as arrays, and each posture as a
:class:`model.structure.Structure` (DELTA.md §3).

Per limb k: the actuator (rigid: the upper arm clamped to the ground at B_k; with a finite
stiffness k_θ: a massless shaft jointed to the ground by a revolute about t_k at B_k and
held by a torsional spring k_θ, the arm clamped to it); the upper arm, an Euler–Bernoulli
member B_k → E_k with section axes n = t_k, p = n × d_a (MODEL.md §2, §10); the rigid
elbow body (SAD at E_k); two forearm bars E_k ± (w/2) t_k → C_k ± (w/2) t_k with ball
joints at both ends (their spins are idle freedoms, left out by the engine); the rigid
platform (SAD at the TCP P).  The platform and elbows carry the design's masses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..inertia import frame_inertia
from ..members.properties import section_properties
from ..members.sections import SectionProperties
from ..springs import beam_stiffness
from ..structure import GROUND, FlexibleMember, GroundedSpring, MemberEnd, RigidBody, Structure
from .design import DeltaDesign
from .kinematics import E_Z, DeltaGeometryArrays, delta_points

__all__ = ["DeltaBatch", "delta_structure", "ELBOWS", "PLATFORM"]

ELBOWS = ("elbow1", "elbow2", "elbow3")
PLATFORM = "platform"


def _stack_sections(props: list[SectionProperties]) -> SectionProperties:
    return SectionProperties(*(np.array([np.asarray(getattr(p, f), dtype=float) for p in props])
                               for f in ("ea", "gj", "ei_n", "ei_p", "mass_per_length")))


@dataclass(frozen=True)
class DeltaBatch:
    """Delta designs as arrays (one entry per design, axis 0): geometry, the upper arm's and
    the bars' sections, the actuator stiffness (N·m/rad; NaN: rigid), the bodies' masses,
    centres of mass (m) and principal inertias (kg·m²)."""

    names: list[str]
    geometry: DeltaGeometryArrays
    arm: SectionProperties
    bar: SectionProperties
    actuator: np.ndarray
    elbow_mass: np.ndarray
    elbow_com: np.ndarray
    elbow_inertia: np.ndarray
    platform_mass: np.ndarray
    platform_com: np.ndarray
    platform_inertia: np.ndarray
    reference_pose: np.ndarray

    def __len__(self) -> int:
        return len(self.names)

    @classmethod
    def from_designs(cls, designs) -> DeltaBatch:
        designs = [designs] if isinstance(designs, DeltaDesign) else list(designs)
        g = DeltaGeometryArrays(*(np.array([getattr(d.geometry, f) for d in designs], dtype=float)
                                  for f in ("base_radius", "upper_arm", "forearm", "bar_spacing",
                                            "platform_radius", "tool_offset")))
        arm = _stack_sections([section_properties(d.upper_arm.section, d.materials) for d in designs])
        bar = _stack_sections([section_properties(d.forearm.section, d.materials) for d in designs])
        act = np.array([np.nan if d.actuator.stiffness is None else d.actuator.stiffness for d in designs])
        b = [d.bodies for d in designs]
        arr = lambda f: np.array([f(x) for x in b], dtype=float)  # noqa: E731
        return cls([d.name for d in designs], g, arm, bar, act,
                   arr(lambda x: x.elbow.mass), arr(lambda x: x.elbow.com), arr(lambda x: x.elbow.inertia_diag),
                   arr(lambda x: x.platform.mass), arr(lambda x: x.platform.com),
                   arr(lambda x: x.platform.inertia_diag),
                   np.array([d.reference_pose.as_tuple() for d in designs], dtype=float))

    def take(self, i: int) -> DeltaBatch:
        """Design i alone (a batch of one)."""
        def one(x):
            return np.asarray(x)[i:i + 1]

        def sec(s_):
            return SectionProperties(*(one(getattr(s_, f)) for f in ("ea", "gj", "ei_n", "ei_p", "mass_per_length")))

        g = DeltaGeometryArrays(*(one(getattr(self.geometry, f)) for f in self.geometry.__dataclass_fields__))
        return DeltaBatch([self.names[i]], g, sec(self.arm), sec(self.bar), one(self.actuator), one(self.elbow_mass),
                          one(self.elbow_com), one(self.elbow_inertia), one(self.platform_mass),
                          one(self.platform_com), one(self.platform_inertia), one(self.reference_pose))

    def with_pose_axes(self, n: int) -> DeltaBatch:
        """The per-design arrays with `n` singleton axes after the design axis (for poses)."""
        def ax(x):
            x = np.asarray(x)
            return x.reshape(x.shape[:1] + (1,) * n + x.shape[1:])

        def sec(s):
            return SectionProperties(*(ax(getattr(s, f)) for f in ("ea", "gj", "ei_n", "ei_p", "mass_per_length")))

        g = DeltaGeometryArrays(*(ax(getattr(self.geometry, f)) for f in self.geometry.__dataclass_fields__))
        return DeltaBatch(self.names, g, sec(self.arm), sec(self.bar), ax(self.actuator), ax(self.elbow_mass),
                          ax(self.elbow_com), ax(self.elbow_inertia), ax(self.platform_mass), ax(self.platform_com),
                          ax(self.platform_inertia), ax(self.reference_pose))


def _perpendicular(x: np.ndarray, hint: np.ndarray) -> np.ndarray:
    """A unit vector ⟂ x, in the plane of x and `hint` (or of x and e_x when they are parallel)."""
    z = hint - np.sum(hint * x, axis=-1, keepdims=True) * x
    n = np.linalg.norm(z, axis=-1, keepdims=True)
    alt = np.array([1.0, 0.0, 0.0]) - x[..., :1] * x
    z = np.where(n > 1e-6, z, alt)
    return z / np.linalg.norm(z, axis=-1, keepdims=True)


def delta_structure(b: DeltaBatch, p, theta) -> Structure:
    """The Delta's structure at TCP positions p (..., 3) with joint angles theta (..., 3);
    `b` has its arrays broadcastable with p[..., 0] (see DeltaBatch.with_pose_axes)."""
    p = np.asarray(p, dtype=float)
    g = b.geometry
    pts = delta_points(g, p, theta)
    col = lambda x: np.asarray(x, dtype=float)[..., None]  # noqa: E731 - per limb
    la = col(g.upper_arm)
    half_w = 0.5 * np.asarray(g.bar_spacing, dtype=float)[..., None, None]
    finite = np.isfinite(b.actuator)
    shafts = bool(np.any(finite))
    k_theta = np.where(finite, b.actuator, 0.0)
    arm_k = beam_stiffness(la, col(b.arm.ea), col(b.arm.gj), col(b.arm.ei_p), col(b.arm.ei_n), pts.arm, pts.t)
    bodies, members, springs = [], [], []
    elbow_rot = np.stack([pts.u, pts.t, np.broadcast_to(E_Z, pts.u.shape)], axis=-1)  # (..., 3, 3, 3)
    for k, name in enumerate(ELBOWS):
        rot = elbow_rot[..., k, :, :]
        e = pts.e[..., k, :]
        com = e + np.einsum("...ij,...j->...i", rot, np.asarray(b.elbow_com, dtype=float))
        bodies.append(RigidBody(name, e, b.elbow_mass, com, frame_inertia(rot, b.elbow_inertia)))
    pc = pts.pc
    bodies.append(RigidBody(PLATFORM, p, b.platform_mass, pc + np.asarray(b.platform_com, dtype=float),
                            frame_inertia(np.eye(3), b.platform_inertia)))
    for k in range(3):
        base, t = pts.b[..., k, :], pts.t[..., k, :]
        if shafts:
            shaft = f"shaft{k + 1}"
            bodies.append(RigidBody(shaft, base, joint=(GROUND, "R", t, None), passive=finite[..., None]))
            kk = k_theta[..., None, None] * (t[..., :, None] * t[..., None, :])
            k6 = np.zeros(kk.shape[:-2] + (6, 6))
            k6[..., :3, :3] = kk
            springs.append(GroundedSpring(shaft, base, k6))
            start = MemberEnd(shaft, base)
        else:
            start = MemberEnd(GROUND, base)
        members.append(FlexibleMember(f"arm{k + 1}", arm_k[..., k, :, :], start, MemberEnd(ELBOWS[k], pts.e[..., k, :]),
                                      b.arm.mass_per_length * np.asarray(g.upper_arm)))
        for sigma in (1.0, -1.0):
            off = sigma * half_w[..., 0, :] * t
            ei, cj = pts.e[..., k, :] + off, pts.c[..., k, :] + off
            axis = (cj - ei) / np.linalg.norm(cj - ei, axis=-1, keepdims=True)
            kb = beam_stiffness(np.asarray(g.forearm), b.bar.ea, b.bar.gj, b.bar.ei_p, b.bar.ei_n, axis,
                                _perpendicular(axis, t))
            members.append(FlexibleMember(f"bar{k + 1}{'ab'[sigma < 0]}", kb, MemberEnd(ELBOWS[k], ei, "S"),
                                          MemberEnd(PLATFORM, cj, "S"),
                                          b.bar.mass_per_length * np.asarray(g.forearm)))
    return Structure(bodies, members, springs)
