"""A robot's structure at a posture, on the one engine (MODEL.md §2, thesis (3.15)–(3.26)).

Whatever the robot, once its kinematics has placed every part, its elastostatics is the
same: rigid bodies (each with six SAD coordinates, or jointed to another body), flexible
members (a 12×12 between two end plates) with a joint of any kind of Table 3.1 at each
end, grounded springs (a gearbox's compliance), and the ground.  This module holds such a
structure as batched arrays and computes from it, with :class:`model.assembly.Assembly`:

* each member *articulated*: its end joints' freedoms β condensed within the member
  (they belong to no other spring), giving a 12×12 between the two bodies' points;
* the Cartesian stiffness at a body's reference point (the TCP), every other coordinate
  condensed (3.40);
* the elastodynamic stiffness and the mass matrix in the bodies' coordinates (4.12),
  optionally with half of each member's mass lumped at each of its end points.

**Idle freedoms.**  A member's end freedoms that let the member move while both bodies
stay still and store no energy (the spin of a bar between two ball joints about its own
axis) are exactly the null space of the member's β block: the block of a positive
semidefinite matrix, so that the coupling to the bodies vanishes on it too.  They are
recognised there (eigenvalues below 1e-10 of the block's largest) and left out (the
condensation uses the pseudo-inverse on the range of the block): never a singular solve,
never a NaN, and `idle` counts them per member.  A *mechanism* (a body that no spring
holds) shows at the assembly: those items come out NaN, with the offending coordinate
named by :func:`describe_mechanism`.

Shapes: every array may carry leading batch axes ``...`` (designs × poses); they broadcast.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .assembly import Assembly, condense
from .inertia import rigid_body_inertia
from .kernels import kernels_enabled
from .screws import joint_screws

__all__ = ["MemberEnd", "FlexibleMember", "RigidBody", "GroundedSpring", "Structure", "articulate", "articulated",
           "frequencies_from_eigenvalues", "unheld", "UNHELD_REASON",
           "describe_mechanism", "GROUND", "IDLE_TOL", "beam_axes"]

GROUND = "ground"
#: eigenvalues of a member's β block below this fraction of its largest are idle freedoms
IDLE_TOL = 1e-10
#: items per chunk of the compiled assembly (its Hessians, 6 kB each for the Delta, stay in the L2 cache)
_CHUNK = 256
#: the stiffness that sends a freedom locked in some items of a batch to an infinite frequency
LOCKED_STIFFNESS = 1e200


@dataclass
class MemberEnd:
    """A member's end: on `body` (or GROUND) at `point` (..., 3), through a joint of `kind`
    (rigid, R, P, H, C, U, S, F) with axes as :func:`model.screws.joint_screws` takes them."""

    body: str
    point: np.ndarray
    kind: str = "rigid"
    axis: np.ndarray | None = None
    axis2: np.ndarray | None = None
    pitch: float = 0.0

    def screws(self) -> np.ndarray:
        """The joint's freedom screws referred to `point`: (..., 6, k)."""
        if self.kind == "rigid":
            return np.zeros(np.shape(self.point)[:-1] + (6, 0))
        if self.kind == "S" and self.axis is None:  # a ball: any orthonormal frame
            shape = np.shape(self.point)[:-1]
            return np.broadcast_to(np.vstack([np.eye(3), np.zeros((3, 3))]), shape + (6, 3))
        return joint_screws(self.kind, self.axis, self.axis2, self.pitch)


@dataclass
class FlexibleMember:
    """A flexible member: `k` (..., 12, 12) in F0, each end's SAD referred to its point;
    `mass` (...,) kg (for lumping)."""

    name: str
    k: np.ndarray | None
    end_i: MemberEnd
    end_j: MemberEnd
    mass: np.ndarray | float = 0.0
    #: an Euler–Bernoulli member given by its geometry instead (k None until asked for, see
    #: :meth:`stiffness`): (a, b, n hint (..., 3), ea, gj, ei_p, ei_n (...)), the 12×12 built
    #: in the compiled assembly (:func:`model.kernels.condensation.add_beam`)
    beam: tuple | None = None

    def stiffness(self) -> np.ndarray:
        """k (..., 12, 12); a `beam` member's built (and kept) on first use."""
        if self.k is None:
            from .springs import beam_stiffness

            a, b, hint, ea, gj, ei_p, ei_n = self.beam
            length, x, z = beam_axes(a, b, hint)
            self.k = beam_stiffness(length, ea, gj, ei_p, ei_n, x, z)
        return self.k


