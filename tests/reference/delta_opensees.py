"""An independent finite-element reference model of the Delta robot (OpenSees, openseespy).

Written from the specification alone (DELTA.md, MODEL.md §1, §2, §7, §10, VALIDATION-NOTES.md);
nothing here imports or mirrors the project's own stiffness code.  It exists so that the
project's generalized-spring implementation can be compared against a conventional frame FE
model of the same structure.

Conventions (MODEL.md §1, DELTA.md §1)
--------------------------------------
* SI units: m, rad, N, kg, s; frequencies in Hz.
* Base frame F0: origin at the base centre in the plane of the motor axes, **Z down**,
  X toward limb 1's motor axis, Y = Z × X.  Limb k (k = 0, 1, 2 here, "1, 2, 3" in DELTA.md)
  at γ_k = 0°, 120°, 240°; u_k = (cos γ_k, sin γ_k, 0), t_k = e_z × u_k.
* A small-amplitude displacement (SAD) is ``[θ; δ]`` (rotations first), a wrench ``[n; f]``
  (moments first); a 6×6 stiffness maps SAD → wrench: ``[[K11 (N·m), K12 (N)], [K12ᵀ, K22 (N/m)]]``.
  OpenSees orders a node's freedoms ``ux uy uz rx ry rz``; everything returned here is
  reordered to ``rx ry rz ux uy uz`` (``_PERM``).

The FE model (DELTA.md §3)
--------------------------
* Upper arm k: one ``elasticBeamColumn`` (Euler–Bernoulli, MODEL.md §2) from B_k to E_k,
  ``geomTransf Linear`` with vecxz = t_k, so the element's local y = t_k × d_a,k = p and local
  z = t_k = n: ``Iz`` = I about n (``width_n`` along n, ``depth_p`` along p), ``Iy`` = I about p.
  Section properties from MODEL.md §10, computed in :func:`section_properties`.
* Actuator k: ``actuator.stiffness`` null → node B_k fully fixed (the arm is clamped to the
  ground).  A number k_θ → the arm's root node has its three translations fixed exactly and
  is joined to a fixed ground node by a ``zeroLength`` element oriented with local x = t_k
  carrying k_θ about t_k.  The two other rotations of the shaft are held rigid either
  *exactly* (statics: a rigid lever along t_k whose tip has two translations fixed, enforced
  with the Lagrange constraint handler) or by a penalty of ``PENALTY_ROT`` N·m/rad (eigen
  analysis, which needs the Transformation handler; the penalty error is ~1e-8 relative).
* Elbow body k and the platform: rigid, as ``rigidLink('beam', master, slave)`` from the
  body's reference node (E_k; the reference point of the platform, the TCP P by default) to
  its ball-centre nodes and to its mass nodes.
* Forearm bars: ``Truss`` elements between the ball centres (A = 1, E = EA of the section), so
  they carry axial force only; a truss has no rotational freedoms, so the bars' idle spins
  never enter the model (its end nodes are rigid-link slaves of the bodies).
* Laminate sections (MODEL.md §10): ``E_x = 1/(t a11)``, ``G_xy = 1/(t a66)`` with
  ``a = A⁻¹`` and A the laminate's membrane (A) matrix from composipy (``LaminateProperty.A``,
  N/m); a tube gets ``EA = 2π r t E_x = 2π r / a11`` with r the mid-line radius.  This is
  *not* ``A11 × circumference`` (that would be the stiffness of a wall prevented from
  contracting in the hoop direction, 20.5 % stiffer for the reference [0/45/−45/0] laminate;
  the full ABD⁻¹ instead of A⁻¹ would give 0.75 % less: MODEL.md §10 says A⁻¹).

Stiffness: six unit-load cases at the reference node give the 6×6 compliance C (columns =
SAD due to a unit wrench component); K = C⁻¹.

Dynamics (DELTA.md §4): members massless (or, ``lumped=True``, half of each member's mass as
a point mass at each of its two end points); each rigid body's mass and principal inertias
are represented exactly by point masses rigidly linked to its reference node: a node at the
centre of mass and three pairs of equal masses at ±d along the principal axes, chosen so that
the set has the body's mass, centre of mass and inertia tensor (a rotated inertia tensor
cannot be given to an OpenSees node, whose ``mass`` is diagonal in global axes).  Eigen
analysis: ``eigen('-fullGenLapack', n)`` (Transformation handler).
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

_spec = importlib.util.find_spec("openseespylinux")
if _spec is not None:  # VALIDATION-NOTES.md: the wheel's LAPACK needs its bundled BLAS loaded first
    _blas = os.path.join(os.path.dirname(_spec.origin), "lib", "libblas.so.3")
    if os.path.exists(_blas):
        ctypes.CDLL(_blas, mode=ctypes.RTLD_GLOBAL)
import openseespy.opensees as ops  # noqa: E402

E_Z = np.array([0.0, 0.0, 1.0])
# OpenSees node freedoms ux uy uz rx ry rz  ->  ours rx ry rz ux uy uz (MODEL.md §1).
_PERM = np.array([3, 4, 5, 0, 1, 2])
# Penalty stiffness (N·m/rad) of the two locked rotations of a compliant actuator's shaft, used
# only where the exact (Lagrange) constraint cannot be (eigen analysis).  Error ~ k_struct/PENALTY_ROT.
PENALTY_ROT = 1.0e12
# Relative margin of the reachability test |K| >= rho of DELTA.md §2 ("to rounding").
_REACH_EPS = 1e-12


# ----------------------------------------------------------------------------------------------
# Input
# ----------------------------------------------------------------------------------------------

def load_delta(path_or_dict) -> dict:
    """Read a Delta design in the interchange format of DELTA.md §5 (``"robot": "delta"``).

    ``path_or_dict``: a path to the JSON file, or an already parsed dict (deep-copied).
    Returns the design dict with ``geometry.tool_offset`` defaulted to 0 and
    ``actuator.stiffness`` defaulted to null (rigid).  Raises ValueError on a non-Delta design
    or a missing/invalid field.
    """
    if isinstance(path_or_dict, Mapping):
        design = copy.deepcopy(dict(path_or_dict))
    else:
        with open(os.fspath(path_or_dict), encoding="utf-8") as fh:
            design = json.load(fh)
    if design.get("robot") != "delta":
        raise ValueError('not a Delta design (DELTA.md §5 needs "robot": "delta")')
    geo = design.get("geometry")
    if not isinstance(geo, Mapping):
        raise ValueError("design has no geometry")
    geo.setdefault("tool_offset", 0.0)
    for key in ("base_radius", "upper_arm", "forearm", "bar_spacing", "platform_radius", "tool_offset"):
        if key not in geo or not isinstance(geo[key], (int, float)):
            raise ValueError(f"geometry.{key} missing or not a number")
        if key in ("upper_arm", "forearm") and geo[key] <= 0:
            raise ValueError(f"geometry.{key} must be positive")
    for key in ("materials", "upper_arm", "forearm"):
        if key not in design:
            raise ValueError(f"design has no {key}")
    design.setdefault("actuator", {}).setdefault("stiffness", None)
    ks = design["actuator"]["stiffness"]
    if ks is not None and not (isinstance(ks, (int, float)) and ks > 0):
        raise ValueError("actuator.stiffness must be null (rigid) or a positive number (N·m/rad)")
    for part in ("upper_arm", "forearm"):
        section_properties(design[part]["section"], design["materials"])  # validates
    return design


def _pose(P) -> np.ndarray:
    """A TCP position (m) from (x, y, z), (x, y, z, 0) or {x, y, z} (DELTA.md §5)."""
    if isinstance(P, Mapping):
        P = [P["x"], P["y"], P["z"], P.get("phi", 0.0)]
    p = np.asarray(P, dtype=float).ravel()
    if p.size == 4:
        if p[3] != 0.0:
            raise ValueError("a Delta platform does not rotate: the fourth pose value must be 0")
        p = p[:3]
    if p.size != 3:
        raise ValueError("a Delta pose is x, y, z")
    return p


def _geometry_params(design: dict) -> tuple[float, float, float, float, float, float]:
    g = design["geometry"]
    return (float(g["base_radius"]), float(g["upper_arm"]), float(g["forearm"]), float(g["bar_spacing"]),
            float(g["platform_radius"]), float(g.get("tool_offset", 0.0)))


def limb_axes(k: int) -> tuple[np.ndarray, np.ndarray]:
    """(u_k, t_k) of limb k = 0, 1, 2 (DELTA.md §1): radial direction and motor-axis direction."""
    g = 2.0 * math.pi * k / 3.0
    u = np.array([math.cos(g), math.sin(g), 0.0])
    return u, np.cross(E_Z, u)


# ----------------------------------------------------------------------------------------------
# Kinematics (DELTA.md §2) and the test cycle (MODEL.md §7)
# ----------------------------------------------------------------------------------------------

def inverse_kinematics(design: dict, P) -> tuple[np.ndarray, bool]:
    """Closed-form inverse kinematics of DELTA.md §2 (elbow-out branch).

    P: TCP position (m), shape (3,), in F0.  Returns (theta, reachable): theta shape (3,) in rad,
    measured from the horizontal u_k, positive downward (+Z), wrapped to (−π, π]; NaN for a limb
    that cannot reach.  reachable is False when |K| ≥ ρ for any limb.
    """
    R, La, Lb, _w, r, h = _geometry_params(design)
    p = _pose(P)
    pc = p - h * E_Z
    theta = np.full(3, np.nan)
    ok = True
    for k in range(3):
        u, _t = limb_axes(k)
        D = pc + r * u - R * u
        a, c = float(D @ u), float(D @ E_Z)
        rho = math.hypot(a, c)
        K = (float(D @ D) + La * La - Lb * Lb) / (2.0 * La)
        if rho == 0.0 or abs(K) >= rho * (1.0 - _REACH_EPS):
            ok = False
            continue
        th = math.atan2(c, a) - math.acos(K / rho)
        theta[k] = math.atan2(math.sin(th), math.cos(th))  # wrap to (−π, π]
    return theta, ok


def delta_geometry(design: dict, P) -> dict:
    """Points and directions of the Delta at TCP position P (m), DELTA.md §1–2.

    Returns arrays (rows = limbs 0..2): ``theta`` (3,), ``u``, ``t``, ``B``, ``d_a``, ``E``,
    ``C`` (3, 3), ``elbow_balls``, ``platform_balls`` (3, 2, 3) for σ = +1, −1, ``bar_dir`` (3, 3)
    (unit vectors from elbow ball to platform ball), and ``P``, ``Pc`` (3,).
    Raises ValueError if the pose is unreachable.
    """
    R, La, _Lb, w, r, h = _geometry_params(design)
    p = _pose(P)
    theta, ok = inverse_kinematics(design, p)
    if not ok:
        raise ValueError(f"pose {p.tolist()} is not reachable (DELTA.md §2)")
    pc = p - h * E_Z
    out = {k: np.zeros((3, 3)) for k in ("u", "t", "B", "d_a", "E", "C", "bar_dir")}
    out["elbow_balls"] = np.zeros((3, 2, 3))
    out["platform_balls"] = np.zeros((3, 2, 3))
    for k in range(3):
        u, t = limb_axes(k)
        B = R * u
        da = math.cos(theta[k]) * u + math.sin(theta[k]) * E_Z
        E = B + La * da
        C = pc + r * u
        out["u"][k], out["t"][k], out["B"][k], out["d_a"][k], out["E"][k], out["C"][k] = u, t, B, da, E, C
        for i, s in enumerate((1.0, -1.0)):
            out["elbow_balls"][k, i] = E + s * 0.5 * w * t
            out["platform_balls"][k, i] = C + s * 0.5 * w * t
        bar = C - E
        out["bar_dir"][k] = bar / np.linalg.norm(bar)
    out["theta"], out["P"], out["Pc"] = theta, p, pc
    return out


def _smooth(x):
    """S(x) = 10x³ − 15x⁴ + 6x⁵ (MODEL.md §7)."""
    return 10 * x**3 - 15 * x**4 + 6 * x**5


def _smooth_integral(x):
    """∫₀ˣ S = 2.5x⁴ − 3x⁵ + x⁶ (∫₀¹ S = 1/2)."""
    return 2.5 * x**4 - 3 * x**5 + x**6


def cycle_offsets(t) -> tuple[np.ndarray, np.ndarray]:
    """y(t) (m) and w(t) (−) of the MODEL.md §7 cycle at times t (s, 0 ≤ t ≤ 0.5).

    First half t ∈ [0, 0.25], τ = 0.05 s: w = S(t/τ), 1, S((0.25 − t)/τ); y from −0.15 m with
    velocity V σ(t), V = 0.3/(0.25 − τ) = 1.5 m/s; the second half mirrors the first
    (y(0.5 − t) = y(t), w likewise).
    """
    tt = np.atleast_1d(np.asarray(t, dtype=float))
    if np.any(tt < -1e-15) or np.any(tt > 0.5 + 1e-15):
        raise ValueError("cycle time outside [0, 0.5] s")
    half, tau = 0.25, 0.05
    V = 0.3 / (half - tau)
    s = np.where(tt > half, 0.5 - tt, tt)  # fold the second half onto the first
    s = np.clip(s, 0.0, half)
    y = np.empty_like(s)
    w = np.empty_like(s)
    a = s < tau
    b = (s >= tau) & (s <= half - tau)
    c = s > half - tau
    y[a] = -0.15 + V * tau * _smooth_integral(s[a] / tau)
    w[a] = _smooth(s[a] / tau)
    y[b] = -0.15 + V * (0.5 * tau + (s[b] - tau))
    w[b] = 1.0
    y[c] = 0.15 - V * tau * _smooth_integral((half - s[c]) / tau)
    w[c] = _smooth((half - s[c]) / tau)
    return y, w


def cycle_poses(design: dict, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The MODEL.md §7 test cycle for a Delta (DELTA.md §4), without rotation.

    n ≥ 2 samples t_i = 0.5 i/(n − 1) s (both ends included).  Returns (t (n,) in s,
    P (n, 3) in m) with x = x_ref, y = y_ref + y(t), z = z_ref − 0.025 w(t) (up is −Z), from the
    design's ``reference_pose``.
    """
    if n < 2:
        raise ValueError("a cycle needs n >= 2 samples")
    ref = design["reference_pose"]
    t = 0.5 * np.arange(n) / (n - 1)
    y, w = cycle_offsets(t)
    P = np.column_stack([np.full(n, float(ref["x"])), float(ref["y"]) + y, float(ref["z"]) - 0.025 * w])
    return t, P


