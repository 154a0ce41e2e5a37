"""The parts a robot is made of, as interchange data (MODEL.md §10), validated by pydantic:
materials (isotropic, orthotropic plies), member sections (`round`, `rect_tube`,
`laminate_tube`, `laminate_box`, a given `matrix`), Π-joint members and constructions, and
rigid-body data.  Every robot family's format and the general description use them; a
validation error is described one line per problem, naming the field
(:func:`describe_validation_error`).
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

__all__ = ["IsotropicMaterial", "PlyMaterial", "Material", "RoundSection", "RectTubeSection", "LaminateTubeSection",
           "LaminateBoxSection", "MatrixSection", "Section", "SECTION_MATERIAL_KIND", "Member", "PiJointSpec",
           "BodyData", "PositiveFloat", "NonNegFloat", "FiniteFloat", "Length", "Extent", "Offset",
           "describe_validation_error", "check_section",
           "packaged_json"]

_STRICT = ConfigDict(extra="forbid")


class _Model(BaseModel):
    model_config = _STRICT


# numbers are numbers: `true` or "0.6" is refused, not read as 1.0 or 0.6 (strict; an integer is a number)
PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False, strict=True)]
NonNegFloat = Annotated[float, Field(ge=0, allow_inf_nan=False, strict=True)]
FiniteFloat = Annotated[float, Field(allow_inf_nan=False, strict=True)]
#: an elastic modulus (Pa), from soft gels (~1e3) to beyond diamond (~1.2e12): a value outside
#: is a unit slip (GPa, psi) or a stand-in for rigidity, which the mechanics cannot take (it is not
#: resolved against the structure's other stiffnesses in double precision)
Modulus = Annotated[float, Field(ge=1e3, le=1e13, allow_inf_nan=False, strict=True)]
#: a density (kg/m³), from aerogels to beyond osmium
Density = Annotated[float, Field(ge=1.0, le=1e5, allow_inf_nan=False, strict=True)]
#: a member section's outer dimension or wall (m): at most 10 m (a larger one is a unit slip, mm
#: for m, and leaves the structure's stiffness unresolved in double precision)
SectionSize = Annotated[float, Field(gt=0, le=10.0, allow_inf_nan=False, strict=True)]
#: a link length or a spacing (m): 1 µm to 100 m (a larger one is a unit slip, mm for m; beyond
#: either end a member's EI/L³ leaves double precision: overflow, or the structure unresolved)
Length = Annotated[float, Field(ge=1e-6, le=100.0, allow_inf_nan=False, strict=True)]
#: a radius or an offset that may be zero (m): at most 100 m
Extent = Annotated[float, Field(ge=0.0, le=100.0, allow_inf_nan=False, strict=True)]
#: a signed offset (m): within ±100 m
Offset = Annotated[float, Field(ge=-100.0, le=100.0, allow_inf_nan=False, strict=True)]


class IsotropicMaterial(_Model):
    """An isotropic material: moduli E, G (Pa, 1e3 to 1e13), density rho (kg/m³, 1 to 1e5); for
    member stresses its `yield_strength` or an `allowable_stress` (Pa; the allowable is used when
    both are given)."""

    kind: Literal["isotropic"]
    description: str | None = None
    E: Modulus
    G: Modulus
    rho: Density
    yield_strength: PositiveFloat | None = None
    allowable_stress: PositiveFloat | None = None


class PlyMaterial(_Model):
    """Orthotropic unidirectional ply (used by laminate sections)."""

    kind: Literal["ply"]
    description: str | None = None
    E1: Modulus
    E2: Modulus
    G12: Modulus
    nu12: Annotated[float, Field(gt=-1, lt=1, allow_inf_nan=False, strict=True)]
    rho: Density
    t: PositiveFloat
    #: for member stresses: the allowable membrane stress along a member of this ply's laminates (Pa)
    allowable_stress: PositiveFloat | None = None


Material = Annotated[Union[IsotropicMaterial, PlyMaterial], Field(discriminator="kind")]


class RoundSection(_Model):
    kind: Literal["round"]
    diameter: SectionSize
    material: str


class RectTubeSection(_Model):
    kind: Literal["rect_tube"]
    width_n: SectionSize
    depth_p: SectionSize
    wall: SectionSize
    material: str

    @model_validator(mode="after")
    def _wall_fits(self):
        if 2 * self.wall >= min(self.width_n, self.depth_p):
            raise ValueError(
                f"wall {self.wall} m must be less than half the smaller outer side "
                f"({min(self.width_n, self.depth_p)} m)"
            )
        return self


PlyAngle = Annotated[float, Field(ge=-90, le=90, allow_inf_nan=False, strict=True)]
Layup = Annotated[list[PlyAngle], Field(min_length=1)]


class LaminateTubeSection(_Model):
    """Thin-walled circular tube: outer `diameter`, `layup` in degrees from the member axis
    (bottom = inner ply first), plies of the named `ply` material."""

    kind: Literal["laminate_tube"]
    diameter: SectionSize
    layup: Layup
    material: str


class LaminateBoxSection(_Model):
    """Thin-walled rectangular box: outer `width_n` (along n) × `depth_p` (along p), every
    wall of the same `layup` (degrees from the member axis, bottom = inner ply first)."""

    kind: Literal["laminate_box"]
    width_n: SectionSize
    depth_p: SectionSize
    layup: Layup
    material: str


class MatrixSection(_Model):
    """A member stiffness computed elsewhere (FEA), for a member of the given `length`.

    `stiffness` is 12×12, or 6×6 for the body-2 end with the body-1 end clamped, in the
    member frame: x along the member from its body-1 end (d), y = p = n × d, z = n (the
    hinge axis); SAD ``[θ; δ]`` rotation first, each end referred to its hinge point.
    """

    kind: Literal["matrix"]
    stiffness: list[list[FiniteFloat]]
    length: Length
    mass_per_length: NonNegFloat = 0.0

    @model_validator(mode="after")
    def _matrix_ok(self):
        import numpy as np

        from .screws import transfer

        square = all(len(r) == len(self.stiffness) for r in self.stiffness)
        k = np.array(self.stiffness, dtype=float) if square else None
        if k is None or k.shape not in ((6, 6), (12, 12)):
            raise ValueError("stiffness must be a 6×6 or 12×12 matrix")
        scale = np.abs(k).max() or 1.0
        if np.abs(k - k.T).max() > 1e-9 * scale:
            raise ValueError("stiffness must be symmetric")
        if np.linalg.eigvalsh(k)[0] < -1e-9 * scale:
            raise ValueError("stiffness must be positive semi-definite")
        if k.shape == (12, 12):
            rigid = np.vstack([np.eye(6), transfer(np.zeros(3), np.array([self.length, 0.0, 0.0]))])
            if np.abs(k @ rigid).max() > 1e-6 * scale * max(1.0, self.length):
                raise ValueError("a 12×12 stiffness must store no energy in a rigid motion of the member")
        return self


Section = Annotated[
    Union[RoundSection, RectTubeSection, LaminateTubeSection, LaminateBoxSection, MatrixSection],
    Field(discriminator="kind"),
]
SECTION_MATERIAL_KIND = {
    "round": "isotropic",
    "rect_tube": "isotropic",
    "laminate_tube": "ply",
    "laminate_box": "ply",
    "matrix": None,
}


class Member(_Model):
    line: Literal[1, -1]
    offset: Offset = 0.0
    section: Section


class PiJointSpec(_Model):
    """A Π-joint (MODEL.md §3): spacing s along q, hinge locking, α, members."""

    description: str | None = None
    spacing: Length
    locked_hinges: Literal["body1", "body2", "none", "all"]
    short_side_angle_deg: FiniteFloat | None = None
    members: Annotated[list[Member], Field(min_length=1)]

    @property
    def passive_hinges(self) -> tuple[bool, bool]:
        """(hinges on body 1 passive, hinges on body 2 passive)."""
        return (self.locked_hinges in ("body2", "none"), self.locked_hinges in ("body1", "none"))


class BodyData(_Model):
    mass: PositiveFloat
    com: Annotated[list[FiniteFloat], Field(min_length=3, max_length=3)]
    com_frame: str | None = None
    inertia_diag: Annotated[list[NonNegFloat], Field(min_length=3, max_length=3)]


def describe_validation_error(err: ValidationError) -> str:
    """One line per problem: ``field.path: message`` (the first problem first)."""
    lines = []
    for e in err.errors():
        loc = ".".join(str(p) for p in e["loc"] if not (isinstance(p, str) and p in _UNION_TAGS))
        msg = e["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
        if ": " in msg and not loc:
            lines.append(msg)
            continue
        got = e.get("input")
        tail = f" (got {got!r})" if e["type"] not in ("missing",) and not isinstance(got, (dict, list)) else ""
        lines.append(f"{loc or '<design>'}: {msg}{tail}")
    return "\n".join(lines)


_UNION_TAGS = {"round", "rect_tube", "laminate_tube", "laminate_box", "matrix", "isotropic", "ply",
               "named-space", "variables-space"}


def check_section(sec, materials: dict, where: str) -> None:
    """A section against the design's materials (ValueError naming `where`): its material
    defined and of the kind its section needs, a laminate's wall thinner than half the section.
    A `matrix` section has no material: its own checks are the caller's."""
    want = SECTION_MATERIAL_KIND[sec.kind]
    if want is None:
        return
    if sec.material not in materials:
        raise ValueError(f"{where}.material: unknown material {sec.material!r} (defined: {sorted(materials)})")
    mat = materials[sec.material]
    if mat.kind != want:
        raise ValueError(f"{where}.material: section kind {sec.kind!r} needs an {want!r} material, "
                         f"{sec.material!r} is {mat.kind!r}")
    if want == "ply":
        wall = len(sec.layup) * mat.t
        limit = sec.diameter if sec.kind == "laminate_tube" else min(sec.width_n, sec.depth_p)
        if 2 * wall >= limit:
            raise ValueError(f"{where}.layup: wall {wall:.6g} m ({len(sec.layup)} plies × {mat.t} m) must be less "
                             f"than half the section ({limit} m)")


@cache
def _packaged_text(filename: str) -> str:
    return resources.files("model").joinpath("data", filename).read_text(encoding="utf-8")


def packaged_json(filename: str):
    """One of the project's data files of assumed values (`model/data/`), parsed (a fresh copy)."""
    return json.loads(_packaged_text(filename))
