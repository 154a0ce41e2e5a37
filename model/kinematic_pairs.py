"""Kinematic constraint matrices of the eight pairs (thesis §2.1, (2.1), (2.14)–(2.48)).

A pair joining link i−1 to link i imposes ``K_{i,i−1} t_{i−1} + K_{i,i} t_i = 0`` on the
links' twists ``t = [ω; ċ]`` (angular velocity, velocity of the centre of mass).  With
ρ_i the vector from link i's COM to the joint point P on link i and γ_{i−1} the vector
from link i−1's COM to its joint point, the velocity of P as a point of each link is
``ċ_i + ω_i × ρ_i`` and ``ċ_{i−1} + ω_{i−1} × γ_{i−1}``; writing ``X`` for CPM(x):

* R (axis e): ``E(ω_i − ω_{i−1}) = 0`` and the two velocities of P equal             (2.15)
* P (direction e): ``ω_i = ω_{i−1}`` and ``E(v_P^i − v_P^{i−1}) = 0``                   (2.21)
* H (axis e, pitch p): ``E(ω_i − ω_{i−1}) = 0``, ``v_P^i − v_P^{i−1} = p(ω_i − ω_{i−1})``  (2.27)
* C (axis e): ``E(ω_i − ω_{i−1}) = 0`` and ``E(v_P^i − v_P^{i−1}) = 0``                 (2.30)
* S (centre P): the velocities of P equal
* F (plane normal e): ``E(ω_i − ω_{i−1}) = 0`` and ``e eᵀ(v_P^i − v_P^{i−1}) = 0``
* U (e1 on link i−1, e2 on link i, meeting at P): ``f fᵀ(ω_i − ω_{i−1}) = 0`` with
  f = e1 × e2, and the velocities of P equal
* Π (hinge axis e, u from the hinge on link i−1 to that on link i): ``ω_i = ω_{i−1}``
  and ``L(ċ_i + ω_i × ρ_i − ċ_{i−1} − ω_{i−1} × (γ_{i−1} + u)) = 0``, L = CPM(e × u),
  γ_{i−1} pointing to the hinge on link i−1 and ρ_i to the hinge on link i           (2.48)

Each pair's 6 rows have rank 6 − f (f its degrees of freedom); :func:`null_screws`
gives the f-column basis S_i of their left null space, the joint-screw matrix of (2.9):
the joint's multiplier λ_i (6 components, axis coordinates) obeys ``S_iᵀ λ_i = 0`` and
the constraint wrench it puts on link i, at its COM, is ``K_{i,i}ᵀ λ_i`` (2.3).
All functions are batched over leading axes.
"""

from __future__ import annotations

import numpy as np

from .screws import cpm

__all__ = ["PAIRS", "DOF", "constraint_matrices", "null_screws", "freedom_screws"]

PAIRS = ("R", "P", "H", "C", "S", "F", "U", "PI")
DOF = {"R": 1, "P": 1, "H": 1, "C": 2, "S": 3, "F": 3, "U": 2, "PI": 1}


def _shape(*arrays):
    return np.broadcast_shapes(*(np.shape(a)[:-1] for a in arrays if a is not None))


