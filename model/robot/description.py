"""The general robot description: any parallel robot with Π-joints, as data (JSON, pydantic).

Modelled on descriptions people already use — URDF's links and joints, OpenSees's nodes and
elements — with the mechanics of the thesis: every point and axis is given **at the home
configuration, in the base frame F0** (MODEL.md §1: Z down, SI units), like a drawing; a
joint's freedoms move everything beyond it (the product of exponentials).  A number may be an
expression over the named `parameters` (`model.robot.expressions`), so that an optimiser
can vary any of them by name.

* `bodies`: rigid bodies with mass, centre of mass (home, F0) and principal inertias (about
  the centre of mass, in the body's `axes`, F0's by default).  "ground" is implicit.
* `joints`: the edges between bodies.  Kinematic pairs of Table 3.1 (R, P, H, C, U, S, F):
  rigid but for their freedoms, each `passive`, `held` (actuated, motor held: rigid) or
  with an actuation `stiffness` (the drive's compliance on its freedoms).  Joints realised
  by flexible members: `member` (one member clamped at both ends: kinematically rigid),
  `Pi` (a Π-joint, MODEL.md §3: members hinged about n at both ends, one freedom, the
  circular translation) and `SPi` (a spatial parallelogram: ball-jointed bars, three
  freedoms: the translation on a sphere and the rotation about the ball-pair line).
* `platform`: the body whose 6×6 is computed, its motion type (`3T`: translations;
  `3T1R`: Schönflies, φ about Z; `6`) and its TCP (home, F0).
* Limbs are found from the joints: the chains of bodies from the ground to the platform.

Validation gives one line per problem, naming the field.
"""

from __future__ import annotations

from functools import cache
from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, model_validator

from ..parts import Material, Section
from .expressions import ExpressionError, parse_expression

__all__ = ["RobotDescription", "Value", "Vec3", "PAIR_KINDS", "MEMBER_JOINTS", "GROUND"]

GROUND = "ground"
#: the fields of a description's parts that hold no number or expression
_NOT_NUMBERS = frozenset({"name", "parent", "child", "kind", "section", "body", "motion", "held", "locked_hinges"})


@cache
def _number_fields(cls) -> tuple[str, ...]:
    """The fields of a part's model that may hold numbers or expressions."""
    return tuple(f for f in cls.model_fields if f not in _NOT_NUMBERS)
PAIR_KINDS = ("R", "P", "H", "C", "U", "S", "F")
MEMBER_JOINTS = ("member", "Pi", "SPi")

Value = Union[float, Annotated[str, Field(max_length=500)]]
Vec3 = Annotated[list[Value], Field(min_length=3, max_length=3)]