# ----------------------------------------------------------------------------------------------
# Sections (MODEL.md §10)
# ----------------------------------------------------------------------------------------------

def laminate_A(layup, ply: dict) -> np.ndarray:
    """Membrane (A) matrix (N/m, 3×3, engineering shear) of a laminate from composipy.

    layup: ply angles in degrees from the member axis, bottom ply first; ply: a ``"kind": "ply"``
    material (E1, E2, G12, nu12 in SI, t ply thickness in m).
    """
    from composipy import LaminateProperty, OrthotropicMaterial

    mat = OrthotropicMaterial(float(ply["E1"]), float(ply["E2"]), float(ply["nu12"]), float(ply["G12"]),
                              float(ply["t"]))
    lam = LaminateProperty([float(a) for a in layup], mat)
    return np.array(lam.A, dtype=float)


def section_properties(section: dict, materials: dict) -> dict:
    """Stiffness and mass of a member section by the formulas of MODEL.md §10.

    Returns EA (N), GJ (N·m²), EI_n and EI_p (N·m², bending about the section's n and p axes,
    i.e. ``width_n`` along n, ``depth_p`` along p) and mass per length ``mu`` (kg/m); laminate
    kinds also E_x, G_xy (Pa) and the wall t (m).
    """
    kind = section.get("kind")
    mat = materials.get(section.get("material"))
    if mat is None:
        raise ValueError(f"section material {section.get('material')!r} not in materials")
    if kind in ("round", "rect_tube"):
        if mat.get("kind") != "isotropic":
            raise ValueError(f"{kind} needs an isotropic material")
        E, G, rho = float(mat["E"]), float(mat["G"]), float(mat["rho"])
        if kind == "round":
            D = float(section["diameter"])
            A, J = math.pi * D**2 / 4, math.pi * D**4 / 32
            In = Ip = math.pi * D**4 / 64
        else:
            b, h, t = float(section["width_n"]), float(section["depth_p"]), float(section["wall"])
            if not (0 < 2 * t < min(b, h)):
                raise ValueError("rect_tube wall too thick")
            bi, hi = b - 2 * t, h - 2 * t
            A = b * h - bi * hi
            In = (b * h**3 - bi * hi**3) / 12.0  # about n: depth h along p
            Ip = (h * b**3 - hi * bi**3) / 12.0  # about p: width b along n
            Am, Sm = (b - t) * (h - t), 2 * (b - t) + 2 * (h - t)
            J = 4 * Am**2 * t / Sm  # Bredt, mid-line
        return {"EA": E * A, "GJ": G * J, "EI_n": E * In, "EI_p": E * Ip, "mu": rho * A}
    if kind in ("laminate_tube", "laminate_box"):
        if mat.get("kind") != "ply":
            raise ValueError(f"{kind} needs a ply material")
        layup = list(section["layup"])
        if not layup:
            raise ValueError("empty layup")
        t = len(layup) * float(mat["t"])
        a = np.linalg.inv(laminate_A(layup, mat))
        Ex, Gxy = 1.0 / (t * float(a[0, 0])), 1.0 / (t * float(a[2, 2]))
        if kind == "laminate_tube":
            D = float(section["diameter"])
            if not 0 < t < D / 2:
                raise ValueError("laminate tube wall too thick")
            r = (D - t) / 2
            area = 2 * math.pi * r * t
            EA, EI, GJ = area * Ex, math.pi * r**3 * t * Ex, 2 * math.pi * r**3 * t * Gxy
            out = {"EA": EA, "GJ": GJ, "EI_n": EI, "EI_p": EI}
        else:
            b, h = float(section["width_n"]), float(section["depth_p"])
            bp, hp = b - t, h - t
            if bp <= 0 or hp <= 0:
                raise ValueError("laminate box wall too thick")
            area = 2 * (bp + hp) * t
            out = {"EA": area * Ex,
                   "EI_n": Ex * (t * hp**3 / 6 + bp * t * hp**2 / 2),
                   "EI_p": Ex * (t * bp**3 / 6 + hp * t * bp**2 / 2),
                   "GJ": Gxy * 4 * (bp * hp) ** 2 * t / (2 * bp + 2 * hp)}
        out.update({"mu": float(mat["rho"]) * area, "E_x": Ex, "G_xy": Gxy, "t": t})
        return {key: float(val) for key, val in out.items()}
    raise ValueError(f"unknown section kind {kind!r}")


