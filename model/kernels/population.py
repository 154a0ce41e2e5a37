"""The SMG's population evaluation in one compiled pass: per design, the 6×6 and indices at the
reference pose, the test cycle's postures (reachability, or with `cycle_stiffness` the 6×6 and
indices at every cycle pose, reduced to their least and mean values over the evaluable poses) and
the workspace volume, from the batch packed once (:attr:`model.smg.batch.DesignBatch.kernel_arrays`).
The same computations as the separate calls it replaces (:func:`model.kernels.smg.smg_stiffness_batch`
on each design's poses, :func:`model.kernels.smg.posture_item` (here its ok-ness alone,
:func:`model.kernels.smg.posture_ok`), :func:`model.kernels.indices.indices_one`,
:func:`model.kernels.workspace.workspace_item`), which the tests compare it with; status codes as
:mod:`model.kernels.smg`'s."""

from __future__ import annotations

import numpy as np

from ._jit import jit
from .indices import indices_one
from .smg import posture_ok, smg_stiffness_batch
from .workspace import workspace_item

__all__ = ["smg_population_batch"]


@jit
def smg_population_batch(geo, kart_p, mem_p, kart_d, mem_d, lengths, ref_poses, cycle_poses, cycle_stiffness, lim,
                         gx, gw, ref_scal, ref_code, cycle_ok, cycle_scal, volume):
    """nd designs: ref_poses (nd, 4), cycle_poses (nd, nc, 4) (nc may be 0), lim, gx, gw as
    :func:`model.kernels.workspace.workspace_item`'s.  Writes ref_scal (nd, 4) κ_t, κ_r, λ_min(K22),
    λ_min(K11) at the reference pose (NaN unless ref_code (nd,) is 0); cycle_ok (nd,) the fraction of
    cycle poses whose posture (or, with `cycle_stiffness`, whose stiffness) is evaluable; cycle_scal
    (nd, 2, 4) the least and the mean of the four indices over those poses (NaN when none is, or
    without `cycle_stiffness`); volume (nd,) m³."""
    nd = geo.shape[0]
    nc = cycle_poses.shape[1]
    width = 1 + (nc if cycle_stiffness else 0)  # the reference pose, then the cycle's
    poses = np.empty((1, width, 4))
    k = np.empty((1, width, 6, 6))
    theta = np.empty((1, width, 2, 4))
    shear = np.empty((1, width, 2, 2))
    margin = np.empty((1, width))
    code = np.empty((1, width), dtype=np.int64)
    ca = np.empty(4)
    sa = np.empty(4)
    s4 = np.empty(4)
    for d in range(nd):
        g = geo[d]
        for i in range(4):
            ca[i], sa[i] = np.cos(g[9 + i]), np.sin(g[9 + i])
        dk = 0 if kart_p.shape[0] == 1 else d
        for i in range(4):
            poses[0, 0, i] = ref_poses[d, i]
        for ip in range(width - 1):
            for i in range(4):
                poses[0, 1 + ip, i] = cycle_poses[d, ip, i]
        smg_stiffness_batch(geo[d:d + 1], kart_p[dk:dk + 1], mem_p[d:d + 1], kart_d[dk:dk + 1], mem_d[d:d + 1],
                            lengths[d:d + 1], poses, k, theta, shear, margin, code)
        ref_code[d] = code[0, 0]
        indices_one(k[0, 0], ref_scal[d])
        count = 0
        for i in range(4):
            cycle_scal[d, 0, i] = np.inf
            cycle_scal[d, 1, i] = 0.0
        for ip in range(nc):
            if cycle_stiffness:
                c = code[0, 1 + ip]
                if c == 0:
                    indices_one(k[0, 1 + ip], s4)
                    for i in range(4):
                        cycle_scal[d, 0, i] = min(cycle_scal[d, 0, i], s4[i])
                        cycle_scal[d, 1, i] += s4[i]
            else:
                c = 0 if posture_ok(g, cycle_poses[d, ip], ca, sa) else 1
            if c == 0:
                count += 1
        cycle_ok[d] = count / nc if nc else np.nan
        for i in range(4):
            if count == 0 or not cycle_stiffness:
                cycle_scal[d, 0, i] = np.nan
                cycle_scal[d, 1, i] = np.nan
            else:
                cycle_scal[d, 1, i] /= count
        volume[d] = workspace_item(g, lim, gx, gw)
