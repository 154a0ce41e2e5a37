"""The Delta robot's interchange format (DELTA.md §5): a pydantic model with field paths.

``"robot": "delta"`` marks the family.  Materials and sections are those of MODEL.md §10
(`model.design`); the elbow body's centre of mass is given from E_k with its principal
inertias in the limb axes (u_k, t_k, e_z), the platform's from P_c = P − h e_z in F0's axes.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from ..parts import (
    SECTION_MATERIAL_KIND,
    BodyData,
    Extent,
    FiniteFloat,
    Length,
    Material,
    Offset,
    PositiveFloat,
    Section,
    _Model,
    check_section,
    packaged_json,
)

__all__ = ["DeltaDesign", "DeltaGeometry", "DELTA_PRESETS", "delta_preset"]


class DeltaGeometry(_Model):
    """DELTA.md §2 lengths (m): R, L_a, L_b (1 µm to 100 m), w, r (at most 100 m), h (within ±100 m)."""

    base_radius: Length
    upper_arm: Length
    forearm: Length
    bar_spacing: Extent
    platform_radius: Extent
    tool_offset: Offset = 0.0


class MemberSection(_Model):
    section: Section


class Actuator(_Model):
    """`stiffness`: the drive's torsional stiffness about t_k (N·m/rad), or null: rigid."""

    stiffness: PositiveFloat | None = None


class DeltaBodies(_Model):
    elbow: BodyData
    platform: BodyData


class DeltaPose(_Model):
    """A TCP position P = (x, y, z) in F0 (m, Z down); the platform never rotates."""

    x: FiniteFloat
    y: FiniteFloat
    z: FiniteFloat

    def as_tuple(self) -> tuple[float, float, float]:
        return (self.x, self.y, self.z)


class DeltaDesign(_Model):
    """A complete Delta design (DELTA.md §5)."""

    robot: Literal["delta"]
    name: str = "delta"
    description: str | None = None
    geometry: DeltaGeometry
    materials: Annotated[dict[str, Material], Field(min_length=1)]
    upper_arm: MemberSection
    forearm: MemberSection
    actuator: Actuator = Field(default_factory=Actuator)
    bodies: DeltaBodies
    reference_pose: DeltaPose

    @model_validator(mode="after")
    def _sections_known(self):
        for part in ("upper_arm", "forearm"):
            sec = getattr(self, part).section
            want = SECTION_MATERIAL_KIND[sec.kind]
            if want is None:
                raise ValueError(f"{part}.section: a matrix section is not supported for a Delta member "
                                 "(its length changes with the design)")
            check_section(sec, self.materials, f"{part}.section")
        g = self.geometry
        if g.forearm <= g.bar_spacing / 2:
            raise ValueError("geometry.forearm: must be longer than half the bar spacing")
        return self

    def to_interchange(self) -> dict:
        return self.model_dump(mode="json")


#: Named Delta presets: name -> data file under model/data.
DELTA_PRESETS = {"delta-reference": "delta-reference.json"}


def delta_preset(name: str = "delta-reference") -> DeltaDesign:
    """A named Delta preset (a fresh copy)."""
    if name not in DELTA_PRESETS:
        raise KeyError(f"unknown Delta preset {name!r}; known: {sorted(DELTA_PRESETS)}")
    return DeltaDesign.model_validate(packaged_json(DELTA_PRESETS[name]))