def constraint_matrices(kind: str, rho, gamma, e=None, e2=None, u=None, pitch=0.0):
    """(K_{i,i−1}, K_{i,i}), each (..., 6, 6), for the pair `kind` (see the module doc).

    rho, gamma: (..., 3); e, e2, u: (..., 3) as the kind needs; pitch: H's pitch (m/rad).
    """
    if kind not in PAIRS:
        raise ValueError(f"unknown kinematic pair {kind!r}; expected one of {PAIRS}")
    rho = np.asarray(rho, dtype=float)
    gamma = np.asarray(gamma, dtype=float)
    shape = _shape(rho, gamma, e, e2, u)
    one = np.broadcast_to(np.eye(3), shape + (3, 3))
    zero = np.zeros(shape + (3, 3))
    r_i = np.broadcast_to(cpm(rho), shape + (3, 3))
    d_prev = np.broadcast_to(cpm(gamma), shape + (3, 3))
    if kind in ("R", "P", "H", "C", "F"):
        ee = np.broadcast_to(cpm(e), shape + (3, 3))
    # rows acting on the angular velocities (top) and on the point velocities (bottom)
    if kind == "R":
        top, rows = ee, one
    elif kind == "P":
        top, rows = one, ee
    elif kind == "H":
        top, rows = ee, one
    elif kind == "C":
        top, rows = ee, ee
    elif kind == "S":
        top, rows = zero, one
    elif kind == "F":
        en = np.asarray(e, dtype=float)
        top, rows = ee, np.broadcast_to(en[..., :, None] * en[..., None, :], shape + (3, 3))
    elif kind == "U":
        f = np.cross(e, e2)
        top, rows = np.broadcast_to(f[..., :, None] * f[..., None, :], shape + (3, 3)), one
    else:  # PI
        top = one
        rows = np.broadcast_to(cpm(np.cross(e, u)), shape + (3, 3))
        d_prev = np.broadcast_to(cpm(gamma + np.asarray(u, dtype=float)), shape + (3, 3))
    top_prev, top_this = -top, top
    # v_P^i − v_P^{i−1} = ċ_i − R_i ω_i − ċ_{i−1} + D_{i−1} ω_{i−1}
    bot_this_w, bot_this_c = -rows @ r_i, rows
    bot_prev_w, bot_prev_c = rows @ d_prev, -rows
    if kind == "H":  # minus p (ω_i − ω_{i−1})
        p = np.asarray(pitch, dtype=float)[..., None, None]
        bot_this_w = bot_this_w - p * one
        bot_prev_w = bot_prev_w + p * one
    k_prev = np.concatenate([np.concatenate([top_prev, zero], -1), np.concatenate([bot_prev_w, bot_prev_c], -1)], -2)
    k_this = np.concatenate([np.concatenate([top_this, zero], -1), np.concatenate([bot_this_w, bot_this_c], -1)], -2)
    return k_prev, k_this


def null_screws(kind: str, e=None, e2=None, u=None) -> np.ndarray:
    """Basis (..., 6, f) of the left null space of the pair's rows: the S_i of (2.9).

    R, H: [e; 0]; P: [0; e]; C: [e; 0], [0; e]; S: the three [e_k; 0]; F: [e; 0] and the
    two [0; t] with t ⟂ e; U: [e1; 0], [e2; 0]; Π: [0; (e × u)/|e × u|].
    """
    if kind not in PAIRS:
        raise ValueError(f"unknown kinematic pair {kind!r}; expected one of {PAIRS}")
    z = np.zeros(3)

    def col(a, b):
        a, b = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
        return np.concatenate([a, b], axis=-1)

    if kind in ("R", "H"):
        cols = [col(e, z)]
    elif kind == "P":
        cols = [col(z, e)]
    elif kind == "C":
        cols = [col(e, z), col(z, e)]
    elif kind == "S":
        cols = [col(v, z) for v in np.eye(3)]
    elif kind == "F":
        t1, t2 = _plane_basis(np.asarray(e, dtype=float))
        cols = [col(e, z), col(z, t1), col(z, t2)]
    elif kind == "U":
        cols = [col(e, z), col(e2, z)]
    else:
        w = np.cross(e, u)
        cols = [col(z, w / np.linalg.norm(w, axis=-1, keepdims=True))]
    shape = np.broadcast_shapes(*(c.shape for c in cols))
    return np.stack([np.broadcast_to(c, shape) for c in cols], axis=-1)


def freedom_screws(kind: str, e=None, e2=None, u=None, pitch=0.0) -> np.ndarray:
    """The pair's relative-twist freedoms [ω; v_P] referred to its point P: (..., 6, f).

    The twists link i may have relative to link i−1 (for Π: the translation e × u).
    A constraint wrench referred to P does no work on any of them (reciprocity, (2.8)).
    """
    z = np.zeros(3)

    def col(a, b):
        a, b = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
        return np.concatenate([a, b], axis=-1)

    if kind == "H":
        cols = [col(e, np.asarray(pitch)[..., None] * np.asarray(e))]
    elif kind == "F":
        t1, t2 = _plane_basis(np.asarray(e, dtype=float))
        cols = [col(z, t1), col(z, t2), col(e, z)]
    elif kind == "PI":
        cols = [col(z, np.cross(e, u))]
    else:
        return null_screws(kind, e, e2, u)
    shape = np.broadcast_shapes(*(c.shape for c in cols))
    return np.stack([np.broadcast_to(c, shape) for c in cols], axis=-1)


def _plane_basis(e):
    a = np.where(np.abs(e[..., :1]) < 0.9, np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
    t1 = np.cross(e, a)
    t1 = t1 / np.linalg.norm(t1, axis=-1, keepdims=True)
    return t1, np.cross(e, t1)