# ----------------------------------------------------------------------------------------------
# Rigid-body masses as point masses
# ----------------------------------------------------------------------------------------------

def _rigid_body_point_masses(mass: float, com: np.ndarray, axes: np.ndarray, inertia_diag) -> list:
    """Point masses [(position (3,), mass)] with the body's mass, centre of mass and inertia.

    axes: rows are the principal axes (unit, orthogonal), inertia_diag the principal moments
    (kg·m²) about the centre of mass ``com``.  Three pairs m_i/2 at com ± d a_i give the inertia
    Σ m_i d² (1 − a_i a_iᵀ), so m_i d² = (I_j + I_k − I_i)/2; d² = ΣI/m puts half the mass in
    the pairs and the rest at com.
    """
    mom = np.asarray(inertia_diag, dtype=float)
    if mass <= 0:
        raise ValueError("a body's mass must be positive")
    if np.any(mom < 0):
        raise ValueError("negative principal inertia")
    total = float(mom.sum())
    if total == 0.0:
        return [(com, mass)]
    d2 = total / mass
    mi = np.array([(mom[1] + mom[2] - mom[0]), (mom[0] + mom[2] - mom[1]), (mom[0] + mom[1] - mom[2])]) / (2 * d2)
    if np.any(mi < -1e-12 * mass):
        raise ValueError("principal inertias violate the triangle inequality (not a physical body)")
    d = math.sqrt(d2)
    pts = [(com, mass - float(mi.sum()))]
    for i in range(3):
        if mi[i] > 0:
            for s in (1.0, -1.0):
                pts.append((com + s * d * axes[i], 0.5 * float(mi[i])))
    return pts


