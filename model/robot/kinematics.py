"""Kinematics of any described robot: forward kinematics by the product of exponentials and
inverse kinematics by batched Newton iteration on each limb's loop closure.

For a platform pose (its motion type's coordinates: x, y, z for 3T; x, y, z, φ for 3T1R;
x, y, z and a rotation vector for 6), every limb's variables q solve
``g_limb(q) = g_platform``.  Newton's method (Gauss–Newton on the pose error at the TCP,
``[θ; δ]``, with the limb's Jacobian of current twists) starts from the home configuration
(q = 0), so the branch is the one Newton reaches from home; a fixed budget of iterations (each
item stops once converged far below the tolerance, so unreachable ones cost no others), batched over
designs × poses; a pose whose loops do not close within the tolerance is unreachable, with
the reason and the residual.  Lengths in m, angles in rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernels import kernels_enabled
from ..screws import cpm
from .compiled import CompiledRobot

__all__ = ["exp_twist", "limb_chain", "platform_target", "inverse_kinematics", "IKResult", "MAX_ITERATIONS",
           "TOLERANCE", "rotation_vector"]

MAX_ITERATIONS = 60
TOLERANCE = 1e-10


def exp_twist(twist, angle) -> tuple[np.ndarray, np.ndarray]:
    """The rigid motion exp(ξ q) of a unit twist ξ = [ω; v] (..., 6) at the origin by q (...):
    rotation (..., 3, 3) and translation (..., 3) (Rodrigues; a translation when ω = 0)."""
    twist = np.asarray(twist, dtype=float)
    q = np.asarray(angle, dtype=float)
    w, v = twist[..., :3], twist[..., 3:]
    k = cpm(w)
    s, c = np.sin(q)[..., None, None], np.cos(q)[..., None, None]
    rot = np.eye(3) + s * k + (1 - c) * (k @ k)
    is_rot = np.sum(w * w, axis=-1) > 0.5
    wxv = np.cross(w, v)
    p_rot = np.einsum("...ij,...j->...i", np.eye(3) - rot, wxv) \
        + w * np.sum(w * v, axis=-1, keepdims=True) * q[..., None]
    p = np.where(is_rot[..., None], p_rot, v * q[..., None])
    return rot, p


def _compose(r1, p1, r2, p2):
    return r1 @ r2, np.einsum("...ij,...j->...i", r1, p2) + p1


def _adjoint(rot, p, twist):
    """The twist ξ (…, 6) at the origin after the rigid motion (rot, p): [R ω; R v + p × R ω]."""
    w = np.einsum("...ij,...j->...i", rot, twist[..., :3])
    v = np.einsum("...ij,...j->...i", rot, twist[..., 3:]) + np.cross(p, w)
    return np.concatenate([w, v], axis=-1)


def _factor_twists(factors) -> np.ndarray:
    """The factors' home twists as one array (nd, nf, 6)."""
    return np.ascontiguousarray(np.stack([f.twist for f in factors], axis=1), dtype=float)


