"""An independent finite-element reference model of the Orthoglide-type 3-PRPaR robot (OpenSees).

Written from the specification alone (docs/robots/orthoglide.md, MODEL.md §1–§3, §7, §10,
VALIDATION-NOTES.md); nothing here imports or mirrors the project's own model code.  It exists so
that the project's generalized-spring implementation can be compared with a conventional frame
FE model of the same structure.

Conventions (MODEL.md §1, orthoglide.md §1)
--------------------------------------------
* SI units (m, rad, N, kg, s; frequencies in Hz).  F0: origin at the TCP's home position, Z down.
* Limb i = 0, 1, 2 here ("1, 2, 3" in the spec): e_i = e_x, e_y, e_z, q_i = e_z, e_x, e_y.
* A SAD is ``[θ; δ]`` (rotations first), a wrench ``[n; f]``; the 6×6 stiffness at the TCP P
  maps SAD → wrench, ``[[K11 (N·m/rad), K12 (N/rad)], [K12ᵀ, K22 (N/m)]]``.  OpenSees orders a
  node's freedoms ``ux uy uz rx ry rz``; everything returned is reordered to
  ``rx ry rz ux uy uz`` (``_PERM``).

The FE model (orthoglide.md §2)
-------------------------------
* Π-joint member (line σ = ±1): one ``elasticBeamColumn`` (Euler–Bernoulli) from the hinge point
  B_i + σ(s/2)q_i to C_i + σ(s/2)q_i, ``geomTransf Linear`` with vecxz = n_i.  OpenSees then
  takes local y = vecxz × x = n × d = p and local z = x × y = n, so ``Iz`` = I_n (bending about
  n: the in-plane bending, ``depth_p`` along p) and ``Iy`` = I_p (out-of-plane bending, about p,
  ``width_n`` along n).  Both hinges: ``-releasez 3``, the end moments about local z = n are
  released at both ends, i.e. a hinge about n between the member and its block at each hinge
  point; nothing else is released.  Section properties: MODEL.md §10.
* Blocks and platform: rigid, ``rigidLink('beam', master, slave)`` from a master node (proximal
  block: B_i, distal block: C_i, platform: the TCP P) to the hinge-point nodes (and the platform's
  nodes at C_i).
* Slider, actuator and R_i,1: both axes are F0 axes (e_i, q_i) and the slider does not rotate, so
  the slider and the proximal block share the master node at B_i, with single-point constraints:
  its two translations ⟂ e_i and its two rotations ⟂ q_i fixed (prismatic joint, slider's locked
  rotations and the revolute R_i,1 together, exactly); its rotation about q_i is the R_i,1 angle;
  its translation along e_i is the slider's coordinate: fixed (rigid actuator) or held by a
  ``zeroLength`` spring k_ρ along e_i to a fixed ground node (compliant actuator).  The slider's
  mass sits on that node's translations only (its rotations are locked; the node's rotational
  mass is the proximal block's alone).  Coincident nodes tied by ``equalDOF`` were not used here
  because the block node would then be both a constrained node and the retained node of the
  block's rigid links: OpenSees 3.7.1.2's Transformation handler silently returns wrong
  displacements for such chained constraints, and the Lagrange handler aborts (both verified).
* R_i,2 (distal block – platform, axis q_i through C_i): a platform node at C_i (rigid-link slave
  of P) and the distal block's master node at C_i, joined by a ``zeroLength`` element with springs
  on the three translations and the two rotations ⟂ q_i (F0 axes).  Two ways to use it:
  - ``method="exact"`` (default): OpenSees assembles the structure's K and M (``GimmeMCK``,
    Transformation handler: rigid links and single-point constraints exact); the three R_i,2
    joints are then imposed exactly by a transformation to the spec's coordinates
    (orthoglide.md §4), u_distal = [θ + γ_i q_i; δ + θ × (C_i − P)], under which the joint springs
    store no energy (their stiffness, ``TIE_K``, only keeps the matrix non-singular).  K at the
    TCP is the Schur complement onto the platform's SAD; frequencies from scipy's ``eigh``.
  - ``method="penalty"``: plain OpenSees, the joint springs are penalties (``PENALTY_T`` N/m,
    ``PENALTY_R`` N·m/rad); K = C⁻¹ from six unit loads at the TCP node (static analyses),
    frequencies from ``eigen('-fullGenLapack')`` (softer penalties ``PENALTY_*_EIGEN``).  Against
    "exact": K within ~3e-7 (scaled), frequencies within ~1e-6 (relative).

Dynamics (orthoglide.md §4): members massless (``lumped=True``: half of each member's mass as a
point mass at each hinge point, on the block there); each body's mass at its centre of mass (the
slider and proximal block at B_i, the distal block at C_i, the platform at P) with its principal
inertias in F0 axes: that tensor is diagonal in global axes, so it is given directly as the
master node's rotational mass (no point-mass construction needed).
"""

from __future__ import annotations

