"""A described robot at its postures, as a :class:`model.structure.Structure` for the engine.

From each limb's variables (inverse kinematics) the product of exponentials places every
body; then:

* kinematic pairs group bodies into rigid clusters (each a tree of joints).  A cluster with
  the ground is held by it, the platform's cluster hangs from the platform (a free body with
  its SAD at the TCP), any other cluster's first body is free (six coordinates); every other
  body of a cluster is *jointed* to its neighbour toward the root, its coordinates the
  joint's freedoms at the posture (the current twists of its factors, referred to the joint's
  point), locked where the joint is actuated and held, and held by a spring where the
  actuation has a stiffness;
* joints realised by members become flexible members between the two bodies' points: a
  `member` clamped at both ends, a Π-joint's members hinged about n (turned with the
  parent body), a spatial parallelogram's bars on balls (their spins idle).
"""

from __future__ import annotations

import numpy as np

from ..inertia import frame_inertia
from ..kernels import kernels_enabled
from ..springs import beam_stiffness
from ..structure import GROUND, FlexibleMember, GroundedSpring, MemberEnd, RigidBody, Structure, beam_axes
from .compiled import CompiledRobot
from .description import MemberJoint, PairJoint, PiJoint
from .kinematics import limb_chain, platform_target

__all__ = ["robot_structure", "body_motions"]


def _apply(rot, pos, x):
    """rot x + pos: rot (..., 3, 3), pos and x (..., 3) (broadcast); by the compiled
    :func:`model.kernels.motion.apply_motion` where rot and pos are (nd, m, …) and x broadcasts
    to them without growing them."""
    x = np.asarray(x, dtype=float)
    if (kernels_enabled() and rot.ndim == 4 and pos.shape == rot.shape[:-1] and x.ndim == 3
            and x.shape[0] in (1, rot.shape[0]) and x.shape[1] in (1, rot.shape[1])
            and rot.dtype == float and pos.dtype == float):
        from ..kernels.motion import apply_motion

        out = np.empty(pos.shape)
        apply_motion(rot, pos, x, out)
        return out
    return rot[..., 0] * x[..., 0, None] + rot[..., 1] * x[..., 1, None] + rot[..., 2] * x[..., 2, None] + pos


def _rotate(rot, x):
    """rot x: rot (..., 3, 3), x (..., 3) (broadcast)."""
    return rot[..., 0] * x[..., 0, None] + rot[..., 1] * x[..., 1, None] + rot[..., 2] * x[..., 2, None]


def _col(a, extra):
    a = np.asarray(a, dtype=float)
    return a.reshape(a.shape[:1] + (1,) * extra + a.shape[1:])


def body_motions(robot: CompiledRobot, q: list[np.ndarray], pose) -> tuple[dict, dict]:
    """Each body's rigid motion from home {name: (rot, pos)} and each joint's current factor
    twists {joint index: (…, n_factors, 6)} at limb variables q and platform poses."""
    pose = np.asarray(pose, dtype=float)
    ax = pose.ndim - 2  # batch axes after the design axis
    tcp = _col(robot.tcp, ax)
    home = robot.home_rotation.reshape(robot.home_rotation.shape[:1] + (1,) * ax + (3, 3))
    rot_p, pos_p = platform_target(robot.spec.platform.motion, pose, tcp, home)
    motions = {GROUND: (np.broadcast_to(np.eye(3), rot_p.shape), np.zeros(pos_p.shape)),
               robot.spec.platform.body: (rot_p, pos_p)}
    twists = {}
    for li, limb in enumerate(robot.limbs):
        ch = limb_chain(robot, li, q[li], ax)
        for ji, body in zip(limb.joints, limb.bodies + (robot.spec.platform.body,)):
            ja = robot.joints[ji]
            twists[ji] = ch.twists[..., ja.first:ja.first + ja.count, :]
            if body != robot.spec.platform.body:
                if ja.count:
                    last = ja.first + ja.count - 1
                    motions[body] = (ch.rot[..., last, :, :], ch.pos[..., last, :])
                else:  # a rigid member: the body moves like the one before it
                    prev = ja.first - 1
                    motions[body] = ((ch.rot[..., prev, :, :], ch.pos[..., prev, :]) if prev >= 0
                                     else motions[GROUND])
    return motions, twists