def _segments(twists: np.ndarray, factors) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The limb's factors in segments for :func:`model.kernels.ik.limb_newton_segments`: runs of
    consecutive factors whose home twists (nd, nf, 6) are equal in every design turn as one,
    ``exp(ξ a) exp(ξ b) = exp(ξ (a + b))`` (the angle of a segment ``Σ coef q_var``).  Returns
    (a factor of each segment (ns,), the segments' starts in the terms (ns + 1,), the terms'
    variables and ±1 coefficients (nf,), each segment's mirror (ns,): an earlier rotation whose
    angle is exactly its negative, whose sine and cosine it reuses, or −1)."""
    seg_factor, seg_start = [], []
    for f in range(len(factors)):
        if not (f and np.array_equal(twists[:, f], twists[:, f - 1])):
            seg_factor.append(f)
            seg_start.append(f)
    seg_start.append(len(factors))
    terms = [[(factors[f].var, factors[f].coef) for f in range(a, b)] for a, b in zip(seg_start, seg_start[1:])]
    mirror = []  # an earlier rotation segment whose angle is exactly this one's negative, or −1
    for s, ts in enumerate(terms):
        neg = [(v, -c) for v, c in ts]
        rot = bool(np.all(np.sum(twists[:, seg_factor[s], :3] ** 2, -1) > 0.5))
        mirror.append(next((e for e in range(s) if rot and terms[e] == neg and mirror[e] < 0
                            and np.all(np.sum(twists[:, seg_factor[e], :3] ** 2, -1) > 0.5)), -1))
    return (np.array(seg_factor, dtype=np.int64), np.array(seg_start, dtype=np.int64),
            np.array([f.var for f in factors], dtype=np.int64), np.array([f.coef for f in factors], dtype=float),
            np.array(mirror, dtype=np.int64))


@dataclass
class Chain:
    """A limb at variables q: the motion after each factor (…, nf, 3, 3) and (…, nf, 3), each
    factor's current twist at the origin (…, nf, 6), and the end motion."""

    rot: np.ndarray
    pos: np.ndarray
    twists: np.ndarray
    end_rot: np.ndarray
    end_pos: np.ndarray


def limb_chain(robot: CompiledRobot, limb: int, q: np.ndarray, batch_axes: int, rows=None) -> Chain:
    """Forward kinematics of one limb: q (nd, …, nv) with `batch_axes` axes after the design
    axis; or, with `rows` (m,) the design of each item, q (m, nv) for those items."""
    factors = robot.factors[limb]
    shape = q.shape[:-1]
    if factors and q.shape[-1] and kernels_enabled():
        from ..kernels.ik import limb_motions

        if rows is None:
            rows = np.broadcast_to(np.arange(q.shape[0]).reshape((-1,) + (1,) * batch_axes), shape)
        rows = np.ascontiguousarray(np.broadcast_to(rows, shape).ravel(), dtype=np.int64)
        nf, m = len(factors), rows.size
        rot, pos, tw = np.empty((m, nf, 3, 3)), np.empty((m, nf, 3)), np.empty((m, nf, 6))
        limb_motions(_factor_twists(factors), np.array([f.coef for f in factors], dtype=float),
                     np.array([f.var for f in factors], dtype=np.int64), rows,
                     np.ascontiguousarray(q.reshape(m, -1), dtype=float), rot, pos, tw)
        rot, pos, tw = rot.reshape(shape + (nf, 3, 3)), pos.reshape(shape + (nf, 3)), tw.reshape(shape + (nf, 6))
        return Chain(rot, pos, tw, rot[..., -1, :, :], pos[..., -1, :])
    r = np.broadcast_to(np.eye(3), shape + (3, 3))
    p = np.zeros(shape + (3,))
    rots, poss, twists = [], [], []
    for f in factors:
        tw = f.twist[rows] if rows is not None else f.twist.reshape(f.twist.shape[:1] + (1,) * batch_axes + (6,))
        twists.append(_adjoint(r, p, np.broadcast_to(tw, shape + (6,))))
        er, ep = exp_twist(np.broadcast_to(tw, shape + (6,)), f.coef * q[..., f.var])
        r, p = _compose(r, p, er, ep)
        rots.append(r)
        poss.append(p)
    if not factors:
        return Chain(np.zeros(shape + (0, 3, 3)), np.zeros(shape + (0, 3)), np.zeros(shape + (0, 6)), r, p)
    return Chain(np.stack(rots, -3), np.stack(poss, -2), np.stack(twists, -2), r, p)


def _rz(phi):
    c, s = np.cos(phi), np.sin(phi)
    z, o = np.zeros_like(phi), np.ones_like(phi)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def rodrigues(v):
    """The rotation (…, 3, 3) of rotation vectors v (…, 3) (rad)."""
    theta = np.linalg.norm(v, axis=-1)
    safe = np.where(theta > 0, theta, 1.0)
    e = v / safe[..., None]
    rot, _ = exp_twist(np.concatenate([e, np.zeros_like(e)], -1), theta)
    return np.where((theta > 0)[..., None, None], rot, np.eye(3))