import copy
import ctypes
import importlib.util
import json
import math
import os
import time
from collections.abc import Mapping

import numpy as np
import scipy.linalg as sla

_spec = importlib.util.find_spec("openseespylinux")
if _spec is not None:  # VALIDATION-NOTES.md: the wheel's LAPACK needs its bundled BLAS loaded first
    _blas = os.path.join(os.path.dirname(_spec.origin), "lib", "libblas.so.3")
    if os.path.exists(_blas):
        ctypes.CDLL(_blas, mode=ctypes.RTLD_GLOBAL)
import openseespy.opensees as ops  # noqa: E402

_EYE = np.eye(3)
E_AX = (_EYE[0], _EYE[1], _EYE[2])  # e_i, limb i = 0, 1, 2
Q_AX = (_EYE[2], _EYE[0], _EYE[1])  # q_i (cyclic)
# OpenSees node freedoms ux uy uz rx ry rz  ->  ours rx ry rz ux uy uz (MODEL.md §1).
_PERM = np.array([3, 4, 5, 0, 1, 2])
# Penalty springs of the R_i,2 revolutes for method="penalty" (N/m, N·m/rad): the penalty error
# falls as 1/k and round-off grows with k; these minimise the sum (scaled error of K <= ~3e-7).
PENALTY_T = 1.0e15
PENALTY_R = 1.0e13
# The same for eigen('-fullGenLapack'): its QZ algorithm loses relative accuracy in the lowest
# eigenvalues as the penalty modes' eigenvalues grow, so softer penalties are best (~6e-7 in Hz).
PENALTY_T_EIGEN = 1.0e14
PENALTY_R_EIGEN = 1.0e11
# Joint-spring stiffness for method="exact": any positive value; the exact transformation makes it
# store no energy, it only keeps the OpenSees system matrix non-singular.
TIE_K = 1.0
# Relative margin of the reachability test |P_⊥,i| >= L (orthoglide.md §3, "to rounding").
_REACH_EPS = 1e-12
ROBOT_KIND = "orthoglide-spec"


# ----------------------------------------------------------------------------------------------
# Input
# ----------------------------------------------------------------------------------------------