def beam_axes(a, b, n_hint) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A member a → b (..., 3): its length (...) and unit axes x along it, z its section's n axis
    along n_hint made ⟂ to x (a fixed direction ⟂ x where n_hint ∥ x) (..., 3)."""
    d = np.asarray(b, dtype=float) - np.asarray(a, dtype=float)
    length = np.linalg.norm(d, axis=-1)
    x = d / length[..., None]
    z = n_hint - np.sum(n_hint * x, -1, keepdims=True) * x
    zn = np.linalg.norm(z, axis=-1, keepdims=True)
    alt = np.cross(x, np.array([0.3, -0.4, 0.866]))
    z = np.where(zn > 1e-9, z, alt)
    return length, x, z / np.linalg.norm(z, axis=-1, keepdims=True)


@dataclass
class RigidBody:
    """A rigid body: SAD referred to `ref` (..., 3); mass (kg), centre of mass (..., 3) and
    inertia (..., 3, 3) about it in F0 axes.  `joint`: None for a free body (six
    coordinates), or (parent, kind, axis, axis2) for a body joined to `parent` by a joint
    through `ref` (its freedoms are the coordinates; all locked if `passive` is False)."""

    name: str
    ref: np.ndarray
    mass: np.ndarray | float = 0.0
    com: np.ndarray | None = None
    inertia: np.ndarray | None = None
    joint: tuple | None = None
    passive: np.ndarray | bool | None = None


@dataclass
class GroundedSpring:
    """A 6×6 spring (..., 6, 6) between `body`'s plate at `point` and the ground, or with
    `other` a 12×12 between `body`'s and `other`'s plates at `point` (a drive's compliance)."""

    body: str
    point: np.ndarray
    k: np.ndarray
    other: str | None = None


@dataclass
class Structure:
    """Bodies, members and grounded springs of one robot at its postures (see the module doc)."""

    bodies: list[RigidBody]
    members: list[FlexibleMember]
    springs: list[GroundedSpring] = field(default_factory=list)

    def body(self, name: str) -> RigidBody:
        for b in self.bodies:
            if b.name == name:
                return b
        raise KeyError(name)

    def _bodies(self, asm: Assembly) -> dict:
        """The bodies' coordinate groups in `asm`: {name: model.assembly.Body}, the ground's too."""
        bodies = {GROUND: asm.ground()}
        for b in self.bodies:
            if b.joint is None:
                bodies[b.name] = asm.free_body(b.name, b.ref)
            else:
                parent, *how = b.joint
                s = how[0] if len(how) == 1 else joint_screws(*how)
                bodies[b.name] = asm.jointed_body(b.name, bodies[parent], b.ref, s, b.passive)
        return bodies

    def _inertias(self, asm: Assembly, bodies: dict, lumped: bool) -> None:
        """Every body's inertia into `asm` (and with `lumped` half of each member's mass at each end)."""
        for b in self.bodies:
            if np.any(np.asarray(b.mass) > 0) or (b.inertia is not None and np.any(np.asarray(b.inertia) != 0)):
                com = b.ref if b.com is None else b.com
                inertia = np.zeros(np.shape(com)[:-1] + (3, 3)) if b.inertia is None else b.inertia
                asm.add_inertia(bodies[b.name], rigid_body_inertia(b.mass, com, inertia, b.ref))
        if lumped:
            for m in self.members:
                for end in (m.end_i, m.end_j):
                    if end.body != GROUND and np.any(np.asarray(m.mass) > 0):
                        body = bodies[end.body]
                        z = np.zeros(np.shape(end.point)[:-1] + (3, 3))
                        asm.add_inertia(body, rigid_body_inertia(0.5 * np.asarray(m.mass), end.point, z, body.ref))

    def assembly(self, lumped: bool = False) -> tuple[Assembly, np.ndarray]:
        """The engine assembly with every member articulated; and the idle-freedom count
        per member (..., n_members)."""
        asm = Assembly()
        bodies = self._bodies(asm)
        idle = []
        for m in self.members:
            k_art, n_idle = articulate(m)
            asm.add_spring(k_art, asm.attach(bodies[m.end_i.body], m.end_i.point),
                           asm.attach(bodies[m.end_j.body], m.end_j.point))
            idle.append(n_idle)
        for sp in self.springs:
            if sp.other is None:
                asm.add_spring(sp.k, asm.attach(bodies[sp.body], sp.point))
            else:
                asm.add_spring(sp.k, asm.attach(bodies[sp.body], sp.point), asm.attach(bodies[sp.other], sp.point))
        self._inertias(asm, bodies, lumped)
        shape = np.broadcast_shapes(*(np.shape(i) for i in idle)) if idle else ()
        return asm, np.stack([np.broadcast_to(i, shape) for i in idle], axis=-1) if idle else np.zeros(shape + (0,))

    def compiled_forms(self, mass: bool = False, lumped: bool = False, keep=None):
        """The Hessian (and with `mass` the mass matrix) of :meth:`assembly` by the compiled
        kernels (:mod:`model.kernels.condensation`), each member articulated in the kernel:
        (asm, h (..., n, n), m (..., n, n) or None, idle (..., n_members)); with `keep` (indices, or a body's name)
        h condensed to them instead (3.26, NaN where K_cc is singular), chunk by chunk of items
        while each chunk's Hessians are in cache (the full (..., n, n) never built).  Each end plate's
        map is its body's map at the body's reference point (built once per body) and the
        transfer to the plate point, applied in the kernel (3.17)."""
        from .kernels.condensation import add_member, flat, lock_freedoms, plate_map, schur_spd

        asm = Assembly()
        bodies = self._bodies(asm)
        from .kernels.condensation import add_beam

        springs = []  # (k or a beam's geometry, s_i, s_j, (body, point) of end i, of end j | None)
        for mb in self.members:
            k = (tuple(np.asarray(v, dtype=float) for v in mb.beam) if mb.k is None
                 else np.asarray(mb.k, dtype=float))
            springs.append((k, mb.end_i.screws(), mb.end_j.screws(),
                            (mb.end_i.body, mb.end_i.point), (mb.end_j.body, mb.end_j.point)))
        for sp in self.springs:
            springs.append((np.asarray(sp.k, dtype=float), None, None, (sp.body, sp.point),
                            None if sp.other is None else (sp.other, sp.point)))
        if mass:
            self._inertias(asm, bodies, lumped)
        shapes = []
        for k, s_i, s_j, e_i, e_j in springs:
            if isinstance(k, tuple):
                shapes += [v.shape[:-1] for v in k[:3]] + [v.shape for v in k[3:]]
            else:
                shapes.append(k.shape[:-2])
            shapes += [x.shape[:-2] for x in (s_i, s_j) if x is not None]
            shapes += [np.shape(e[1])[:-1] for e in (e_i, e_j) if e is not None]
        shapes += [np.shape(bodies[b].ref)[:-1] for b in bodies]
        for bd in bodies.values():
            shapes += [t.shape[:-2] for t in bd.terms.values() if t is not None]
        shapes += [np.shape(p)[:-1] for p in asm._locks.values()]
        for m6, e, _, _ in asm._inertias:
            shapes += [m6.shape[:-2]] + [t.shape[:-2] for t in e.terms.values() if t is not None]
        shape = np.broadcast_shapes(*shapes)
        nb = int(np.prod(shape, dtype=int))
        off, sizes, n = asm.offsets(), asm.sizes, asm.size
        none = np.zeros((1, 6, 0))
        no_idx = np.zeros(0, dtype=np.int64)
        eye = np.zeros((1, 0, 0))  # the identity map (a free body's own coordinates)
        origin = np.zeros((1, 3))
        maps = {}

        def body_map(name):
            """A body's map at its reference point: (M (B, 6, c) or the identity, indices (c,))."""
            if name not in maps:
                terms = bodies[name].terms
                if len(terms) == 1 and next(iter(terms.values())) is None:
                    g = next(iter(terms))
                    maps[name] = (eye, np.arange(off[g], off[g] + sizes[g], dtype=np.int64))
                elif not terms:
                    maps[name] = (none, no_idx)
                else:
                    maps[name] = plate_map(terms, off, sizes, shape)
            return maps[name]

        def end_args(e):
            if e is None:
                return none, origin, no_idx
            name, point = e
            m_e, idx = body_map(name)
            if not idx.size:
                return none, origin, no_idx
            r = np.asarray(point, dtype=float) - np.asarray(bodies[name].ref, dtype=float)
            return m_e, flat(r, shape, (3,)), idx

        def pad(k):  # one plate: the 12×12 with an empty second end
            if k.shape[-1] == 12:
                return k
            return np.concatenate([np.concatenate([k, np.zeros(k.shape)], -1), np.zeros(k.shape[:-1] + (12,))], -2)

        def member_args(k, s_i, s_j, e_i, e_j):
            s_i = none if s_i is None else flat(s_i, shape, s_i.shape[-2:])
            s_j = none if s_j is None else flat(s_j, shape, s_j.shape[-2:])
            if isinstance(k, tuple):  # a beam's geometry: its 12×12 built in the kernel
                geo = [flat(v, shape, (3,)) for v in k[:3]] + [flat(v, shape, ()) for v in k[3:]]
                return (*geo, s_i, s_j, *end_args(e_i), *end_args(e_j))
            return (flat(pad(k), shape, (12, 12)), s_i, s_j, *end_args(e_i), *end_args(e_j))

        stiff = [member_args(*sp) for sp in springs]
        inert = []
        if mass:
            for m6, e, _, _ in asm._inertias:
                t, idx = plate_map(e.terms, off, sizes, shape)
                inert.append((flat(pad(m6), shape, (12, 12)), none, none, t, flat(origin, shape, (3,)), idx,
                              none, origin, no_idx))
        lock_d = np.array([i for g in asm._locks for i in range(off[g], off[g] + sizes[g])], dtype=np.int64)
        lock_keep = (np.concatenate([flat(p.astype(float), shape, (sizes[g],)) for g, p in asm._locks.items()], -1)
                     if lock_d.size else np.zeros((nb, 0)))
        n_mem = len(self.members)
        idle = np.zeros((n_mem, nb), dtype=np.int64)
        scratch = np.zeros(nb, dtype=np.int64)
        if keep is not None:
            keep = np.asarray(asm.indices(keep) if isinstance(keep, str) else keep, dtype=np.int64)
            cond = np.setdiff1d(np.arange(n), keep).astype(np.int64)
            out = np.empty((nb, keep.size, keep.size))
            bad = np.empty(nb, dtype=np.bool_)
            h = np.empty((min(nb, _CHUNK), n, n))
        else:
            h = np.empty((nb, n, n))
        m = np.empty((nb, n, n)) if mass else None

        for start in range(0, nb, _CHUNK):  # a chunk of items through every spring: its Hessians stay in cache
            sl = slice(start, min(start + _CHUNK, nb))
            hc = h[: sl.stop - sl.start] if keep is not None else h[sl]
            hc[...] = 0.0
            for i, args in enumerate(stiff):  # the kernels read the chunk's items from start on
                (add_beam if len(args) == 15 else add_member)(hc, start, *args, IDLE_TOL,
                                                              idle[i] if i < n_mem else scratch)
            if lock_d.size:  # as Assembly.apply_locks
                lock_freedoms(hc, lock_d, lock_keep[sl])
            if keep is not None:
                if cond.size:
                    schur_spd(hc, keep, cond, out[sl], bad[sl])
                else:
                    out[sl] = hc[:, keep[:, None], keep[None, :]]
            if mass:
                mc = m[sl]
                mc[...] = 0.0
                for args in inert:
                    add_member(mc, start, *args, IDLE_TOL, scratch)
        idle = np.ascontiguousarray(idle.T).reshape(shape + (n_mem,))
        m = None if m is None else m.reshape(shape + (n, n))
        if keep is not None:
            return asm, out.reshape(shape + (keep.size, keep.size)), m, idle
        return asm, h.reshape(shape + (n, n)), m, idle

    def cartesian_stiffness(self, tcp_body: str, forms=None) -> tuple[np.ndarray, np.ndarray]:
        """The 6×6 at `tcp_body`'s reference point, every other coordinate condensed (3.40):
        (K (..., 6, 6), NaN where the structure is a mechanism; idle counts).  By the compiled
        kernels unless ``SMG_KERNELS=numpy`` (the reference: :meth:`assembly`); `forms`: this
        structure's :meth:`compiled_forms` already computed, condensed instead (the same
        elimination item by item: the same K)."""
        if kernels_enabled():
            if forms is not None:
                from .kernels.condensation import condense_compiled

                asm, h, _, idle = forms
                return condense_compiled(h, asm.indices(tcp_body)), idle
            _, k, _, idle = self.compiled_forms(keep=tcp_body)
            return k, idle
        asm, idle = self.assembly()
        return asm.condensed(tcp_body), idle

    def stiffness_and_mass(self, lumped: bool = False) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """K condensed to the coordinates that carry inertia and M in them (4.12), with the
        coordinate groups' names: (..., n, n) twice.  A group is kept when it carries inertia
        (its block of M is not zero in some item: a body with mass moves with it) and is not
        locked in every item; the others (massless bodies, a point mass on a shaft's axis)
        are condensed statically.  A freedom locked in only some items of a batch (an actuator
        held in one design, compliant in another) gets an infinite frequency there: its
        eigenvalue comes out above 1e190, which `frequencies_from_eigenvalues` turns into +inf."""
        if kernels_enabled():
            asm, h, m, _ = self.compiled_forms(mass=True, lumped=lumped)
        else:
            asm, _ = self.assembly(lumped)
            m = asm.mass_matrix()
            h = asm.hessian()
        diag = np.abs(np.diagonal(m, axis1=-2, axis2=-1)).reshape(-1, asm.size)
        top = max(float(diag.max(initial=0.0)), 1e-300)
        off = asm.offsets()
        locked_everywhere = {g for g, passive in asm._locks.items() if not np.any(passive)}
        keep_names = [name for g, name in enumerate(asm.names) if g not in locked_everywhere
                      and diag[:, off[g]:off[g] + asm.sizes[g]].max(initial=0.0) > 1e-12 * top]
        keep = asm.indices(*keep_names)
        m = np.array(m)
        for g, passive in asm._locks.items():  # freedoms locked in some items: out of the dynamics
            if g in locked_everywhere:
                continue
            idx = np.arange(off[g], off[g] + asm.sizes[g])
            locked = ~np.broadcast_to(passive, h.shape[:-2] + passive.shape[-1:])
            for c, i in enumerate(idx):
                lk = locked[..., c]
                m[..., i, :] = np.where(lk[..., None], 0.0, m[..., i, :])
                m[..., :, i] = np.where(lk[..., None], 0.0, m[..., :, i])
                m[..., i, i] = np.where(lk, 1.0, m[..., i, i])
                h = np.array(h)
                h[..., i, i] = np.where(lk, LOCKED_STIFFNESS, h[..., i, i])
        if kernels_enabled():
            from .kernels.condensation import condense_compiled

            k = condense_compiled(h, keep)
        else:
            k = condense(h, keep)
        return k, m[..., keep[:, None], keep[None, :]], keep_names


#: a 6×6 whose scaled least eigenvalue is below this leaves the platform a mechanism
UNHELD_TOL = 1e-9
UNHELD_REASON = "the platform is not held in all its freedoms (a mechanism: the 6×6 is singular)"


def unheld(k) -> np.ndarray:
    """Whether a 6×6 (…, 6, 6) leaves its body free in some direction (a mechanism in the kept
    coordinates themselves): the least eigenvalue of ``D^-½ K D^-½`` (D = diag K, so that
    rotations and translations compare) below UNHELD_TOL; NaN items are False (reported apart).
    By the compiled Cholesky test (:func:`model.kernels.condensation.least_eigenvalue_below`)
    unless ``SMG_KERNELS=numpy`` (the reference: the eigenvalues)."""
    k = np.asarray(k, dtype=float)
    if kernels_enabled() and k.ndim >= 2:
        from .kernels.condensation import least_eigenvalue_below

        flat_k = np.ascontiguousarray(k.reshape((-1,) + k.shape[-2:]))
        out = np.empty(flat_k.shape[0], dtype=np.bool_)
        least_eigenvalue_below(flat_k, UNHELD_TOL, out)
        return out.reshape(k.shape[:-2])
    finite = np.all(np.isfinite(k), axis=(-1, -2))
    d = np.sqrt(np.abs(np.diagonal(np.where(finite[..., None, None], k, np.eye(6)), axis1=-2, axis2=-1)))
    d = np.where(d > 0, d, 1.0)
    scaled = np.where(finite[..., None, None], k, np.eye(6)) / (d[..., :, None] * d[..., None, :])
    return finite & (np.linalg.eigvalsh(scaled)[..., 0] < UNHELD_TOL)


def frequencies_from_eigenvalues(lam) -> np.ndarray:
    """Natural frequencies (Hz) from eigenvalues ω² of ``K v = ω² M v``; a locked freedom's
    (above 1e190, see `Structure.stiffness_and_mass`) is +inf."""
    lam = np.asarray(lam, dtype=float)
    with np.errstate(invalid="ignore"):
        f = np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi)
    return np.where(lam > 1e190, np.inf, f)


