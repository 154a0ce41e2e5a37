"""A robot description compiled to arrays: every value evaluated (one entry per design, axis
0), each limb as a product of exponentials (Brockett's formula), each joint's structure.

A limb's motion from the ground is ``g(q) = Π_f exp(ξ_f c_f q_{v(f)})`` over its *factors*
f, in order from the ground: ξ_f a unit twist at the home configuration referred to the
origin of F0 (``[e; r × e]`` for a rotation about an axis through r, ``[0; e]`` for a
translation, ``[e; r × e + p e]`` for a screw), v(f) the limb variable it turns, c_f ±1.
A joint's factors: R, P, H one each; C = R + P on one axis; U two rotations; S three (about
x, y, z through its point); F two translations and a rotation; a Π-joint the rotations about
n through c1 (+ψ) and through c2 (−ψ): the circular translation; a spatial parallelogram the
rotations about t and m = t × d through c1 (+a, +b), through c2 (−b, −a), and about t
through c2 (+g, the spin about the ball-pair line).  A joint whose parent is on the
platform side enters its limb inverted (factors reversed, coefficients negated).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..members.properties import section_properties
from ..members.sections import SectionProperties
from .description import MemberJoint, PairJoint, PiJoint, RobotDescription, SPiJoint
from .expressions import evaluate
from .topology import limbs_of

__all__ = ["CompiledRobot", "Factor", "compile_robot", "JointArrays"]


def _unit(v):
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


def _rot_twist(e, r):
    e = _unit(e)
    return np.concatenate([e, np.cross(r, e)], axis=-1)


def _trans_twist(e):
    e = _unit(e)
    return np.concatenate([np.zeros_like(e), e], axis=-1)


@dataclass
class Factor:
    """One exponential factor: twist (nd, 6) at home (origin of F0), limb variable, ±1."""

    twist: np.ndarray
    var: int
    coef: float


@dataclass
class JointArrays:
    """A joint's evaluated geometry (nd, …) and the index range of its factors in its limb."""

    index: int
    spec: object
    limb: int
    first: int
    count: int
    variables: list[int]
    forward: bool
    data: dict = field(default_factory=dict)


@dataclass
class CompiledRobot:
    """Evaluated descriptions of one structure (see the module doc); arrays (nd, …)."""

    names: list[str]
    spec: RobotDescription
    limbs: list
    factors: list[list[Factor]]
    n_vars: list[int]
    joints: list[JointArrays]
    bodies: dict
    tcp: np.ndarray
    reference_pose: np.ndarray
    sections: dict
    home_rotation: np.ndarray = None
    cycle_rotation_ratio: np.ndarray = None
    #: the descriptions compiled, one per design (their evaluated sections, for member stresses)
    descriptions: list = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.names)


def _values(descs, getter, params):
    """getter(desc) → value or list; evaluated per design and stacked: (nd, …).  Where every design
    has the same expressions (one structure, other parameter values) they are evaluated once over
    the parameters stacked across the designs (params, `_stacked_parameters`); plain numbers are
    stacked as they are."""
    raw = [getter(d) for d in descs]
    nd = len(raw)
    first = raw[0]
    items = first if isinstance(first, list) else [first]
    if nd > 1 and all(r == first for r in raw[1:]) and any(isinstance(x, str) for x in items):
        if params is not None:
            vals = [np.broadcast_to(evaluate(x, params), (nd,)) for x in items]
            return np.stack(vals, axis=-1) if isinstance(first, list) else vals[0].copy()
    if not any(isinstance(x, str) for r in raw for x in (r if isinstance(r, list) else [r])):
        return np.asarray(raw, dtype=float)
    out = []
    for d, v in zip(descs, raw):
        out.append(np.asarray([evaluate(x, d.parameters) for x in v], dtype=float) if isinstance(v, list)
                   else evaluate(v, d.parameters))
    return np.stack(out)


def _stacked_parameters(descs) -> dict | None:
    """{name: (nd,)} of parameters every design defines (None when their names differ)."""
    names = list(descs[0].parameters)
    if any(list(d.parameters) != names for d in descs[1:]):
        return None
    try:
        return {n: np.array([float(d.parameters[n]) for d in descs]) for n in names}
    except (ValueError, TypeError):
        return None


