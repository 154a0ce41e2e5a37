"""A batch of designs as arrays: what the evaluator consumes (one entry per design).

`DesignBatch.from_designs` turns validated `SMGDesign` objects into arrays once
(section properties, member 12×12s, hinge condensation, short-side angles α); the
evaluator then works on whole batches.  Designs that are well-formed but unusable (the
reference pose out of reach, a Π-joint flattened at the reference pose) are kept with
``valid = False`` and a reason, so that a population can be evaluated as a whole.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from .design import SMGDesign
from .kinematics import GeometryArrays, inverse_kinematics
from .pi_joint import PiJointMembers, articulated_members, member_stiffness_local
from .sections import SectionProperties, rect_tube_section, round_section

__all__ = ["DesignBatch", "section_properties", "joint_members"]

LIMBS = ("I", "II")
JOINTS = ("proximal", "distal")


def section_properties(section, materials) -> SectionProperties:
    """EA, GJ, EI_n, EI_p, mass/length of one validated section (MODEL.md §10)."""
    mat = materials[section.material]
    if section.kind == "round":
        return round_section(section.diameter, mat.E, mat.G, mat.rho)
    if section.kind == "rect_tube":
        return rect_tube_section(section.width_n, section.depth_p, section.wall, mat.E, mat.G, mat.rho)
    raise ValueError(f"unknown section kind {section.kind!r}")  # unreachable after validation


def joint_members(designs: list[SMGDesign], joint: str) -> tuple[PiJointMembers, np.ndarray]:
    """One Π-joint kind of every design as padded arrays; also mass per length (nd, M)."""
    specs = [getattr(d, joint) for d in designs]
    lengths = np.array([d.geometry.l2 if joint == "proximal" else d.geometry.l3 for d in designs])
    m_max = max(len(s.members) for s in specs)
    nd = len(designs)
    line = np.zeros((nd, m_max))
    offset = np.zeros((nd, m_max))
    active = np.zeros((nd, m_max), dtype=bool)
    props = np.zeros((5, nd, m_max))
    for i, (d, s) in enumerate(zip(designs, specs)):
        for m, mem in enumerate(s.members):
            sp = section_properties(mem.section, d.materials)
            props[:, i, m] = (sp.ea, sp.gj, sp.ei_n, sp.ei_p, sp.mass_per_length)
            line[i, m] = mem.line
            offset[i, m] = mem.offset
            active[i, m] = True
    # padding members get unit properties (finite matrices) and are then zeroed
    safe = np.where(active, props, 1.0)
    k_local = member_stiffness_local(lengths[:, None], *safe[:4]) * active[..., None, None]
    passive = np.array([s.passive_hinges for s in specs], dtype=bool).reshape(nd, 2)
    members = PiJointMembers(
        k_local, line, offset, active, np.array([s.spacing for s in specs]), lengths, passive
    )
    return members, props[4] * active


@dataclass(frozen=True)
class DesignBatch:
    """Designs as arrays; leading axis = design.

    geometry: §4 lengths (nd,); rotation_ratio (nd,); reference_pose (nd, 4);
    members and k_art: (proximal, distal) PiJointMembers and articulated member
    12×12s (nd, M, 12, 12); mass_per_length: (proximal, distal) (nd, M) kg/m;
    alpha: short-side angles (nd, 2 limbs, 2 joints) rad; theta_ref: joint angles at
    the reference pose (nd, 2, 4); valid (nd,) and reason (nd,) ('' when valid).
    """

    names: list[str]
    geometry: GeometryArrays
    rotation_ratio: np.ndarray
    reference_pose: np.ndarray
    members: tuple[PiJointMembers, PiJointMembers]
    k_art: tuple[np.ndarray, np.ndarray]
    mass_per_length: tuple[np.ndarray, np.ndarray]
    alpha: np.ndarray
    theta_ref: np.ndarray
    valid: np.ndarray
    reason: np.ndarray

    def __len__(self) -> int:
        return len(self.names)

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
        ref = np.array([d.reference_pose.as_tuple() for d in designs])
        members, mpl = zip(*(joint_members(designs, j) for j in JOINTS))
        k_art = tuple(articulated_members(m) for m in members)
        theta_ref, reach = inverse_kinematics(g, ref)
        reason = np.full(len(designs), "", dtype=object)
        for j, limb in enumerate(LIMBS):
            reason = np.where(~reach[:, j] & (reason == ""), f"reference pose unreachable by limb {limb}", reason)
        given = np.array(
            [[np.nan if getattr(d, j).short_side_angle_deg is None else np.radians(getattr(d, j).short_side_angle_deg)
              for j in JOINTS] for d in designs]
        )  # (nd, 2 joints)
        default = theta_ref[..., 1:3] - np.pi / 2  # rectangle at the reference pose, per limb
        alpha = np.where(np.isnan(given)[:, None, :], default, given[:, None, :])
        rel = theta_ref[..., 1:3] - alpha
        flat = np.abs(np.sin(rel)) < 1e-3
        for j, limb in enumerate(LIMBS):
            for k, joint in enumerate(JOINTS):
                reason = np.where(
                    flat[:, j, k] & (reason == ""), f"{joint} Π-joint of limb {limb} flattened at the reference pose",
                    reason,
                )
        valid = reason == ""
        return cls(
            [d.name for d in designs], g, np.array([d.geometry.rotation_ratio for d in designs]), ref,
            tuple(members), k_art, tuple(mpl), alpha, theta_ref, valid, reason,
        )

    def take(self, idx) -> DesignBatch:
        """The designs at integer indices `idx` (1-D)."""
        idx = np.asarray(idx, dtype=int)
        return DesignBatch(
            [self.names[i] for i in idx],
            self.geometry.map(lambda a: np.asarray(a)[idx]),
            self.rotation_ratio[idx],
            self.reference_pose[idx],
            tuple(m.take(idx) for m in self.members),
            tuple(k[idx] for k in self.k_art),
            tuple(m[idx] for m in self.mass_per_length),
            self.alpha[idx],
            self.theta_ref[idx],
            self.valid[idx],
            self.reason[idx],
        )
