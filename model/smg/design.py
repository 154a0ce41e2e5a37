"""The SMG design type: the interchange format of MODEL.md §10, validated.

`SMGDesign` reads and writes the interchange format (``SMGDesign.model_validate(d)``,
``design.to_interchange()``).  Validation errors name the field path and the problem
(`model.parts.describe_validation_error`).  The reference design is the named preset
``"mcgill-smg-prototype"`` (alias ``"reference"``), read from the project's one data
file of assumed values, ``model/data/reference-design.json`` (package data).
"""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import Field, field_validator, model_validator

from ..parts import (
    SECTION_MATERIAL_KIND,
    BodyData,
    Extent,
    FiniteFloat,
    Length,
    Material,
    Offset,
    PiJointSpec,
    PositiveFloat,
    _Model,
    check_section,
    describe_validation_error,
    packaged_json,
)

__all__ = ["SMGDesign", "Geometry", "Pose", "preset", "PRESETS", "design_from_thesis_vector", "thesis_link_lengths",
           "describe_validation_error", "Bodies"]


class Geometry(_Model):
    """MODEL.md §4 lengths (m: l0, l2, l3 1 µm to 100 m, the others within 100 m) and the platform's
    rotation ratio ρ of §7."""

    l0: Length
    l1: Extent
    a1: Offset
    l2: Length
    l3: Length
    w_II: Extent
    a_II: Extent
    a_I: Extent
    h: Offset
    rotation_ratio: PositiveFloat = 2.0


class Bodies(_Model):
    drive_unit: BodyData
    elbow_bracket: BodyData
    wrist_bracket: BodyData
    platform: BodyData


class Pose(_Model):
    """A platform pose: P = (x, y, z) in F0 (m, Z down) and the platform angle φ (rad)."""

    x: FiniteFloat
    y: FiniteFloat
    z: FiniteFloat
    phi: FiniteFloat = 0.0

    def as_tuple(self) -> tuple[float, float, float, float]:
        return (self.x, self.y, self.z, self.phi)


class SMGDesign(_Model):
    """A complete SMG design in the interchange format (MODEL.md §10)."""

    name: str = "design"
    description: str | None = None
    geometry: Geometry
    materials: Annotated[dict[str, Material], Field(min_length=1)]
    proximal: PiJointSpec
    distal: PiJointSpec
    bodies: Bodies
    reference_pose: Pose

    @field_validator("materials")
    @classmethod
    def _names(cls, v):
        for name in v:
            if not name:
                raise ValueError("material names must be non-empty")
        return v

    @model_validator(mode="after")
    def _sections_fit(self):
        lengths = {"proximal": ("l2", self.geometry.l2), "distal": ("l3", self.geometry.l3)}
        for joint in ("proximal", "distal"):
            for i, m in enumerate(getattr(self, joint).members):
                sec = m.section
                base = f"{joint}.members.{i}.section"
                want = SECTION_MATERIAL_KIND[sec.kind]
                if want is None:  # a matrix section: its length must be the joint's
                    lname, length = lengths[joint]
                    if abs(sec.length - length) > 1e-6 * length:
                        raise ValueError(
                            f"{base}.length: the matrix is for a {sec.length} m member, "
                            f"geometry.{lname} is {length} m"
                        )
                    continue
                check_section(sec, self.materials, base)
        return self

    def to_interchange(self) -> dict:
        """The design as an interchange-format dict (JSON-serialisable)."""
        return self.model_dump(mode="json")


#: Named presets: name -> data file under model/data.
PRESETS = {"mcgill-smg-prototype": "reference-design.json", "reference": "reference-design.json"}


def preset(name: str = "reference") -> SMGDesign:
    """A named preset design (a fresh copy; see PRESETS)."""
    if name not in PRESETS:
        raise KeyError(f"unknown design preset {name!r}; known: {sorted(PRESETS)}")
    return SMGDesign.model_validate(packaged_json(PRESETS[name]))


def thesis_link_lengths(l0, theta2, theta3, w_ii, a_ii, l1, a1, h, z_p):
    """l2, l3 from the thesis's design vector at the reference pose (5.8–5.9).

    ``a_I = w_II + a_II`` (5.6), ``H = l0/2 − l1 − a_I``, ``V = Z_P − a1 − h``,
    ``l2 = (H sin θ3 − V cos θ3)/sin(θ3 − θ2)``, ``l3 = (V cos θ2 − H sin θ2)/sin(θ3 − θ2)``.
    Angles in rad; works elementwise on arrays (NumPy) or floats.
    """
    import numpy as np

    a_i = np.asarray(w_ii) + np.asarray(a_ii)
    big_h = np.asarray(l0) / 2 - l1 - a_i
    big_v = z_p - a1 - h
    den = np.sin(np.asarray(theta3) - theta2)
    with np.errstate(divide="ignore", invalid="ignore"):
        l2 = (big_h * np.sin(theta3) - big_v * np.cos(theta3)) / den
        l3 = (big_v * np.cos(theta2) - big_h * np.sin(theta2)) / den
    return l2, l3


def design_from_thesis_vector(x, base: SMGDesign | None = None) -> SMGDesign:
    """A design from the thesis's vector ``x = [l0, θ2, θ3, w_II, a_II]`` (m, rad) (5.10).

    Everything else comes from `base` (default: the reference design); l2, l3 follow
    from (5.8–5.9) at the reference pose ``(l0/2, 0, Z_P, 0)`` with base's Z_P.
    Raises ValueError if l2 or l3 ≤ 0.
    """
    base = base or preset()
    l0, t2, t3, w_ii, a_ii = (float(v) for v in x)
    g = base.geometry
    l2, l3 = thesis_link_lengths(l0, t2, t3, w_ii, a_ii, g.l1, g.a1, g.h, base.reference_pose.z)
    l2, l3 = float(l2), float(l3)
    for name, val in (("l2", l2), ("l3", l3)):
        if not (math.isfinite(val) and val > 0):
            raise ValueError(f"geometry.{name}: the design vector gives {name} = {val:.6g} m, must be > 0")
    data = base.to_interchange()
    data["geometry"].update(l0=l0, l2=l2, l3=l3, w_II=w_ii, a_II=a_ii, a_I=w_ii + a_ii)
    data["reference_pose"].update(x=l0 / 2, y=0.0, phi=0.0)
    return SMGDesign.model_validate(data)