def _structure_key(d: RobotDescription):
    """What a batch of descriptions must share: everything but the values of its numbers."""
    def actuation(a):
        if a is None:
            return None
        k = a.stiffness
        return (a.held, None if k is None else (len(k) if isinstance(k, list) else 1))

    def key(j):  # a field's value, or a stand-in where the joint's kind has no such field
        f = j.__dict__  # (a pydantic model's fields; getattr of a missing one raises, slowly)
        return (j.name, j.kind, j.parent, j.child, len(f.get("members") or []), actuation(f.get("actuation")),
                f.get("locked_hinges"), f.get("axis", 0) is None, f.get("axis2", 0) is None)

    joints = [key(j) for j in d.joints]
    bodies = [(b.name, b.com is None, b.ref is None, b.axes is None) for b in d.bodies]
    return joints, bodies, d.platform.body, d.platform.motion, len(d.reference_pose)


def _joint_factors(j, ji, get, nd) -> tuple[list[tuple[np.ndarray, int, float]], int, dict]:
    """(twist, local variable, coefficient) per factor, the number of variables, the data; j the
    first description's joint number ji (the same joint in every description of the batch)."""
    if isinstance(j, PairJoint):
        r = get(lambda d, ji=ji: d.joints[ji].point)
        e = get(lambda d, ji=ji: d.joints[ji].axis) if j.axis is not None else np.tile([0.0, 0, 1], (nd, 1))
        e2 = get(lambda d, ji=ji: d.joints[ji].axis2) if j.axis2 is not None else None
        pitch = get(lambda d, ji=ji: d.joints[ji].pitch)
        data = {"point": r, "axis": _unit(e), "axis2": None if e2 is None else _unit(e2), "pitch": pitch,
                "stiffness": None}
        k = j.kind
        if j.actuation is not None and j.actuation.stiffness is not None:
            n_free = {"R": 1, "P": 1, "H": 1, "C": 2, "U": 2, "S": 3, "F": 3}[k]

            def stiff(d, ji=ji):
                v = d.joints[ji].actuation.stiffness
                return v if isinstance(v, list) else [v] * n_free

            data["stiffness"] = get(stiff)
            if data["stiffness"].shape[-1] != n_free or np.any(~(data["stiffness"] > 0)):
                raise ValueError(f"joints.{j.name}.actuation.stiffness: one positive value per freedom ({n_free})")
        if k == "R":
            return [(_rot_twist(e, r), 0, 1.0)], 1, data
        if k == "P":
            return [(_trans_twist(e), 0, 1.0)], 1, data
        if k == "H":
            tw = _rot_twist(e, r)
            tw[:, 3:] += pitch[:, None] * _unit(e)
            return [(tw, 0, 1.0)], 1, data
        if k == "C":
            return [(_rot_twist(e, r), 0, 1.0), (_trans_twist(e), 1, 1.0)], 2, data
        if k == "U":
            return [(_rot_twist(e, r), 0, 1.0), (_rot_twist(e2, r), 1, 1.0)], 2, data
        if k == "S":
            eye = np.eye(3)
            return [(_rot_twist(np.tile(eye[i], (nd, 1)), r), i, 1.0) for i in range(3)], 3, data
        # F (as model.screws.joint_screws): axis the plane's normal, axis2 one direction in the plane
        n = _unit(e)
        e1 = _unit(e2 - np.sum(e2 * n, -1, keepdims=True) * n)
        return [(_trans_twist(e1), 0, 1.0), (_trans_twist(np.cross(n, e1)), 1, 1.0), (_rot_twist(n, r), 2, 1.0)], \
            3, data
    c1 = get(lambda d, ji=ji: d.joints[ji].c1) if not isinstance(j, MemberJoint) else None
    c2 = get(lambda d, ji=ji: d.joints[ji].c2) if not isinstance(j, MemberJoint) else None
    if isinstance(j, MemberJoint):
        data = {"point": get(lambda d, ji=ji: d.joints[ji].point),
                "point2": get(lambda d, ji=ji: d.joints[ji].point2),
                "n": _unit(get(lambda d, ji=ji: d.joints[ji].n))}
        return [], 0, data
    offs = np.stack([get(lambda d, ji=ji, k=k: d.joints[ji].members[k].offset)
                     for k in range(len(j.members))], axis=-1)
    if isinstance(j, PiJoint):
        n = _unit(get(lambda d, ji=ji: d.joints[ji].n))
        q = _unit(get(lambda d, ji=ji: d.joints[ji].q))
        offs_n = np.stack([get(lambda d, ji=ji, k=k: d.joints[ji].members[k].offset_n)
                           for k in range(len(j.members))], axis=-1)
        data = {"c1": c1, "c2": c2, "n": n, "q": q, "offset": offs, "offset_n": offs_n}
        return [(_rot_twist(n, c1), 0, 1.0), (_rot_twist(n, c2), 0, -1.0)], 1, data
    t = _unit(get(lambda d, ji=ji: d.joints[ji].t))
    d_home = _unit(c2 - c1)
    m = _unit(np.cross(t, d_home))
    data = {"c1": c1, "c2": c2, "t": t, "offset": offs}
    return [(_rot_twist(t, c1), 0, 1.0), (_rot_twist(m, c1), 1, 1.0), (_rot_twist(m, c2), 1, -1.0),
            (_rot_twist(t, c2), 0, -1.0), (_rot_twist(t, c2), 2, 1.0)], 3, data