def _clusters(robot: CompiledRobot) -> dict[str, tuple[str, int] | None]:
    """For every body, (its neighbour toward the cluster's root, the joint) or None for a root."""
    adj: dict[str, list[tuple[str, int]]] = {}
    pairs = [i for i, j in enumerate(robot.spec.joints) if isinstance(j, PairJoint)]
    for i in pairs:
        j = robot.spec.joints[i]
        adj.setdefault(j.parent, []).append((j.child, i))
        adj.setdefault(j.child, []).append((j.parent, i))
    parent: dict[str, tuple[str, int] | None] = {}
    tree_edges: set[int] = set()
    for root in [GROUND, robot.spec.platform.body] + [b.name for b in robot.spec.bodies]:
        if root in parent:
            continue
        parent[root] = None
        todo = [root]
        while todo:
            here = todo.pop()
            for other, ji in adj.get(here, []):
                if other not in parent:
                    parent[other] = (here, ji)
                    tree_edges.add(ji)
                    todo.append(other)
    for ji in pairs:
        if ji not in tree_edges:
            raise ValueError(f"joints.{ji}: kinematic pairs close a loop without a flexible member "
                             "(such a structure is rigid or over-constrained)")
    if parent[robot.spec.platform.body] is not None:
        raise ValueError("joints: the platform is joined to the ground by kinematic pairs alone; "
                         "a structure needs flexible members between them")
    return parent