def _num(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def load_orthoglide(path_or_dict) -> dict:
    """Read the plain Orthoglide parameters (tests/reference/orthoglide-reference.json format).

    ``path_or_dict``: a path to the JSON file or an already parsed dict (deep-copied).  Validates
    every field this model uses and raises ValueError otherwise.  Returns the design dict with
    ``actuator.stiffness`` defaulted to null (rigid).
    """
    if isinstance(path_or_dict, Mapping):
        design = copy.deepcopy(dict(path_or_dict))
    else:
        with open(os.fspath(path_or_dict), encoding="utf-8") as fh:
            design = json.load(fh)
    if design.get("robot") != ROBOT_KIND:
        raise ValueError(f'not an Orthoglide design (needs "robot": "{ROBOT_KIND}")')
    geo = design.get("geometry")
    if not isinstance(geo, Mapping):
        raise ValueError("design has no geometry")
    for key in ("leg_length", "platform_offset", "spacing"):
        if not _num(geo.get(key)):
            raise ValueError(f"geometry.{key} missing or not a number")
    if geo["leg_length"] <= 0 or geo["spacing"] <= 0:
        raise ValueError("geometry.leg_length and geometry.spacing must be positive")
    if not isinstance(design.get("materials"), Mapping):
        raise ValueError("design has no materials")
    member = design.get("member")
    if not isinstance(member, Mapping) or not isinstance(member.get("section"), Mapping):
        raise ValueError("design has no member.section")
    section_properties(member["section"], design["materials"])  # validates
    design.setdefault("actuator", {}).setdefault("stiffness", None)
    ks = design["actuator"]["stiffness"]
    if ks is not None and not (_num(ks) and ks > 0):
        raise ValueError("actuator.stiffness must be null (rigid) or a positive number (N/m)")
    bodies = design.get("bodies")
    if not isinstance(bodies, Mapping):
        raise ValueError("design has no bodies")
    for name in ("slider", "proximal_block", "distal_block", "platform"):
        body = bodies.get(name)
        if not isinstance(body, Mapping):
            raise ValueError(f"bodies.{name} missing")
        m, inertia = body.get("mass"), body.get("inertia_diag")
        if not (_num(m) and m >= 0):
            raise ValueError(f"bodies.{name}.mass must be a number >= 0")
        if not (isinstance(inertia, (list, tuple)) and len(inertia) == 3 and all(_num(v) and v >= 0 for v in inertia)):
            raise ValueError(f"bodies.{name}.inertia_diag must be three numbers >= 0")
        a, b, c = inertia
        tol = 1e-12 * (a + b + c)
        if a > b + c + tol or b > a + c + tol or c > a + b + tol:
            raise ValueError(f"bodies.{name}: principal inertias violate the triangle inequality")
    pose = design.get("reference_pose")
    if not (isinstance(pose, Mapping) and all(_num(pose.get(k)) for k in ("x", "y", "z"))):
        raise ValueError("reference_pose must have numbers x, y, z")
    return design


def section_properties(section: Mapping, materials: Mapping) -> dict:
    """EA (N), GJ (N·m²), EI_n, EI_p (N·m²) and mass per length mu (kg/m) of a member section.

    MODEL.md §10: ``rect_tube`` (``width_n`` b along n, ``depth_p`` h along p, ``wall`` t): A and
    both I exact (outer minus inner rectangle), I_n = (b h³ − b_i h_i³)/12 (about n), I_p =
    (h b³ − h_i b_i³)/12 (about p), J by Bredt on the mid-line 4 A_m² t / S_m with
    A_m = (b − t)(h − t), S_m = 2(b − t) + 2(h − t).  ``round`` (``diameter``): A = πD²/4,
    I = πD⁴/64, J = πD⁴/32.  ``explicit`` (a reference-model extension for tests, not part of the
    spec): the five numbers EA, GJ, EI_n, EI_p, mu given directly.
    """
    kind = section.get("kind")
    if kind == "explicit":
        out = {}
        for key in ("EA", "GJ", "EI_n", "EI_p", "mu"):
            if not _num(section.get(key)) or section[key] < 0 or (key != "mu" and section[key] == 0):
                raise ValueError(f"explicit section needs {key} > 0 (mu >= 0)")
            out[key] = float(section[key])
        return out
    mat = materials.get(section.get("material")) if isinstance(materials, Mapping) else None
    if not isinstance(mat, Mapping):
        raise ValueError(f"section material {section.get('material')!r} not in materials")
    if kind not in ("rect_tube", "round"):
        raise ValueError(f"section kind {kind!r} not supported by this reference (rect_tube, round, explicit)")
    if mat.get("kind", "isotropic") != "isotropic" or not all(_num(mat.get(k)) and mat[k] > 0 for k in ("E", "G")):
        raise ValueError(f"{kind} needs an isotropic material with E, G > 0")
    E, G = float(mat["E"]), float(mat["G"])
    rho = float(mat.get("rho", 0.0))
    if kind == "round":
        D = float(section["diameter"])
        if not D > 0:
            raise ValueError("round diameter must be positive")
        A, J = math.pi * D**2 / 4, math.pi * D**4 / 32
        In = Ip = math.pi * D**4 / 64
    else:
        try:
            b, h, t = float(section["width_n"]), float(section["depth_p"]), float(section["wall"])
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError("rect_tube needs width_n, depth_p, wall") from exc
        if not (t > 0 and 2 * t < min(b, h)):
            raise ValueError("rect_tube wall must be positive and less than half of each side")
        bi, hi = b - 2 * t, h - 2 * t
        A = b * h - bi * hi
        In = (b * h**3 - bi * hi**3) / 12.0  # about n: the depth h lies along p
        Ip = (h * b**3 - hi * bi**3) / 12.0  # about p: the width b lies along n
        Am, Sm = (b - t) * (h - t), 2 * (b - t) + 2 * (h - t)
        J = 4 * Am**2 * t / Sm
    return {"EA": E * A, "GJ": G * J, "EI_n": E * In, "EI_p": E * Ip, "mu": rho * A}


def _pose(P) -> np.ndarray:
    """A TCP position (m) from (x, y, z) or {x, y, z}; the platform does not rotate."""
    if isinstance(P, Mapping):
        if float(P.get("phi", 0.0)) != 0.0:
            raise ValueError("the Orthoglide's platform does not rotate (phi must be 0)")
        P = [P["x"], P["y"], P["z"]]
    p = np.asarray(P, dtype=float).ravel()
    if p.size == 4 and p[3] == 0.0:
        p = p[:3]
    if p.size != 3 or not np.all(np.isfinite(p)):
        raise ValueError("an Orthoglide pose is x, y, z")
    return p


def _geo(design: Mapping) -> tuple[float, float, float]:
    g = design["geometry"]
    return float(g["leg_length"]), float(g["platform_offset"]), float(g["spacing"])


# ----------------------------------------------------------------------------------------------
# Kinematics (orthoglide.md §3) and the test cycle (MODEL.md §7)
# ----------------------------------------------------------------------------------------------

def inverse_kinematics(design: Mapping, P) -> tuple[np.ndarray, bool]:
    """ρ_i = p_i + L − sqrt(L² − |P_⊥,i|²), the branch (C_i − B_i)·e_i > 0 (orthoglide.md §3).

    P: TCP position (m).  Returns (rho (3,) in m, reachable); rho_i is NaN for a limb with
    |P_⊥,i| >= L (to a relative 1e-12), and reachable is then False.
    """
    L, _c, _s = _geo(design)
    p = _pose(P)
    rho = np.full(3, np.nan)
    ok = True
    for i in range(3):
        pi = float(p @ E_AX[i])
        perp = p - pi * E_AX[i]
        r2 = float(perp @ perp)
        if math.sqrt(r2) >= L * (1.0 - _REACH_EPS):
            ok = False
            continue
        rho[i] = pi + L - math.sqrt(L * L - r2)
    return rho, ok


def limb_geometry(design: Mapping, P) -> dict:
    """Points and axes of the three limbs at TCP position P (m), orthoglide.md §1–§3.

    Rows = limbs 0, 1, 2: ``rho`` (3,), ``e``, ``q``, ``B`` (R_i,1 point), ``C`` (R_i,2 point),
    ``d`` (member direction (C − B)/L), ``n`` (hinge axis q × d/|q × d|), ``p`` (n × d), all (3, 3);
    ``hinge_B``, ``hinge_C`` (3, 2, 3): the members' end points for lines σ = +1, −1
    (B_i + σ(s/2)q_i, C_i + σ(s/2)q_i); ``shear_deg`` (3,): 90° minus the angle between d and q
    (0 at the rectangle); ``d_dot_e`` (3,) (→ 0 at a serial singularity, |P_⊥,i| → L) and
    ``det_d`` = det[d_0 d_1 d_2] (→ 0 at a parallel singularity); ``P`` (3,).
    Raises ValueError for an unreachable pose or a flattened Π-joint (q ∥ d).
    """
    L, c, s = _geo(design)
    p = _pose(P)
    rho, ok = inverse_kinematics(design, p)
    if not ok:
        raise ValueError(f"pose {p.tolist()} is not reachable (orthoglide.md §3)")
    out = {k: np.zeros((3, 3)) for k in ("e", "q", "B", "C", "d", "n", "p")}
    out["hinge_B"] = np.zeros((3, 2, 3))
    out["hinge_C"] = np.zeros((3, 2, 3))
    shear, dde = np.zeros(3), np.zeros(3)
    for i in range(3):
        e, q = E_AX[i], Q_AX[i]
        B = (rho[i] + c - L) * e
        C = p + c * e
        d = (C - B) / L
        qxd = np.cross(q, d)
        if np.linalg.norm(qxd) < 1e-9:
            raise ValueError(f"limb {i}: the Π-joint has flattened (q ∥ d), singular (MODEL.md §3)")
        n = qxd / np.linalg.norm(qxd)
        pp = np.cross(n, d)
        for k, v in (("e", e), ("q", q), ("B", B), ("C", C), ("d", d), ("n", n), ("p", pp)):
            out[k][i] = v
        for j, sg in enumerate((1.0, -1.0)):
            out["hinge_B"][i, j] = B + sg * 0.5 * s * q
            out["hinge_C"][i, j] = C + sg * 0.5 * s * q
        shear[i] = math.degrees(math.asin(max(-1.0, min(1.0, float(d @ q)))))
        dde[i] = float(d @ e)
    out.update({"rho": rho, "shear_deg": shear, "d_dot_e": dde, "det_d": float(np.linalg.det(out["d"])), "P": p})
    return out


def _smooth(x):
    """S(x) = 10x³ − 15x⁴ + 6x⁵ (MODEL.md §7)."""
    return 10 * x**3 - 15 * x**4 + 6 * x**5


def _smooth_integral(x):
    """∫₀ˣ S(u) du = 2.5x⁴ − 3x⁵ + x⁶."""
    return 2.5 * x**4 - 3 * x**5 + x**6


def cycle_offsets(t) -> tuple[np.ndarray, np.ndarray]:
    """y(t) (m) and w(t) (−) of the MODEL.md §7 cycle, 0 <= t <= 0.5 s.

    First half (t <= 0.25 s, τ = 0.05 s): w = S(t/τ), 1, S((0.25 − t)/τ); ẏ = V σ(t) with σ rising
    as S(t/τ), 1, falling as S((0.25 − t)/τ), V = 0.3/(0.25 − τ) = 1.5 m/s, y(0) = −0.15 m.
    Second half: the first played backwards (y(0.5 − t) = y(t), w likewise).
    """
    tt = np.atleast_1d(np.asarray(t, dtype=float))
    if np.any(tt < -1e-15) or np.any(tt > 0.5 + 1e-15):
        raise ValueError("cycle time outside [0, 0.5] s")
    half, tau = 0.25, 0.05
    V = 0.3 / (half - tau)
    s = np.clip(np.where(tt > half, 0.5 - tt, tt), 0.0, half)
    y, w = np.empty_like(s), np.empty_like(s)
    a, c = s < tau, s > half - tau
    b = ~a & ~c
    y[a] = -0.15 + V * tau * _smooth_integral(s[a] / tau)
    w[a] = _smooth(s[a] / tau)
    y[b] = -0.15 + V * (0.5 * tau + (s[b] - tau))
    w[b] = 1.0
    y[c] = 0.15 - V * tau * _smooth_integral((half - s[c]) / tau)
    w[c] = _smooth((half - s[c]) / tau)
    return y, w


def cycle_poses(design: Mapping, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The MODEL.md §7 cycle without rotation, relative to the reference pose (orthoglide.md §4).

    n >= 2 samples t_i = 0.5 i/(n − 1) s.  Returns (t (n,) s, P (n, 3) m): x = x_ref,
    y = y_ref + y(t), z = z_ref − 0.025 w(t) (up is −Z).
    """
    if n < 2:
        raise ValueError("a cycle needs n >= 2 samples")
    ref = design["reference_pose"]
    t = 0.5 * np.arange(n) / (n - 1)
    y, w = cycle_offsets(t)
    P = np.column_stack([np.full(n, float(ref["x"])), float(ref["y"]) + y, float(ref["z"]) - 0.025 * w])
    return t, P


# ----------------------------------------------------------------------------------------------
# Small helpers
# ----------------------------------------------------------------------------------------------

def _cpm(v) -> np.ndarray:
    """Cross-product matrix: CPM(v) x = v × x."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _axis_index(v) -> int:
    """0, 1, 2 for ±e_x, ±e_y, ±e_z (the model relies on e_i and q_i being F0 axes)."""
    k = int(np.argmax(np.abs(v)))
    if abs(abs(v[k]) - 1.0) > 1e-15:
        raise ValueError("axis is not an F0 axis")
    return k


def stiffness_indices(K: np.ndarray) -> dict:
    """MODEL.md §5: κ_t (N), κ_r (N·m), λ_min(K22) (N/m), λ_min(K11) (N·m/rad) of a 6×6 K."""
    K11, K12, K22 = K[:3, :3], K[:3, 3:], K[3:, 3:]
    return {"kappa_t": float(math.sqrt(max(np.linalg.eigvalsh(K12.T @ K12 + K22 @ K22)[0], 0.0))),
            "kappa_r": float(math.sqrt(max(np.linalg.eigvalsh(K11 @ K11 + K12 @ K12.T)[0], 0.0))),
            "lambda_min_K22": float(np.linalg.eigvalsh(0.5 * (K22 + K22.T))[0]),
            "lambda_min_K11": float(np.linalg.eigvalsh(0.5 * (K11 + K11.T))[0])}


# ----------------------------------------------------------------------------------------------
# The OpenSees model
# ----------------------------------------------------------------------------------------------

class _Builder:
    """Creates OpenSees objects with running tags."""

    def __init__(self) -> None:
        ops.wipe()
        ops.model("basic", "-ndm", 3, "-ndf", 6)
        self.n = self.e = self.m = self.t = 0
        self.mass: dict[int, np.ndarray] = {}

    def node(self, xyz) -> int:
        self.n += 1
        ops.node(self.n, *map(float, xyz))
        return self.n

    def material(self, k: float) -> int:
        self.m += 1
        ops.uniaxialMaterial("Elastic", self.m, float(k))
        return self.m

    def element_tag(self) -> int:
        self.e += 1
        return self.e

    def transf(self, vecxz) -> int:
        self.t += 1
        ops.geomTransf("Linear", self.t, *map(float, vecxz))
        return self.t

    def add_mass(self, tag: int, translational: float = 0.0, rotational=(0.0, 0.0, 0.0)) -> None:
        m = self.mass.setdefault(tag, np.zeros(6))
        m[:3] += float(translational)
        m[3:] += np.asarray(rotational, dtype=float)

    def finish_masses(self) -> None:
        for tag, m in self.mass.items():
            if np.any(m != 0.0):
                ops.mass(tag, *map(float, m))


def _build_model(design: Mapping, P, *, joint_k: tuple[float, float], dynamics: bool = False,
                 lumped: bool = False) -> dict:
    """Build the OpenSees model of orthoglide.md §2 at TCP position P (m).

    joint_k: (translational N/m, rotational N·m/rad) stiffness of the R_i,2 joint springs.
    dynamics: give the bodies their masses (orthoglide.md §4); lumped: plus half of each member's
    mass at each of its hinge points.  Returns node tags: ``P`` (platform master at the TCP),
    ``prox`` and ``dist`` (master nodes of the proximal (and slider) and distal blocks, per limb),
    and ``geometry``.
    """
    g = limb_geometry(design, P)
    L, _c, _s = _geo(design)
    sec = section_properties(design["member"]["section"], design["materials"])
    k_act = design["actuator"]["stiffness"]
    bodies = design["bodies"]
    b = _Builder()
    nP = b.node(g["P"])
    if dynamics:
        pl = bodies["platform"]
        b.add_mass(nP, pl["mass"], pl["inertia_diag"])
    kt, kr = b.material(joint_k[0]), b.material(joint_k[1])
    prox, dist = [], []
    for i in range(3):
        e, q, n = g["e"][i], g["q"][i], g["n"][i]
        ie, iq = _axis_index(e), _axis_index(q)
        # slider + proximal block: master node at B_i, single-point constraints (module docstring)
        nb = b.node(g["B"][i])
        fixity = [1, 1, 1, 1, 1, 1]
        fixity[3 + iq] = 0  # R_i,1: the rotation about q_i
        if k_act is not None:
            fixity[ie] = 0  # the slider's translation along e_i
            ground = b.node(g["B"][i])
            ops.fix(ground, 1, 1, 1, 1, 1, 1)
            ops.element("zeroLength", b.element_tag(), ground, nb, "-mat", b.material(k_act), "-dir", ie + 1)
        ops.fix(nb, *fixity)
        # distal block master at C_i and the platform's node there; R_i,2 joint springs between
        nd = b.node(g["C"][i])
        npc = b.node(g["C"][i])
        ops.rigidLink("beam", nP, npc)
        rot_dirs = [4 + k for k in range(3) if k != iq]
        ops.element("zeroLength", b.element_tag(), npc, nd, "-mat", kt, kt, kt, kr, kr,
                    "-dir", 1, 2, 3, *rot_dirs)
        prox.append(nb)
        dist.append(nd)
        # the two members, hinged about n at both ends
        tr = b.transf(n)  # local x = d, y = n × d = p, z = n
        for j in range(2):
            hb = b.node(g["hinge_B"][i, j])
            hc = b.node(g["hinge_C"][i, j])
            ops.rigidLink("beam", nb, hb)
            ops.rigidLink("beam", nd, hc)
            ops.element("elasticBeamColumn", b.element_tag(), hb, hc, sec["EA"], 1.0, 1.0, sec["GJ"],
                        sec["EI_p"], sec["EI_n"], tr, "-releasez", 3)
            if dynamics and lumped:
                half = 0.5 * sec["mu"] * L
                b.add_mass(hb, half)
                b.add_mass(hc, half)
        if dynamics:
            sl, pb, db = bodies["slider"], bodies["proximal_block"], bodies["distal_block"]
            # the slider translates only; its rotational mass is not the block's (R_i,1 between)
            b.add_mass(nb, float(sl["mass"]) + float(pb["mass"]), pb["inertia_diag"])
            b.add_mass(nd, db["mass"], db["inertia_diag"])
    if dynamics:
        b.finish_masses()
    return {"P": nP, "prox": prox, "dist": dist, "geometry": g}


def _setup(system: str = "FullGeneral") -> None:
    ops.constraints("Transformation")
    ops.numberer("Plain")
    ops.system(system)


def _gimme(mck: tuple[float, float, float]) -> np.ndarray:
    """The assembled system matrix m M + c C + k K (Transformation handler), as a dense array."""
    ops.wipeAnalysis()
    _setup()
    ops.algorithm("Linear")
    ops.integrator("GimmeMCK", *map(float, mck))
    ops.analysis("Transient")
    ops.analyze(1, 0.0)  # forms the matrix; the solve of a singular M may fail: irrelevant
    size = ops.systemSize()
    return np.array(ops.printA("-ret"), dtype=float).reshape(size, size)


def coordinate_names(design: Mapping) -> list[str]:
    """Names of the elastodynamic coordinates of orthoglide.md §4, in this model's order."""
    names = ["theta_x", "theta_y", "theta_z", "delta_x", "delta_y", "delta_z"]
    names += [f"alpha_{i + 1}" for i in range(3)]  # proximal block angle about q_i (R_i,1)
    names += [f"gamma_{i + 1}" for i in range(3)]  # distal block angle about q_i relative to the platform
    if design["actuator"]["stiffness"] is not None:
        names += [f"rho_{i + 1}" for i in range(3)]  # slider displacement along e_i
    return names


def elastodynamic_matrices(design: Mapping, P, lumped: bool = False,
                           dynamics: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(K, M) of orthoglide.md §4 in the coordinates of :func:`coordinate_names`, exact.

    Coordinates: the platform's SAD [θ; δ] at the TCP P (6), α_i (the proximal blocks' angles
    about q_i at B_i), γ_i (the distal blocks' angles about q_i at C_i relative to the platform),
    and, with a compliant actuator, ρ_i (the sliders' displacements along e_i).  OpenSees
    assembles K and M (``GimmeMCK``) with rigid links and the single-point constraints exact; the
    R_i,2 joints are imposed exactly by x_OpenSees = T x with the distal block's SAD at C_i
    [θ + γ_i q_i; δ + θ × (C_i − P)] (its joint springs then store nothing).
    Units: K in N/m, N, N·m/rad; M in kg, kg·m, kg·m².  ``dynamics=False``: K only (M zero).
    """
    info = _build_model(design, P, joint_k=(TIE_K, TIE_K), dynamics=dynamics, lumped=lumped)
    g = info["geometry"]
    Ks = _gimme((0.0, 0.0, 1.0))
    Ms = _gimme((1.0, 0.0, 0.0)) if dynamics else np.zeros_like(Ks)
    names = coordinate_names(design)
    nx = len(names)
    T = np.zeros((Ks.shape[0], nx))
    seen = np.zeros(Ks.shape[0], dtype=int)

    def dofs(tag):
        return np.array(ops.nodeDOFs(tag), dtype=int)

    dP = dofs(info["P"])
    if np.any(dP < 0):
        raise RuntimeError("a platform freedom is constrained")
    for k in range(3):
        T[dP[3 + k], k] = 1.0  # rotations
        T[dP[k], 3 + k] = 1.0  # translations
        seen[dP[[k, 3 + k]]] += 1
    compliant = design["actuator"]["stiffness"] is not None
    for i in range(3):
        iq, ie = _axis_index(g["q"][i]), _axis_index(g["e"][i])
        db = dofs(info["prox"][i])
        free = [r for r in range(6) if db[r] >= 0]
        if sorted(free) != sorted([3 + iq] + ([ie] if compliant else [])):
            raise RuntimeError(f"unexpected free freedoms {free} of the proximal block {i}")
        T[db[3 + iq], 6 + i] = 1.0
        seen[db[3 + iq]] += 1
        if compliant:
            T[db[ie], 12 + i] = 1.0
            seen[db[ie]] += 1
        dd = dofs(info["dist"][i])
        if np.any(dd < 0):
            raise RuntimeError("a distal block freedom is constrained")
        r = g["C"][i] - g["P"]
        # translations: δ + θ × r = δ − CPM(r) θ ; rotations: θ + γ q
        T[np.ix_(dd[:3], [0, 1, 2])] = -_cpm(r)
        T[np.ix_(dd[:3], [3, 4, 5])] = np.eye(3)
        T[np.ix_(dd[3:], [0, 1, 2])] = np.eye(3)
        T[dd[3:], 9 + i] = g["q"][i]
        seen[dd] += 1
    ops.wipe()
    if np.any(seen != 1):
        raise RuntimeError("the coordinate map does not cover the OpenSees system exactly once")
    K = T.T @ Ks @ T
    M = T.T @ Ms @ T
    return 0.5 * (K + K.T), 0.5 * (M + M.T)


def _schur(K: np.ndarray, keep) -> np.ndarray:
    keep = np.asarray(keep, dtype=int)
    drop = np.setdiff1d(np.arange(K.shape[0]), keep)
    if drop.size == 0:
        return K[np.ix_(keep, keep)].copy()
    return K[np.ix_(keep, keep)] - K[np.ix_(keep, drop)] @ np.linalg.solve(K[np.ix_(drop, drop)], K[np.ix_(drop, keep)])


def _solve_static() -> None:
    _setup()
    ops.algorithm("Linear")
    ops.integrator("LoadControl", 1.0)
    ops.analysis("Static")
    if ops.analyze(1) != 0:
        raise RuntimeError("OpenSees static analysis failed (singular model?)")


def compliance(design: Mapping, P) -> np.ndarray:
    """6×6 compliance at the TCP from six unit-load static analyses (method="penalty" model).

    Column j: the platform node's SAD [θ; δ] under the j-th unit wrench component [n; f].
    """
    c = np.zeros((6, 6))
    for col in range(6):
        info = _build_model(design, P, joint_k=(PENALTY_T, PENALTY_R))
        ops.timeSeries("Linear", 1)
        ops.pattern("Plain", 1, 1)
        load = [0.0] * 6
        load[_PERM[col]] = 1.0
        ops.load(info["P"], *load)
        _solve_static()
        c[:, col] = np.asarray(ops.nodeDisp(info["P"]))[_PERM]
    ops.wipe()
    return c


def cartesian_stiffness(design: Mapping, P, method: str = "exact") -> np.ndarray:
    """The 6×6 Cartesian stiffness at the TCP P (m), rows/cols [θx θy θz δx δy δz] → [n; f].

    method "exact": the Schur complement onto the platform's SAD of the exact K of
    :func:`elastodynamic_matrices` (symmetric).  "penalty": K = C⁻¹ with C from six unit loads on
    the plain OpenSees model with penalty R_i,2 joints (:func:`compliance`; not symmetrised).
    Blocks K11 N·m/rad, K12 N/rad, K22 N/m.
    """
    if method == "exact":
        K, _M = elastodynamic_matrices(design, P, dynamics=False)
        return _schur(K, range(6))
    if method == "penalty":
        return np.linalg.inv(compliance(design, P))
    raise ValueError(f"unknown method {method!r}")


def natural_frequencies(design: Mapping, P, n: int = 6, lumped: bool = False,
                        method: str = "exact") -> np.ndarray:
    """The n lowest natural frequencies (Hz, ascending) of orthoglide.md §4 at TCP position P.

    Massless members (``lumped``: half of each member's mass at each hinge point, on its block);
    rigid bodies with the masses of ``design["bodies"]``.  method "exact": K v = ω² M v with
    (K, M) of :func:`elastodynamic_matrices`; coordinates without mass (a massless body) are
    condensed statically first (exact for massless freedoms), then scipy ``eigh``.  "penalty":
    OpenSees ``eigen('-fullGenLapack', n)`` on the plain model (penalty R_i,2 joints; massless
    freedoms give infinite eigenvalues, which must not be among the n requested).
    """
    if method == "exact":
        K, M = elastodynamic_matrices(design, P, lumped=lumped)
        massive = np.flatnonzero(np.diag(M) > 0.0)
        if massive.size < n:
            raise ValueError(f"only {massive.size} coordinates carry mass; cannot give {n} frequencies")
        Kc = _schur(K, massive)
        lam = sla.eigh(Kc, M[np.ix_(massive, massive)], eigvals_only=True)[:n]
    elif method == "penalty":
        _build_model(design, P, joint_k=(PENALTY_T_EIGEN, PENALTY_R_EIGEN), dynamics=True, lumped=lumped)
        _setup()
        lam = np.array(ops.eigen("-fullGenLapack", int(n)), dtype=float)
        ops.wipe()
    else:
        raise ValueError(f"unknown method {method!r}")
    if lam.size != n or not np.all(np.isfinite(lam)) or np.any(lam <= 0):
        raise RuntimeError(f"eigen analysis gave {lam}")
    return np.sort(np.sqrt(lam) / (2.0 * math.pi))


# ----------------------------------------------------------------------------------------------
# Results for the lead
# ----------------------------------------------------------------------------------------------

REFERENCE_POSES = [(0.0, 0.0, 0.0), (0.02, -0.03, 0.04), (0.06, 0.0, -0.04), (-0.05, 0.07, 0.02)]
VARIANT_ACTUATOR_STIFFNESS = 2.0e6  # N/m (orthoglide.md §5)


def variant_design(design: Mapping, k_rho: float = VARIANT_ACTUATOR_STIFFNESS) -> dict:
    """The spec's variant: the reference design with compliant actuators k_ρ (N/m)."""
    d = copy.deepcopy(dict(design))
    d["name"] = f"{design.get('name', 'orthoglide')}-variant"
    d["actuator"] = dict(d.get("actuator", {}), stiffness=float(k_rho))
    return d


def reference_results(design, poses) -> dict:
    """JSON-ready results per pose: ρ, diagnostics, K (6×6, exact), its eigenvalues and MODEL.md §5
    indices, the six lowest natural frequencies (Hz; massless members, and lumped), and the
    scaled difference of the plain-OpenSees (penalty, unit-load) K from the exact one."""
    design = load_orthoglide(design)
    out = {"design": design.get("name"), "actuator_stiffness": design["actuator"]["stiffness"],
           "units": "SI; K rows/cols [rx ry rz ux uy uz] -> [mx my mz fx fy fz], F0 Z down, at the TCP",
           "model": "tests/reference/orthoglide_opensees.py (OpenSees, independent reference)", "poses": []}
    for P in poses:
        p = _pose(P)
        rho, ok = inverse_kinematics(design, p)
        row = {"P": p.tolist(), "reachable": bool(ok), "rho": [None if math.isnan(v) else float(v) for v in rho]}
        if ok:
            g = limb_geometry(design, p)
            t0 = time.perf_counter()
            K = cartesian_stiffness(design, p)
            t1 = time.perf_counter()
            f = natural_frequencies(design, p, 6)
            t2 = time.perf_counter()
            fl = natural_frequencies(design, p, 6, lumped=True)
            Kp = cartesian_stiffness(design, p, method="penalty")
            dg = np.sqrt(np.abs(np.diag(K)))
            row.update({"shear_deg": g["shear_deg"].tolist(), "det_d": g["det_d"],
                        "K": K.tolist(), "K_eigenvalues": np.linalg.eigvalsh(K).tolist(),
                        "indices": stiffness_indices(K), "frequencies_hz": f.tolist(),
                        "frequencies_lumped_hz": fl.tolist(),
                        "penalty_model_scaled_difference": float(np.max(np.abs(Kp - K) / np.outer(dg, dg))),
                        "seconds": {"stiffness": t1 - t0, "frequencies": t2 - t1}})
        out["poses"].append(row)
    return out


def _main(argv=None) -> None:
    import argparse

    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description="Independent OpenSees reference results for the Orthoglide")
    ap.add_argument("design", nargs="?", default=os.path.join(here, "orthoglide-reference.json"))
    ap.add_argument("--out", help="write the JSON here (default: stdout)")
    ap.add_argument("--cycle", type=int, default=0, help="also this many samples of the MODEL.md §7 cycle")
    args = ap.parse_args(argv)
    ref = load_orthoglide(args.design)
    poses = list(REFERENCE_POSES)
    if args.cycle:
        poses += [tuple(p) for p in cycle_poses(ref, args.cycle)[1]]
    res = {"reference": reference_results(ref, poses), "variant": reference_results(variant_design(ref), poses)}
    text = json.dumps(res, indent=1)
    if args.out:
        with open(args.out, "w", encoding="utf-8") as fh:
            fh.write(text)
    else:
        print(text)


if __name__ == "__main__":
    _main()
