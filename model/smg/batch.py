"""A batch of designs as arrays: what the evaluator consumes (one entry per design).

`DesignBatch.from_designs` turns validated `SMGDesign` objects into arrays once
(section properties, member 12×12s, hinge condensation, short-side angles α); the
evaluator then works on whole batches.  Designs that are well-formed but unusable (the
reference pose out of reach, a Π-joint flattened at the reference pose) are kept with
``valid = False`` and a reason, so that a population can be evaluated as a whole.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import cached_property

import numpy as np

from ..members.pi_joint import FLATTENED_TOL, PiJointMembers, articulated_members, member_stiffness_local
from ..members.properties import length_scaling, section_matrix, section_properties
from .design import SMGDesign, thesis_link_lengths
from .kinematics import GeometryArrays, inverse_kinematics

__all__ = [
    "DesignBatch",
    "BodyArrays",
    "BODIES",
    "JointConstruction",
    "joint_members",
]

LIMBS = ("I", "II")
JOINTS = ("proximal", "distal")


def _repeated(a, n: int) -> np.ndarray:
    """a[0] repeated n times along the leading axis, as a read-only view."""
    a = np.asarray(a)
    return np.broadcast_to(a[0], (n,) + a.shape[1:])


@dataclass(frozen=True)
class JointConstruction:
    """One Π-joint kind's construction for every design, members padded to M slots.

    props: (nd, M, 5) EA (N), GJ (N·m²), EI_n, EI_p (N·m²), mass per length (kg/m);
    line, offset (m), active: (nd, M); spacing s (m): (nd,); passive: (nd, 2) hinges on
    body 1 / body 2 passive; alpha_given: (nd,) short-side angle α (rad), NaN = default;
    matrix: (nd, M) bool, members given as a 12×12 (`matrix` sections) in k_matrix
    (nd, M, 12, 12), whose length is then fixed.
    """

    props: np.ndarray
    line: np.ndarray
    offset: np.ndarray
    active: np.ndarray
    spacing: np.ndarray
    passive: np.ndarray
    alpha_given: np.ndarray
    matrix: np.ndarray
    k_matrix: np.ndarray

    def take(self, idx) -> JointConstruction:
        return JointConstruction(*(np.asarray(getattr(self, f))[idx] for f in self.__dataclass_fields__))

    def repeat(self, n: int) -> JointConstruction:
        """The first design's construction for n designs: read-only broadcast views, no copies."""
        return JointConstruction(*(_repeated(getattr(self, f), n) for f in self.__dataclass_fields__))

    def members(self, length, unit=None) -> PiJointMembers:
        """The members' 12×12s in the joint frame for member length L (nd,); unit: the same
        construction's (1, M, 12, 12) at unit length, then scaled (`length_scaling`)."""
        length = np.asarray(length, dtype=float)
        if unit is not None:
            k_local = length_scaling(length)[:, None] * unit
        else:
            safe = np.where(self.active[..., None], self.props, 1.0)  # padding: finite, then zeroed
            k_local = member_stiffness_local(length[:, None], *np.moveaxis(safe[..., :4], -1, 0))
            k_local = np.where(self.matrix[..., None, None], self.k_matrix, k_local) * self.active[..., None, None]
        return PiJointMembers(k_local, self.line, self.offset, self.active, self.spacing, length, self.passive)

    @classmethod
    def from_designs(cls, designs: list[SMGDesign], joint: str) -> JointConstruction:
        specs = [getattr(d, joint) for d in designs]
        m_max = max(len(s.members) for s in specs)
        nd = len(designs)
        props = np.zeros((nd, m_max, 5))
        line = np.zeros((nd, m_max))
        offset = np.zeros((nd, m_max))
        active = np.zeros((nd, m_max), dtype=bool)
        matrix = np.zeros((nd, m_max), dtype=bool)
        k_matrix = np.zeros((nd, m_max, 12, 12))
        for i, (d, s) in enumerate(zip(designs, specs)):
            for m, mem in enumerate(s.members):
                sp = section_properties(mem.section, d.materials)
                props[i, m] = (sp.ea, sp.gj, sp.ei_n, sp.ei_p, sp.mass_per_length)
                line[i, m] = mem.line
                offset[i, m] = mem.offset
                active[i, m] = True
                if mem.section.kind == "matrix":
                    matrix[i, m] = True
                    k_matrix[i, m] = section_matrix(mem.section)
        alpha = np.array(
            [np.nan if s.short_side_angle_deg is None else np.radians(s.short_side_angle_deg) for s in specs]
        )
        passive = np.array([s.passive_hinges for s in specs], dtype=bool).reshape(nd, 2)
        return cls(props, line, offset, active, np.array([s.spacing for s in specs]), passive, alpha, matrix,
                   k_matrix)