def platform_target(motion: str, pose, tcp, home=None) -> tuple[np.ndarray, np.ndarray]:
    """The platform's rigid motion from home for poses (…, k) of its motion type (absolute
    angles); tcp (…, 3) at home, home (…, 3, 3) its orientation at home (default: F0's): the TCP
    goes to the pose's x, y, z and the platform turns from its home orientation to the pose's."""
    pose = np.asarray(pose, dtype=float)
    if motion == "3T":
        rot = np.broadcast_to(np.eye(3), pose.shape[:-1] + (3, 3))
    else:
        rot = _rz(pose[..., 3]) if motion == "3T1R" else rodrigues(pose[..., 3:6])
        if home is not None:
            rot = rot @ np.swapaxes(home, -1, -2)
    p = pose[..., :3] - np.einsum("...ij,...j->...i", rot, np.broadcast_to(tcp, pose.shape[:-1] + (3,)))
    return rot, p


def rotation_vector(rot) -> np.ndarray:
    """log of a rotation (…, 3, 3) as a rotation vector (…, 3) (angles below π)."""
    a = 0.5 * np.stack([rot[..., 2, 1] - rot[..., 1, 2], rot[..., 0, 2] - rot[..., 2, 0],
                        rot[..., 1, 0] - rot[..., 0, 1]], -1)
    s = np.linalg.norm(a, axis=-1)
    c = 0.5 * (np.trace(rot, axis1=-2, axis2=-1) - 1)
    ang = np.arctan2(s, c)
    scale = np.where(s > 1e-15, ang / np.where(s > 1e-15, s, 1.0), 1.0)
    out = a * scale[..., None]
    near_pi = c < -0.99  # the antisymmetric part vanishes at π: the axis from (R + I)/2 instead
    if np.any(near_pi):
        sym = 0.5 * (rot + np.swapaxes(rot, -1, -2)) + np.eye(3)
        col = np.argmax(np.diagonal(sym, axis1=-2, axis2=-1), axis=-1)
        axis = np.take_along_axis(sym, col[..., None, None], axis=-1)[..., 0]
        axis = axis / np.maximum(np.linalg.norm(axis, axis=-1, keepdims=True), 1e-300)
        axis = np.where((np.sum(axis * a, -1, keepdims=True) < 0), -axis, axis)  # the sense of sin
        out = np.where(near_pi[..., None], axis * ang[..., None], out)
    return out


def _jacobian(chain: Chain, factors, n_vars: int, tcp_now) -> np.ndarray:
    """∂(TCP SAD)/∂q (…, 6, nv): each factor's current twist referred to the TCP, summed per variable."""
    tw = chain.twists
    w, v = tw[..., :3], tw[..., 3:] + np.cross(tw[..., :3], tcp_now[..., None, :])
    cols = np.concatenate([w, v], -1)  # (…, nf, 6)
    j = np.zeros(cols.shape[:-2] + (6, n_vars))
    for i, f in enumerate(factors):
        j[..., :, f.var] += f.coef * cols[..., i, :]
    return j


@dataclass(frozen=True)
class IKResult:
    """q per limb (nd, …, nv_limb); ok (nd, …); residual (nd, …) m or rad; reason (nd, …)."""

    q: list[np.ndarray]
    ok: np.ndarray
    residual: np.ndarray
    reason: np.ndarray