class _M(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class BodySpec(_M):
    """A rigid body: mass (kg), centre of mass (m, home, F0), principal inertias (kg·m²) about
    it along `axes` (three unit vectors, home, F0; default F0's axes); `ref`: the point its
    SAD is referred to when it is free (default its centre of mass)."""

    name: Annotated[str, Field(min_length=1, max_length=100)]
    mass: Value = 0.0
    com: Vec3 | None = None
    inertia_diag: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    axes: Annotated[list[Vec3], Field(min_length=3, max_length=3)] | None = None
    ref: Vec3 | None = None


class Actuation(_M):
    """`held`: actuated, the motor held (rigid); `stiffness`: the drive's stiffness on the
    joint's freedom(s) (N·m/rad or N/m), a number or one per freedom."""

    held: bool = True
    stiffness: Value | list[Value] | None = None


class PairJoint(_M):
    """A kinematic pair (Table 3.1) at `point`; `range`: per freedom [lo, hi] of its variable (rad
    or m, measured from home in the sense of its axis) for the workspace."""

    name: Annotated[str, Field(min_length=1, max_length=100)]
    kind: Literal["R", "P", "H", "C", "U", "S", "F"]
    parent: str
    child: str
    point: Vec3
    axis: Vec3 | None = None
    axis2: Vec3 | None = None
    pitch: Value = 0.0
    actuation: Actuation | None = None
    range: Annotated[list[Annotated[list[Value], Field(min_length=2, max_length=2)]], Field(min_length=1,
                                                                                          max_length=3)] | None = None


class MemberOnJoint(_M):
    """One member of a Π-joint or spatial parallelogram: its offset along q (Π) or t (SPi),
    along n (Π only), and its section (a name from `sections` or an inline section)."""

    name: Annotated[str, Field(min_length=1, max_length=100)] | None = None
    offset: Value = 0.0
    offset_n: Value = 0.0
    section: Union[str, Section]


class MemberJoint(_M):
    """A single member from `point` on the parent to `point2` on the child, clamped at both
    ends (kinematically rigid); its section's n axis along `n` (home, F0)."""

    name: Annotated[str, Field(min_length=1, max_length=100)]
    kind: Literal["member"]
    parent: str
    child: str
    point: Vec3
    point2: Vec3
    n: Vec3
    section: Union[str, Section]


class PiJoint(_M):
    """A Π-joint (MODEL.md §3): pivot centres c1 (parent), c2 (child), hinge axis n, short
    side q; each member at c1 + offset q + offset_n n → c2 + offset q + offset_n n, hinged
    about n at both ends; `locked_hinges`: the hinges an actuator holds (on the parent, the
    child, none or all), rigid in the structure (the joint's freedom stays a limb variable);
    `range`: [[lo, hi]] of its variable (rad, from home) for the workspace."""

    name: Annotated[str, Field(min_length=1, max_length=100)]
    kind: Literal["Pi"]
    parent: str
    child: str
    c1: Vec3
    c2: Vec3
    n: Vec3
    q: Vec3
    members: Annotated[list[MemberOnJoint], Field(min_length=1, max_length=16)]
    locked_hinges: Literal["none", "parent", "child", "all"] = "none"
    range: Annotated[list[Annotated[list[Value], Field(min_length=2, max_length=2)]], Field(min_length=1,
                                                                                          max_length=1)] | None = None


class SPiJoint(_M):
    """A spatial parallelogram: bars with ball joints at both ends, from c1 + offset t on the
    parent to c2 + offset t on the child (t the ball-pair direction)."""

    name: Annotated[str, Field(min_length=1, max_length=100)]
    kind: Literal["SPi"]
    parent: str
    child: str
    c1: Vec3
    c2: Vec3
    t: Vec3
    members: Annotated[list[MemberOnJoint], Field(min_length=2, max_length=16)]


Joint = Annotated[Union[PairJoint, MemberJoint, PiJoint, SPiJoint], Field(discriminator="kind")]


class PlatformSpec(_M):
    """The platform: its body, motion type, TCP (home, F0); `home_orientation`: its orientation at
    home as a rotation vector (rad; for 3T1R [0, 0, φ_home]), so that a pose's angles are absolute;
    `cycle_rotation_ratio`: the test cycle turns a 3T1R platform by ψ(t)/ρ (MODEL.md §7)."""

    body: str
    motion: Literal["3T", "3T1R", "6"]
    tcp: Vec3
    home_orientation: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    cycle_rotation_ratio: Value = 1.0


class RobotDescription(_M):
    """A robot as data (see the module doc)."""

    robot: Literal["general"]
    name: Annotated[str, Field(max_length=200)] = "robot"
    description: Annotated[str, Field(max_length=5000)] | None = None
    parameters: dict[str, float] = Field(default_factory=dict, max_length=1000)
    materials: Annotated[dict[str, Material], Field(min_length=1)]
    sections: dict[str, Section] = Field(default_factory=dict)
    bodies: Annotated[list[BodySpec], Field(min_length=1, max_length=200)]
    joints: Annotated[list[Joint], Field(min_length=1, max_length=500)]
    platform: PlatformSpec
    reference_pose: Annotated[list[Value], Field(min_length=3, max_length=6)]

    @model_validator(mode="after")
    def _consistent(self):
        names = set(self.parameters)
        for p in names:
            if not p.isidentifier():
                raise ValueError(f"parameters.{p}: a parameter name must be an identifier")
        bodies = [b.name for b in self.bodies]
        if len(set(bodies)) != len(bodies) or GROUND in bodies:
            raise ValueError("bodies: names must be unique and not 'ground'")
        joints = [j.name for j in self.joints]
        if len(set(joints)) != len(joints):
            raise ValueError("joints: names must be unique")
        known = set(bodies) | {GROUND}
        for i, j in enumerate(self.joints):
            for end in ("parent", "child"):
                if getattr(j, end) not in known:
                    raise ValueError(f"joints.{i}.{end}: no body {getattr(j, end)!r} (bodies: {sorted(known)})")
            if j.parent == j.child:
                raise ValueError(f"joints.{i}: a joint between {j.parent!r} and itself")
            if isinstance(j, PairJoint) and j.kind != "S" and j.axis is None:
                raise ValueError(f"joints.{i}.axis: a {j.kind} joint needs an axis")
            if isinstance(j, PairJoint) and j.kind in ("U", "F") and j.axis2 is None:
                raise ValueError(f"joints.{i}.axis2: a {j.kind} joint needs a second axis")
        if self.platform.body not in bodies:
            raise ValueError(f"platform.body: no body {self.platform.body!r}")
        self._sections_known()
        names = frozenset(names)
        self._expressions_known(names)
        self._values_valid(names)
        self._members_have_length(names)
        from .topology import limbs_of

        limbs_of(self)  # every body on one chain from the ground to the platform
        return self

    def _values_valid(self, names: frozenset) -> None:
        """Every value finite once evaluated; masses and inertias not negative; axes not zero
        (and a U's or an F's two axes not parallel); body axes orthonormal; a centre of mass for
        every body with mass; a reference pose of the motion type's size.  names: the
        parameters' names."""
        import numpy as np

        from .expressions import evaluate

        def num(v, where):
            x = float(v) if type(v) is float else float(evaluate(v, self.parameters, names))
            if not np.isfinite(x):
                raise ValueError(f"{where}: evaluates to {x} (a finite number is needed)")
            return x

        def vec(v, where):
            return np.array([num(x, f"{where}.{k}") for k, x in enumerate(v)])

        def unit(v, where):
            a = vec(v, where)
            if np.linalg.norm(a) < 1e-12:
                raise ValueError(f"{where}: a zero vector (an axis needs a direction)")
            return a / np.linalg.norm(a)

        for i, b in enumerate(self.bodies):
            where = f"bodies.{i}"
            mass = num(b.mass, f"{where}.mass")
            inertia = vec(b.inertia_diag, f"{where}.inertia_diag")
            if mass < 0 or np.any(inertia < 0):
                raise ValueError(f"{where}: mass and principal inertias must not be negative")
            if mass > 0 and b.com is None:
                raise ValueError(f"{where}.com: a body with mass needs its centre of mass")
            if b.com is not None:
                vec(b.com, f"{where}.com")
            if b.ref is not None:
                vec(b.ref, f"{where}.ref")
            if b.axes is not None:
                ax = np.stack([vec(a, f"{where}.axes.{k}") for k, a in enumerate(b.axes)], -1)
                if np.max(np.abs(ax.T @ ax - np.eye(3))) > 1e-9:
                    raise ValueError(f"{where}.axes: the principal axes must be three orthonormal vectors")
        for i, j in enumerate(self.joints):
            where = f"joints.{i}"
            if getattr(j, "range", None) is not None:
                for k, (lo, hi) in enumerate(j.range):
                    if not num(lo, f"{where}.range.{k}.0") < num(hi, f"{where}.range.{k}.1"):
                        raise ValueError(f"{where}.range.{k}: the lower limit must be below the upper")
            if isinstance(j, PairJoint):
                vec(j.point, f"{where}.point")
                num(j.pitch, f"{where}.pitch")
                if j.axis is not None:
                    e = unit(j.axis, f"{where}.axis")
                    if j.axis2 is not None:
                        e2 = unit(j.axis2, f"{where}.axis2")
                        if np.linalg.norm(np.cross(e, e2)) < 1e-9:
                            raise ValueError(f"{where}.axis2: parallel to axis (the joint's two axes must differ)")
            elif isinstance(j, MemberJoint):
                vec(j.point, f"{where}.point")
                vec(j.point2, f"{where}.point2")
                unit(j.n, f"{where}.n")
            else:
                vec(j.c1, f"{where}.c1")
                vec(j.c2, f"{where}.c2")
                for key in ("n", "q") if isinstance(j, PiJoint) else ("t",):
                    unit(getattr(j, key), f"{where}.{key}")
                for k, m in enumerate(j.members):
                    num(m.offset, f"{where}.members.{k}.offset")
                    num(m.offset_n, f"{where}.members.{k}.offset_n")
                if isinstance(j, SPiJoint):
                    offsets = {num(m.offset, f"{where}.members.{k}.offset") for k, m in enumerate(j.members)}
                    if len(offsets) < 2:
                        raise ValueError(f"{where}.members: the bars must not all lie on one line (offsets differ)")
        vec(self.platform.tcp, "platform.tcp")
        vec(self.platform.home_orientation, "platform.home_orientation")
        if num(self.platform.cycle_rotation_ratio, "platform.cycle_rotation_ratio") <= 0:
            raise ValueError("platform.cycle_rotation_ratio: must be positive")
        size = {"3T": 3, "3T1R": 4, "6": 6}[self.platform.motion]
        if len(self.reference_pose) != size:
            raise ValueError(f"reference_pose: a {self.platform.motion} platform's pose has {size} values, "
                             f"got {len(self.reference_pose)}")
        vec(self.reference_pose, "reference_pose")

    def _members_have_length(self, names: frozenset) -> None:
        import numpy as np

        from .expressions import evaluate

        def point(v):
            return np.array([float(x) if type(x) is float else float(evaluate(x, self.parameters, names)) for x in v])

        for i, j in enumerate(self.joints):
            if isinstance(j, MemberJoint):
                a, b, where = point(j.point), point(j.point2), f"joints.{i}.point2"
            elif isinstance(j, (PiJoint, SPiJoint)):
                a, b, where = point(j.c1), point(j.c2), f"joints.{i}.c2"
            else:
                continue
            if not np.all(np.isfinite(a - b)) or np.linalg.norm(b - a) < 1e-9:
                raise ValueError(f"{where}: a member of zero length (its two ends coincide)")
            if isinstance(j, (PiJoint, SPiJoint)):
                d = (b - a) / np.linalg.norm(b - a)
                side = point(j.q if isinstance(j, PiJoint) else j.t)
                if np.linalg.norm(np.cross(d, side)) < 1e-9 * max(np.linalg.norm(side), 1e-300):
                    raise ValueError(f"joints.{i}: the members are parallel to the ball-pair/short side "
                                     "(a flattened parallelogram)")

    def _sections_known(self) -> None:
        from ..parts import check_section

        def check(sec, where):
            if isinstance(sec, str):
                if sec not in self.sections:
                    raise ValueError(f"{where}: no section {sec!r} (sections: {sorted(self.sections)})")
                sec = self.sections[sec]
            if sec.kind == "matrix":
                raise ValueError(f"{where}: a matrix section is not supported in a description yet")
            check_section(sec, self.materials, where)

        for i, j in enumerate(self.joints):
            if isinstance(j, MemberJoint):
                check(j.section, f"joints.{i}.section")
            elif isinstance(j, (PiJoint, SPiJoint)):
                for k, m in enumerate(j.members):
                    check(m.section, f"joints.{i}.members.{k}.section")

    def _expressions_known(self, names: frozenset) -> None:
        def known(value) -> bool:  # the check without the messages: most descriptions pass it
            if type(value) is float:
                return True
            if isinstance(value, str):
                try:
                    parse_expression(value, names)
                except ExpressionError:
                    return False
                return True
            if isinstance(value, list):
                return all(known(v) for v in value)
            if isinstance(value, _M):
                return all(known(getattr(value, f)) for f in _number_fields(type(value)))
            return True

        def walk(value, where):
            if isinstance(value, str):
                try:
                    parse_expression(value, names)
                except ExpressionError as e:
                    raise ValueError(f"{where}: {e}") from None
            elif isinstance(value, list):
                for k, v in enumerate(value):
                    walk(v, f"{where}.{k}")
            elif isinstance(value, _M):
                for f in _number_fields(type(value)):
                    walk(getattr(value, f), f"{where}.{f}")

        parts = [(b, f"bodies.{i}") for i, b in enumerate(self.bodies)]
        parts += [(j, f"joints.{i}") for i, j in enumerate(self.joints)]
        parts += [(self.platform, "platform"), (self.reference_pose, "reference_pose")]
        for value, where in parts:
            if not known(value):
                walk(value, where)  # raises, naming the field

    def section(self, sec):
        return self.sections[sec] if isinstance(sec, str) else sec

    def to_interchange(self) -> dict:
        return self.model_dump(mode="json", exclude_none=True)