def joint_members(designs: list[SMGDesign], joint: str) -> tuple[PiJointMembers, np.ndarray]:
    """One Π-joint kind of every design as padded arrays; also mass per length (nd, M)."""
    c = JointConstruction.from_designs(designs, joint)
    lengths = np.array([d.geometry.l2 if joint == "proximal" else d.geometry.l3 for d in designs])
    return c.members(lengths), c.props[..., 4] * c.active


BODIES = ("drive_unit", "elbow_bracket", "wrist_bracket", "platform")


@dataclass(frozen=True)
class BodyArrays:
    """Rigid-body data (MODEL.md §4, §10) per design, bodies in the order of BODIES.

    mass (nd, 4) kg; com (nd, 4, 3) m and inertia (nd, 4, 3) kg·m² (principal, diagonal):
    drive unit and brackets in the limb frame (u_J, n_J, e_z) from O_J0, O_J2, O_J3; the
    platform in its frame (m(φ), e_z × m(φ), e_z) from P.
    """

    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray

    def take(self, idx) -> BodyArrays:
        return BodyArrays(self.mass[idx], self.com[idx], self.inertia[idx])

    def repeat(self, n: int) -> BodyArrays:
        """The first design's bodies for n designs: read-only broadcast views, no copies."""
        return BodyArrays(_repeated(self.mass, n), _repeated(self.com, n), _repeated(self.inertia, n))

    @classmethod
    def from_designs(cls, designs) -> BodyArrays:
        rows = [[getattr(d.bodies, b) for b in BODIES] for d in designs]
        return cls(
            np.array([[b.mass for b in r] for r in rows]),
            np.array([[b.com for b in r] for r in rows]),
            np.array([[b.inertia_diag for b in r] for r in rows]),
        )