def compile_robot(descs) -> CompiledRobot:
    """Evaluate descriptions of one structure into arrays (ValueError if they differ)."""
    descs = [descs] if isinstance(descs, RobotDescription) else list(descs)
    if not descs:
        raise ValueError("no robot description to compile")
    first = descs[0]
    key = _structure_key(first)
    for i, d in enumerate(descs[1:], 1):
        if _structure_key(d) != key:
            raise ValueError(f"descriptions.{i}: a batch of descriptions must share one structure (the same bodies, "
                             "joints, actuations, locked hinges and given points; only the numbers may differ)")
    nd = len(descs)
    params = _stacked_parameters(descs) if nd > 1 else None
    get = lambda getter: _values(descs, getter, params)  # noqa: E731
    limbs = limbs_of(first)
    factors: list[list[Factor]] = []
    n_vars: list[int] = []
    joints: list[JointArrays] = [None] * len(first.joints)  # type: ignore[list-item]
    for li, limb in enumerate(limbs):
        fs: list[Factor] = []
        nv = 0
        for ji, fwd in zip(limb.joints, limb.forward):
            j = first.joints[ji]
            local, count, data = _joint_factors(j, ji, get, nd)
            if not fwd:
                local = [(tw, v, -c) for tw, v, c in reversed(local)]
            joints[ji] = JointArrays(ji, j, li, len(fs), len(local), list(range(nv, nv + count)), fwd, data)
            fs += [Factor(tw, nv + v, c) for tw, v, c in local]
            nv += count
        factors.append(fs)
        n_vars.append(nv)
    bodies = {}
    for b in first.bodies:
        idx = next(i for i, x in enumerate(first.bodies) if x.name == b.name)
        mass = get(lambda d, i=idx: d.bodies[i].mass)
        com = get(lambda d, i=idx: d.bodies[i].com) if b.com is not None else None
        ref = get(lambda d, i=idx: d.bodies[i].ref) if b.ref is not None else None
        inertia = get(lambda d, i=idx: d.bodies[i].inertia_diag)
        axes = np.stack([get(lambda d, i=idx, k=k: d.bodies[i].axes[k]) for k in range(3)], axis=-1) \
            if b.axes is not None else np.broadcast_to(np.eye(3), (nd, 3, 3))
        bodies[b.name] = {"mass": mass, "com": com, "ref": ref, "inertia": inertia, "axes": axes}
    sections: dict[tuple[int, int], SectionProperties] = {}
    known: list[dict] = [{} for _ in descs]  # per design, a named section's properties, once

    def props_of(i, sec):
        d = descs[i]
        if not isinstance(sec, str):
            return section_properties(sec, d.materials)
        if sec not in known[i]:
            known[i][sec] = section_properties(d.section(sec), d.materials)
        return known[i][sec]

    for ji, j in enumerate(first.joints):
        if isinstance(j, MemberJoint):
            sections[(ji, 0)] = _stack([props_of(i, d.joints[ji].section) for i, d in enumerate(descs)])
        elif isinstance(j, (PiJoint, SPiJoint)):
            for k in range(len(j.members)):
                sections[(ji, k)] = _stack([props_of(i, d.joints[ji].members[k].section) for i, d in enumerate(descs)])
    tcp = get(lambda d: d.platform.tcp)
    ref = np.stack([np.array([float(evaluate(v, d.parameters)) for v in d.reference_pose]) for d in descs]) \
        if len({len(d.reference_pose) for d in descs}) == 1 else None
    from .kinematics import rodrigues

    home = rodrigues(get(lambda d: d.platform.home_orientation))
    ratio = get(lambda d: d.platform.cycle_rotation_ratio)
    return CompiledRobot([d.name for d in descs], first, limbs, factors, n_vars, joints, bodies, tcp, ref, sections,
                         home, ratio, list(descs))


def _stack(props: list[SectionProperties]) -> SectionProperties:
    return SectionProperties(*(np.array([np.asarray(getattr(p, f), dtype=float) for p in props])
                               for f in ("ea", "gj", "ei_n", "ei_p", "mass_per_length")))
