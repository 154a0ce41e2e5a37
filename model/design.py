"""The SMG design type: the interchange format of MODEL.md §10, validated.

`SMGDesign` reads and writes the interchange format (``SMGDesign.model_validate(d)``,
``design.to_interchange()``).  Validation errors name the field path and the problem
(:func:`describe_validation_error`).  The reference design is the named preset
``"mcgill-smg-prototype"`` (alias ``"reference"``), read from the project's one data
file of assumed values, ``model/data/reference-design.json`` (package data).
"""

from __future__ import annotations

import json
import math
from functools import cache
from importlib import resources
from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

__all__ = [
    "SMGDesign",
    "Geometry",
    "PiJointSpec",
    "Member",
    "RoundSection",
    "RectTubeSection",
    "LaminateTubeSection",
    "LaminateBoxSection",
    "MatrixSection",
    "IsotropicMaterial",
    "PlyMaterial",
    "Pose",
    "preset",
    "PRESETS",
    "describe_validation_error",
    "design_from_thesis_vector",
    "thesis_link_lengths",
]

_STRICT = ConfigDict(extra="forbid")


class _Model(BaseModel):
    model_config = _STRICT


PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]
FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]


class IsotropicMaterial(_Model):
    kind: Literal["isotropic"]
    description: str | None = None
    E: PositiveFloat
    G: PositiveFloat
    rho: PositiveFloat


class PlyMaterial(_Model):
    """Orthotropic unidirectional ply (used by laminate sections)."""

    kind: Literal["ply"]
    description: str | None = None
    E1: PositiveFloat
    E2: PositiveFloat
    G12: PositiveFloat
    nu12: Annotated[float, Field(gt=-1, lt=1, allow_inf_nan=False)]
    rho: PositiveFloat
    t: PositiveFloat


Material = Annotated[Union[IsotropicMaterial, PlyMaterial], Field(discriminator="kind")]


class RoundSection(_Model):
    kind: Literal["round"]
    diameter: PositiveFloat
    material: str


class RectTubeSection(_Model):
    kind: Literal["rect_tube"]
    width_n: PositiveFloat
    depth_p: PositiveFloat
    wall: PositiveFloat
    material: str

    @model_validator(mode="after")
    def _wall_fits(self):
        if 2 * self.wall >= min(self.width_n, self.depth_p):
            raise ValueError(
                f"wall {self.wall} m must be less than half the smaller outer side "
                f"({min(self.width_n, self.depth_p)} m)"
            )
        return self


PlyAngle = Annotated[float, Field(ge=-90, le=90, allow_inf_nan=False)]
Layup = Annotated[list[PlyAngle], Field(min_length=1)]


class LaminateTubeSection(_Model):
    """Thin-walled circular tube: outer `diameter`, `layup` in degrees from the member axis
    (bottom = inner ply first), plies of the named `ply` material."""

    kind: Literal["laminate_tube"]
    diameter: PositiveFloat
    layup: Layup
    material: str


class LaminateBoxSection(_Model):
    """Thin-walled rectangular box: outer `width_n` (along n) × `depth_p` (along p), every
    wall of the same `layup` (degrees from the member axis, bottom = inner ply first)."""

    kind: Literal["laminate_box"]
    width_n: PositiveFloat
    depth_p: PositiveFloat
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
    length: PositiveFloat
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
    offset: FiniteFloat = 0.0
    section: Section


class PiJointSpec(_Model):
    """A Π-joint (MODEL.md §3): spacing s along q, hinge locking, α, members."""

    description: str | None = None
    spacing: PositiveFloat
    locked_hinges: Literal["body1", "body2", "none", "all"]
    short_side_angle_deg: FiniteFloat | None = None
    members: Annotated[list[Member], Field(min_length=1)]

    @property
    def passive_hinges(self) -> tuple[bool, bool]:
        """(hinges on body 1 passive, hinges on body 2 passive)."""
        return (self.locked_hinges in ("body2", "none"), self.locked_hinges in ("body1", "none"))


class Geometry(_Model):
    """MODEL.md §4 lengths (m) and the platform's rotation ratio ρ of §7."""

    l0: PositiveFloat
    l1: NonNegFloat
    a1: FiniteFloat
    l2: PositiveFloat
    l3: PositiveFloat
    w_II: NonNegFloat
    a_II: NonNegFloat
    a_I: NonNegFloat
    h: FiniteFloat
    rotation_ratio: PositiveFloat = 2.0


class BodyData(_Model):
    mass: PositiveFloat
    com: Annotated[list[FiniteFloat], Field(min_length=3, max_length=3)]
    com_frame: str | None = None
    inertia_diag: Annotated[list[NonNegFloat], Field(min_length=3, max_length=3)]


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
                name = sec.material
                if name not in self.materials:
                    raise ValueError(
                        f"{base}.material: unknown material {name!r} (defined: {sorted(self.materials)})"
                    )
                mat = self.materials[name]
                if mat.kind != want:
                    raise ValueError(
                        f"{base}.material: section kind {sec.kind!r} needs an {want!r} material, "
                        f"{name!r} is {mat.kind!r}"
                    )
                if want == "ply":
                    wall = len(sec.layup) * mat.t
                    limit = sec.diameter if sec.kind == "laminate_tube" else min(sec.width_n, sec.depth_p)
                    if 2 * wall >= limit:
                        raise ValueError(
                            f"{base}.layup: wall {wall:.6g} m ({len(sec.layup)} plies × {mat.t} m) must be less "
                            f"than half the section ({limit} m)"
                        )
        return self

    def to_interchange(self) -> dict:
        """The design as an interchange-format dict (JSON-serialisable)."""
        return self.model_dump(mode="json")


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


_UNION_TAGS = {"round", "rect_tube", "laminate_tube", "laminate_box", "matrix", "isotropic", "ply"}


@cache
def _preset_data(filename: str) -> str:
    return resources.files("model").joinpath("data", filename).read_text(encoding="utf-8")


#: Named presets: name -> data file under model/data.
PRESETS = {"mcgill-smg-prototype": "reference-design.json", "reference": "reference-design.json"}


def preset(name: str = "reference") -> SMGDesign:
    """A named preset design (a fresh copy; see PRESETS)."""
    if name not in PRESETS:
        raise KeyError(f"unknown design preset {name!r}; known: {sorted(PRESETS)}")
    return SMGDesign.model_validate(json.loads(_preset_data(PRESETS[name])))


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