@dataclass(frozen=True)
class DesignBatch:
    """Designs as arrays; leading axis = design.

    geometry: §4 lengths (nd,); rotation_ratio (nd,); reference_pose (nd, 4);
    constructions, members and k_art: (proximal, distal) JointConstruction,
    PiJointMembers and articulated member 12×12s (nd, M, 12, 12); alpha: short-side
    angles (nd, 2 limbs, 2 joints) rad; theta_ref: joint angles at the reference pose
    (nd, 2, 4); valid (nd,) and reason (nd,) ('' when valid).  unit_art: when every design
    shares one construction scaled to its lengths (`from_thesis_vectors`), the (proximal,
    distal) articulated members at unit length (1, M, 12, 12) that k_art scales, and unit_local
    the members' own 12×12s at unit length, else None; members and k_art are then built on first
    use (the compiled path never needs them).
    """

    names: list[str]
    geometry: GeometryArrays
    rotation_ratio: np.ndarray
    reference_pose: np.ndarray
    constructions: tuple[JointConstruction, JointConstruction]
    _members: tuple[PiJointMembers, PiJointMembers] | None
    _k_art: tuple[np.ndarray, np.ndarray] | None
    alpha: np.ndarray
    theta_ref: np.ndarray
    valid: np.ndarray
    reason: np.ndarray
    bodies: BodyArrays
    unit_art: tuple[np.ndarray, np.ndarray] | None = None
    unit_local: tuple[np.ndarray, np.ndarray] | None = None

    def __len__(self) -> int:
        return len(self.names)

    @cached_property
    def members(self) -> tuple[PiJointMembers, PiJointMembers]:
        """(proximal, distal) members, built on first use from the shared unit-length construction
        when the batch has one (the compiled kernels need only `kernel_arrays`)."""
        if self._members is not None:
            return self._members
        lengths = (self.geometry.l2, self.geometry.l3)
        return tuple(c.members(length, u) for c, length, u in zip(self.constructions, lengths, self.unit_local))

    @cached_property
    def k_art(self) -> tuple[np.ndarray, np.ndarray]:
        """(proximal, distal) articulated member 12×12s (nd, M, 12, 12), scaled on first use from
        `unit_art` when the batch has one."""
        if self._k_art is not None:
            return self._k_art
        lengths = (self.geometry.l2, self.geometry.l3)
        return tuple(length_scaling(np.asarray(length))[:, None] * u for u, length in zip(self.unit_art, lengths))

    @cached_property
    def _repeats(self) -> dict:
        return {}

    def __getstate__(self):
        state = dict(self.__dict__)
        state.pop("_repeats", None)  # views of this batch: rebuilt on use, not pickled at full size
        return state

    def repeated(self, n: int) -> tuple[tuple[JointConstruction, JointConstruction], BodyArrays]:
        """The first design's (proximal, distal) constructions and bodies for n designs, as
        read-only views (kept for the last few n: an optimiser asks for the same n every
        generation)."""
        parts = self._repeats.get(n)
        if parts is None:
            if len(self._repeats) >= 8:
                self._repeats.clear()
            parts = self._repeats[n] = (tuple(c.repeat(n) for c in self.constructions), self.bodies.repeat(n))
        return parts

    @property
    def mass_per_length(self) -> tuple[np.ndarray, np.ndarray]:
        """(proximal, distal) member mass per length (nd, M) kg/m, 0 for padding."""
        return tuple(c.props[..., 4] * c.active for c in self.constructions)

    @classmethod
    def from_designs(cls, designs) -> DesignBatch:
        """From one `SMGDesign` or a sequence of them."""
        if isinstance(designs, SMGDesign):
            designs = [designs]
        designs = list(designs)
        if not designs:
            raise ValueError("an empty batch of designs")
        g = GeometryArrays.from_mapping(
            {f.name: np.array([getattr(d.geometry, f.name) for d in designs]) for f in fields(GeometryArrays)}
        )
        return cls._build(
            [d.name for d in designs], g, np.array([d.geometry.rotation_ratio for d in designs]),
            np.array([d.reference_pose.as_tuple() for d in designs]),
            tuple(JointConstruction.from_designs(designs, j) for j in JOINTS),
            np.full(len(designs), "", dtype=object),
            BodyArrays.from_designs(designs),
        )

    @classmethod
    def from_thesis_vectors(cls, x, base: SMGDesign, names=None, base_batch: DesignBatch | None = None,
                            unit=None) -> DesignBatch:
        """Designs from the thesis's vectors ``x = [l0, θ2, θ3, w_II, a_II]`` (n, 5) (m, rad).

        Vectorized: everything but those five comes from `base`; ``a_I = w_II + a_II`` (5.6),
        l2, l3 from (5.8–5.9) at the reference pose ``(l0/2, 0, Z_P, 0)``.  Vectors giving
        l2 or l3 ≤ 0 are kept, invalid, with the reason.  base_batch: `base` as a batch of
        one, and unit: its `unit_construction`, when the caller already has them.
        """
        one = base_batch if base_batch is not None else cls.from_designs(base)
        if any(c.matrix.any() for c in one.constructions):
            raise ValueError("matrix sections are fixed to their member length: the link lengths cannot vary")
        x = np.atleast_2d(np.asarray(x, dtype=float))
        if x.shape[-1] != 5:
            raise ValueError(f"thesis design vectors: expected shape (n, 5), got {x.shape}")
        n = x.shape[0]
        l0, t2, t3, w_ii, a_ii = x.T
        bg = base.geometry
        z_p = base.reference_pose.z
        l2, l3 = thesis_link_lengths(l0, t2, t3, w_ii, a_ii, bg.l1, bg.a1, bg.h, z_p)
        with np.errstate(invalid="ignore"):
            ok = (np.isfinite(l2) & (l2 > 0) & np.isfinite(l3) & (l3 > 0) & np.isfinite(x).all(axis=1)
                  & (l0 > 0) & (w_ii >= 0) & (a_ii >= 0))
        reason = np.full(n, "", dtype=object)
        if not ok.all():  # the reasons, first failing check first
            for name, val in (("l2", l2), ("l3", l3)):
                bad = ~(np.isfinite(val) & (val > 0)) & (reason == "")
                reason[bad] = [
                    f"geometry.{name}: the design vector gives {name} = {v:.6g} m, must be > 0" for v in val[bad]
                ]
            reason[~ok & (reason == "")] = "design vector: l0 must be > 0, w_II and a_II >= 0"
        full = lambda v: np.full(n, float(v))  # noqa: E731
        g = GeometryArrays(
            l0=np.where(ok, l0, bg.l0), l1=full(bg.l1), a1=full(bg.a1),
            l2=np.where(ok, l2, bg.l2), l3=np.where(ok, l3, bg.l3),
            w_II=np.where(ok, w_ii, bg.w_II), a_II=np.where(ok, a_ii, bg.a_II),
            a_I=np.where(ok, w_ii + a_ii, bg.a_I), h=full(bg.h),
        )
        ref = np.zeros((n, 4))
        ref[:, 0] = g.l0 / 2
        ref[:, 2] = z_p
        cons, bodies = one.repeated(n)
        names = names or [f"{base.name}#{i}" for i in range(n)]
        # one construction for all: the engine once at unit length, then the length scaling
        unit = unit if unit is not None else one.unit_construction()
        return cls._build(list(names), g, full(bg.rotation_ratio), ref, cons, reason, bodies, unit)

    @classmethod
    def _build(cls, names, g, rotation_ratio, ref, constructions, reason, bodies, unit=None) -> DesignBatch:
        """Members, hinge condensation, reference-pose kinematics and α for every design.

        unit: `unit_construction` of a construction shared by all designs, scaled to each
        design's lengths (`length_scaling`) instead of assembled again.
        """
        lengths = (g.l2, g.l3)
        if unit is None:
            members = tuple(c.members(length) for c, length in zip(constructions, lengths))
            k_art = tuple(articulated_members(m) for m in members)
        else:  # built on first use (`members`, `k_art`) from the unit-length construction
            members = k_art = None
        theta_ref, reach = inverse_kinematics(g, ref)
        reason = np.array(reason, dtype=object)
        if not reach.all():
            for j, limb in enumerate(LIMBS):
                reason[~reach[:, j] & (reason == "")] = f"reference pose unreachable by limb {limb}"
        given = np.stack([c.alpha_given for c in constructions], axis=-1)  # (nd, 2 joints)
        default = theta_ref[..., 1:3] - np.pi / 2  # rectangle at the reference pose, per limb
        alpha = np.where(np.isnan(given)[:, None, :], default, given[:, None, :])
        with np.errstate(invalid="ignore"):
            flat = np.abs(np.sin(theta_ref[..., 1:3] - alpha)) < FLATTENED_TOL
        if flat.any():
            for j, limb in enumerate(LIMBS):
                for k, joint in enumerate(JOINTS):
                    msg = f"{joint} Π-joint of limb {limb} flattened at the reference pose"
                    reason[flat[:, j, k] & (reason == "")] = msg
        return cls(names, g, np.asarray(rotation_ratio, dtype=float), np.asarray(ref, dtype=float), constructions,
                   members, k_art, alpha, theta_ref, reason == "", reason, bodies,
                   None if unit is None else tuple(np.asarray(u[1]) for u in unit),
                   None if unit is None else tuple(np.asarray(u[0]) for u in unit))

    @cached_property
    def kernel_arrays(self) -> tuple[np.ndarray, ...]:
        """The batch packed once for :func:`model.kernels.smg.smg_stiffness_batch` (C-contiguous
        float64): geo (nd, 14) rows of `model.kernels.smg.GEO_FIELDS` (m, rad, valid as 1/0);
        then per Π-joint kind (proximal, distal) kart (nd, M, 12, 12) its articulated members, or
        with `unit_art` the shared (1, M, 12, 12) at unit length, and mem (nd, M, 3) rows
        [ℓ s/2 (m), b (m), active]; last lengths (nd, 2) = (l2, l3) (m), which scale a shared
        kart (`length_scaling`), NaN when kart is per design."""
        g = self.geometry
        nd = len(self)
        geo = np.empty((nd, 14))
        for i, f in enumerate(("l0", "l1", "a1", "l2", "l3", "w_II", "a_II", "a_I", "h")):
            geo[:, i] = getattr(g, f)
        geo[:, 9:13] = self.alpha.reshape(nd, 4)
        geo[:, 13] = self.valid
        out = [geo]
        shared = self.unit_art is not None
        for kind, c in enumerate(self.constructions):  # the members' placement is the construction's
            line = np.asarray(c.line, dtype=float)
            mem = np.empty(line.shape + (3,))
            mem[..., 0] = line * 0.5 * np.asarray(c.spacing, dtype=float)[:, None]
            mem[..., 1] = c.offset
            mem[..., 2] = c.active
            kart = self.unit_art[kind] if shared else self.k_art[kind]
            out += [np.ascontiguousarray(kart, dtype=float), np.ascontiguousarray(mem)]
        out.append(geo[:, 3:5].copy() if shared else np.full((nd, 2), np.nan))
        return tuple(out)

    def unit_construction(self):
        """Per Π-joint kind, the first design's (member 12×12s, articulated members), each
        (1, M, 12, 12), at unit member length: what `length_scaling` scales.  Only for
        Euler–Bernoulli members (no `matrix` sections)."""
        out = []
        for c in self.constructions:
            c1 = c.take(np.zeros(1, dtype=int))
            if c1.matrix.any():
                raise ValueError("matrix sections are fixed to their member length: no length scaling")
            m = c1.members(np.ones(1))
            out.append((m.k_local, articulated_members(m)))
        return tuple(out)

    def take(self, idx) -> DesignBatch:
        """The designs at integer indices `idx` (1-D)."""
        idx = np.asarray(idx, dtype=int)
        return DesignBatch(
            [self.names[i] for i in idx],
            self.geometry.map(lambda a: np.asarray(a)[idx]),
            self.rotation_ratio[idx],
            self.reference_pose[idx],
            tuple(c.take(idx) for c in self.constructions),
            None if self._members is None else tuple(m.take(idx) for m in self._members),
            None if self._k_art is None else tuple(k[idx] for k in self._k_art),
            self.alpha[idx],
            self.theta_ref[idx],
            self.valid[idx],
            self.reason[idx],
            self.bodies.take(idx),
            self.unit_art,
            self.unit_local,
        )
