"""Named Π-joint constructions, masses, and the thesis's comparison (Ch. 6, Tables 6.2–6.3).

The presets live in the data file ``model/data/constructions.json``: the thesis's
variants as complete Π-joints in the interchange format, with the materials they use.
:func:`with_construction` puts one into a design.
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources

import numpy as np

from ..members.pi_joint import pi_joint_local
from ..members.properties import section_laminate
from ..parts import PiJointSpec
from .batch import JOINTS, DesignBatch
from .design import SMGDesign, preset

__all__ = [
    "construction_presets",
    "construction_materials",
    "with_construction",
    "joint_masses",
    "moving_mass",
    "clamped_diagonal",
    "comparison_table",
    "construction_warnings",
    "AXES",
]

#: The joint frame's axes in the order of a SAD [θ; δ]: d along the members, q the short
#: side (= p = n × d at the rectangle), n the hinge axis.
AXES = ("rot_d", "rot_q", "rot_n", "tr_d", "tr_q", "tr_n")


@cache
def _data() -> dict:
    return json.loads(resources.files("model").joinpath("data", "constructions.json").read_text(encoding="utf-8"))


def construction_presets() -> dict[str, dict[str, PiJointSpec]]:
    """{"proximal": {name: PiJointSpec}, "distal": {...}} from the data file."""
    d = _data()
    return {j: {name: PiJointSpec.model_validate(spec) for name, spec in d[j].items()} for j in JOINTS}


def construction_materials() -> dict:
    """The data file's material library (interchange-format dicts)."""
    return dict(_data()["materials"])


def with_construction(design: SMGDesign, joint: str, construction: str | PiJointSpec | dict) -> SMGDesign:
    """`design` with its `joint` ("proximal" or "distal") built as `construction` (a preset
    name or a Π-joint); materials the construction names are added from the library."""
    if joint not in JOINTS:
        raise ValueError(f"joint must be 'proximal' or 'distal', got {joint!r}")
    if isinstance(construction, str):
        presets = construction_presets()[joint]
        if construction not in presets:
            raise KeyError(f"unknown {joint} construction {construction!r}; known: {sorted(presets)}")
        spec = presets[construction]
    else:
        spec = PiJointSpec.model_validate(construction) if isinstance(construction, dict) else construction
    data = design.to_interchange()
    library = construction_materials()
    for m in spec.members:
        name = getattr(m.section, "material", None)
        if name is not None and name not in data["materials"] and name in library:
            data["materials"][name] = library[name]
    data[joint] = spec.model_dump(mode="json")
    return SMGDesign.model_validate(data)


def joint_masses(batch: DesignBatch) -> np.ndarray:
    """Mass of each design's proximal and distal Π-joint (kg, one limb): (nd, 2).

    Σ over members of mass per length × member length (l2, l3).
    """
    lengths = (batch.geometry.l2, batch.geometry.l3)
    per_joint = [np.sum(mpl, axis=-1) * np.asarray(length) for mpl, length in zip(batch.mass_per_length, lengths)]
    return np.stack(per_joint, axis=-1)


def moving_mass(design: SMGDesign) -> dict[str, float]:
    """The robot's moving mass (kg): both limbs' Π-joint members, drive units (their
    rotating parts), elbow and wrist brackets, and the platform."""
    pj = joint_masses(DesignBatch.from_designs(design))[0]
    b = design.bodies
    bodies = 2 * (b.drive_unit.mass + b.elbow_bracket.mass + b.wrist_bracket.mass) + b.platform.mass
    out = {"proximal_members": 2 * float(pj[0]), "distal_members": 2 * float(pj[1]), "rigid_bodies": float(bodies)}
    out["total"] = sum(out.values())
    return out


def clamped_diagonal(design: SMGDesign, joint: str) -> dict[str, float]:
    """Diagonal of the Π-joint's 6×6 at c2 with body 1 clamped, in the joint frame, at
    the rectangular posture (the design's reference pose with the default α)."""
    batch = DesignBatch.from_designs(design)
    k = JOINTS.index(joint)
    q = np.array([0.0, 1.0, 0.0])  # q = p: the rectangle
    k22 = pi_joint_local(batch.k_art[k][0], batch.members[k].take(0), q, body1_grounded=True)
    diag = np.diag(k22)
    diag = np.where(np.abs(diag) < 1e-12 * np.abs(diag).max(), 0.0, diag)  # a mechanism is exactly 0
    return dict(zip(AXES, map(float, diag)))


def comparison_table(base: SMGDesign | None = None) -> list[dict]:
    """Every preset on the base design (default: the reference): joint, mass (one joint,
    kg), the clamped diagonal (N·m/rad for rot_*, N/m for tr_*) and laminate warnings."""
    base = base or preset()
    rows = []
    for joint, presets in construction_presets().items():
        for name in presets:
            d = with_construction(base, joint, name)
            mass = joint_masses(DesignBatch.from_designs(d))[0, JOINTS.index(joint)]
            rows.append({
                "name": name, "joint": joint, "mass_kg": float(mass),
                "stiffness_diagonal": clamped_diagonal(d, joint),
                "description": presets[name].description,
                "warnings": construction_warnings(d, joint),
            })
    return rows


def construction_warnings(design: SMGDesign, joint: str | None = None) -> list[str]:
    """Laminates the beam model does not fully represent: unsymmetric layups (bending–
    extension coupling B ≠ 0) and unbalanced ones (shear–extension coupling A16, A26 ≠ 0)."""
    out = []
    for j in (JOINTS if joint is None else (joint,)):
        for i, m in enumerate(getattr(design, j).members):
            if m.section.kind not in ("laminate_tube", "laminate_box"):
                continue
            lam = section_laminate(m.section, design.materials)
            where = f"{j}.members.{i}.section.layup"
            if not lam.symmetric:
                out.append(f"{where}: unsymmetric layup: bending–extension coupling is not captured by the beam model")
            if not lam.balanced:
                out.append(f"{where}: unbalanced layup: shear–extension coupling is not captured by the beam model")
    return out
