"""The generalized-spring condensation engine (MODEL.md §2, thesis (3.15)–(3.26)).

An :class:`Assembly` holds rigid bodies, generalized springs attached to the bodies
through joints, and the ground.  Its coordinates are grouped: the 6 SAD components of
each free body (referred to the body's reference point) and the elastic joint
coordinates β (one per passive joint freedom, 3.16–3.17).  The potential energy is
``V = ½ Σ_springs uᵀ K_s u`` with each end plate's SAD a linear map of the coordinates,

    u_plate = W(ref → plate point) u_body + Σ_k β_k s_k                      (3.17)

so the Hessian is ``Σ Tᵀ K_s T`` (3.21–3.24).  Coordinates that carry no external load
are condensed by a Schur complement (3.25–3.26).  The Π-joint (3.32), the robot's 6×6
(3.40) and its elastodynamic stiffness (4.12) are all built with this class.

Every array may carry leading batch axes ``...`` (designs × poses); they broadcast.
A *locked* freedom (an actuated joint with its motor held) has no β: in a batch where
some items lock a freedom that others leave passive, the locked items get a β that is
decoupled from everything (zero screw, unit diagonal), which condensation removes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .screws import transfer

__all__ = ["Assembly", "Body", "End", "condense"]


@dataclass
class Body:
    """A rigid body whose SAD at `ref` is ``Σ_g terms[g] x_g`` (x_g: coordinate group g).

    ref: (..., 3).  terms maps a group index to its (..., 6, size) matrix, or to None
    for the identity (a free body's own six coordinates).  The ground has no terms.
    """

    name: str
    ref: np.ndarray
    terms: dict[int, np.ndarray | None] = field(default_factory=dict)

    def map_at(self, point=None) -> dict[int, np.ndarray]:
        """The body's SAD referred to `point` (default: `ref`) as {group: (..., 6, size)}."""
        if point is None:
            return {g: (np.eye(6) if m is None else m) for g, m in self.terms.items()}
        w = transfer(self.ref, point)
        return {g: (w if m is None else w @ m) for g, m in self.terms.items()}


@dataclass
class End:
    """A spring's end plate: its SAD as {group: (..., 6, size)} over the coordinates."""

    terms: dict[int, np.ndarray]


class Assembly:
    """Rigid bodies, joints and generalized springs; Hessian and condensation."""

    def __init__(self) -> None:
        self.names: list[str] = []
        self.sizes: list[int] = []
        self._locks: dict[int, np.ndarray] = {}
        self._springs: list[tuple[np.ndarray, End, End, bool]] = []
        self._inertias: list[tuple[np.ndarray, End, None, bool]] = []
        self.bodies: dict[str, Body] = {}

    # -- coordinates -------------------------------------------------------------
    def _group(self, name: str, size: int) -> int:
        if name in self.names:
            raise ValueError(f"coordinate group {name!r} defined twice")
        self.names.append(name)
        self.sizes.append(size)
        return len(self.names) - 1

    @property
    def size(self) -> int:
        """Total number of coordinates."""
        return int(sum(self.sizes))

    def offsets(self) -> list[int]:
        return list(np.cumsum([0] + self.sizes[:-1]))

    def indices(self, *groups: str | Body) -> np.ndarray:
        """Coordinate indices of the named groups (a Body stands for its own group)."""
        off = self.offsets()
        out = []
        for g in groups:
            name = g.name if isinstance(g, Body) else g
            i = self.names.index(name)
            out.extend(range(off[i], off[i] + self.sizes[i]))
        return np.array(out, dtype=int)

    def _joint_group(self, name: str, screws, passive) -> tuple[int, np.ndarray]:
        """A group of β (or γ) for a joint's freedoms; locked ones decoupled (see module doc)."""
        screws = np.asarray(screws, dtype=float)
        k = screws.shape[-1]
        g = self._group(name, k)
        if passive is not None:
            passive = np.asarray(passive, dtype=bool)
            if not passive.all():
                self._locks[g] = passive
        return g, screws

    # -- bodies ------------------------------------------------------------------
    def ground(self, name: str = "ground") -> Body:
        """The fixed frame: zero SAD."""
        return Body(name, np.zeros(3), {})

    def free_body(self, name: str, ref) -> Body:
        """A rigid body with its own six SAD coordinates referred to `ref` (..., 3)."""
        g = self._group(name, 6)
        self.bodies[name] = Body(name, np.asarray(ref, dtype=float), {g: None})
        return self.bodies[name]

    def jointed_body(self, name: str, parent: Body, ref, screws, passive=None) -> Body:
        """A rigid body joined to `parent` by a joint (rigid links, e.g. the WB–MP revolute).

        ``u_body(ref) = W u_parent + Σ_k γ_k s_k`` (3.34): screws (..., 6, k) are the
        joint's unit screws referred to `ref`; each passive freedom adds a coordinate
        group ``name + ".joint"`` of size k; passive (..., k) bool, default all passive.
        """
        ref = np.asarray(ref, dtype=float)
        terms = dict(parent.map_at(ref))
        g, s = self._joint_group(name + ".joint", screws, passive)
        terms[g] = s
        self.bodies[name] = Body(name, ref, terms)
        return self.bodies[name]

    # -- springs -----------------------------------------------------------------
    def attach(self, body: Body, point=None, screws=None, passive=None, name: str | None = None) -> End:
        """A spring end plate on `body` at `point` (default: the body's reference point).

        Without screws the plate is rigidly fixed to the body (or all freedoms locked).
        With screws (..., 6, k) referred to `point`, the joint's passive freedoms add
        the elastic coordinates β of (3.17) as group `name`.
        """
        terms = dict(body.map_at(point))
        if screws is not None and np.asarray(screws).shape[-1] > 0:
            if name is None:
                name = f"beta{len(self.names)}"
            g, s = self._joint_group(name, screws, passive)
            terms[g] = s
        return End(terms)

    def add_spring(self, k, end_i: End, end_j: End | None = None, stacked: bool = False) -> None:
        """Add a generalized spring (..., 12, 12) between two end plates (3.11).

        With stacked=True the last batch axis of `k` (and of the ends' matrices) is a
        set of springs between the same coordinates, summed (the members of a Π-joint).
        A 6×6 `k` is a spring with one end grounded; only `end_i` is then used.
        """
        k = np.asarray(k, dtype=float)
        if k.shape[-2:] not in ((12, 12), (6, 6)):
            raise ValueError(f"a generalized spring is 12×12 (or 6×6 grounded), got {k.shape[-2:]}")
        if k.shape[-1] == 12 and end_j is None:
            raise ValueError("a 12×12 spring needs two end plates")
        self._springs.append((k, end_i, end_j, stacked))

    # -- Hessian and condensation ----------------------------------------------------
    def add_inertia(self, body: Body, m6, point=None) -> None:
        """Add a rigid body's 6×6 inertia (..., 6, 6), referred to `point` (default its
        reference), to the kinetic energy ``T = ½ Σ u̇ᵀ M u̇`` (the mass matrix's terms)."""
        self._inertias.append((np.asarray(m6, dtype=float), self.attach(body, point), None, False))

    def hessian(self) -> np.ndarray:
        """The stiffness in all coordinates: ``Σ Tᵀ K_s T`` (3.21–3.24), (..., n, n)."""
        return self._quadratic(self._springs, locks=True)

    def mass_matrix(self) -> np.ndarray:
        """The Hessian of the kinetic energy in all coordinates, ``Σ Tᵀ M_b T`` (4.49–4.52),
        linearised at the posture: (..., n, n).  Coordinates that carry no inertia (β) are 0."""
        return self._quadratic(self._inertias, locks=False)

    def _quadratic(self, terms, locks: bool) -> np.ndarray:
        """Σ Tᵀ Q T over (Q, end_i, end_j, stacked) terms: the one assembly of both forms."""
        off = self.offsets()
        n = self.size
        blocks: list[tuple[list, np.ndarray]] = []
        for k, end_i, end_j, stacked in terms:
            ends = [end_i, end_j] if k.shape[-1] == 12 else [end_i]
            # a grounded end (no coordinates) contributes nothing: keep the other's block
            live = [e for e, end in enumerate(ends) if end.terms]
            if not live:
                continue
            if len(live) < len(ends):
                e = live[0]
                k = k[..., 6 * e : 6 * e + 6, 6 * e : 6 * e + 6]
                ends = [ends[e]]
            groups = sorted(set().union(*(end.terms for end in ends)))
            runs = _runs([(off[g], self.sizes[g]) for g in groups])
            if len(ends) == 2 and all(len(e.terms) == 1 for e in ends) and len(groups) == 2:
                # T is block diagonal (each plate on one body): four 6-column products
                local = _block_diagonal_congruence(k, ends, groups, stacked)
                blocks.append((runs, local))
                continue
            rows = []
            for end in ends:
                parts = []
                for g in groups:
                    m = end.terms.get(g)
                    if m is None:
                        m = np.zeros((6, self.sizes[g]))
                    parts.append(m)
                shape = np.broadcast_shapes(*(p.shape[:-2] for p in parts))
                rows.append(np.concatenate([np.broadcast_to(p, shape + p.shape[-2:]) for p in parts], axis=-1))
            shape = np.broadcast_shapes(*(r.shape[:-2] for r in rows))
            t = np.concatenate([np.broadcast_to(r, shape + r.shape[-2:]) for r in rows], axis=-2)
            if t.ndim == 2:  # the same T for every item: two large products
                r, c = t.shape
                kt = (k.reshape(-1, r) @ t).reshape(k.shape[:-1] + (c,))
                local = (np.swapaxes(kt, -1, -2).reshape(-1, r) @ t).reshape(kt.shape[:-2] + (c, c))
            else:
                local = np.ascontiguousarray(np.swapaxes(t, -1, -2)) @ (k @ t)
            if stacked:
                local = local.sum(axis=-3)
            blocks.append((runs, local))
        lock_items = self._locks.items() if locks else ()
        shape = np.broadcast_shapes(*(b.shape[:-2] for _, b in blocks), *(m.shape[:-1] for _, m in lock_items))
        whole = [i for i, (runs, _) in enumerate(blocks) if len(runs) == 1 and runs[0][0] == slice(0, n)]
        if whole:  # a spring that covers every coordinate in order: start from it, no scatter
            h = np.array(np.broadcast_to(blocks[whole[0]][1], shape + (n, n)))
            blocks = blocks[: whole[0]] + blocks[whole[0] + 1 :]
        else:
            h = np.zeros(shape + (n, n))
        for runs, local in blocks:  # slice-wise scatter: contiguous runs of coordinates
            for g1, l1 in runs:
                for g2, l2 in runs:
                    h[..., g1, g2] += local[..., l1, l2]
        return self.apply_locks(h) if locks else h

    def apply_locks(self, h: np.ndarray) -> np.ndarray:
        """Locked freedoms decoupled with a unit diagonal, in place: h (..., n, n) (see the module doc)."""
        off = self.offsets()
        for g, passive in self._locks.items():
            i = slice(off[g], off[g] + self.sizes[g])
            keep = passive.astype(float)
            h[..., i, :] *= keep[..., :, None]
            h[..., :, i] *= keep[..., None, :]
            d = np.arange(off[g], off[g] + self.sizes[g])
            h[..., d, d] += 1.0 - keep
        return h

    def spring_map(self, index: int) -> np.ndarray:
        """The dense map T (..., 6 per live end, n) from all coordinates to spring
        `index`'s end-plate SADs (in the order springs were added): ``u_s = T x``."""
        k, end_i, end_j, _ = self._springs[index]
        off = self.offsets()
        ends = [end_i, end_j] if k.shape[-1] == 12 else [end_i]
        rows = []
        for end in ends:
            parts = {g: (np.eye(6) if m is None else m) for g, m in end.terms.items()}
            shape = np.broadcast_shapes(*(p.shape[:-2] for p in parts.values())) if parts else ()
            t = np.zeros(shape + (6, self.size))
            for g, m in parts.items():
                t[..., :, off[g] : off[g] + self.sizes[g]] = m
            rows.append(t)
        shape = np.broadcast_shapes(*(r.shape[:-2] for r in rows))
        return np.concatenate([np.broadcast_to(r, shape + r.shape[-2:]) for r in rows], axis=-2)

    def condensation_modes(self, *keep: str | Body) -> np.ndarray:
        """X (..., n, k): every coordinate's static response to unit motions of the kept ones
        (the others carrying no load): ``X = [1; −K_cc⁻¹ K_ck]`` in full order.  The
        condensed stiffness is ``Xᵀ K X``, and its derivative for a change δK of the
        Hessian is ``Xᵀ δK X`` (the Schur complement's first variation)."""
        h = self.hessian()
        keep_idx = self.indices(*keep)
        cond = np.setdiff1d(np.arange(self.size), keep_idx)
        x = np.zeros(h.shape[:-2] + (self.size, keep_idx.size))
        x[..., keep_idx, np.arange(keep_idx.size)] = 1.0
        if cond.size:
            kcc = h[..., cond[:, None], cond[None, :]]
            kck = h[..., cond[:, None], keep_idx[None, :]]
            x[..., cond, :] = -np.linalg.solve(kcc, kck)
        return x

    def condensed(self, *keep: str | Body) -> np.ndarray:
        """The stiffness in the `keep` coordinates, every other one condensed (3.26)."""
        return condense(self.hessian(), self.indices(*keep))


def _block_diagonal_congruence(k, ends, groups, stacked: bool) -> np.ndarray:
    """``Tᵀ K T`` for T = diag(M_i, M_j) (each end on its own group), ordered as `groups`;
    with `stacked`, summed over the springs' axis block by block."""
    order = [0, 1] if next(iter(ends[0].terms)) == groups[0] else [1, 0]
    m = [next(iter(ends[e].terms.values())) for e in order]
    kb = [[np.ascontiguousarray(k[..., 6 * a : 6 * a + 6, 6 * b : 6 * b + 6]) for b in order] for a in order]
    sizes = [6 if mm is None else mm.shape[-1] for mm in m]
    prods = [[None, None], [None, None]]
    for a in range(2):
        for b in range(a, 2):
            x = kb[a][b] if m[b] is None else kb[a][b] @ m[b]
            x = x if m[a] is None else np.swapaxes(m[a], -1, -2) @ x
            prods[a][b] = x.sum(axis=-3) if stacked else x
    shape = np.broadcast_shapes(prods[0][0].shape[:-2], prods[0][1].shape[:-2], prods[1][1].shape[:-2])
    out = np.empty(shape + (sizes[0] + sizes[1],) * 2)
    s0 = sizes[0]
    out[..., :s0, :s0] = prods[0][0]
    out[..., :s0, s0:] = prods[0][1]
    out[..., s0:, :s0] = np.swapaxes(prods[0][1], -1, -2)
    out[..., s0:, s0:] = prods[1][1]
    return out


def _runs(spans: list[tuple[int, int]]) -> list[tuple[slice, slice]]:
    """Merge sorted (offset, size) spans into contiguous runs: [(global slice, local slice)]."""
    runs: list[list[int]] = []
    local = 0
    for start, size in spans:
        if runs and runs[-1][0] + runs[-1][2] == start:
            runs[-1][2] += size
        else:
            runs.append([start, local, size])
        local += size
    return [(slice(g, g + n), slice(lo, lo + n)) for g, lo, n in runs]


#: Batched systems with at most this many condensed coordinates are solved by elimination
#: vectorized over the batch (LAPACK's per-matrix call costs ~1.5 µs); the choice depends
#: on the shape only, never on the batch size, so a result never depends on its batch.
_VECTOR_SOLVE_MAX_N = 24


def _solve_spd(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solve ``a x = b`` for symmetric positive definite a (..., n, n), b (..., n, k).

    Gaussian elimination without pivoting (stable for SPD), a Python loop over the n
    columns with every step vectorized over the batch.  Returns x and a mask of the
    items whose pivots were not positive (singular or indefinite: x is meaningless there).
    """
    a = np.array(a, dtype=float)
    b = np.array(b, dtype=float)
    n = a.shape[-1]
    scale = np.max(np.abs(np.diagonal(a, axis1=-2, axis2=-1)), axis=-1)
    bad = ~(scale > 0)
    pivots = []
    for k in range(n):
        piv = a[..., k, k]
        bad |= ~(piv > 1e-13 * scale)
        piv = np.where(bad, 1.0, piv)
        pivots.append(piv)
        if k + 1 < n:
            f = a[..., k + 1 :, k] / piv[..., None]
            a[..., k + 1 :, k + 1 :] -= f[..., :, None] * a[..., None, k, k + 1 :]
            b[..., k + 1 :, :] -= f[..., :, None] * b[..., None, k, :]
    x = np.empty_like(b)
    for k in range(n - 1, -1, -1):
        acc = b[..., k, :]
        if k + 1 < n:
            acc = acc - np.einsum("...j,...jk->...k", a[..., k, k + 1 :], x[..., k + 1 :, :])
        x[..., k, :] = acc / pivots[k][..., None]
    return x, bad


def condense(h: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """Schur complement ``K_kk − K_kc K_cc⁻¹ K_ck`` of a batched stiffness (3.26).

    h: (..., n, n); keep: indices of the kept coordinates.  Batch items whose condensed
    block K_cc is singular (a mechanism no spring restrains) come out as NaN, to be
    reported by the caller (the evaluator marks them "singular stiffness").
    """
    n = h.shape[-1]
    keep = np.asarray(keep, dtype=int)
    cond = np.setdiff1d(np.arange(n), keep)
    kkk = h[..., keep[:, None], keep[None, :]]
    if cond.size == 0:
        return kkk
    kcc = h[..., cond[:, None], cond[None, :]]
    kck = h[..., cond[:, None], keep[None, :]]
    if kcc.ndim > 2 and cond.size <= _VECTOR_SOLVE_MAX_N:
        x, bad = _solve_spd(kcc, kck)
        bad = bad if bad.any() else None
    else:
        try:
            x = np.linalg.solve(kcc, kck)
            bad = None
        except np.linalg.LinAlgError:
            # Some items are singular: solve item by item (the error case only), so that whether an
            # item is singular never depends on what else is in its batch.
            shape = np.broadcast_shapes(kcc.shape[:-2], kck.shape[:-2])
            a = np.broadcast_to(kcc, shape + kcc.shape[-2:]).reshape((-1,) + kcc.shape[-2:])
            b = np.broadcast_to(kck, shape + kck.shape[-2:]).reshape((-1,) + kck.shape[-2:])
            x = np.zeros(b.shape)
            bad = np.zeros(len(a), dtype=bool)
            for i in range(len(a)):
                try:
                    x[i] = np.linalg.solve(a[i], b[i])
                except np.linalg.LinAlgError:
                    bad[i] = True
            x, bad = x.reshape(shape + kck.shape[-2:]), bad.reshape(shape)
    out = kkk - np.swapaxes(kck, -1, -2) @ x
    out = 0.5 * (out + np.swapaxes(out, -1, -2))
    if bad is not None:
        out = np.where(bad[..., None, None], np.nan, out)
    return out
