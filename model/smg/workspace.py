"""Workspace volume of the SMG (MODEL.md §9, thesis Ch. 5).

The volume of platform positions P at φ = 0 that both limbs reach within the joint
limits below.  The limits (`WorkspaceLimits`, defaults in `model/data/workspace.json`)
bound, in each limb's plane, the elbow angle D = θJ2 − θJ3 between the proximal and distal
links (equivalently the distance d from O_J1 to the distal pivot O_J3:
``d² = l2² + l3² + 2 l2 l3 cos D``) and the elevation β of the line O_J1 → O_J3 below the
horizontal (positive downward, as θ); θJ1 turns freely.  (O_J3 is the wrist point A_J for
limb I; limb II's A_II lies w_II further along u_II.)  So each limb's wrist points form
an annular sector in its plane, and at each height:

* limb J's wrist points at height v below O_J1 lie at a horizontal distance
  ``ρ = l1 + w_J + r`` from the base axis, r in the interval where the line v crosses the
  sector: ``[max(√(d_min² − v²), v cot β_max), min(√(d_max² − v²), v cot β_min)]``
  (0 < β_min ≤ β_max < 90°), one interval;
* with φ = 0 the platform point is P = A_I + a_I x̂ + h e_z = A_II − a_II x̂ + h e_z, so P's
  horizontal positions are an annulus about O_I0 + a_I x̂ (limb I) and one about
  O_II0 − a_II x̂ (limb II);
* the slice's area is that of the two annuli's intersection, by inclusion–exclusion of
  four circle–circle lens areas,

and the volume is the integral of the slice area over the height: Gauss–Legendre on
`NODES` nodes between the heights where both limbs have wrist points.
:func:`workspace_volume_grid` counts grid points through the inverse kinematics
instead: the independent reference of the tests.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cache, lru_cache
from importlib import resources

import numpy as np

from .kinematics import GeometryArrays, inverse_kinematics

__all__ = ["WorkspaceLimits", "default_limits", "workspace_volume", "workspace_volume_grid", "lens_area",
           "within_limits"]

#: Gauss–Legendre nodes for the height integral (the slice area is piecewise smooth).
NODES = 96


@dataclass(frozen=True)
class WorkspaceLimits:
    """Joint limits of the workspace (degrees): elbow D = θ2 − θ3 and elevation β."""

    elbow_min_deg: float
    elbow_max_deg: float
    elevation_min_deg: float
    elevation_max_deg: float

    def __post_init__(self):
        if not 0 <= self.elbow_min_deg < self.elbow_max_deg <= 180:
            raise ValueError("workspace limits: need 0 ≤ elbow_min_deg < elbow_max_deg ≤ 180")
        if not 0 < self.elevation_min_deg < self.elevation_max_deg < 90:
            raise ValueError("workspace limits: need 0 < elevation_min_deg < elevation_max_deg < 90")


@cache
def default_limits() -> WorkspaceLimits:
    """The documented default limits (model/data/workspace.json)."""
    data = json.loads(resources.files("model").joinpath("data", "workspace.json").read_text(encoding="utf-8"))
    return WorkspaceLimits(**{k: v for k, v in data["limits"].items()})


def lens_area(r1, r2, d) -> np.ndarray:
    """Area of the intersection of two disks of radii r1, r2 with centres d apart (arrays)."""
    r1, r2, d = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (r1, r2, d)))
    r1 = np.maximum(r1, 0.0)
    r2 = np.maximum(r2, 0.0)
    small = np.minimum(r1, r2)
    out = np.where(d <= np.abs(r1 - r2), np.pi * small**2, 0.0)
    part = (d < r1 + r2) & (d > np.abs(r1 - r2))
    with np.errstate(invalid="ignore", divide="ignore"):
        dd = np.where(part, d, 1.0)
        a1 = np.arccos(np.clip((dd**2 + r1**2 - r2**2) / (2 * dd * np.where(r1 > 0, r1, 1.0)), -1, 1))
        a2 = np.arccos(np.clip((dd**2 + r2**2 - r1**2) / (2 * dd * np.where(r2 > 0, r2, 1.0)), -1, 1))
        tri = 0.5 * np.sqrt(np.maximum((-dd + r1 + r2) * (dd + r1 - r2) * (dd - r1 + r2) * (dd + r1 + r2), 0.0))
    return np.where(part, r1**2 * a1 + r2**2 * a2 - tri, out)


def _reach(g: GeometryArrays, lim: WorkspaceLimits):
    d2 = lambda deg: g.l2**2 + g.l3**2 + 2 * g.l2 * g.l3 * np.cos(np.radians(deg))  # noqa: E731
    dmin = np.sqrt(np.maximum(d2(lim.elbow_max_deg), 0.0))
    dmax = np.sqrt(d2(lim.elbow_min_deg))
    return dmin, dmax, np.radians(lim.elevation_min_deg), np.radians(lim.elevation_max_deg)


def _radial_interval(v, dmin, dmax, bmin, bmax):
    """r-interval [lo, hi] of the sector at height v > 0 below O_J1 (empty when lo > hi)."""
    with np.errstate(invalid="ignore"):
        lo = np.maximum(np.sqrt(np.maximum(dmin**2 - v**2, 0.0)), v / np.tan(bmax))
        hi = np.minimum(np.sqrt(np.maximum(dmax**2 - v**2, 0.0)), v / np.tan(bmin))
    ok = (v > 0) & (v < dmax * np.sin(bmax)) & (lo < hi)
    return lo, hi, ok


@lru_cache(maxsize=16)
def _gauss_legendre(nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights on [−1, 1] (computed once per count: an eigenproblem)."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    x.flags.writeable = False
    w.flags.writeable = False
    return x, w


def workspace_volume(g: GeometryArrays, limits: WorkspaceLimits | None = None, nodes: int = NODES) -> np.ndarray:
    """Workspace volume (m³) of each design: (...) for geometry arrays (...)."""
    lim = limits or default_limits()
    dmin, dmax, bmin, bmax = (np.asarray(x, dtype=float)[..., None] for x in _reach(g, lim))
    col = lambda x: np.asarray(x, dtype=float)[..., None]  # noqa: E731
    # heights of P: v = z_P − h − a1 (the same for both limbs) in (0, dmax sin βmax)
    top = col(np.asarray(dmax)[..., 0] * np.sin(np.asarray(bmax)[..., 0]))
    bottom = col(np.asarray(dmin)[..., 0] * np.sin(np.asarray(bmin)[..., 0])) * 0.0
    x, w = _gauss_legendre(nodes)
    v = bottom + (top - bottom) * (x + 1) / 2  # (..., nodes)
    lo, hi, ok = _radial_interval(v, dmin, dmax, bmin, bmax)
    c_i = col(g.l1)
    c_ii = col(g.l1) + col(g.w_II)
    in_i, out_i = np.maximum(c_i + lo, 0.0), c_i + hi
    in_ii, out_ii = np.maximum(c_ii + lo, 0.0), c_ii + hi
    dist = np.abs(col(g.l0) - col(g.a_II) - col(g.a_I))  # between the two annuli's centres
    area = (lens_area(out_i, out_ii, dist) - lens_area(out_i, in_ii, dist) - lens_area(in_i, out_ii, dist)
            + lens_area(in_i, in_ii, dist))
    area = np.where(ok, np.maximum(area, 0.0), 0.0)
    return np.sum(area * w, axis=-1) * (top - bottom)[..., 0] / 2


def within_limits(g: GeometryArrays, theta, limits: WorkspaceLimits | None = None) -> np.ndarray:
    """Whether joint angles (..., 2, ≥3) respect the workspace limits, per limb (..., 2)."""
    lim = limits or default_limits()
    theta = np.asarray(theta, dtype=float)
    t2, t3 = theta[..., 1], theta[..., 2]
    elbow = np.degrees(t2 - t3)
    l2 = np.asarray(g.l2, dtype=float)[..., None]
    l3 = np.asarray(g.l3, dtype=float)[..., None]
    r = l2 * np.cos(t2) + l3 * np.cos(t3)
    v = l2 * np.sin(t2) + l3 * np.sin(t3)
    beta = np.degrees(np.arctan2(v, r))
    with np.errstate(invalid="ignore"):
        return ((elbow >= lim.elbow_min_deg) & (elbow <= lim.elbow_max_deg)
                & (beta >= lim.elevation_min_deg) & (beta <= lim.elevation_max_deg))


def workspace_volume_grid(g: GeometryArrays, spacing: float, limits: WorkspaceLimits | None = None) -> float:
    """The same volume by brute force: P on a cubic grid of the given spacing (m), each
    point through the inverse kinematics and the limits; count × spacing³.  One design."""
    lim = limits or default_limits()
    g1 = g.map(lambda a: float(np.asarray(a).reshape(-1)[0]))
    reach = g1.l1 + g1.w_II + g1.l2 + g1.l3 + g1.a_I + g1.a_II
    xs = np.arange(-reach, g1.l0 + reach, spacing) + spacing / 2
    ys = np.arange(-reach, reach, spacing) + spacing / 2
    zs = np.arange(g1.a1 + g1.h, g1.a1 + g1.h + g1.l2 + g1.l3, spacing) + spacing / 2
    count = 0
    gx = g.map(lambda a: np.asarray(a, dtype=float).reshape(-1)[0])
    for z in zs:  # a loop over grid slices (a test reference), vectorized within each slice
        xx, yy = np.meshgrid(xs, ys, indexing="ij")
        pose = np.stack([xx.ravel(), yy.ravel(), np.full(xx.size, z), np.zeros(xx.size)], -1)
        theta, ok = inverse_kinematics(gx, pose)
        good = ok.all(-1) & within_limits(gx, theta, lim).all(-1)
        count += int(good.sum())
    return count * spacing**3