def articulate(m: FlexibleMember) -> tuple[np.ndarray, np.ndarray]:
    """A member's 12×12 between its end plates fixed to the bodies, its end joints' freedoms
    condensed within it (idle ones left out, see the module doc): (k (..., 12, 12), idle (...))."""
    k = np.asarray(m.stiffness(), dtype=float)
    s_i, s_j = m.end_i.screws(), m.end_j.screws()
    ni, nj = s_i.shape[-1], s_j.shape[-1]
    shape = np.broadcast_shapes(k.shape[:-2], s_i.shape[:-2], s_j.shape[:-2])
    if ni + nj == 0:
        return np.broadcast_to(k, shape + (12, 12)), np.zeros(shape, dtype=int)
    # u_plate = [u_i; u_j] + S β with S = diag(S_i, S_j) (3.17)
    s = np.zeros(shape + (12, ni + nj))
    s[..., :6, :ni] = s_i
    s[..., 6:, ni:] = s_j
    kb = k @ s  # (..., 12, nb)
    b = np.swapaxes(s, -1, -2) @ kb  # the β block
    lam, v = np.linalg.eigh(0.5 * (b + np.swapaxes(b, -1, -2)))
    top = np.max(np.abs(lam), axis=-1, keepdims=True)
    live = lam > IDLE_TOL * np.where(top > 0, top, 1.0)
    inv = np.where(live, 1.0 / np.where(live, lam, 1.0), 0.0)
    b_pinv = (v * inv[..., None, :]) @ np.swapaxes(v, -1, -2)
    out = k - kb @ b_pinv @ np.swapaxes(kb, -1, -2)
    out = 0.5 * (out + np.swapaxes(out, -1, -2))
    return out, np.sum(~live, axis=-1)