def body_mass_matrix(mass: float, com_offset, inertia_global) -> np.ndarray:
    """6×6 mass matrix of a rigid body referred to its reference point A, SAD [θ; δ_A].

    com_offset c = r_G − r_A (m); inertia_global the 3×3 inertia about G in F0 axes (kg·m²).
    T = ½ m |δ̇_A + θ̇ × c|² + ½ θ̇ᵀ I_G θ̇ gives [[I_G − m ĉ ĉ, m ĉ], [−m ĉ, m 1]] (ĉ = CPM(c)).
    """
    c = np.asarray(com_offset, dtype=float)
    C = _cpm(c)
    M = np.zeros((6, 6))
    M[:3, :3] = np.asarray(inertia_global) - mass * C @ C
    M[:3, 3:] = mass * C
    M[3:, :3] = -mass * C
    M[3:, 3:] = mass * np.eye(3)
    return M


def _cpm(v) -> np.ndarray:
    """Cross-product matrix: CPM(v) x = v × x."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def transfer(r_from, r_to) -> np.ndarray:
    """SAD transfer W (6×6) on one body from point A = r_from to B = r_to (MODEL.md §1, (3.10)).

    u_B = W u_A, W = [[1, 0], [−CPM(r_B − r_A), 1]], i.e. δ_B = δ_A + θ × (r_B − r_A).
    A stiffness known at B is referred to A as K_A = Wᵀ K_B W.
    """
    W = np.eye(6)
    W[3:, :3] = -_cpm(np.asarray(r_to, dtype=float) - np.asarray(r_from, dtype=float))
    return W


# ----------------------------------------------------------------------------------------------
# The OpenSees model
# ----------------------------------------------------------------------------------------------

class _Builder:
    """Creates OpenSees objects with running tags."""

    def __init__(self) -> None:
        ops.wipe()
        ops.model("basic", "-ndm", 3, "-ndf", 6)
        self.n = self.e = self.m = self.t = 0
        self.node_mass: dict[int, float] = {}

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

    def add_mass(self, tag: int, m: float) -> None:
        self.node_mass[tag] = self.node_mass.get(tag, 0.0) + float(m)

    def point_mass(self, master: int, master_xyz, xyz, m: float) -> None:
        """A translational point mass at xyz on the rigid body of master node ``master``."""
        if m == 0.0:
            return
        if np.linalg.norm(np.asarray(xyz) - np.asarray(master_xyz)) < 1e-14:
            self.add_mass(master, m)
        else:
            s = self.node(xyz)
            ops.rigidLink("beam", master, s)
            self.add_mass(s, m)

    def finish_masses(self) -> None:
        for tag, m in self.node_mass.items():
            ops.mass(tag, m, m, m, 0.0, 0.0, 0.0)


def _build_model(design: dict, P, at=None, *, dynamics: bool = False, lumped: bool = False,
                 actuator_model: str = "exact") -> dict:
    """Build the OpenSees model of DELTA.md §3 at TCP position P (m).

    at: the point (m) where the platform's reference (master) node sits (default the TCP P).
    dynamics: add the bodies' masses (DELTA.md §4); lumped: plus half of each member's mass as a
    point mass at each end.  actuator_model: "exact" (Lagrange-enforced shaft constraint) or
    "penalty" (PENALTY_ROT on the shaft's two locked rotations); irrelevant for rigid actuators.
    Returns {"ref": platform node, "elbows": [E-node × 3], "handler": constraint handler name,
    "geometry": delta_geometry(...)}.
    """
    g = delta_geometry(design, P)
    ref_xyz = g["P"] if at is None else np.asarray(at, dtype=float)
    arm = section_properties(design["upper_arm"]["section"], design["materials"])
    bar = section_properties(design["forearm"]["section"], design["materials"])
    k_act = design.get("actuator", {}).get("stiffness")
    La, Lb = _geometry_params(design)[1:3]
    b = _Builder()
    handler = "Transformation"
    ref = b.node(ref_xyz)
    bar_mat = b.material(bar["EA"])  # truss with A = 1: E carries EA (N)
    elbows = []
    for k in range(3):
        u, t = g["u"][k], g["t"][k]
        nb = b.node(g["B"][k])
        ne = b.node(g["E"][k])
        elbows.append(ne)
        if k_act is None:
            ops.fix(nb, 1, 1, 1, 1, 1, 1)
        else:
            ops.fix(nb, 1, 1, 1, 0, 0, 0)  # the shaft's translations: exact
            ground = b.node(g["B"][k])
            ops.fix(ground, 1, 1, 1, 1, 1, 1)
            ele = b.element_tag()
            if actuator_model == "exact":
                ops.element("zeroLength", ele, ground, nb, "-mat", b.material(k_act), "-dir", 4,
                            "-orient", *t, *u)
                # a rigid lever along t_k: fixing its tip's displacement along e_z and along the
                # global horizontal axis closest to u_k leaves the shaft only the rotation about t_k
                tip = b.node(g["B"][k] + La * t)
                ops.rigidLink("beam", nb, tip)
                if abs(u[0]) >= abs(u[1]):
                    ops.fix(tip, 1, 0, 1, 0, 0, 0)
                else:
                    ops.fix(tip, 0, 1, 1, 0, 0, 0)
                handler = "Lagrange"
            elif actuator_model == "penalty":
                kr = b.material(PENALTY_ROT)
                ops.element("zeroLength", ele, ground, nb, "-mat", b.material(k_act), kr, kr,
                            "-dir", 4, 5, 6, "-orient", *t, *u)
            else:
                raise ValueError(f"unknown actuator_model {actuator_model!r}")
        # upper arm: local x = d_a, vecxz = t_k -> local y = t × d_a = p, local z = n = t_k
        tr = b.transf(t)
        ops.element("elasticBeamColumn", b.element_tag(), nb, ne, arm["EA"], 1.0, 1.0, arm["GJ"],
                    arm["EI_p"], arm["EI_n"], tr)
        for i in range(2):
            ni = b.node(g["elbow_balls"][k, i])
            nj = b.node(g["platform_balls"][k, i])
            ops.rigidLink("beam", ne, ni)
            ops.rigidLink("beam", ref, nj)
            ops.element("Truss", b.element_tag(), ni, nj, 1.0, bar_mat)
            if dynamics and lumped:
                b.add_mass(ni, 0.5 * bar["mu"] * Lb)
                b.add_mass(nj, 0.5 * bar["mu"] * Lb)
        if dynamics:
            body = design["bodies"]["elbow"]
            axes = np.array([u, t, E_Z])
            com = g["E"][k] + np.asarray(body["com"], dtype=float) @ axes
            for xyz, m in _rigid_body_point_masses(float(body["mass"]), com, axes, body["inertia_diag"]):
                b.point_mass(ne, g["E"][k], xyz, m)
            if lumped:  # half the arm at E_k (the half at B_k sits on the shaft axis: no effect)
                b.add_mass(ne, 0.5 * arm["mu"] * La)
    if dynamics:
        body = design["bodies"]["platform"]
        com = g["Pc"] + np.asarray(body["com"], dtype=float)
        for xyz, m in _rigid_body_point_masses(float(body["mass"]), com, np.eye(3), body["inertia_diag"]):
            b.point_mass(ref, ref_xyz, xyz, m)
        b.finish_masses()
    return {"ref": ref, "elbows": elbows, "handler": handler, "geometry": g}


def _solve_static(handler: str) -> None:
    ops.constraints(handler)
    ops.numberer("Plain")
    ops.system("FullGeneral")
    ops.algorithm("Linear")
    ops.integrator("LoadControl", 1.0)
    ops.analysis("Static")
    if ops.analyze(1) != 0:
        raise RuntimeError("OpenSees static analysis failed (singular model?)")


def compliance(design: dict, P, at=None, actuator_model: str = "exact") -> np.ndarray:
    """6×6 compliance (SAD [θ; δ] per unit wrench [n; f]) of the platform at ``at`` (default P).

    Six unit-load cases on the OpenSees model; column j is the SAD of the platform reference
    node under the j-th unit wrench component.  Units: rad/(N·m), rad/N, m/(N·m), m/N.
    """
    c = np.zeros((6, 6))
    for col in range(6):
        info = _build_model(design, P, at, actuator_model=actuator_model)
        ops.timeSeries("Linear", 1)
        ops.pattern("Plain", 1, 1)
        load = [0.0] * 6
        load[col] = 1.0
        ops.load(info["ref"], *load)
        _solve_static(info["handler"])
        c[:, col] = ops.nodeDisp(info["ref"])
    ops.wipe()
    return c[np.ix_(_PERM, _PERM)]


def cartesian_stiffness(design: dict, P, at=None, actuator_model: str = "exact") -> np.ndarray:
    """The 6×6 Cartesian stiffness of DELTA.md §4 at the TCP P (or at the platform point ``at``).

    P: TCP position (m) in F0.  Returns K (6×6): rows/columns [θx θy θz δx δy δz], K = C⁻¹ with C
    from :func:`compliance` (not symmetrised; symmetric to round-off).  Blocks K11 N·m/rad,
    K12 N/rad = N·m/m, K22 N/m (MODEL.md §1).
    """
    return np.linalg.inv(compliance(design, P, at, actuator_model))


def stiffness_indices(K: np.ndarray) -> dict:
    """MODEL.md §5 indices of a 6×6 K: κ_t (N), κ_r (N·m), λ_min(K22) (N/m), λ_min(K11) (N·m/rad)."""
    K11, K12, K22 = K[:3, :3], K[:3, 3:], K[3:, 3:]
    return {"kappa_t": float(math.sqrt(np.linalg.eigvalsh(K12.T @ K12 + K22 @ K22)[0])),
            "kappa_r": float(math.sqrt(np.linalg.eigvalsh(K11 @ K11 + K12 @ K12.T)[0])),
            "lambda_min_K22": float(np.linalg.eigvalsh(0.5 * (K22 + K22.T))[0]),
            "lambda_min_K11": float(np.linalg.eigvalsh(0.5 * (K11 + K11.T))[0])}


def natural_frequencies(design: dict, P, n: int = 6, lumped: bool = False) -> np.ndarray:
    """The n lowest natural frequencies (Hz, ascending) of DELTA.md §4 at TCP position P (m).

    Massless members (``lumped=True``: half of each member's mass at each end), rigid elbow
    bodies and platform with the masses of ``design["bodies"]``; OpenSees
    ``eigen('-fullGenLapack', n)`` on the Transformation-handled model (a compliant actuator's
    shaft: ``actuator_model="penalty"``; its massless rotations give infinite eigenvalues only).
    """
    _build_model(design, P, dynamics=True, lumped=lumped, actuator_model="penalty")
    ops.constraints("Transformation")
    ops.numberer("Plain")
    ops.system("FullGeneral")
    lam = np.array(ops.eigen("-fullGenLapack", int(n)), dtype=float)
    ops.wipe()
    if lam.size != n or not np.all(np.isfinite(lam)) or np.any(lam <= 0):
        raise RuntimeError(f"eigen analysis gave {lam}")
    return np.sort(np.sqrt(lam) / (2.0 * math.pi))


def _gimme(mck: tuple[float, float, float]) -> np.ndarray:
    ops.wipeAnalysis()
    ops.constraints("Transformation")
    ops.numberer("Plain")
    ops.system("FullGeneral")
    ops.algorithm("Linear")
    ops.integrator("GimmeMCK", *mck)
    ops.analysis("Transient")
    ops.analyze(1, 0.0)  # forms the matrix (the solve may fail for a singular M: irrelevant)
    size = ops.systemSize()
    return np.array(ops.printA("-ret"), dtype=float).reshape(size, size)


def elastodynamic_matrices(design: dict, P, lumped: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """The 24×24 (K, M) of DELTA.md §4 as assembled by OpenSees, in our ordering.

    Coordinates: the SADs [θ; δ] of elbow bodies 0, 1, 2 (referred to E_k) and of the platform
    (referred to the TCP P), 6 each.  Other freedoms (a compliant actuator's shaft rotations,
    massless) are condensed out of K by a Schur complement.  K in N/m, N, N·m; M in kg, kg·m,
    kg·m².  Diagnostic for the mass model and the eigen analysis.
    """
    info = _build_model(design, P, dynamics=True, lumped=lumped, actuator_model="penalty")
    Kf = _gimme((0.0, 0.0, 1.0))
    Mf = _gimme((1.0, 0.0, 0.0))
    idx = []
    for tag in [*info["elbows"], info["ref"]]:
        dofs = np.array(ops.nodeDOFs(tag), dtype=int)
        idx.extend(dofs[_PERM].tolist())
    ops.wipe()
    idx = np.array(idx)
    if np.any(idx < 0):
        raise RuntimeError("a body freedom is constrained")
    rest = np.setdiff1d(np.arange(Kf.shape[0]), idx)
    if np.any(np.abs(Mf[np.ix_(rest, rest)]) > 0) or np.any(np.abs(Mf[np.ix_(idx, rest)]) > 0):
        raise RuntimeError("a condensed freedom carries mass")
    K = Kf[np.ix_(idx, idx)]
    if rest.size:
        K = K - Kf[np.ix_(idx, rest)] @ np.linalg.solve(Kf[np.ix_(rest, rest)], Kf[np.ix_(rest, idx)])
    return K, Mf[np.ix_(idx, idx)]


# ----------------------------------------------------------------------------------------------
# Results for the lead
# ----------------------------------------------------------------------------------------------

REFERENCE_POSES = [(0.0, 0.0, 0.75), (0.1, 0.0, 0.8), (-0.05, 0.1, 0.8), (0.0, -0.15, 0.7),
                   (0.12, 0.12, 0.85), (0.0, 0.0, 0.9)]


def second_design(design: dict) -> dict:
    """The brief's second design: the reference with actuator.stiffness = 2.0e4 N·m/rad,
    tool_offset h = 0.05 m and upper-arm section depth_p = 0.060 m."""
    d = copy.deepcopy(design)
    d["name"] = f"{design.get('name', 'delta')}-variant"
    d["actuator"]["stiffness"] = 2.0e4
    d["geometry"]["tool_offset"] = 0.05
    d["upper_arm"]["section"]["depth_p"] = 0.06
    return d


def reference_results(design: dict, poses) -> dict:
    """JSON-ready results per pose: θ (rad, deg), K (6×6), its eigenvalues and MODEL.md §5
    indices, and the six lowest natural frequencies (Hz; massless members, and lumped)."""
    design = load_delta(design)
    out = {"design": design.get("name"), "units": "SI; K rows/cols [rx ry rz ux uy uz], F0 Z down",
           "model": "tests/reference/delta_opensees.py (OpenSees, independent reference)", "poses": []}
    for P in poses:
        p = _pose(P)
        theta, ok = inverse_kinematics(design, p)
        row = {"P": p.tolist(), "reachable": bool(ok), "theta_rad": theta.tolist(),
               "theta_deg": np.degrees(theta).tolist()}
        if ok:
            t0 = time.perf_counter()
            K = cartesian_stiffness(design, p)
            t1 = time.perf_counter()
            f = natural_frequencies(design, p, 6)
            t2 = time.perf_counter()
            fl = natural_frequencies(design, p, 6, lumped=True)
            row.update({"K": K.tolist(), "K_eigenvalues": np.linalg.eigvalsh(0.5 * (K + K.T)).tolist(),
                        "indices": stiffness_indices(K), "frequencies_hz": f.tolist(),
                        "frequencies_lumped_hz": fl.tolist(),
                        "seconds": {"stiffness": t1 - t0, "frequencies": t2 - t1}})
        out["poses"].append(row)
    return out


def _main(argv=None) -> None:
    import argparse

    here = os.path.dirname(os.path.abspath(__file__))
    default = os.path.normpath(os.path.join(here, "..", "..", "..", "shared", "design", "delta-reference.json"))
    ap = argparse.ArgumentParser(description="Independent OpenSees reference results for the Delta")
    ap.add_argument("design", nargs="?", default=default)
    ap.add_argument("--out", help="write the JSON here (default: stdout)")
    args = ap.parse_args(argv)
    ref = load_delta(args.design)
    res = {"reference": reference_results(ref, REFERENCE_POSES),
           "variant": reference_results(second_design(ref), REFERENCE_POSES)}
    text = json.dumps(res, indent=1)
    if args.out:
        with open(args.out, "w", encoding="utf-8") as fh:
            fh.write(text)
    else:
        print(text)


if __name__ == "__main__":
    _main()
