"""Member stresses of any described robot along a trajectory: each member's section forces from
the rigid-body motion's d'Alembert loads carried by the elastic structure, and the ratio of its
largest von Mises stress to its material's allowable (`model.members.stress`).

At each instant the rigid inverse dynamics (`model.robot.dynamics`) gives every body's motion;
its Newton–Euler wrench at its centre of mass, minus gravity, is ``η = [I ω̇ + ω × I ω; m (a_c −
g e_z)]``, so the body loads the structure with −η (its inertia and its weight).  These loads,
referred to the bodies' coordinates (``Qᵀ = Σ_b M_b(c)ᵀ (−η_b)``, M_b(c) the body's SAD map at
c, thesis (3.17)), are carried by the structure of the posture with the actuators held: its
Hessian H (3.21–3.24; held freedoms take their reaction and no load) gives the displacements
``u = H⁻¹ Q`` and each member's end wrenches ``w = K_art [u_i; u_j]`` (its articulated 12×12,
the loads it receives at its end plates).  With x the member's axis from end i to j, at each end
the axial force ``N = f·x``, the torque ``T = n·x`` and the bending moment ``|n − (n·x) x|``
(largest at an end: the members carry no load between their ends; their own mass is not part
of the rigid model), and σ_vm from the section's factors.  In an isostatic structure (a Delta's
bars and arms) these are the joint constraint forces of the rigid robot; in a hyperstatic one
(the SMG's Π-joints) they are its elastically compatible share.

Batched over designs × instants; an instant that cannot be evaluated is NaN with its reason.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernels.condensation import plate_map
from ..members.stress import stress_factors
from ..structure import GROUND, articulated
from .analysis import RobotPosture, as_compiled
from .description import MemberJoint, PairJoint
from .dynamics import GRAVITY, robot_inverse_dynamics
from .posture import robot_structure

__all__ = ["MemberStressResult", "robot_member_stresses", "member_stress_factors"]


@dataclass(frozen=True)
class MemberStressResult:
    """members: names; ratio (nd, n, n_members): largest σ_vm / allowable at the member's two
    ends; sigma (nd, n, n_members) that σ_vm (Pa); axial (nd, n, n_members) N at end j (N,
    tension positive); ok, reason (nd, n)."""

    members: list[str]
    ratio: np.ndarray
    sigma: np.ndarray
    axial: np.ndarray
    ok: np.ndarray
    reason: np.ndarray


def member_stress_factors(robot) -> list[list]:
    """Per member of the structure (in `robot_structure`'s order), per design, its section's
    `StressFactors` (ValueError naming the section or material that has none)."""
    r = as_compiled(robot)
    descs = r.descriptions
    out = []
    known = [{} for _ in descs]  # per design, a named section's factors, once
    for ji, j in enumerate(r.spec.joints):
        if isinstance(j, PairJoint):
            continue
        count = 1 if isinstance(j, MemberJoint) else len(j.members)
        for k in range(count):
            per = []
            for d, seen in zip(descs, known):
                jd = d.joints[ji]
                name = jd.section if isinstance(j, MemberJoint) else jd.members[k].section
                if not isinstance(name, str):  # a section given in place
                    where = f"joints.{ji}.section" if isinstance(j, MemberJoint) else f"joints.{ji}.members.{k}.section"
                    per.append(stress_factors(name, d.materials, where))
                    continue
                if name not in seen:
                    seen[name] = stress_factors(d.section(name), d.materials, f"sections.{name}")
                per.append(seen[name])
            out.append(per)
    return out


def _solve(h, q):
    """u = H⁻¹ Q per item (NaN where H is singular): h (B, n, n), q (B, n)."""
    try:
        return np.linalg.solve(h, q[..., None])[..., 0]
    except np.linalg.LinAlgError:
        out = np.full(q.shape, np.nan)
        for i in range(len(h)):
            try:
                out[i] = np.linalg.solve(h[i], q[i])
            except np.linalg.LinAlgError:
                pass
        return out


def robot_member_stresses(robot, poses, dposes, ddposes, gravity: bool = True,
                          posture: RobotPosture | None = None) -> MemberStressResult:
    """Every member's stress ratio along a trajectory (see the module doc); the arguments as
    `robot_inverse_dynamics`'s (with a posture at these poses, its kinematics and structure)."""
    r = as_compiled(robot)
    factors = member_stress_factors(r)
    dyn = robot_inverse_dynamics(r, poses, dposes, ddposes, gravity=gravity, posture=posture)
    x = dyn.poses
    ok = dyn.ok
    if posture is None:
        st = robot_structure(r, [np.where(ok[..., None], np.nan_to_num(qi), 0.0) for qi in dyn.q], x)
        asm, h, _, _ = st.compiled_forms()
    else:  # the same structure where the dynamics is ok (elsewhere the result is NaN)
        st = posture.structure
        asm, h, _, _ = posture.forms()
    bodies = dict(asm.bodies)
    bodies[GROUND] = asm.ground()
    shape = x.shape[:-1]
    nb = int(np.prod(shape))
    n = asm.size
    off, sizes = asm.offsets(), asm.sizes
    h = np.broadcast_to(h, shape + (n, n)).reshape(nb, n, n)
    load = np.zeros((nb, n))
    g = np.array([0.0, 0.0, GRAVITY if gravity else 0.0])
    for b in st.bodies:
        mass = np.broadcast_to(np.asarray(b.mass, float), shape)
        if not np.any(mass > 0) and (b.inertia is None or not np.any(np.asarray(b.inertia) != 0)):
            continue
        c = np.nan_to_num(dyn.points[b.name])
        tw, acc = np.nan_to_num(dyn.twists[b.name]), np.nan_to_num(dyn.accelerations[b.name])
        inertia = np.zeros(shape + (3, 3)) if b.inertia is None else np.broadcast_to(b.inertia, shape + (3, 3))
        w, dw, ac = tw[..., :3], acc[..., :3], acc[..., 3:]
        f = mass[..., None] * (ac - g)
        n_c = np.einsum("...ij,...j->...i", inertia, dw) + np.cross(w, np.einsum("...ij,...j->...i", inertia, w))
        wrench = -np.concatenate([n_c, f], -1).reshape(nb, 6)  # the body's load on the structure at c
        t, idx = plate_map(bodies[b.name].map_at(c), off, sizes, shape)
        np.add.at(load, (slice(None), idx), np.einsum("bsc,bs->bc", t, wrench))
    for gi, passive in asm._locks.items():  # a held freedom takes its load as a reaction
        keep = np.broadcast_to(np.asarray(passive, float), shape + passive.shape[-1:]).reshape(nb, -1)
        load[:, off[gi]:off[gi] + sizes[gi]] *= keep
    u = _solve(h, load)
    names, ratio, sigma, axial = [], [], [], []
    for mi, m in enumerate(st.members):
        k_art, _ = articulated(m, shape)
        ends = []
        for e in (m.end_i, m.end_j):
            t, idx = plate_map(bodies[e.body].map_at(e.point), off, sizes, shape)
            ends.append(np.einsum("bsc,bc->bs", t, u[:, idx]))
        wr = np.einsum("bij,bj->bi", k_art, np.concatenate(ends, -1))
        a = np.broadcast_to(m.end_i.point, shape + (3,)).reshape(nb, 3)
        bpt = np.broadcast_to(m.end_j.point, shape + (3,)).reshape(nb, 3)
        xa = (bpt - a) / np.linalg.norm(bpt - a, axis=-1, keepdims=True)
        worst = np.zeros(nb)
        ratio_m = np.zeros(nb)
        for side in (wr[:, :6], wr[:, 6:]):
            mom, force = side[:, :3], side[:, 3:]
            nn = np.sum(force * xa, -1)
            tt = np.sum(mom * xa, -1)
            mb = np.linalg.norm(mom - tt[:, None] * xa, axis=-1)
            sv = _von_mises(factors[mi], shape, nn, mb, tt)
            allow = _allowable(factors[mi], shape)
            worst = np.maximum(worst, sv)
            ratio_m = np.maximum(ratio_m, sv / allow)
        names.append(m.name)
        sigma.append(worst)
        ratio.append(ratio_m)
        axial.append(np.sum(wr[:, 9:] * xa, -1))
    good = ok.reshape(nb) & np.all(np.isfinite(u), -1)
    reason = np.where(ok, np.where(good.reshape(shape), "", "singular stiffness (a mechanism)"), dyn.reason)

    def pack(vals):
        arr = np.stack(vals, -1) if vals else np.zeros((nb, 0))
        return np.where(good[:, None], arr, np.nan).reshape(shape + (arr.shape[-1],))

    return MemberStressResult(names, pack(ratio), pack(sigma), pack(axial), good.reshape(shape),
                              reason.astype(object))


def _per_design(values, shape):
    """A per-design array (nd,) broadcast over the items (nd, …) and flattened."""
    v = np.asarray(values, dtype=float).reshape((-1,) + (1,) * (len(shape) - 1))
    return np.broadcast_to(v, shape).reshape(-1)


def _von_mises(factors, shape, n, m, t):
    axial = _per_design([f.axial for f in factors], shape)
    bending = _per_design([f.bending for f in factors], shape)
    torsion = _per_design([f.torsion for f in factors], shape)
    s = axial * np.abs(n) + bending * np.abs(m)
    return np.sqrt(s * s + 3.0 * (torsion * t) ** 2)


def _allowable(factors, shape):
    return _per_design([f.allowable for f in factors], shape)
