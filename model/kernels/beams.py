"""The Euler–Bernoulli member's 12×12 in F0 (thesis (3.12)–(3.14)), compiled: the same matrix as
:func:`model.springs.beam_stiffness` (its NumPy reference), ``K0 = D K Dᵀ`` with D = diag(R, R, R, R)
and R's columns the member's axes (x along it, y = z × x, z the axis of EI_z), written block by
block of 3×3.  Units: m, N, N·m²; SAD [θ; δ] per end, each referred to its own end point.
"""

from __future__ import annotations

import numpy as np

from ._jit import jit

__all__ = ["beam_global"]


@jit
def beam_global(length, ea, gj, ei_y, ei_z, x, z, out):
    """length, ea, gj, ei_y, ei_z (B,); x, z (B, 3) unit axes; out (B, 12, 12)."""
    nbat = out.shape[0]
    kl = np.zeros((12, 12))
    rot = np.empty((3, 3))
    tmp = np.empty((3, 3))
    for b in range(nbat):
        L = length[b]
        ax = ea[b] / L
        to = gj[b] / L
        z12, z6, z4, z2 = 12 * ei_z[b] / L**3, 6 * ei_z[b] / L**2, 4 * ei_z[b] / L, 2 * ei_z[b] / L
        y12, y6, y4, y2 = 12 * ei_y[b] / L**3, 6 * ei_y[b] / L**2, 4 * ei_y[b] / L, 2 * ei_y[b] / L
        # local [θi; δi; θj; δj]: θ = 0..2, δ = 3..5 (end i), 6..8, 9..11 (end j)
        kl[3, 3] = ax
        kl[3, 9] = -ax
        kl[9, 9] = ax
        kl[0, 0] = to
        kl[0, 6] = -to
        kl[6, 6] = to
        kl[4, 4] = z12
        kl[4, 2] = z6
        kl[4, 10] = -z12
        kl[4, 8] = z6
        kl[2, 2] = z4
        kl[2, 10] = -z6
        kl[2, 8] = z2
        kl[10, 10] = z12
        kl[10, 8] = -z6
        kl[8, 8] = z4
        kl[5, 5] = y12
        kl[5, 1] = -y6
        kl[5, 11] = -y12
        kl[5, 7] = -y6
        kl[1, 1] = y4
        kl[1, 11] = y6
        kl[1, 7] = y2
        kl[11, 11] = y12
        kl[11, 7] = y6
        kl[7, 7] = y4
        for i in range(12):
            for j in range(i):
                kl[i, j] = kl[j, i] if kl[j, i] != 0.0 else kl[i, j]
                kl[j, i] = kl[i, j]
        x0, x1, x2 = x[b, 0], x[b, 1], x[b, 2]
        z0, z1, z2_ = z[b, 0], z[b, 1], z[b, 2]
        y0, y1, y2_ = z1 * x2 - z2_ * x1, z2_ * x0 - z0 * x2, z0 * x1 - z1 * x0
        rot[0, 0], rot[1, 0], rot[2, 0] = x0, x1, x2
        rot[0, 1], rot[1, 1], rot[2, 1] = y0, y1, y2_
        rot[0, 2], rot[1, 2], rot[2, 2] = z0, z1, z2_
        for bi in range(4):
            for bj in range(bi, 4):
                for i in range(3):
                    for j in range(3):
                        acc = 0.0
                        for t in range(3):
                            acc += rot[i, t] * kl[3 * bi + t, 3 * bj + j]
                        tmp[i, j] = acc
                for i in range(3):
                    for j in range(3):
                        acc = 0.0
                        for t in range(3):
                            acc += tmp[i, t] * rot[j, t]
                        out[b, 3 * bi + i, 3 * bj + j] = acc
                        out[b, 3 * bj + j, 3 * bi + i] = acc
        for i in range(12):
            for j in range(12):
                kl[i, j] = 0.0
