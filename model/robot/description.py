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

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, model_validator

from ..parts import Material, Section
from .expressions import ExpressionError, parse_expression

__all__ = ["RobotDescription", "Value", "Vec3", "PAIR_KINDS", "MEMBER_JOINTS", "GROUND", "VALUES_CHECKED"]

GROUND = "ground"
#: a validation context key: ``model_validate(data, context={VALUES_CHECKED: True})`` skips every
#: check but the sections' (see `RobotDescription.value_failures`); for callers that derive designs
#: from a validated one by parameter values and section fields only
VALUES_CHECKED = object()
PAIR_KINDS = ("R", "P", "H", "C", "U", "S", "F")
MEMBER_JOINTS = ("member", "Pi", "SPi")

#: the fields of a description's parts that hold no number or expression
_NOT_NUMBERS = frozenset({"name", "parent", "child", "kind", "section", "body", "motion", "held", "locked_hinges"})


@cache
def _number_fields(cls) -> tuple[str, ...]:
    """The fields of a part's model that may hold numbers or expressions."""
    return tuple(f for f in cls.model_fields if f not in _NOT_NUMBERS)


Value = Union[Annotated[float, Field(strict=True)], Annotated[str, Field(max_length=500)]]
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


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _norm(a):
    return np.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


class RobotDescription(_M):
    """A robot as data (see the module doc)."""

    robot: Literal["general"]
    name: Annotated[str, Field(max_length=200)] = "robot"
    description: Annotated[str, Field(max_length=5000)] | None = None
    parameters: dict[str, Annotated[float, Field(strict=True)]] = Field(default_factory=dict, max_length=1000)
    materials: Annotated[dict[str, Material], Field(min_length=1)]
    sections: dict[str, Section] = Field(default_factory=dict)
    bodies: Annotated[list[BodySpec], Field(min_length=1, max_length=200)]
    joints: Annotated[list[Joint], Field(min_length=1, max_length=500)]
    platform: PlatformSpec
    reference_pose: Annotated[list[Value], Field(min_length=3, max_length=6)]

    @model_validator(mode="after")
    def _consistent(self, info: ValidationInfo):
        if info.context and info.context.get(VALUES_CHECKED):
            # the caller vouches for everything but the sections: this description is an already
            # validated one with other parameter values (which `value_failures` passed) and
            # other section fields (checked here)
            self._sections_known()
            return self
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
        for failed, message in self._value_checks(self.parameters, names):
            if failed:
                raise ValueError(message())
        from .topology import limbs_of

        limbs_of(self)  # every body on one chain from the ground to the platform
        return self

    def value_failures(self, parameters: dict, n: int) -> np.ndarray:
        """Which of n designs of this description's structure, with `parameters` {name: (n,)
        array, every name of its own} instead of its own, fail one of its value checks: (n,) bool.
        The checks of validation (`_value_checks`) over the stacked parameters at once; a design
        that passes them is valid with those parameters (given sections that pass their own
        checks)."""
        if set(parameters) != set(self.parameters):
            raise ValueError("value_failures: give every parameter of the description, and no other")
        bad = np.zeros(n, dtype=bool)
        with np.errstate(all="ignore"):
            for failed, _ in self._value_checks(parameters, frozenset(parameters)):
                bad |= np.broadcast_to(np.asarray(failed, dtype=bool), (n,))
        return bad

    def _value_checks(self, params: dict, names: frozenset):
        """The value checks, in order, as (failed, message) pairs: every value finite once evaluated;
        masses and inertias not negative; a centre of mass for every body with mass; axes not zero
        (and a U's or an F's two axes not parallel); body axes orthonormal; joint ranges ordered; an
        SPi's bars not all on one line; a positive cycle rotation ratio; a reference pose of the
        motion type's size; then every member of non-zero length and no Π-joint flattened.
        `failed` is a bool for scalar parameters, or a bool array (one per design) where params are
        arrays; `message()` the error's text (scalar parameters).  Validation raises at the first
        failure; `value_failures` ors them all.  Norms, cross and dot products are written out
        component by component, so that one design and a stack of designs round alike (bitwise);
        within a rounding step of a tolerance (1e-12, 1e-9) a verdict may differ from what
        ``np.linalg.norm`` and ``np.cross`` would give."""
        from .expressions import evaluate

        def value(v):
            return float(v) if type(v) is float else evaluate(v, params, names)

        last = [0.0]

        def num(v, where):
            x = last[0] = value(v)
            yield ~np.isfinite(x), lambda: f"{where}: evaluates to {float(x)} (a finite number is needed)"

        def vec(v, where, out):
            for k, x in enumerate(v):
                yield from num(x, f"{where}.{k}")
                out.append(last[0])

        def unit(v, where, out):
            a = []
            yield from vec(v, where, a)
            length = _norm(a)
            yield length < 1e-12, lambda: f"{where}: a zero vector (an axis needs a direction)"
            out.extend(c / length for c in a)

        for i, b in enumerate(self.bodies):
            where = f"bodies.{i}"
            yield from num(b.mass, f"{where}.mass")
            mass = last[0]
            inertia = []
            yield from vec(b.inertia_diag, f"{where}.inertia_diag", inertia)
            yield ((mass < 0) | (inertia[0] < 0) | (inertia[1] < 0) | (inertia[2] < 0),
                   lambda where=where: f"{where}: mass and principal inertias must not be negative")
            if b.com is None:
                yield mass > 0, lambda where=where: f"{where}.com: a body with mass needs its centre of mass"
            else:
                yield from vec(b.com, f"{where}.com", [])
            if b.ref is not None:
                yield from vec(b.ref, f"{where}.ref", [])
            if b.axes is not None:
                ax = []
                for k, a in enumerate(b.axes):
                    col = []
                    yield from vec(a, f"{where}.axes.{k}", col)
                    ax.append(col)
                worst = 0.0
                for p in range(3):
                    for q in range(3):
                        dot = ax[p][0] * ax[q][0] + ax[p][1] * ax[q][1] + ax[p][2] * ax[q][2]
                        worst = np.maximum(worst, np.abs(dot - (1.0 if p == q else 0.0)))
                yield worst > 1e-9, lambda where=where: (
                    f"{where}.axes: the principal axes must be three orthonormal vectors")
        for i, j in enumerate(self.joints):
            where = f"joints.{i}"
            if getattr(j, "range", None) is not None:
                for k, (lo, hi) in enumerate(j.range):
                    yield from num(lo, f"{where}.range.{k}.0")
                    low = last[0]
                    yield from num(hi, f"{where}.range.{k}.1")
                    yield np.logical_not(low < last[0]), lambda where=where, k=k: (
                        f"{where}.range.{k}: the lower limit must be below the upper")
            if isinstance(j, PairJoint):
                yield from vec(j.point, f"{where}.point", [])
                yield from num(j.pitch, f"{where}.pitch")
                if j.axis is not None:
                    e = []
                    yield from unit(j.axis, f"{where}.axis", e)
                    if j.axis2 is not None:
                        e2 = []
                        yield from unit(j.axis2, f"{where}.axis2", e2)
                        yield _norm(_cross(e, e2)) < 1e-9, lambda where=where: (
                            f"{where}.axis2: parallel to axis (the joint's two axes must differ)")
            elif isinstance(j, MemberJoint):
                yield from vec(j.point, f"{where}.point", [])
                yield from vec(j.point2, f"{where}.point2", [])
                yield from unit(j.n, f"{where}.n", [])
            else:
                yield from vec(j.c1, f"{where}.c1", [])
                yield from vec(j.c2, f"{where}.c2", [])
                for key in ("n", "q") if isinstance(j, PiJoint) else ("t",):
                    yield from unit(getattr(j, key), f"{where}.{key}", [])
                offsets = []
                for k, m in enumerate(j.members):
                    yield from num(m.offset, f"{where}.members.{k}.offset")
                    offsets.append(last[0])
                    yield from num(m.offset_n, f"{where}.members.{k}.offset_n")
                if isinstance(j, SPiJoint):
                    differ = False
                    for o in offsets[1:]:
                        differ = differ | (o != offsets[0])
                    yield np.logical_not(differ), lambda where=where: (
                        f"{where}.members: the bars must not all lie on one line (offsets differ)")
        yield from vec(self.platform.tcp, "platform.tcp", [])
        yield from vec(self.platform.home_orientation, "platform.home_orientation", [])
        yield from num(self.platform.cycle_rotation_ratio, "platform.cycle_rotation_ratio")
        yield np.logical_not(last[0] > 0), lambda: "platform.cycle_rotation_ratio: must be positive"
        size = {"3T": 3, "3T1R": 4, "6": 6}[self.platform.motion]
        yield len(self.reference_pose) != size, lambda: (
            f"reference_pose: a {self.platform.motion} platform's pose has {size} values, "
            f"got {len(self.reference_pose)}")
        yield from vec(self.reference_pose, "reference_pose", [])
        # every member of non-zero length, no parallelogram flattened
        for i, j in enumerate(self.joints):
            if isinstance(j, MemberJoint):
                ends, where = (j.point, j.point2), f"joints.{i}.point2"
            elif isinstance(j, (PiJoint, SPiJoint)):
                ends, where = (j.c1, j.c2), f"joints.{i}.c2"
            else:
                continue
            a, b = ([value(x) for x in e] for e in ends)
            span = [q - p for p, q in zip(a, b)]
            length = _norm(span)
            yield ~(np.isfinite(span[0]) & np.isfinite(span[1]) & np.isfinite(span[2])) | (length < 1e-9), \
                lambda where=where: f"{where}: a member of zero length (its two ends coincide)"
            if isinstance(j, (PiJoint, SPiJoint)):
                d = [c / length for c in span]
                side = [value(x) for x in (j.q if isinstance(j, PiJoint) else j.t)]
                yield _norm(_cross(d, side)) < 1e-9 * np.maximum(_norm(side), 1e-300), lambda i=i: (
                    f"joints.{i}: the members are parallel to the ball-pair/short side (a flattened parallelogram)")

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