def articulated(m: FlexibleMember, shape: tuple) -> tuple[np.ndarray, np.ndarray]:
    """:func:`articulate` over the items of `shape`, flattened: (k (B, 12, 12), idle (B,)),
    B = prod(shape).  By the compiled kernels (:func:`model.kernels.condensation.articulated_beam`
    for a member given by its geometry, else :func:`~model.kernels.condensation.articulated`) unless
    ``SMG_KERNELS=numpy`` (the reference: :func:`articulate`)."""
    nb = int(np.prod(shape, dtype=int))
    if not kernels_enabled():
        k, idle = articulate(m)
        return (np.broadcast_to(k, shape + (12, 12)).reshape(nb, 12, 12),
                np.broadcast_to(idle, shape).reshape(nb))
    from .kernels.condensation import articulated as articulated_k
    from .kernels.condensation import articulated_beam, flat

    s_i, s_j = m.end_i.screws(), m.end_j.screws()
    s_i, s_j = flat(s_i, shape, s_i.shape[-2:]), flat(s_j, shape, s_j.shape[-2:])
    out = np.empty((nb, 12, 12))
    idle = np.empty(nb, dtype=np.int64)
    if m.k is None:
        geo = [flat(v, shape, (3,)) for v in m.beam[:3]] + [flat(v, shape, ()) for v in m.beam[3:]]
        articulated_beam(*geo, s_i, s_j, IDLE_TOL, out, idle)
    else:
        articulated_k(flat(m.k, shape, (12, 12)), s_i, s_j, IDLE_TOL, out, idle)
    return out, idle


def describe_mechanism(h: np.ndarray, keep: np.ndarray, names: list[str], sizes: list[int]) -> str:
    """For one singular item: which condensed coordinate no spring holds, e.g.
    "elbow2 freedom 4 (δx)" (h (n, n) the Hessian, keep the kept indices)."""
    n = h.shape[-1]
    cond = np.setdiff1d(np.arange(n), keep)
    kcc = h[np.ix_(cond, cond)]
    lam, v = np.linalg.eigh(kcc)
    mode = v[:, 0]
    i = int(cond[np.argmax(np.abs(mode))])
    off = np.cumsum([0] + sizes[:-1])
    g = int(np.searchsorted(off, i, side="right") - 1)
    local = i - int(off[g])
    label = ("θx", "θy", "θz", "δx", "δy", "δz")[local] if sizes[g] == 6 else f"freedom {local + 1}"
    return f"{names[g]} {label} is not held by any spring (a mechanism)"
