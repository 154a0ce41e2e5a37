"""Rigid motions applied to points, compiled: ``R x + p`` for the generic path's bodies
(:func:`model.robot.posture._apply`), the motions strided views of the limbs' forward
kinematics, the points shared across poses (broadcast by index, not copied).  Lengths m.
"""

from __future__ import annotations

from ._jit import jit

__all__ = ["apply_motion"]


@jit
def apply_motion(rot, pos, x, out):
    """out (nd, m, 3) = rot x + pos for rot (nd, m, 3, 3), pos (nd, m, 3) and x (nd or 1, m or 1, 3)
    (a length-1 axis of x broadcast); each component summed as rot[i, 0] x0 + rot[i, 1] x1 +
    rot[i, 2] x2, then + pos."""
    nd, m = out.shape[0], out.shape[1]
    xd, xm = x.shape[0] > 1, x.shape[1] > 1
    for d in range(nd):
        for j in range(m):
            a = d if xd else 0
            b = j if xm else 0
            x0, x1, x2 = x[a, b, 0], x[a, b, 1], x[a, b, 2]
            for i in range(3):
                out[d, j, i] = rot[d, j, i, 0] * x0 + rot[d, j, i, 1] * x1 + rot[d, j, i, 2] * x2 + pos[d, j, i]
