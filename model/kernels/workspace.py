"""The SMG's workspace volume, compiled (MODEL.md §9, thesis Ch. 5): the same integral as the
NumPy reference :func:`model.smg.workspace.workspace_volume`, which the tests compare it with
(1e-12): per height node v of a Gauss–Legendre rule, each limb's radial interval of wrist points,
the two annuli about the limbs' centres and their intersection's area by inclusion–exclusion of
four circle–circle lens areas.  Lengths m, angles degrees on input, volumes m³."""

from __future__ import annotations

import numpy as np

from ._jit import jit

__all__ = ["lens_area", "workspace_item", "workspace_volume_batch"]


@jit
def lens_area(r1, r2, d):
    """Area of the intersection of two disks of radii r1, r2 (negative: 0) with centres d apart."""
    r1 = max(r1, 0.0)
    r2 = max(r2, 0.0)
    if d <= abs(r1 - r2):
        small = min(r1, r2)
        return np.pi * small * small
    if not d < r1 + r2:
        return 0.0
    a1 = np.arccos(min(max((d * d + r1 * r1 - r2 * r2) / (2 * d * r1), -1.0), 1.0))
    a2 = np.arccos(min(max((d * d + r2 * r2 - r1 * r1) / (2 * d * r2), -1.0), 1.0))
    tri = 0.5 * np.sqrt(max((-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2), 0.0))
    return r1 * r1 * a1 + r2 * r2 * a2 - tri


@jit
def workspace_item(g, lim, gx, gw):
    """The workspace volume (m³) of one design: g a row of :data:`model.kernels.smg.GEO_FIELDS`,
    lim (4,) the limits (elbow min, max, elevation min, max; degrees), gx, gw the Gauss–Legendre
    nodes and weights on [−1, 1]."""
    l0, l1, l2, l3, w_ii, a_ii, a_i = g[0], g[1], g[3], g[4], g[5], g[6], g[7]
    dmin = np.sqrt(max(l2 * l2 + l3 * l3 + 2 * l2 * l3 * np.cos(np.radians(lim[1])), 0.0))
    dmax = np.sqrt(l2 * l2 + l3 * l3 + 2 * l2 * l3 * np.cos(np.radians(lim[0])))
    bmin, bmax = np.radians(lim[2]), np.radians(lim[3])
    top = dmax * np.sin(bmax)
    c_i, c_ii = l1, l1 + w_ii
    dist = abs(l0 - a_ii - a_i)
    tb, tt = np.tan(bmax), np.tan(bmin)
    total = 0.0
    for k in range(gx.shape[0]):
        v = top * (gx[k] + 1) / 2
        lo = max(np.sqrt(max(dmin * dmin - v * v, 0.0)), v / tb)
        hi = min(np.sqrt(max(dmax * dmax - v * v, 0.0)), v / tt)
        if not (v > 0 and v < top and lo < hi):
            continue
        in_i, out_i = max(c_i + lo, 0.0), c_i + hi
        in_ii, out_ii = max(c_ii + lo, 0.0), c_ii + hi
        area = (lens_area(out_i, out_ii, dist) - lens_area(out_i, in_ii, dist) - lens_area(in_i, out_ii, dist)
                + lens_area(in_i, in_ii, dist))
        total += max(area, 0.0) * gw[k]
    return total * top / 2


@jit
def workspace_volume_batch(geo, lim, gx, gw, out):
    """out (nd,) the workspace volumes (m³) of geo (nd, 14) rows (see :func:`workspace_item`)."""
    for d in range(geo.shape[0]):
        out[d] = workspace_item(geo[d], lim, gx, gw)