def robot_structure(robot: CompiledRobot, q: list[np.ndarray], pose, inertia: bool = True) -> Structure:
    """The structure at limb variables q (per limb (nd, …, nv)) and platform poses (nd, …, k);
    without `inertia` the bodies' inertia tensors are left out (None: for the stiffness alone)."""
    pose = np.asarray(pose, dtype=float)
    ax = pose.ndim - 2  # batch axes after the design axis
    motions, twists = body_motions(robot, q, pose)
    tree = _clusters(robot)
    spec = robot.spec
    tcp_now = _apply(*motions[spec.platform.body], _col(robot.tcp, ax))
    bodies, members, springs = [], [], []
    order = [b.name for b in spec.bodies]
    roots = [n for n in order if tree[n] is None]
    jointed = [n for n in order if tree[n] is not None]
    done = set(roots) | {GROUND}
    sequence = list(roots)
    while len(sequence) < len(order):  # jointed bodies after their parents
        for n in jointed:
            if n not in done and tree[n][0] in done:
                sequence.append(n)
                done.add(n)
    for name in sequence:
        rot, pos = motions[name]
        data = robot.bodies[name]
        home_com = data["com"]
        mass = _col(data["mass"], ax)
        if tree[name] is None:
            if name == spec.platform.body:
                ref = tcp_now
            else:
                home_ref = data["ref"] if data["ref"] is not None else home_com
                if home_ref is None:
                    raise ValueError(f"bodies: {name!r} needs a `ref` or `com` point (its SAD's reference)")
                ref = _apply(rot, pos, _col(home_ref, ax))
            joint, passive = None, None
        else:
            parent_name, ji = tree[name]
            ja = robot.joints[ji]
            j = spec.joints[ji]
            gside = j.parent if ja.forward else j.child
            ref = _apply(*motions[gside], _col(ja.data["point"], ax))
            tw = twists[ji]  # (…, n_factors, 6) at the origin
            s = np.zeros(tw.shape[:-2] + (6, len(ja.variables)))
            for k in range(ja.count):  # pair joints: one factor per variable (reversed: last first)
                v = k if ja.forward else ja.count - 1 - k
                w = tw[..., k, :3]
                s[..., :3, v] = w
                s[..., 3:, v] = tw[..., k, 3:] + np.cross(w, ref)
            if j.kind == "S":  # a ball's freedoms: rotations about the ground-side body's own axes
                s = np.zeros(s.shape)  # (the Euler factors of its kinematics would degenerate at gimbal lock)
                s[..., :3, :] = motions[gside][0]
            act = j.actuation
            held = act is not None and act.held and act.stiffness is None
            passive = np.broadcast_to(not held, s.shape[:-2] + (s.shape[-1],))
            joint = (parent_name, s)
            if ja.data.get("stiffness") is not None:
                kvals = _col(ja.data["stiffness"], ax)  # (nd, …, n_freedoms)
                dual = s @ np.linalg.inv(np.swapaxes(s, -1, -2) @ s)  # s̃ with s̃ᵀ s = 1
                k6 = (dual * kvals[..., None, :]) @ np.swapaxes(dual, -1, -2)
                if parent_name == GROUND:
                    springs.append(GroundedSpring(name, ref, k6))
                else:
                    k12 = np.concatenate([np.concatenate([k6, -k6], -1), np.concatenate([-k6, k6], -1)], -2)
                    springs.append(GroundedSpring(name, ref, k12, parent_name))
        com = None if home_com is None else _apply(rot, pos, _col(home_com, ax))
        tensor = frame_inertia(rot @ _col(data["axes"], ax), _col(data["inertia"], ax)) if inertia else None
        bodies.append(RigidBody(name, ref, mass, com, tensor, joint, passive))
    for ji, j in enumerate(spec.joints):
        if isinstance(j, PairJoint):
            continue
        ja = robot.joints[ji]
        rp, pp = motions[j.parent]
        rc, pc = motions[j.child]
        if isinstance(j, MemberJoint):
            sec = robot.sections[(ji, 0)]
            a = _apply(rp, pp, _col(ja.data["point"], ax))
            b = _apply(rc, pc, _col(ja.data["point2"], ax))
            n = _rotate(rp, _col(ja.data["n"], ax))
            members.append(_member(f"{j.name}", a, b, n, sec, ax, MemberEnd(j.parent, a), MemberEnd(j.child, b)))
            continue
        c1, c2 = _col(ja.data["c1"], ax), _col(ja.data["c2"], ax)
        for k, m in enumerate(j.members):
            sec = robot.sections[(ji, k)]
            off = _col(ja.data["offset"][..., k], ax)[..., None]
            name = m.name or f"{j.name}.{k + 1}"
            if isinstance(j, PiJoint):
                qv, nv = _col(ja.data["q"], ax), _col(ja.data["n"], ax)
                off_n = _col(ja.data["offset_n"][..., k], ax)[..., None]
                a = _apply(rp, pp, c1 + off * qv + off_n * nv)
                b = _apply(rc, pc, c2 + off * qv + off_n * nv)
                n = _rotate(rp, nv)
                lock = j.locked_hinges
                members.append(_member(name, a, b, n, sec, ax,
                                       MemberEnd(j.parent, a, "rigid" if lock in ("parent", "all") else "R", n),
                                       MemberEnd(j.child, b, "rigid" if lock in ("child", "all") else "R", n)))
            else:
                tv = _col(ja.data["t"], ax)
                a = _apply(rp, pp, c1 + off * tv)
                b = _apply(rc, pc, c2 + off * tv)
                t_now = _rotate(rp, tv)
                members.append(_member(name, a, b, t_now, sec, ax, MemberEnd(j.parent, a, "S"),
                                       MemberEnd(j.child, b, "S")))
    return Structure(bodies, members, springs)


def _member(name, a, b, n_hint, sec, ax, end_i, end_j) -> FlexibleMember:
    """An Euler–Bernoulli member a → b, its section's n axis along n_hint (made ⟂ to it): with the
    kernels given by its geometry (its 12×12 built in the compiled assembly), else its 12×12."""
    col = lambda v: _col(v, ax)  # noqa: E731
    props = (col(sec.ea), col(sec.gj), col(sec.ei_p), col(sec.ei_n))
    if kernels_enabled():
        length = np.sqrt(np.sum((b - a) ** 2, axis=-1))
        return FlexibleMember(name, None, end_i, end_j, col(sec.mass_per_length) * length,
                              beam=(a, b, n_hint) + props)
    length, x, z = beam_axes(a, b, n_hint)
    k = beam_stiffness(length, *props, x, z)
    return FlexibleMember(name, k, end_i, end_j, col(sec.mass_per_length) * length)