def inverse_kinematics(robot: CompiledRobot, pose, iterations: int = MAX_ITERATIONS) -> IKResult:
    """Each limb's variables for platform poses (nd, …, k) by Newton's method from home."""
    pose = np.asarray(pose, dtype=float)
    extra = pose.ndim - 2
    tcp = robot.tcp.reshape(robot.tcp.shape[:1] + (1,) * extra + (3,))
    home = robot.home_rotation.reshape(robot.home_rotation.shape[:1] + (1,) * extra + (3, 3))
    rot_t, pos_t = platform_target(robot.spec.platform.motion, pose, tcp, home)
    tcp_t = np.einsum("...ij,...j->...i", rot_t, np.broadcast_to(tcp, pos_t.shape)) + pos_t
    batch = pose.shape[:-1]
    rows = np.broadcast_to(np.arange(pose.shape[0]).reshape((-1,) + (1,) * extra), batch).ravel()
    rot_t, tcp_t = rot_t.reshape(-1, 3, 3), tcp_t.reshape(-1, 3)
    tcp_i = robot.tcp[rows]
    qs, oks, res = [], [], []
    compiled = kernels_enabled()
    for li, factors in enumerate(robot.factors):
        nv = robot.n_vars[li]
        if compiled and factors and nv:
            from ..kernels.ik import limb_newton_segments

            q = np.empty((len(rows), nv))
            r = np.empty(len(rows))
            twists = _factor_twists(factors)
            limb_newton_segments(twists, *_segments(twists, factors), nv, np.ascontiguousarray(rows),
                                 np.ascontiguousarray(rot_t), np.ascontiguousarray(tcp_t),
                                 np.ascontiguousarray(tcp_i, dtype=float), iterations, TOLERANCE, q, r)
            r = r.reshape(batch)
            qs.append(q.reshape(batch + (nv,)))
            oks.append(r < TOLERANCE)
            res.append(r)
            continue
        q = np.zeros((len(rows), nv))
        live = np.arange(len(rows))  # the items still iterating: converged ones stop

        def error(items, q_items, li=li):
            ch = limb_chain(robot, li, q_items, 0, rows[items])
            now = np.einsum("...ij,...j->...i", ch.end_rot, tcp_i[items]) + ch.end_pos
            rot_err = rotation_vector(rot_t[items] @ np.swapaxes(ch.end_rot, -1, -2))
            return ch, now, np.concatenate([rot_err, tcp_t[items] - now], -1)

        for _ in range(iterations):
            if not len(live):
                break
            ch, now, err = error(live, q[live])
            j = _jacobian(ch, factors, nv, now)
            jt = np.swapaxes(j, -1, -2)
            a = jt @ j
            mu = 1e-12 * (np.trace(a, axis1=-2, axis2=-1)[..., None, None] + 1e-30)
            step = np.linalg.solve(a + mu * np.eye(nv), (jt @ err[..., None]))[..., 0]
            norm = np.linalg.norm(step, axis=-1, keepdims=True)
            new = q[live] + step * np.minimum(1.0, 0.5 / np.maximum(norm, 1e-300))  # at most 0.5 per step
            q[live] = np.where(np.isfinite(new), new, 0.0)
            # an item whose error was already far below the tolerance has had its polishing step: done
            live = live[np.max(np.abs(err), axis=-1) >= 1e-3 * TOLERANCE]
        _, _, err = error(np.arange(len(rows)), q)
        r = np.max(np.abs(err), axis=-1).reshape(batch)
        qs.append(q.reshape(batch + (nv,)))
        oks.append(r < TOLERANCE)
        res.append(r)
    ok = np.all(np.stack(oks), axis=0)
    residual = np.max(np.stack(res), axis=0)
    reason = np.full(ok.shape, "", dtype=object)
    for li, limb_ok in enumerate(oks):
        bad = ~limb_ok & (reason == "")
        reason[bad] = (f"pose out of reach: limb {li + 1}'s loop does not close from the home configuration "
                       f"(residual {{}} m)")
    for idx in np.argwhere(~ok):
        reason[tuple(idx)] = reason[tuple(idx)].format(f"{residual[tuple(idx)]:.3g}")
    return IKResult(qs, ok, residual, reason)
